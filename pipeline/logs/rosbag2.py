"""Read a rosbag2 folder (``metadata.yaml`` + ``.mcap`` or ``.db3``) or a ROS 1 ``.bag`` file.

Both are read by :func:`pipeline.logs.bags.read_bag_recording` (rosbags' AnyReader, after
the decode limits of :mod:`pipeline.logs.bag_limits`); see there for channels, times, frames
and the pose from TF. This module keeps the readers' public names.
"""

from __future__ import annotations

from pathlib import Path

from cprim.pipeline.logs._common import LoadedDemonstration
from cprim.pipeline.logs.bags import read_bag_recording
from cprim.pipeline.logs.mcap_stream import DecodeLimits
from cprim.pipeline.logs.teach_events import Recording
from cprim.schemas.tool import ToolModel


def read_recording_rosbag2(
    path: str | Path,
    *,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    events_topic: str | None = None,
    pose_from_tf: tuple[str, str] | None = None,
    tool: ToolModel | None = None,
    with_events: bool = True,
    limits: DecodeLimits | None = None,
) -> Recording:
    """Read a rosbag2 folder as a whole recording (:mod:`pipeline.logs.bags`)."""
    return read_bag_recording(
        path,
        ros1=False,
        wrench_topic=wrench_topic,
        pose_topic=pose_topic,
        events_topic=events_topic,
        pose_from_tf=pose_from_tf,
        tool=tool,
        with_events=with_events,
        limits=limits,
    )


def read_recording_rosbag1(
    path: str | Path,
    *,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    events_topic: str | None = None,
    pose_from_tf: tuple[str, str] | None = None,
    tool: ToolModel | None = None,
    with_events: bool = True,
    limits: DecodeLimits | None = None,
) -> Recording:
    """Read a ROS 1 ``.bag`` file as a whole recording (the same as a rosbag2 folder)."""
    return read_bag_recording(
        path,
        ros1=True,
        wrench_topic=wrench_topic,
        pose_topic=pose_topic,
        events_topic=events_topic,
        pose_from_tf=pose_from_tf,
        tool=tool,
        with_events=with_events,
        limits=limits,
    )


def read_demonstration_rosbag2(
    path: str | Path,
    *,
    wrench_topic: str | None = None,
    pose_topic: str | None = None,
    pose_from_tf: tuple[str, str] | None = None,
    tool: ToolModel | None = None,
    limits: DecodeLimits | None = None,
) -> LoadedDemonstration:
    """Read a rosbag2 folder, or a ROS 1 ``.bag`` file, as one demonstration."""
    recording = read_bag_recording(
        path,
        ros1=Path(path).suffix.lower() == ".bag" and Path(path).is_file(),
        wrench_topic=wrench_topic,
        pose_topic=pose_topic,
        pose_from_tf=pose_from_tf,
        tool=tool,
        with_events=False,
        limits=limits,
    )
    return LoadedDemonstration(demonstration=recording.demonstration, warnings=recording.warnings)
