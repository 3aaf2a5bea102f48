"""Demonstration logs: read them (MCAP, CSV, ``.dat``, rosbag2), write them, read recordings.

:func:`read_demonstration` is the one entry point for reading one demonstration; it picks
the format by the file's suffix (a folder is a rosbag2 bag). :func:`read_recording` reads a
whole log with its teach events, for segmentation. Every failure is a
:class:`~pipeline.errors.LogReadError` (file problems) or
an :class:`~pipeline.errors.InvalidDemonstrationError` (the data do not make a
demonstration), with a one-line message that names the file.
"""

from __future__ import annotations

from importlib import import_module
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cprim.pipeline.errors import LogReadError

if TYPE_CHECKING:  # the names load on first use: see __getattr__
    from cprim.pipeline.logs._common import LoadedDemonstration
    from cprim.pipeline.logs.csv_io import read_demonstration_csv, write_demonstration_csv
    from cprim.pipeline.logs.invariants import read_demonstration_invariants
    from cprim.pipeline.logs.mcap_reader import read_demonstration_mcap
    from cprim.pipeline.logs.mcap_stream import DecodeLimits
    from cprim.pipeline.logs.mcap_writer import write_demonstration_mcap
    from cprim.pipeline.logs.recording import read_recording
    from cprim.pipeline.logs.rosbag2 import read_demonstration_rosbag2
    from cprim.pipeline.logs.teach_events import Recording
    from cprim.schemas.tool import ToolModel

#: Where each public name is defined. A name loads its module on first use, so that a light
#: submodule (``pipeline.logs.mcap_stream``, which the API imports at start-up) does not pay
#: for the readers' rosbags and the compensation's scipy.
_SUBMODULES = {
    "DecodeLimits": "mcap_stream",
    "LoadedDemonstration": "_common",
    "Recording": "teach_events",
    "read_demonstration_csv": "csv_io",
    "read_demonstration_invariants": "invariants",
    "read_demonstration_mcap": "mcap_reader",
    "read_demonstration_rosbag2": "rosbag2",
    "read_recording": "recording",
    "write_demonstration_csv": "csv_io",
    "write_demonstration_mcap": "mcap_writer",
}


def __getattr__(name: str) -> Any:
    submodule = _SUBMODULES.get(name)
    if submodule is None:
        raise AttributeError(f"module 'cprim.pipeline.logs' has no attribute {name!r}")
    value = getattr(import_module(f"cprim.pipeline.logs.{submodule}"), name)
    globals()[name] = value
    return value


#: File suffixes :func:`read_demonstration` accepts (compared case-insensitively; ``.bag`` is
#: a ROS 1 bag); a folder is read as a rosbag2 bag.
SUFFIXES = (".mcap", ".bag", ".csv", ".dat")


def read_demonstration(
    path: str | Path,
    *,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    tool: ToolModel | None = None,
    limits: DecodeLimits | None = None,
) -> LoadedDemonstration:
    """Read the one demonstration held in ``path`` (``.mcap``, ``.bag``, ``.csv``, ``.dat``, a bag).

    Parameters
    ----------
    path
        The file. ``.mcap``: ROS 2 MCAP with ``WrenchStamped`` and ``PoseStamped``
        channels. ``.csv``: columns ``t`` (s), ``px..pz`` (m), ``fx..fz`` (N), optional
        ``qx..qw`` and ``tx..tz`` (N m). ``.dat``: an invariants_mat recording, compensated
        with the tool of its configuration. ``.bag``: a ROS 1 bag. A folder: a rosbag2 bag
        (``metadata.yaml``).
    wrench_topic, pose_topic
        MCAP and rosbag2: the channel to use when the file has several of that type.
    tool
        ``.dat``, MCAP and rosbag2: compensate the raw streams with this tool model (for
        ``.dat`` it replaces the configuration's tool).
    limits
        ``.mcap`` and rosbag2: how much the file or bag may decompress to
        (:class:`DecodeLimits`; default 64 MiB a chunk or message, 1 GiB a file or bag).

    Returns
    -------
    LoadedDemonstration
        The demonstration (``source`` is the path) and warnings about what was recovered.

    Raises
    ------
    LogReadError
        If the file does not exist, has another suffix, or cannot be read; subclasses
        ``MissingChannelError``, ``CorruptLogError`` and ``CsvFormatError`` say why.
    InvalidDemonstrationError
        If the file's data do not make a valid demonstration.
    """
    # Each reader (and the compensation's scipy) is imported by the branch that needs it.
    source = Path(path)
    if not source.exists():
        raise LogReadError(f"{source}: no such file")
    if source.is_dir() or (source.suffix.lower() == ".bag" and source.is_file()):
        from cprim.pipeline.logs.rosbag2 import read_demonstration_rosbag2  # noqa: PLC0415

        return read_demonstration_rosbag2(
            source, wrench_topic=wrench_topic, pose_topic=pose_topic, tool=tool, limits=limits
        )
    if not source.is_file():
        raise LogReadError(f"{source}: not a file")
    suffix = source.suffix.lower()
    if suffix == ".dat":
        from cprim.pipeline.logs.invariants import read_demonstration_invariants  # noqa: PLC0415

        return read_demonstration_invariants(source, tool=tool)
    if suffix == ".mcap":
        from cprim.pipeline.logs.mcap_reader import read_demonstration_mcap  # noqa: PLC0415

        loaded = read_demonstration_mcap(
            source, wrench_topic=wrench_topic, pose_topic=pose_topic, limits=limits
        )
    elif suffix == ".csv":
        from cprim.pipeline.logs.csv_io import read_demonstration_csv  # noqa: PLC0415

        loaded = read_demonstration_csv(source)
    else:
        raise LogReadError(
            f"{source}: unknown log format {source.suffix or '(no suffix)'!r}; "
            f"accepted suffixes are {', '.join(SUFFIXES)} (.bag: ROS 1), or a rosbag2 folder"
        )
    if tool is None:
        return loaded
    from cprim.pipeline.compensation import compensate_demonstration  # noqa: PLC0415
    from cprim.pipeline.logs._common import LoadedDemonstration  # noqa: PLC0415

    return LoadedDemonstration(
        compensate_demonstration(loaded.demonstration, tool), loaded.warnings
    )


__all__ = [
    "SUFFIXES",
    "DecodeLimits",
    "LoadedDemonstration",
    "Recording",
    "read_demonstration",
    "read_demonstration_csv",
    "read_demonstration_invariants",
    "read_demonstration_mcap",
    "read_demonstration_rosbag2",
    "read_recording",
    "write_demonstration_csv",
    "write_demonstration_mcap",
]
