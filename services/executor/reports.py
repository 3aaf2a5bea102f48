"""Deliver execution reports to the API; nothing is lost when it cannot be reached.

:func:`post_reports` posts each :class:`~schemas.api.ExecutionReport` to
``POST /primitives/{name}/versions/{n}/executions``:

- first the **outbox** (``<cache>/_outbox/``, oldest first): reports that could not be
  delivered before are sent and deleted, now that the API answers;
- then the new reports;
- the API unreachable (or 5xx), the token refused (401/403), or asked to come back
  (408/429): the report goes to, or stays in, the outbox (a warning says so);
- any other 4xx (an unknown version, a report it finds invalid): the report is moved to
  ``<cache>/_rejected/`` with the API's reason, printed once, and not retried.

Each outbox file is one JSON object ``{"name", "version", "report", "queued_at",
"reason"}``, written atomically.
"""

from __future__ import annotations

import json
import time
import uuid
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from cprim.schemas.api import ExecutionReport
from cprim.services.client import Client
from cprim.services.client.errors import ApiError, ServerError, UnreachableError
from cprim.services.executor.api_errors import DEFAULT_TIMEOUT_S, refused, unreachable
from cprim.services.executor.cache import PrimitiveCache, default_cache_dir, write_json_atomic
from cprim.services.executor.errors import ApiRefusedError, ApiUnreachableError
from cprim.services.executor.pull import Warn, warn_on_stderr

#: Statuses after which a report stays in the outbox (the report is not to blame).
RETRY_STATUSES = (401, 403, 408, 429)


@dataclass
class Delivery:
    """What became of the reports.

    Attributes
    ----------
    posted
        Ids the API gave the new reports it stored.
    flushed
        Reports from the outbox delivered now.
    queued
        Outbox files written or kept for later (the API unreachable, the token refused).
    rejected
        Files in ``_rejected/`` written now (the API refused the report itself).
    """

    posted: list[str] = field(default_factory=list)
    flushed: int = 0
    queued: list[Path] = field(default_factory=list)
    rejected: list[Path] = field(default_factory=list)

    def describe(self) -> str:
        """E.g. ``4 reports posted, 2 queued reports delivered``."""
        parts = [f"{len(self.posted)} report{'s' if len(self.posted) != 1 else ''} posted"]
        if self.flushed:
            parts.append(f"{self.flushed} queued report{'s' * (self.flushed != 1)} delivered")
        if self.queued:
            parts.append(f"{len(self.queued)} in the outbox")
        if self.rejected:
            parts.append(f"{len(self.rejected)} rejected")
        return ", ".join(parts)


def _post(client: Client, name: str, version: int, report: dict[str, Any]) -> str:
    """Post one report; its id (the errors of :mod:`.api_errors`)."""
    try:
        stored = client.executions.report(name, version, ExecutionReport.model_validate(report))
    except (UnreachableError, ServerError) as exc:
        raise unreachable(exc, client.url) from None
    except ApiError as exc:
        what = f"report a run of {name}/{version}"
        raise refused(exc, what, url=client.url, has_token=client.has_token) from None
    return stored.id


def _write(folder: Path, name: str, version: int, report: dict[str, Any], reason: str) -> Path:
    path = folder / f"{time.time_ns()}-{uuid.uuid4().hex[:8]}.json"
    entry = {
        "name": name,
        "version": version,
        "report": report,
        "queued_at": datetime.now(UTC).isoformat(timespec="seconds"),
        "reason": reason,
    }
    write_json_atomic(path, entry)
    return path


def _reject(cache: PrimitiveCache, source: Path, entry: dict[str, Any], reason: str) -> Path:
    target = cache.rejected / source.name
    write_json_atomic(target, {**entry, "reason": reason})
    source.unlink(missing_ok=True)
    return target


def _flush(client: Client, cache: PrimitiveCache, delivery: Delivery, warn: Warn) -> str | None:
    """Deliver the outbox, oldest first; why it stopped if the API stopped answering."""
    for path in sorted(cache.outbox.glob("*.json")):
        try:
            entry = json.loads(path.read_text(encoding="utf-8"))
            name, version = str(entry["name"]), int(entry["version"])
            report = ExecutionReport.model_validate(entry["report"]).model_dump(mode="json")
        except (OSError, ValueError, KeyError, TypeError, ValidationError) as exc:
            target = _reject(cache, path, {"file": path.name}, f"unreadable outbox entry: {exc}")
            warn(f"outbox file {path} is not a report; moved to {target}")
            delivery.rejected.append(target)
            continue
        try:
            _post(client, name, version, report)
        except ApiUnreachableError as exc:
            return str(exc)
        except ApiRefusedError as exc:
            if exc.status in RETRY_STATUSES:
                return str(exc)
            target = _reject(cache, path, entry, str(exc))
            warn(f"queued report rejected by the API: {exc}; kept in {target}")
            delivery.rejected.append(target)
            continue
        path.unlink(missing_ok=True)
        delivery.flushed += 1
    return None


def post_reports(
    api_url: str,
    name: str,
    version: int,
    reports: list[ExecutionReport],
    *,
    token: str | None = None,
    cache_dir: str | Path | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    warn: Warn = warn_on_stderr,
) -> Delivery:
    """Deliver the outbox, then post ``reports`` of version ``version`` of ``name``.

    Never raises for the API's sake: what cannot be delivered is queued or set aside (see
    the module docstring) and ``warn`` is told.

    Parameters
    ----------
    api_url
        The API's base URL.
    name, version
        The version that ran.
    reports
        One report per run.
    token
        Bearer token (scope ``primitives:read``).
    cache_dir
        The cache directory holding the outbox (default ``~/.cache/cprim/primitives``).
    timeout_s
        Timeout of each request, seconds.
    warn
        Called with each warning line.
    """
    cache = PrimitiveCache(cache_dir if cache_dir is not None else default_cache_dir())
    delivery = Delivery()
    pending = [report.model_dump(mode="json") for report in reports]
    with Client(api_url, token, timeout_s=timeout_s) as client:
        reason = _flush(client, cache, delivery, warn)
        for index, report in enumerate(pending):
            if reason is None:
                try:
                    delivery.posted.append(_post(client, name, version, report))
                    continue
                except ApiUnreachableError as exc:
                    reason = str(exc)
                except ApiRefusedError as exc:
                    if exc.status in RETRY_STATUSES:
                        reason = str(exc)
                    else:
                        target = _write(cache.rejected, name, version, report, str(exc))
                        warn(f"report of run {index} rejected by the API: {exc}; kept in {target}")
                        delivery.rejected.append(target)
                        continue
            delivery.queued.append(_write(cache.outbox, name, version, report, str(reason)))
    if reason is not None:
        waiting = outbox_size(cache.root)
        warn(
            f"{reason}: {waiting} report(s) wait in the outbox {cache.outbox}, to be sent "
            "the next time the API answers"
        )
    return delivery


def outbox_size(cache_dir: str | Path | None = None) -> int:
    """Reports waiting in the outbox."""
    cache = PrimitiveCache(cache_dir if cache_dir is not None else default_cache_dir())
    return len(list(cache.outbox.glob("*.json")))


__all__ = ["RETRY_STATUSES", "Delivery", "outbox_size", "post_reports"]
