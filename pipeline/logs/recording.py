"""Read a whole recording for segmentation: both streams and the teach events.

:func:`read_recording` picks the reader by what ``path`` is: a folder is a rosbag2 bag, and
files go by suffix (``.mcap``, ``.dat``, ``.csv``, and ``.bag``: a ROS 1 bag). CSV files and
``.dat`` recordings carry no teach events; MCAP files and bags do when they have a
``cprim_msgs/msg/TeachEvent`` channel.
"""

from __future__ import annotations

from pathlib import Path

from cprim.pipeline.compensation import compensate_demonstration
from cprim.pipeline.errors import LogReadError
from cprim.pipeline.logs.csv_io import read_demonstration_csv
from cprim.pipeline.logs.invariants import read_demonstration_invariants
from cprim.pipeline.logs.mcap_reader import read_demonstration_mcap
from cprim.pipeline.logs.mcap_stream import DecodeLimits
from cprim.pipeline.logs.rosbag2 import read_recording_rosbag1, read_recording_rosbag2
from cprim.pipeline.logs.teach_events import Recording, read_teach_events_mcap
from cprim.schemas.tool import ToolModel

#: File suffixes :func:`read_recording` accepts (besides rosbag2 folders).
RECORDING_SUFFIXES = (".mcap", ".bag", ".csv", ".dat")


def read_recording(
    path: str | Path,
    tool: ToolModel | None = None,
    *,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    events_topic: str | None = None,
    pose_from_tf: tuple[str, str] | None = None,
    configuration: str | None = None,
    limits: DecodeLimits | None = None,
) -> Recording:
    """Read the whole of one log, with its teach events, for cutting into demonstrations.

    Parameters
    ----------
    path
        A rosbag2 folder, or a ``.mcap``, ``.bag`` (ROS 1), ``.csv`` or ``.dat`` file.
    tool
        If given, the log's pose is the tracked frame in the world and its wrench the raw
        sensor reading; both are compensated with this model. For ``.dat`` files it replaces
        the tool of the file's configuration.
    wrench_topic, pose_topic, events_topic
        MCAP and bags: the topic to use where there are several of a type.
    pose_from_tf
        MCAP and bags: ``(BASE, TOOL)``, the pose of TOOL in BASE from the log's TF
        (``tf2_msgs/msg/TFMessage``) instead of a ``PoseStamped`` topic.
    configuration
        ``.dat`` only: a key of ``pipeline.logs.invariants.INVARIANTS_TOOLS``.
    limits
        ``.mcap`` and rosbag2: how much the file or bag may decompress to
        (:class:`~pipeline.logs.mcap_stream.DecodeLimits`).

    Returns
    -------
    Recording
        The streams as one demonstration, the events in time order, the warnings.

    Raises
    ------
    LogReadError
        If the path does not exist, has an unknown suffix, or cannot be read (subclasses
        say why).
    ToolConfigError, InvalidDemonstrationError
        If the ``.dat`` configuration is unknown, or the streams do not make a
        demonstration.
    """
    source = Path(path)
    suffix = source.suffix.lower()
    if source.is_dir() or (suffix == ".bag" and source.is_file()):
        read_bag = read_recording_rosbag2 if source.is_dir() else read_recording_rosbag1
        return read_bag(
            source,
            wrench_topic=wrench_topic,
            pose_topic=pose_topic,
            events_topic=events_topic,
            pose_from_tf=pose_from_tf,
            tool=tool,
            limits=limits,
        )
    if not source.exists():
        raise LogReadError(f"{source}: no such file or folder")
    if suffix == ".dat":
        loaded = read_demonstration_invariants(source, tool=tool, configuration=configuration)
        return Recording(demonstration=loaded.demonstration, warnings=loaded.warnings)
    if suffix == ".mcap":
        loaded = read_demonstration_mcap(
            source,
            wrench_topic=wrench_topic,
            pose_topic=pose_topic,
            pose_from_tf=pose_from_tf,
            limits=limits,
        )
        events = read_teach_events_mcap(source, events_topic, limits)
    elif suffix == ".csv":
        loaded = read_demonstration_csv(source)
        events = ()
    else:
        raise LogReadError(
            f"{source}: unknown log format {source.suffix or '(no suffix)'!r}; accepted are "
            f"rosbag2 folders and {', '.join(RECORDING_SUFFIXES)}"
        )
    demo = loaded.demonstration
    if tool is not None:  # the wrench is rotated into the base frame: no other frame is kept
        demo = compensate_demonstration(demo, tool)
    kept = loaded.wrench_frame_id if tool is None else None
    return Recording(
        demonstration=demo, events=events, warnings=loaded.warnings, wrench_frame_id=kept
    )
