"""``cprim import``: bring logs recorded elsewhere into the data directory and the catalog.

Inputs are what :func:`pipeline.logs.read_recording` reads: ROS 2 MCAP files, rosbag2
folders, CSV files and the hand-held ``.dat`` recordings (invariants_mat). Each is read
whole (compensated with ``--tool`` when given; ``.dat`` files with their own tool; MCAP
decoding bounded by ``CPRIM_MAX_CHUNK_BYTES`` / ``CPRIM_MAX_DECOMPRESSED_BYTES``), written
as a project MCAP file (ROS 2 profile, ``/<robot>/ft_sensor/wrench`` and
``/<robot>/tcp_pose``) under ``<data_dir>/imports/<robot dir>/<id>.mcap``, and registered as
``closed`` with its teach events. ``--robot`` must be a robot name (:mod:`schemas.robot`),
so the file is always inside the data directory and the topics are ROS names. The file is
written under a temporary name and moved into place only once complete, and registered
only after that, so a bad input leaves neither a file nor a catalog row behind.
"""

from __future__ import annotations

import hashlib
import uuid
from dataclasses import dataclass
from pathlib import Path

from cprim.pipeline.logs import DecodeLimits, write_demonstration_mcap
from cprim.pipeline.logs.recording import read_recording
from cprim.pipeline.tool_file import load_tool
from cprim.schemas.robot import robot_dirname, robot_name_problem
from cprim.services.errors import ConfigError
from cprim.services.registry.catalog import Catalog, TeachEvent


@dataclass(frozen=True)
class ImportedLog:
    """One imported log: its catalog id, where it came from and where it is now."""

    log_id: str
    source: Path
    path: Path
    messages: int
    warnings: tuple[str, ...]


def _inputs(path: Path) -> list[Path]:
    # A folder with metadata.yaml is one rosbag2 bag; another folder is imported file by file.
    if path.is_dir() and not (path / "metadata.yaml").exists():
        return sorted(p for p in path.iterdir() if p.suffix.lower() in {".mcap", ".csv", ".dat"})
    return [path]


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def import_logs(
    path: Path,
    data_dir: Path,
    *,
    robot: str,
    tool_file: Path | None = None,
    limits: DecodeLimits | None = None,
) -> list[ImportedLog]:
    """Import ``path`` (a file, a bag, or a folder of files) into ``data_dir``.

    Raises
    ------
    services.errors.ConfigError
        ``robot`` is not a robot name (:mod:`schemas.robot`).
    pipeline.errors.PipelineError
        The first input that cannot be read, with file and reason; nothing of it is kept.
    services.errors.CatalogError
        The catalog cannot be written.
    """
    problem = robot_name_problem(robot)
    if problem is not None:
        raise ConfigError(f"--robot: {problem}")
    tool = load_tool(tool_file) if tool_file is not None else None
    data_dir.mkdir(parents=True, exist_ok=True)
    target_dir = data_dir / "imports" / robot_dirname(robot)
    imported: list[ImportedLog] = []
    with Catalog.for_data_dir(data_dir) as catalog:
        for source in _inputs(path):
            recording = read_recording(source, tool, limits=limits)
            demo = recording.demonstration
            log_id = str(uuid.uuid4())
            target_dir.mkdir(parents=True, exist_ok=True)
            target = target_dir / f"{log_id}.mcap"
            partial = target.with_suffix(".mcap.partial")
            wrench_topic, pose_topic = f"/{robot}/ft_sensor/wrench", f"/{robot}/tcp_pose"
            try:
                write_demonstration_mcap(
                    partial, demo, wrench_topic=wrench_topic, pose_topic=pose_topic, robot=robot
                )
                partial.replace(target)
            finally:
                partial.unlink(missing_ok=True)
            try:
                catalog.register(
                    robot=robot,
                    path=target,
                    status="closed",
                    log_id=log_id,
                    topics={
                        wrench_topic: "geometry_msgs/msg/WrenchStamped",
                        pose_topic: "geometry_msgs/msg/PoseStamped",
                    },
                    message_counts={
                        wrench_topic: len(demo.wrench_t_ns),
                        pose_topic: len(demo.pose_t_ns),
                    },
                    start_ns=int(min(demo.pose_t_ns[0], demo.wrench_t_ns[0])),
                    end_ns=int(max(demo.pose_t_ns[-1], demo.wrench_t_ns[-1])),
                    sha256=_sha256(target),
                    size_bytes=target.stat().st_size,
                )
                events = [
                    TeachEvent(t_ns=e.t_ns, event=str(e.event), label=e.label)
                    for e in recording.events
                ]
                if events:
                    catalog.add_teach_events(log_id, events)
            except BaseException:
                target.unlink(missing_ok=True)
                raise
            messages = len(demo.wrench_t_ns) + len(demo.pose_t_ns)
            imported.append(
                ImportedLog(log_id, source, target, messages, tuple(recording.warnings))
            )
    return imported
