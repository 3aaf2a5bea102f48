"""Rich tables of the API's bodies, for the registry's commands (ids are never cut)."""

from __future__ import annotations

from datetime import UTC, datetime

from rich.table import Table

from schemas.api import (
    JobList,
    JobView,
    LogList,
    LogView,
    PrimitiveList,
    PrimitiveView,
    SegmentList,
)

#: Stamps past this are nanoseconds since the epoch (2001 on); below, a clock from zero.
_EPOCH_NS = 10**18


def when(value: datetime | None) -> str:
    """A time in the local zone, to the second (``-`` for none)."""
    return "-" if value is None else value.astimezone().strftime("%Y-%m-%d %H:%M:%S")


def stamp(t_ns: int | None) -> str:
    """A log or header time: local date and time if since the epoch, else seconds."""
    if t_ns is None:
        return "-"
    if t_ns >= _EPOCH_NS:
        moment = datetime.fromtimestamp(t_ns / 1e9, tz=UTC).astimezone()
        return moment.strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]
    return f"{t_ns / 1e9:.3f} s"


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
    table = Table(title=title, title_justify="left", box=None, padding=(0, 2), header_style="bold")
    for column in columns:
        right = column in ("messages", "size", "duration", "#", "latest")
        table.add_column(column, justify="right" if right else "left", no_wrap=column == "id")
    return table


def logs_table(body: LogList) -> Table:
    """One row per log: id, robot, state, first message, duration, messages, size."""
    table = _table(None, "id", "robot", "status", "from", "duration", "messages", "size")
    for log in body.logs:
        table.add_row(
            log.id,
            log.robot,
            log.status,
            stamp(log.start_ns),
            _duration(log.start_ns, log.end_ns),
            str(sum(log.message_counts.values())),
            _size(log.size_bytes),
        )
    return table


def log_table(log: LogView) -> Table:
    """A log's fields, then its topics with their types and message counts."""
    table = _table(f"log {log.id}", "topic", "type", "messages")
    table.caption = (
        f"robot {log.robot}, {log.status}, catalogued {when(log.created_at)}; "
        f"{stamp(log.start_ns)} for {_duration(log.start_ns, log.end_ns)}, "
        f"{_size(log.size_bytes)}, sha256 {log.sha256 or '-'}"
    )
    table.caption_justify = "left"
    for topic, kind in sorted(log.topics.items()):
        table.add_row(topic, kind, str(log.message_counts.get(topic, 0)))
    return table


def segments_table(body: SegmentList) -> Table:
    """The demonstrations of a log: ordinal, id, start, duration, label, how cut."""
    table = _table(f"segments of log {body.log_id}", "#", "id", "start", "duration", "label")
    table.add_column("found by")
    for segment in body.segments:
        table.add_row(
            str(segment.ordinal),
            segment.id,
            stamp(segment.start_ns),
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


def versions_table(body: PrimitiveView) -> Table:
    """A primitive's versions: number, when, axes, aliases, runs reported, job."""
    aliases = ", ".join(f"{alias} -> {n}" for alias, n in sorted(body.aliases.items()))
    title = f"{body.name}: {len(body.versions)} version(s); {aliases or 'no aliases'}"
    table = _table(title, "#", "created", "axes", "aliases", "runs", "last run", "job")
    for version in body.versions:
        table.add_row(
            str(version.number),
            when(version.created_at),
            str(version.n_compliant_axes),
            ", ".join(version.aliases) or "-",
            f"{version.successes}/{version.runs} ok" if version.runs else "-",
            when(version.last_run_at),
            version.job_id or "-",
        )
    return table


def jobs_table(body: JobList | JobView) -> Table:
    """One row per job: id, primitive, state, version made, times, the failure."""
    jobs = body.jobs if isinstance(body, JobList) else [body]
    table = _table(None, "id", "primitive", "state", "version", "created", "finished")
    table.add_column("error")
    for job in jobs:
        error = f"{job.error.code}: {job.error.message}" if job.error else ""
        table.add_row(
            job.id,
            job.name,
            job.state,
            "-" if job.version is None else str(job.version),
            when(job.created_at),
            when(job.finished_at),
            error,
        )
    return table


__all__ = [
    "jobs_table",
    "log_table",
    "logs_table",
    "primitives_table",
    "segments_table",
    "stamp",
    "versions_table",
    "when",
]
