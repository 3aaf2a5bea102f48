"""``cprim import``: bring logs recorded elsewhere into the data directory and the catalog.

Inputs are what :func:`pipeline.logs.read_recording` reads: ROS 2 MCAP files, rosbag2
folders, ROS 1 ``.bag`` files, CSV files and the hand-held ``.dat`` recordings
(invariants_mat), one path or every log under a folder (:mod:`services.ingest.import_inputs`).
Each is read whole (compensated with ``--tool`` when given; ``.dat`` files with their own
tool; the topics named by ``--wrench-topic`` / ``--pose-topic``, or the pose from TF with
``--pose-from-tf``; decoding bounded by ``CPRIM_MAX_CHUNK_BYTES`` /
``CPRIM_MAX_DECOMPRESSED_BYTES``), written as a project MCAP file (ROS 2 profile,
``/<robot>/ft_sensor/wrench`` and ``/<robot>/tcp_pose``) under
``<data_dir>/imports/<robot dir>/<id>.mcap``, and registered as ``closed`` with its teach
events and its absolute path.

The wrench keeps the frame its headers named where no tool rotated it (a raw ``link_ft``
stays ``link_ft``; the pose's frame is the base frame, as the readers take it); with
``--tool`` it is compensated into the base frame and says so.

Each input is all or nothing: its file is written under a temporary name, moved into place
once complete, and registered after that; on any failure neither the file nor a row stays.
A file whose SHA-256 a log of the same robot already has is not stored twice: its row says
``duplicate`` and names that log. :func:`iter_import` yields one :class:`ImportRow` per
input as it goes, so a command that stops half-way (a catalog failure) still has the rows,
and the ids, of what was done.
"""

from __future__ import annotations

import hashlib
import logging
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from cprim.pipeline.errors import LogTooLargeError, PipelineError
from cprim.pipeline.logs import DecodeLimits, write_demonstration_mcap
from cprim.pipeline.logs.recording import read_recording
from cprim.pipeline.tool_file import load_tool
from cprim.schemas.robot import robot_dirname, robot_name_problem
from cprim.services.errors import ConfigError
from cprim.services.limits import limit_message
from cprim.services.registry.catalog import Catalog, TeachEvent

Status = Literal["imported", "duplicate", "refused"]

logger = logging.getLogger("cprim.ingest")


@dataclass(frozen=True)
class ReadOptions:
    """How each input is read (the command's flags)."""

    wrench_topic: str | None = None
    pose_topic: str | None = None
    pose_from_tf: tuple[str, str] | None = None
    limits: DecodeLimits | None = None


@dataclass(frozen=True)
class ImportRow:
    """What became of one input.

    Attributes
    ----------
    source
        The input (file or bag folder).
    status
        ``imported`` (a new log), ``duplicate`` (a log of the robot already has this file:
        ``log_id`` is that one) or ``refused`` (``reason`` says why; nothing was kept).
    log_id, path
        The catalog id and the absolute path of the stored file (not for ``refused``).
    messages
        Wrench and pose messages in the stored file.
    reason
        Why it was refused (one line naming the file).
    warnings
        What the reader recovered or assumed.
    """

    source: Path
    status: Status
    log_id: str | None = None
    path: Path | None = None
    messages: int = 0
    reason: str = ""
    warnings: tuple[str, ...] = field(default=())

    def as_json(self) -> dict[str, Any]:
        """The row for ``--json``: every attribute, paths as strings."""
        return {
            "source": str(self.source),
            "status": self.status,
            "log_id": self.log_id,
            "path": None if self.path is None else str(self.path),
            "messages": self.messages,
            "reason": self.reason or None,
            "warnings": list(self.warnings),
        }


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _one_line(exc: PipelineError) -> str:
    if isinstance(exc, LogTooLargeError):
        return limit_message(exc)  # names the variable that sets the limit
    return " ".join(str(exc).split())


class Importer:
    """Import inputs one at a time into one data directory and its catalog.

    Parameters
    ----------
    catalog
        Where the logs are registered.
    data_dir
        The data directory (absolute: :func:`~services.ingest.import_inputs.check_data_dir`).
    robot
        The robot the logs belong to (:mod:`schemas.robot`).
    tool_file
        A tool model to compensate every input with.
    options
        Topics, pose from TF, decode limits.

    Raises
    ------
    ConfigError
        ``robot`` is not a robot name.
    ToolConfigError
        The tool file cannot be read.
    """

    def __init__(
        self,
        catalog: Catalog,
        data_dir: Path,
        *,
        robot: str,
        tool_file: Path | None = None,
        options: ReadOptions | None = None,
    ) -> None:
        problem = robot_name_problem(robot)
        if problem is not None:
            raise ConfigError(f"--robot: {problem}")
        self._catalog = catalog
        self._robot = robot
        self._tool = load_tool(tool_file) if tool_file is not None else None
        self._options = options or ReadOptions()
        self._target_dir = data_dir.absolute() / "imports" / robot_dirname(robot)

    def run(self, source: Path) -> ImportRow:
        """Import one input; a row ``refused`` if it cannot be read (nothing kept).

        Raises
        ------
        services.registry.errors.CatalogError
            The catalog cannot be written (the input's file is removed again).
        OSError
            The data directory cannot be written.
        """
        options = self._options
        try:
            recording = read_recording(
                source,
                self._tool,
                wrench_topic=options.wrench_topic,
                pose_topic=options.pose_topic,
                pose_from_tf=options.pose_from_tf,
                limits=options.limits,
            )
        except PipelineError as exc:
            return ImportRow(source, "refused", reason=_one_line(exc))
        demo = recording.demonstration
        robot = self._robot
        log_id = str(uuid.uuid4())
        self._target_dir.mkdir(parents=True, exist_ok=True)
        target = self._target_dir / f"{log_id}.mcap"
        partial = target.with_suffix(".mcap.partial")
        wrench_topic, pose_topic = f"/{robot}/ft_sensor/wrench", f"/{robot}/tcp_pose"
        warnings = tuple(recording.warnings)
        try:
            try:
                write_demonstration_mcap(
                    partial,
                    demo,
                    wrench_topic=wrench_topic,
                    pose_topic=pose_topic,
                    robot=robot,
                    wrench_frame_id=recording.wrench_frame_id,
                )
            except PipelineError as exc:
                return ImportRow(source, "refused", reason=_one_line(exc), warnings=warnings)
            sha256 = _sha256(partial)
            existing = self._catalog.find_by_sha256(sha256, robot=robot)
            if existing is not None:
                return ImportRow(
                    source,
                    "duplicate",
                    log_id=existing.id,
                    path=Path(existing.path),
                    messages=sum(existing.message_counts.values()),
                    reason=f"the same file as log {existing.id}",
                    warnings=warnings,
                )
            partial.replace(target)
        finally:
            partial.unlink(missing_ok=True)
        try:
            self._catalog.register(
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
                sha256=sha256,
                size_bytes=target.stat().st_size,
            )
            events = [
                TeachEvent(t_ns=e.t_ns, event=str(e.event), label=e.label) for e in recording.events
            ]
            if events:
                self._catalog.add_teach_events(log_id, events)
        except BaseException:
            target.unlink(missing_ok=True)
            self._forget(log_id)
            raise
        messages = len(demo.wrench_t_ns) + len(demo.pose_t_ns)
        return ImportRow(source, "imported", log_id, target, messages, warnings=warnings)

    def _forget(self, log_id: str) -> None:
        """Remove a half-registered log (its teach events failed); best effort."""
        try:
            self._catalog.delete(log_id)
        except Exception as exc:  # noqa: BLE001 - the first failure is the one to raise
            logger.warning(
                "import: cannot remove the half-registered log %s: %s",
                log_id,
                " ".join(str(exc).split()),
            )


def iter_import(
    inputs: tuple[Path, ...] | list[Path],
    data_dir: Path,
    *,
    robot: str,
    tool_file: Path | None = None,
    options: ReadOptions | None = None,
    catalog_url: str | None = None,
) -> Iterator[ImportRow]:
    """Import ``inputs`` into ``data_dir``; yield a row per input as each is done.

    Raises
    ------
    services.errors.ConfigError
        ``robot`` is not a robot name (before anything is read).
    pipeline.errors.ToolConfigError
        The tool file cannot be read.
    services.registry.errors.CatalogError
        The catalog cannot be written: the import stops; the rows yielded so far stand.
    """
    with Catalog.for_data_dir(data_dir, catalog_url) as catalog:
        importer = Importer(catalog, data_dir, robot=robot, tool_file=tool_file, options=options)
        for source in inputs:
            yield importer.run(source)


__all__ = ["ImportRow", "Importer", "ReadOptions", "Status", "iter_import"]
