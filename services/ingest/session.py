"""The ingest's Zenoh side: session configuration, subscribers, the sample callback.

The session is a peer listening on explicit endpoints (loopback by default; a peer without
``listen/endpoints`` listens on every interface) with multicast scouting off, or connects to
the given endpoints (a ``zenohd`` router for a fleet). Subscribers use callbacks, which run
on Zenoh's threads: the callback does no more than take the key, the payload and the
attachment as bytes and the receive time, and hand them to the recorder (``handoff=lock``)
or to the writer thread's bounded queue (``handoff=queue``).

The queue handoff is a bounded list under a condition: :meth:`Handoff.put` blocks while it
is full (backpressure up to Zenoh, where BLOCK publishers then wait too) and gives up only
after ``timeout_s``, counting a drop; the writer takes everything queued in one swap, so the
per-sample cost is an append and, rarely, a wake-up. ``bench/ingest.py`` measures both
handoffs.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import zenoh

from cprim.services.errors import ConfigError
from cprim.services.ingest.settings import IngestSettings
from cprim.services.robotbus.session import open_config, zenoh_message
from cprim.services.robotbus.session import zenoh_config as bus_config

#: ``(key, payload, attachment, receive_ns)`` -> whether it was taken.
SampleSink = Callable[[str, bytes, bytes | None, int], object]


def zenoh_config(settings: IngestSettings) -> zenoh.Config:
    """The session's configuration (docs/contracts.md#zenoh-sessions)."""
    return bus_config(settings.mode, settings.listen, settings.connect, settings.security)


def open_session(settings: IngestSettings) -> zenoh.Session:
    """Open the Zenoh session.

    Raises
    ------
    ConfigError
        If Zenoh refuses the configuration (an endpoint in use or not resolvable, the
        credentials refused).
    """
    endpoints = settings.listen + settings.connect
    return open_config(zenoh_config(settings), endpoints, settings.security)


def sample_callback(
    sink: SampleSink, on_delete: Callable[[str], None], on_error: Callable[[str, Exception], None]
) -> Callable[[zenoh.Sample], None]:
    """The subscriber callback: bytes out of the sample, receive time, into ``sink``."""
    now_ns = time.time_ns
    put = zenoh.SampleKind.PUT

    def on_sample(sample: zenoh.Sample) -> None:
        receive_ns = now_ns()
        key = str(sample.key_expr)
        try:
            if sample.kind != put:
                on_delete(key)
                return
            attachment = sample.attachment
            sink(
                key,
                sample.payload.to_bytes(),
                None if attachment is None else attachment.to_bytes(),
                receive_ns,
            )
        except Exception as exc:  # noqa: BLE001 - a callback must not die on one sample
            on_error(key, exc)

    return on_sample


def subscribe(
    session: zenoh.Session, keys: list[str], callback: Callable[[zenoh.Sample], None]
) -> list[Any]:
    """Declare one subscriber per key expression; return them (undeclare to stop).

    Raises
    ------
    ConfigError
        If Zenoh refuses a key expression.
    """
    subscribers = []
    for key in keys:
        try:
            subscribers.append(session.declare_subscriber(key, callback))
        except zenoh.ZError as exc:
            for subscriber in subscribers:
                subscriber.undeclare()  # type: ignore[no-untyped-call]
            raise ConfigError(f"zenoh subscriber on {key!r}: {zenoh_message(exc)}") from None
    return subscribers


#: A queued sample: ``(key, payload, attachment, receive_ns)``.
Item = tuple[str, bytes, bytes | None, int]


class Handoff:
    """A bounded multi-producer, single-consumer queue of samples.

    Parameters
    ----------
    capacity
        Samples held at most; producers block beyond.
    timeout_s
        How long a producer blocks before the sample is dropped.
    """

    def __init__(self, capacity: int, timeout_s: float) -> None:
        self._capacity = capacity
        self._timeout_s = timeout_s
        self._items: list[Item] = []
        self._cond = threading.Condition()
        self._closed = False
        self.dropped = 0

    def put(self, key: str, payload: bytes, attachment: bytes | None, receive_ns: int) -> bool:
        """Queue one sample; return ``False`` if it was dropped (full too long, or closed)."""
        with self._cond:
            if len(self._items) >= self._capacity and not self._cond.wait_for(
                lambda: len(self._items) < self._capacity or self._closed, self._timeout_s
            ):
                self.dropped += 1
                return False
            if self._closed:
                self.dropped += 1
                return False
            self._items.append((key, payload, attachment, receive_ns))
            if len(self._items) == 1:
                self._cond.notify_all()
        return True

    def take(self, timeout_s: float) -> list[Item]:
        """Everything queued (waiting up to ``timeout_s`` for something); frees producers."""
        with self._cond:
            if not self._items and not self._closed:
                self._cond.wait(timeout_s)
            items, self._items = self._items, []
            self._cond.notify_all()
        return items

    def close(self) -> None:
        """Refuse new samples; :meth:`take` returns what is left without waiting."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` was called."""
        return self._closed


def writer_loop(
    handoff: Handoff, record: Callable[[str, bytes, bytes | None, int], object], idle_s: float
) -> None:
    """The writer thread: record queued samples until the handoff is closed and empty."""
    while True:
        items = handoff.take(idle_s)
        for item in items:
            record(*item)
        if not items and handoff.closed:
            return
