"""The recorder: samples in, one MCAP file per robot per session out, catalogued.

:meth:`Recorder.record` is the hot path. It runs under one lock (on Zenoh's threads, or on
the writer thread of the queue handoff): a cached route lookup, the cheap CDR check, the
attachment's two integers, ``Writer.add_message`` with the bytes as received. Everything
slow happens in :meth:`Recorder.flush_pass`, which the ingest's flusher thread calls every
half flush interval: it closes the open chunks (so a crash loses at most that much), rotates
files by duration and size, an idle stream's file after ``rotate_idle_s`` without a teach
event (and, if asked, after each teach 'stop'), fsyncs, and talks to the catalog
(registration, teach events, closing rows) outside the lock.

Unless ``record_executing`` is set, the state samples of a robot that is executing
(:class:`~services.ingest.executing.ExecutionWatch`, fed by :meth:`Recorder.command`) are
left out and counted per robot.
"""

from __future__ import annotations

import logging
import threading
import time
import uuid
from collections.abc import Callable
from datetime import UTC, datetime
from pathlib import Path

from cprim.pipeline.logs import ros2
from cprim.services.ingest.executing import ExecutionWatch
from cprim.services.ingest.keys import KeyParser
from cprim.services.ingest.logfile import LogFile, Opener, OsFile, error_kind
from cprim.services.ingest.routes import Rejection, RobotState, Route, Router
from cprim.services.ingest.settings import IngestSettings
from cprim.services.ingest.status import Problems
from cprim.services.registry.catalog import Catalog, TeachEvent
from cprim.services.registry.errors import CatalogError
from cprim.services.registry.models import TEACH_EVENTS
from cprim.services.robotbus.attachment import decode_fields

_NS_PER_S = 1_000_000_000
_UINT32_MASK = 0xFFFFFFFF
_FINISH_ATTEMPTS = 3

logger = logging.getLogger("cprim.ingest")


def robot_dirname(robot: str) -> str:
    """The directory/file name of a robot: ``fleet/robot_7`` -> ``fleet__robot_7``.

    ROS 2 names never contain ``__``, so the mapping is one to one.
    """
    return robot.replace("/", "__")


class Recorder:
    """Record samples of many robots into MCAP files and register them in the catalog.

    Parameters
    ----------
    settings
        The ingest's settings (data directory, rotation, compression, limits).
    catalog
        Where every file is registered.
    opener
        Creates a file's :class:`~services.ingest.logfile.FileTarget` (tests pass a failing
        disk).
    session
        The session id in file names and metadata (random if not given).
    clock
        Monotonic seconds, by which files rotate by age and after a teach ``stop`` (tests
        pass one they advance).
    """

    def __init__(
        self,
        settings: IngestSettings,
        catalog: Catalog,
        *,
        opener: Opener = OsFile,
        session: str | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._settings = settings
        self._clock = clock
        self._catalog = catalog
        self._opener = opener
        self.session = session or uuid.uuid4().hex[:8]
        self.problems = Problems(logger)
        self.router = Router(KeyParser(settings.topic_types, settings.namespace_depth))
        self._lock = threading.Lock()
        self._space = threading.Condition(self._lock)
        self._closed = False
        self._unfinished: list[tuple[LogFile, int]] = []
        self._flood = settings.flood_msgs_per_s
        self._max_pending = settings.max_pending_bytes
        self._routes = self.router.cache
        self._rotate_on_stop = settings.rotate_on_teach_stop
        self._rotate_delay_s = settings.flush_interval_s / 2
        self._detached: list[LogFile] = []  # rotated in the hot path, finished by the flusher
        self.watch: ExecutionWatch | None = None
        if not settings.record_executing:
            self.watch = ExecutionWatch(settings.execution_hold_s, settings.namespace_depth)

    def command(self, key: str, payload: bytes, _attachment: bytes | None, receive_ns: int) -> None:
        """Note an executor's command sample (the command subscribers' sink).

        A robot's command that does not decode is counted (``bad_command``), not recorded.
        """
        if self.watch is not None and not self.watch.command(key, payload, receive_ns):
            self.problems.count("bad_command", key, f"{len(payload)}-byte payload")

    # ---------------------------------------------------------------- hot path
    def record(  # noqa: PLR0912 - the hot path stays one function: a call costs
        self, key: str, payload: bytes, attachment: bytes | None, receive_ns: int
    ) -> bool:
        """Record one sample; return whether it was written (else it was counted).

        ``payload`` is stored as is; ``attachment`` (rmw_zenoh's) gives the MCAP sequence
        and publish time, else a per-channel counter and ``receive_ns`` do; ``receive_ns``
        is the log time.
        """
        with self._lock:
            route = self._routes.get(key) or self.router.resolve(key)
            if route.__class__ is not Route or self._closed:
                return self._refuse(key, route)
            assert isinstance(route, Route)  # for mypy; the line above decided
            problem = route.check.problem(payload)
            if problem is not None:
                self.problems.count(problem, key, f"{len(payload)}-byte payload")
                return False
            channel = route.channel
            watch = self.watch
            if (
                watch is not None
                and not channel.is_teach
                and watch.executing(route.robot.robot, receive_ns)
            ):
                return False
            publish_ns, sequence = receive_ns, channel.count
            if attachment is not None:
                fields = decode_fields(attachment)
                if fields is None or fields[1] < 0:
                    self.problems.count("bad_attachment", key, f"{len(attachment)} bytes")
                else:
                    sequence, publish_ns = fields
                    if publish_ns > channel.last_publish_ns:
                        channel.last_publish_ns = publish_ns
                    else:
                        self._order_problem(key, publish_ns, channel.last_publish_ns)
            channel.window_count += 1
            if channel.window_count > self._flood:
                if receive_ns - channel.window_start_ns < _NS_PER_S:
                    self.problems.count("flood", key, f"over {self._flood} msgs/s")
                channel.window_start_ns, channel.window_count = receive_ns, 0
            if channel.is_teach and self._rotate_on_stop:
                self._teach_rotation(route.robot, payload, receive_ns)
            log = route.robot.file
            if log is None or log.stream.pending_bytes > self._max_pending:
                log = self._file_slow(route.robot, key)
                if log is None:
                    return False
            if channel.file is not log:
                channel.channel_id = log.register_channel(
                    channel.topic, channel.msgtype, channel.type_hash
                )
                channel.file = log
            channel_id = channel.channel_id
            log.writer.add_message(
                channel_id, receive_ns, payload, publish_ns, sequence & _UINT32_MASK
            )
            log.counts[channel_id] += 1
            channel.count += 1
            if receive_ns > log.end_ns:
                log.end_ns = receive_ns
                if not log.start_ns:
                    log.start_ns = receive_ns
            if channel.is_teach:
                log.teach_pending.append((receive_ns, payload))
                self._note_teach(log, payload, receive_ns)
            return True

    def _note_teach(self, log: LogFile, payload: bytes, receive_ns: int) -> None:
        """Keep the file's teaching state for the idle rotation (teach events are rare)."""
        event = teach_event(payload, receive_ns)
        if event is not None:
            log.taught_mono_s = self._clock()
            log.demonstrating = event.event == "start"

    def _teach_rotation(self, robot: RobotState, payload: bytes, receive_ns: int) -> None:
        """``rotate_on_teach_stop``: a file ends after a ``stop``, or at the next ``start``.

        The rotation waits half a flush interval after the ``stop``, so that samples of the
        demonstration still in flight (and a ``discard`` right after) land in its file; a
        ``start`` before then opens the next file at once.
        """
        log = robot.file
        event = teach_event(payload, receive_ns) if log is not None else None
        if log is None or event is None:
            return
        if event.event == "stop" and log.rotate_at_mono_s is None:
            log.rotate_at_mono_s = self._clock() + self._rotate_delay_s
        elif event.event == "start" and log.rotate_at_mono_s is not None:
            robot.file = None
            self._detached.append(log)

    def _refuse(self, key: str, route: Route | Rejection) -> bool:
        if self._closed:
            self.problems.count("dropped_after_stop", key)
        elif isinstance(route, Rejection):
            self.problems.count(route.kind, key, route.reason)
        return False

    def _order_problem(self, key: str, publish_ns: int, last_ns: int) -> None:
        kind = "duplicate_time" if publish_ns == last_ns else "out_of_order_time"
        self.problems.count(kind, key, f"publish time {publish_ns} after {last_ns}")

    def _file_slow(self, robot: RobotState, key: str) -> LogFile | None:
        """The robot's file when it must be opened or its buffer is full (disk refusing)."""
        deadline = time.monotonic() + self._settings.backpressure_timeout_s
        while True:
            log = robot.file or self._open(robot)
            if log is None:
                self.problems.count("dropped_backpressure", key, "cannot create a file")
                return None
            if log.stream.pending_bytes <= self._max_pending:
                return log
            # Wait (the lock is released meanwhile) for the flusher to write the buffer out.
            now = time.monotonic()
            if now >= deadline or self._closed:
                self.problems.count("dropped_backpressure", key, "write buffer full")
                return None
            self._space.wait(deadline - now)

    def _open(self, robot: RobotState) -> LogFile | None:
        name = robot_dirname(robot.robot)
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        path = (
            self._settings.data_dir / name / f"{name}_{stamp}_{self.session}_{robot.part:03d}.mcap"
        )
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            target = self._opener(path)
        except OSError as exc:
            self.problems.count(error_kind(exc), str(path), exc.strerror or str(exc))
            return None
        robot.part += 1
        robot.file = LogFile.open(
            path,
            robot=robot.robot,
            log_id=str(uuid.uuid4()),
            session=self.session,
            part=robot.part - 1,
            target=target,
            compression=self._settings.compression,
            chunk_bytes=self._settings.chunk_bytes,
            on_error=lambda exc: self.problems.count(
                error_kind(exc), str(path), exc.strerror or str(exc)
            ),
            opened_mono_s=self._clock(),
        )
        return robot.file

    # ---------------------------------------------------------------- flusher
    def flush_pass(self) -> None:
        """Close open chunks, rotate, fsync, and update the catalog (the flusher's work)."""
        now = self._clock()
        open_files: list[LogFile] = []
        with self._lock:
            detached, self._detached = self._detached, []
            for robot in self.router.robots.values():
                log = robot.file
                if log is None:
                    continue
                age_s = now - log.opened_mono_s
                idle_s = now - (log.taught_mono_s or log.opened_mono_s)
                if (
                    log.size_bytes >= self._settings.rotate_bytes
                    or age_s >= self._settings.rotate_s
                    or (not log.demonstrating and idle_s >= self._settings.rotate_idle_s)
                    or (log.rotate_at_mono_s is not None and now >= log.rotate_at_mono_s)
                ):
                    robot.file = None
                    detached.append(log)
                    continue
                log.flush()
                open_files.append(log)
            teach = [(log, log.teach_pending) for log in open_files + detached if log.teach_pending]
            for log, _events in teach:
                log.teach_pending = []
            self._space.notify_all()
        for log in open_files:
            log.stream.fsync()
        for log in open_files + detached:
            self._register(log)
        for log, events in teach:
            self._store_teach_events(log, events)
        self._unfinished.extend((log, 0) for log in detached)
        self._finish_pending(final=False)

    def close(self) -> None:
        """Finish every file (summary, fsync, catalog ``closed``); later samples are dropped."""
        with self._lock:
            self._closed = True
            detached, self._detached = self._detached, []
            for robot in self.router.robots.values():
                if robot.file is not None:
                    detached.append(robot.file)
                    robot.file = None
            self._space.notify_all()
        for log in detached:
            self._register(log)
            if log.teach_pending:
                self._store_teach_events(log, log.teach_pending)
                log.teach_pending = []
        self._unfinished.extend((log, 0) for log in detached)
        for attempt in range(_FINISH_ATTEMPTS):
            self._finish_pending(final=attempt == _FINISH_ATTEMPTS - 1)
            if not self._unfinished:
                break
            time.sleep(0.2)

    def _finish_pending(self, *, final: bool) -> None:
        """Finish detached files; a file the disk still refuses is retried next pass."""
        still: list[tuple[LogFile, int]] = []
        for log, attempts in self._unfinished:
            durable = log.finish() if attempts == 0 else log.stream.sync()
            if durable or final:
                if not durable:
                    log.stream.close()
                self._close_row(log, "closed" if durable else "failed")
            else:
                still.append((log, attempts + 1))
        self._unfinished = still

    # ---------------------------------------------------------------- catalog
    def _catalog_call(self, what: str, log: LogFile, call: Callable[[], object]) -> bool:
        """Run a catalog call; count a failure (the next pass tries again) and say if it ran."""
        try:
            call()
        except CatalogError as exc:
            self.problems.count("catalog_error", str(log.path), f"{what}: {exc}")
            return False
        return True

    def _register(self, log: LogFile) -> None:
        if not log.registered:
            log.registered = self._catalog_call(
                "register",
                log,
                lambda: self._catalog.register(
                    robot=log.robot, path=log.path, status="recording", log_id=log.log_id
                ),
            )

    def _close_row(self, log: LogFile, status: str) -> None:
        self._register(log)
        self._catalog_call(
            "close",
            log,
            lambda: self._catalog.update(
                log.log_id,
                status=status,
                start_ns=log.start_ns or None,
                end_ns=log.end_ns or None,
                topics=log.topic_types(),
                message_counts=log.message_counts(),
                sha256=log.stream.sha256() if status == "closed" else None,
                size_bytes=log.stream.durable_bytes,
            ),
        )
        logger.info("%s %s: %d messages", status, log.path, sum(log.counts))

    def _store_teach_events(self, log: LogFile, events: list[tuple[int, bytes]]) -> None:
        decoded = []
        for receive_ns, payload in events:
            event = teach_event(payload, receive_ns)
            if event is None:
                self.problems.count("bad_teach_event", str(log.path), f"at {receive_ns}")
            else:
                decoded.append(event)
        if decoded:
            self._catalog_call(
                "teach events", log, lambda: self._catalog.add_teach_events(log.log_id, decoded)
            )


def teach_event(payload: bytes, receive_ns: int) -> TeachEvent | None:
    """Decode a ``TeachEvent`` payload; ``None`` if it does not decode or names no event.

    The time is the header stamp, or ``receive_ns`` if the stamp is zero.
    """
    try:
        message = ros2.typestore().deserialize_cdr(payload, ros2.TEACH_EVENT)
    except Exception:  # noqa: BLE001 - rosbags raises several types on bad bytes
        return None
    if message.event not in TEACH_EVENTS:
        return None
    stamp = message.header.stamp
    t_ns = int(stamp.sec) * _NS_PER_S + int(stamp.nanosec) or receive_ns
    return TeachEvent(t_ns=t_ns, event=message.event, label=message.label)


def data_files(data_dir: Path) -> list[Path]:
    """Every ``.mcap`` file the ingest may have written under ``data_dir``."""
    return sorted(path for path in data_dir.glob("*/*.mcap") if path.is_file())
