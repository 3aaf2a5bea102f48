"""Demonstration logs: read one demonstration from an MCAP or CSV file, and write them.

:func:`read_demonstration` is the one entry point for reading; it picks the format by the
file's suffix. Every failure is a :class:`~pipeline.errors.LogReadError` (file problems) or
an :class:`~pipeline.errors.InvalidDemonstrationError` (the data do not make a
demonstration), with a one-line message that names the file.
"""

from __future__ import annotations

from pathlib import Path

from pipeline.errors import LogReadError
from pipeline.logs._common import LoadedDemonstration
from pipeline.logs.csv_io import read_demonstration_csv, write_demonstration_csv
from pipeline.logs.mcap_reader import read_demonstration_mcap
from pipeline.logs.mcap_writer import write_demonstration_mcap

#: File suffixes :func:`read_demonstration` accepts (compared case-insensitively).
SUFFIXES = (".mcap", ".csv")


def read_demonstration(
    path: str | Path, *, wrench_topic: str | None = None, pose_topic: str | None = None
) -> LoadedDemonstration:
    """Read the one demonstration held in ``path`` (``.mcap`` or ``.csv``).

    Parameters
    ----------
    path
        The file. ``.mcap``: ROS 2 MCAP with ``WrenchStamped`` and ``PoseStamped``
        channels. ``.csv``: columns ``t`` (s), ``px..pz`` (m), ``fx..fz`` (N), optional
        ``qx..qw`` and ``tx..tz`` (N m).
    wrench_topic, pose_topic
        MCAP only: the channel to use when the file has several of that type.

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
    source = Path(path)
    if not source.exists():
        raise LogReadError(f"{source}: no such file")
    if not source.is_file():
        raise LogReadError(f"{source}: not a file")
    suffix = source.suffix.lower()
    if suffix == ".mcap":
        return read_demonstration_mcap(source, wrench_topic=wrench_topic, pose_topic=pose_topic)
    if suffix == ".csv":
        return read_demonstration_csv(source)
    raise LogReadError(
        f"{source}: unknown log format {source.suffix or '(no suffix)'!r}; "
        f"accepted suffixes are {', '.join(SUFFIXES)}"
    )


__all__ = [
    "SUFFIXES",
    "LoadedDemonstration",
    "read_demonstration",
    "read_demonstration_csv",
    "read_demonstration_mcap",
    "write_demonstration_csv",
    "write_demonstration_mcap",
]
