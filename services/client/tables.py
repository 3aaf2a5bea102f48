"""Rich tables of the API's bodies, for the registry's commands (ids are never cut)."""

from __future__ import annotations

from datetime import UTC, datetime

from rich.console import Group
from rich.table import Table
from rich.text import Text

from cprim.schemas.api import (
    JobList,
    JobView,
    LogList,
    LogView,
    PrimitiveList,
    PrimitiveView,
    SegmentList,
    TokenList,
)

#: Stamps past this are nanoseconds since the epoch (2001 on); below, a clock from zero.
_EPOCH_NS = 10**18
#: Columns of numbers (right-aligned), and columns never wrapped (ids and times).
_NUMBERS = frozenset({"messages", "duration", "#", "latest", "versions", "version"})
_WHOLE = frozenset({"id", "from", "start", "created", "updated", "last run", "state"})


def when(value: datetime | None) -> str:
    """A time in the local zone, to the minute (``-`` for none)."""
    return "-" if value is None else value.astimezone().strftime("%Y-%m-%d %H:%M")


def stamp(t_ns: int | None, *, precise: bool = False) -> str:
    """A log or header time: the local time if since the epoch, else seconds from zero.

    To the minute, or ``precise``: to the millisecond.
    """
    if t_ns is None:
        return "-"
    if t_ns < _EPOCH_NS:
        return f"{t_ns / 1e9:.3f} s"
    moment = datetime.fromtimestamp(t_ns / 1e9, tz=UTC).astimezone()
    if precise:
        return moment.strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]
    return moment.strftime("%Y-%m-%d %H:%M")


def _duration(start_ns: int | None, end_ns: int | None) -> str:
    if start_ns is None or end_ns is None:
        return "-"
    return f"{(end_ns - start_ns) / 1e9:.1f} s"


def _size(size_bytes: int | None) -> str:
    if size_bytes is None:
        return "-"
    for unit in ("B", "kB", "MB"):
        if size_bytes < 1000:
            return f"{size_bytes:.0f} {unit}"
        size_bytes = round(size_bytes / 1000)
    return f"{size_bytes} GB"


def _table(title: str | None, *columns: str) -> Table:
    table = Table(
        title=title,
        title_justify="left",
        box=None,
        padding=(0, 1),
        pad_edge=False,
        collapse_padding=True,
        header_style="bold",
    )
    for column in columns:
        right = column in _NUMBERS
        table.add_column(column, justify="right" if right else "left", no_wrap=column in _WHOLE)
    return table


def logs_table(body: LogList) -> Table:
    """One row per log: id, robot, state, first message, duration."""
    table = _table(None, "id", "robot", "status", "from", "duration")
    for log in body.logs:
        table.add_row(
            log.id,
            log.robot,
            log.status,
            stamp(log.start_ns),
            _duration(log.start_ns, log.end_ns),
        )
    return table


def log_table(log: LogView) -> Group:
    """A log's fields, then its topics with their types and message counts."""
    fields = Table.grid(padding=(0, 2))
    fields.add_column(style="bold")
    fields.add_column(overflow="fold")
    fields.add_row("log", log.id)
    fields.add_row("robot", log.robot)
    fields.add_row("status", f"{log.status}, catalogued {when(log.created_at)}")
    first, last = stamp(log.start_ns, precise=True), stamp(log.end_ns, precise=True)
    fields.add_row("messages", f"{first} to {last} ({_duration(log.start_ns, log.end_ns)})")
    fields.add_row("size", f"{_size(log.size_bytes)}, sha256 {log.sha256 or '-'}")
    topics = _table(None, "topic", "type", "messages")
    for topic, kind in sorted(log.topics.items()):
        topics.add_row(topic, kind, str(log.message_counts.get(topic, 0)))
    return Group(fields, topics)


def segments_table(body: SegmentList) -> Table:
    """The demonstrations of a log: ordinal, id, start (time of day), duration, label, how."""
    first = body.segments[0].start_ns if body.segments else None
    day = f" ({stamp(first)[:10]})" if first is not None and first >= _EPOCH_NS else ""
    table = _table(f"segments of log {body.log_id}{day}", "#", "id", "start", "duration")
    table.add_column("label")
    table.add_column("found by", no_wrap=True)
    for segment in body.segments:
        start = stamp(segment.start_ns, precise=True)
        table.add_row(
            str(segment.ordinal),
            segment.id,
            start[11:] if day else start,
            f"{segment.duration_s:.1f} s",
            segment.label or "-",
            segment.reason,
        )
    return table


def primitives_table(body: PrimitiveList) -> Table:
    """One row per primitive: name, latest version, versions, last change."""
    table = _table(None, "name", "latest", "versions", "updated")
    for item in body.primitives:
        table.add_row(item.name, str(item.latest), str(item.n_versions), when(item.updated_at))
    return table


def versions_table(body: PrimitiveView) -> Group:
    """A primitive's versions: number, when, record version, axes, aliases, runs reported."""
    aliases = ", ".join(f"{alias} -> {n}" for alias, n in sorted(body.aliases.items()))
    title = Text(f"{body.name}: {len(body.versions)} version(s); {aliases or 'no aliases'}")
    table = _table(None, "#", "created", "record", "axes", "aliases", "runs", "last run")
    for version in body.versions:
        table.add_row(
            str(version.number),
            when(version.created_at),
            f"v{version.schema_version}" if version.schema_version else "-",
            str(version.n_compliant_axes),
            ", ".join(version.aliases) or "-",
            f"{version.successes}/{version.runs} ok" if version.runs else "-",
            when(version.last_run_at),
        )
    return Group(title, table)


def jobs_table(body: JobList | JobView) -> Group:
    """One row per job: id, primitive, state, version made, when; then why jobs failed."""
    jobs = body.jobs if isinstance(body, JobList) else [body]
    table = _table(None, "id", "primitive", "state", "version", "created")
    failures = []
    for job in jobs:
        version = "-" if job.version is None else str(job.version)
        table.add_row(job.id, job.name, job.state, version, when(job.created_at))
        if job.error is not None:
            failures.append(Text(f"job {job.id}: {job.error.code}: {job.error.message}"))
    return Group(table, *failures)


def tokens_table(body: TokenList) -> Table:
    """One row per token: id, scopes, robot, state, created, label (never the token)."""
    table = _table(None, "id", "scopes", "robot", "state", "created", "label")
    for token in body.tokens:
        state = "active" if token.revoked_at is None else f"revoked {when(token.revoked_at)}"
        table.add_row(
            token.id,
            ", ".join(token.scopes),
            token.robot or "-",
            state,
            when(token.created_at),
            token.label,
        )
    return table


__all__ = [
    "jobs_table",
    "log_table",
    "logs_table",
    "primitives_table",
    "segments_table",
    "stamp",
    "tokens_table",
    "versions_table",
    "when",
]
