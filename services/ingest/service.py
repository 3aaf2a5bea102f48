"""The running ingest: recovery, the recorder, the Zenoh subscribers and the flusher.

>>> from cprim.services.ingest.service import Ingest
>>> from cprim.services.ingest.settings import load_settings
>>> with Ingest(load_settings(data_dir="data", listen=["tcp/127.0.0.1:7447"])) as ingest:
...     ...                      # recording; ingest.stats() for counters
>>> # leaving the block stops: subscribers undeclared, every file finished and catalogued

:meth:`Ingest.start` recovers files a crash left unfinished, opens the catalog and the Zenoh
session and declares the subscribers; :meth:`Ingest.stop` undeclares them, drains the queue
(``handoff=queue``) and finishes every file. The flusher thread closes open chunks every
half ``flush_interval_s``, so a crash loses less than one flush interval of data.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import zenoh

from cprim.services.errors import ConfigError
from cprim.services.ingest.logfile import Opener, OsFile
from cprim.services.ingest.recorder import Recorder
from cprim.services.ingest.recovery import Recovered, recover_unfinished
from cprim.services.ingest.routes import known_type
from cprim.services.ingest.session import (
    Handoff,
    open_session,
    sample_callback,
    subscribe,
    writer_loop,
)
from cprim.services.ingest.settings import IngestSettings
from cprim.services.ingest.status import DROPPED, REJECTED, IngestStats
from cprim.services.registry.catalog import Catalog
from cprim.services.registry.errors import CatalogError

logger = logging.getLogger("cprim.ingest")


def _check_writable(data_dir: Path) -> None:
    try:
        data_dir.mkdir(parents=True, exist_ok=True)
        probe = data_dir / ".cprim-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(
            f"ingest setting data_dir: {data_dir} is not writable ({exc.strerror or exc})"
        ) from None


def _warn_overlaps(keys: list[str]) -> None:
    exprs = [zenoh.KeyExpr(key) for key in keys]
    for index, first in enumerate(exprs):
        for second in exprs[index + 1 :]:
            if first.includes(second) or second.includes(first):
                logger.warning(
                    "key expression %s and %s overlap: a sample on both is recorded twice",
                    first,
                    second,
                )


class Ingest:
    """The Zenoh -> MCAP recorder as a start/stop object (also a context manager).

    Parameters
    ----------
    settings
        See :class:`~services.ingest.settings.IngestSettings`.
    opener
        Creates each file's target (tests simulate a full disk with it).
    catalog
        The catalog to register files in; by default ``settings.catalog_url`` is opened
        (and closed by :meth:`stop`).
    """

    def __init__(
        self,
        settings: IngestSettings,
        *,
        opener: Opener = OsFile,
        catalog: Catalog | None = None,
    ) -> None:
        self.settings = settings
        self._opener = opener
        self._own_catalog = catalog is None
        self.catalog = catalog
        self.recorder: Recorder | None = None
        self.recovered: list[Recovered] = []
        self._session: zenoh.Session | None = None
        self._subscribers: list[Any] = []
        self._handoff: Handoff | None = None
        self._threads: list[threading.Thread] = []
        self._stop = threading.Event()

    def __enter__(self) -> Ingest:
        self.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self.stop()

    def start(self) -> None:
        """Recover, open catalog and session, subscribe, start the flusher.

        Raises
        ------
        ConfigError
            If the data directory is not writable, a configured type is unknown, or Zenoh
            refuses an endpoint or a key expression.
        CatalogError
            If the catalog cannot be opened.
        """
        settings = self.settings
        for topic, msgtype in settings.topic_types.items():
            if not known_type(msgtype):
                raise ConfigError(f"ingest setting topic_types: {topic}: unknown type {msgtype}")
        _check_writable(settings.data_dir)
        _warn_overlaps(settings.keys)
        if self.catalog is None:
            self.catalog = Catalog(settings.catalog_url)
        try:
            self.recovered = recover_unfinished(
                settings.data_dir,
                self.catalog,
                compression=settings.compression,
                limits=settings.decode_limits(),
            )
            self.recorder = recorder = Recorder(settings, self.catalog, opener=self._opener)
            for result in self.recovered:  # the recorder's count of the same problem
                if result.bad_teach_events:
                    recorder.problems.count(
                        "bad_teach_event", str(result.path), "in recovery", result.bad_teach_events
                    )
            self._session = open_session(settings)
        except (ConfigError, CatalogError):
            self._close_catalog()
            raise
        sink: Callable[[str, bytes, bytes | None, int], object] = recorder.record
        if settings.handoff == "queue":
            self._handoff = Handoff(settings.queue_size, settings.backpressure_timeout_s)
            sink = self._queue_put
            self._spawn("cprim-ingest-writer", writer_loop, self._handoff, recorder.record, 0.1)
        callback = sample_callback(
            sink,
            on_delete=lambda key: recorder.problems.count("delete", key),
            on_error=lambda key, exc: recorder.problems.count(
                "internal_error", key, f"{type(exc).__name__}: {exc}"
            ),
        )
        try:
            self._subscribers = subscribe(self._session, settings.keys, callback)
            if recorder.watch is not None:  # which robots execute: their state is left out
                commands = sample_callback(
                    recorder.command,
                    on_delete=lambda _key: None,
                    on_error=lambda key, exc: recorder.problems.count(
                        "internal_error", key, f"{type(exc).__name__}: {exc}"
                    ),
                )
                self._subscribers += subscribe(self._session, settings.command_keys, commands)
        except ConfigError:
            self.stop()
            raise
        self._spawn("cprim-ingest-flusher", self._flush_loop)
        logger.info(
            "ingest: session %s recording %s into %s (listen %s, connect %s)",
            self.recorder.session,
            ", ".join(settings.keys),
            settings.data_dir,
            (", ".join(settings.listen) if settings.mode == "peer" else "") or "-",
            ", ".join(settings.connect) or "-",
        )

    def _queue_put(self, key: str, payload: bytes, attachment: bytes | None, t_ns: int) -> None:
        assert self._handoff is not None
        assert self.recorder is not None
        if not self._handoff.put(key, payload, attachment, t_ns):
            self.recorder.problems.count("dropped_backpressure", key, "queue full")

    def _spawn(self, name: str, target: Any, *args: Any) -> None:
        thread = threading.Thread(target=target, args=args, name=name, daemon=True)
        thread.start()
        self._threads.append(thread)

    def _flush_loop(self) -> None:
        assert self.recorder is not None
        period_s = self.settings.flush_interval_s / 2
        while not self._stop.wait(period_s):
            try:
                self.recorder.flush_pass()
            except Exception:
                logger.exception("ingest: flush pass failed")

    def stats(self) -> IngestStats:
        """The recorder's counters now."""
        if self.recorder is None:
            return IngestStats()
        problems = self.recorder.problems
        robots = list(self.recorder.router.robots.values())
        return IngestStats(
            messages={robot.robot: robot.total for robot in robots},
            rejected=problems.total(REJECTED),
            dropped=problems.total(DROPPED),
            problems=problems.by_kind(),
            open_files=sum(robot.file is not None for robot in robots),
            executing_skipped=dict(self.recorder.watch.skipped) if self.recorder.watch else {},
        )

    def stop(self) -> None:
        """Stop receiving, record what is queued, finish every file, update the catalog."""
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self._subscribers = []
        if self._handoff is not None:
            self._handoff.close()
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=30)
        self._threads = []
        if self.recorder is not None:
            self.recorder.close()
        if self._session is not None:
            self._session.close()  # type: ignore[no-untyped-call]
            self._session = None
        self._close_catalog()

    def _close_catalog(self) -> None:
        if self._own_catalog and self.catalog is not None:
            self.catalog.close()
            self.catalog = None
