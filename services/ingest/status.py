"""What the ingest counts, and how it shows it: problems, the stats, the live status line.

Every problem has a *kind* (``not_cdr``, ``truncated``, ``unexpected_type``, ``disk_full``,
...) and the key expression (or file) it happened on. The first occurrence of each kind is
logged with its key; the rest are only counted, so a robot that sends garbage at 1 kHz
cannot flood the log. Counts are kept per kind and per (kind, key), the latter bounded.

The status is one line, msgs/s per robot and the rejected and dropped samples: on a
terminal redrawn twice a second (``rich.live``), otherwise (a service manager, a pipe) a log
line every ``interval_s``.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

from rich.console import Console
from rich.live import Live
from rich.text import Text

logger = logging.getLogger("cprim.ingest")

#: Kinds where the sample was *not* recorded because it is not valid input.
REJECTED = frozenset(
    {
        "not_cdr",
        "truncated",
        "size_mismatch",
        "unexpected_type",
        "unknown_type",
        "bad_key",
        "bad_type_name",
        "bad_namespace",
        "untyped_topic",
        "delete",
        "bad_command",
    }
)
#: Kinds where a valid sample was lost (queue or buffer full too long, or after stop).
DROPPED = frozenset({"dropped_backpressure", "dropped_after_stop"})
#: Kinds that are warnings: the sample was recorded (or the file kept) all the same.
WARNINGS = frozenset(
    {
        "out_of_order_time",
        "duplicate_time",
        "flood",
        "disk_full",
        "write_error",
        "bad_attachment",
        "bad_teach_event",
        "catalog_error",
    }
)
_MAX_KEYS = 1000


class Problems:
    """Thread-safe counts of problems, each kind logged once with its key.

    Parameters
    ----------
    logger
        Where the first occurrence of each kind is logged (warning level).
    """

    def __init__(self, logger: logging.Logger) -> None:
        self._logger = logger
        self._lock = threading.Lock()
        self._by_kind: Counter[str] = Counter()
        self._by_key: Counter[tuple[str, str]] = Counter()

    def count(self, kind: str, key: str, detail: str = "", n: int = 1) -> None:
        """Count ``n`` problems of ``kind`` on ``key``; log the first of its kind."""
        with self._lock:
            first = kind not in self._by_kind
            self._by_kind[kind] += n
            if (kind, key) in self._by_key or len(self._by_key) < _MAX_KEYS:
                self._by_key[kind, key] += n
        if first:
            extra = f": {detail}" if detail else ""
            self._logger.warning(
                "%s on %s%s (further %s problems are counted, not logged)", kind, key, extra, kind
            )

    def by_kind(self) -> dict[str, int]:
        """Counts per kind."""
        with self._lock:
            return dict(self._by_kind)

    def by_key(self) -> dict[tuple[str, str], int]:
        """Counts per (kind, key) (at most 1000 pairs are tracked)."""
        with self._lock:
            return dict(self._by_key)

    def total(self, kinds: frozenset[str]) -> int:
        """The number of problems of the given kinds."""
        with self._lock:
            return sum(count for kind, count in self._by_kind.items() if kind in kinds)


@dataclass(frozen=True)
class IngestStats:
    """A snapshot of the recorder's counters.

    Attributes
    ----------
    messages
        Messages recorded per robot since the start.
    rejected
        Samples not recorded because they are not valid input (all kinds together).
    dropped
        Valid samples lost (a queue or buffer full too long, or after stop).
    problems
        Counts per problem kind (rejections, drops and warnings).
    open_files
        Files being written.
    executing_skipped
        State samples left out per robot because it was executing (``record_executing``
        off: :mod:`services.ingest.executing`).
    """

    messages: dict[str, int] = field(default_factory=dict)
    rejected: int = 0
    dropped: int = 0
    problems: dict[str, int] = field(default_factory=dict)
    open_files: int = 0
    executing_skipped: dict[str, int] = field(default_factory=dict)

    @property
    def total(self) -> int:
        """Messages recorded, all robots."""
        return sum(self.messages.values())


def status_line(stats: IngestStats, previous: IngestStats, elapsed_s: float) -> str:
    """One line: ``robot_7 1000 msg/s (52341) | ... | rejected 0 | dropped 0 | files 2``."""
    parts = []
    for robot in sorted(stats.messages):
        count = stats.messages[robot]
        rate = (count - previous.messages.get(robot, 0)) / max(elapsed_s, 1e-9)
        parts.append(f"{robot} {rate:.0f} msg/s ({count})")
    parts.append(f"rejected {stats.rejected}")
    parts.append(f"dropped {stats.dropped}")
    parts.append(f"files {stats.open_files}")
    return " | ".join(parts) if stats.messages else "waiting for samples | " + " | ".join(parts)


class StatusReporter:
    """A thread showing :func:`status_line` (live on a TTY, else logged periodically).

    Parameters
    ----------
    snapshot
        Returns the current counters.
    interval_s
        Logging period when stdout is not a terminal.
    console
        Where the live line goes (``Console()`` by default); its ``is_terminal`` decides.
    """

    def __init__(
        self,
        snapshot: Callable[[], IngestStats],
        interval_s: float,
        console: Console | None = None,
    ) -> None:
        self._snapshot = snapshot
        self._console = console or Console()
        self._tty = self._console.is_terminal
        self._interval_s = 0.5 if self._tty else interval_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="cprim-ingest-status", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)

    def _run(self) -> None:
        previous, since = self._snapshot(), time.monotonic()
        live = Live(Text(""), console=self._console, auto_refresh=False) if self._tty else None
        if live is not None:
            live.start()
        try:
            while not self._stop.wait(self._interval_s):
                stats, now = self._snapshot(), time.monotonic()
                line = status_line(stats, previous, now - since)
                if live is not None:
                    live.update(Text(line), refresh=True)
                else:
                    logger.info("%s", line)
                previous, since = stats, now
        finally:
            if live is not None:
                live.stop()
