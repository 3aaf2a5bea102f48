"""Claiming jobs under a lease, renewing the lease, giving up on jobs that keep crashing workers.

A job is *claimable* when it is ``queued``, or ``running`` with an expired lease
(``claimed_until`` in the past: its worker died or hung), and it has been claimed fewer than
``max_attempts`` times. A claim sets ``state = running``, ``claimed_by``, ``claimed_until =
now + lease`` and ``attempts + 1`` in one statement:

- PostgreSQL: ``UPDATE jobs SET ... WHERE id = (SELECT id FROM jobs WHERE <claimable> ORDER BY
  created_at LIMIT 1 FOR UPDATE SKIP LOCKED) RETURNING ...``. Concurrent workers skip each
  other's locked candidate rows instead of waiting on them, so each gets a different job.
  Times are the database's clock (``now()``), so workers on several hosts agree on leases.
- SQLite: the same ``UPDATE ... WHERE id = (SELECT ...) AND <claimable> RETURNING`` inside
  ``BEGIN IMMEDIATE``: SQLite has one writer at a time, so the select and the update see
  the same state. Times are this host's clock (SQLite is single-host by nature).

Every function takes an optional ``clock`` (a callable returning an aware UTC ``datetime``)
that replaces both: tests drive leases with it instead of waiting for real time to pass.

The worker renews its lease every third of the lease while it learns; a completion
(:func:`services.registry.jobs.complete_job`) only succeeds if the claim is still the
current one.
"""

from __future__ import annotations

from collections.abc import Callable
from datetime import datetime, timedelta
from typing import Any, cast

from sqlalchemy import Table, and_, func, or_, select, update

from cprim.services.registry.database import Database
from cprim.services.registry.jobs import Claim
from cprim.services.registry.models import utc_now
from cprim.services.registry.primitives import JobRow

_JOBS = cast("Table", JobRow.__table__)
#: A job claimed this many times without finishing (its workers died) fails for good.
DEFAULT_MAX_ATTEMPTS = 3


#: Returns the current time, an aware UTC ``datetime``.
Clock = Callable[[], datetime]


def _now(database: Database, clock: Clock | None) -> Any:
    if clock is not None:
        return clock()
    return utc_now() if database.is_sqlite else func.now()


def _claimable(now: Any, max_attempts: int) -> Any:
    expired = and_(_JOBS.c.state == "running", _JOBS.c.claimed_until < now)
    return and_(or_(_JOBS.c.state == "queued", expired), _JOBS.c.attempts < max_attempts)


def claim_job(
    database: Database,
    worker_id: str,
    lease_s: float,
    max_attempts: int = DEFAULT_MAX_ATTEMPTS,
    *,
    clock: Clock | None = None,
) -> Claim | None:
    """Claim the oldest claimable job for ``worker_id``; ``None`` if there is none.

    ``clock``, if given, is the time leases are measured by (default: the database's).

    Raises
    ------
    DatabaseUnavailableError
        If the database cannot be reached.
    """
    now = _now(database, clock)
    claimable = _claimable(now, max_attempts)
    with database.read() as connection:  # idle workers look without taking the writer lock
        if connection.execute(select(_JOBS.c.id).where(claimable).limit(1)).first() is None:
            return None
    candidate = select(_JOBS.c.id).where(claimable).order_by(_JOBS.c.created_at).limit(1)
    if not database.is_sqlite:
        candidate = candidate.with_for_update(skip_locked=True)
    statement = (
        update(_JOBS)
        .where(_JOBS.c.id == candidate.scalar_subquery(), claimable)
        .values(
            state="running",
            claimed_by=worker_id,
            claimed_until=now + timedelta(seconds=lease_s),
            attempts=_JOBS.c.attempts + 1,
            started_at=func.coalesce(_JOBS.c.started_at, now),
        )
        .returning(_JOBS.c.id, _JOBS.c.name, _JOBS.c.attempts, _JOBS.c.request)
    )
    with database.write() as connection:
        row = connection.execute(statement).mappings().first()
    if row is None:
        return None
    return Claim(
        job_id=row["id"],
        name=row["name"],
        worker_id=worker_id,
        attempt=int(row["attempts"]),
        request=dict(row["request"]),
    )


def renew_lease(
    database: Database, claim: Claim, lease_s: float, *, clock: Clock | None = None
) -> bool:
    """Extend the claim's lease to ``now + lease_s``; ``False`` if the claim was lost."""
    now = _now(database, clock)
    statement = (
        update(_JOBS)
        .where(
            _JOBS.c.id == claim.job_id,
            _JOBS.c.state == "running",
            _JOBS.c.claimed_by == claim.worker_id,
            _JOBS.c.attempts == claim.attempt,
        )
        .values(claimed_until=now + timedelta(seconds=lease_s))
    )
    with database.write() as connection:
        return connection.execute(statement).rowcount == 1


def abandon_exhausted(
    database: Database, max_attempts: int = DEFAULT_MAX_ATTEMPTS, *, clock: Clock | None = None
) -> int:
    """Fail the jobs whose lease expired after ``max_attempts`` claims; return how many."""
    now = _now(database, clock)
    statement = (
        update(_JOBS)
        .where(
            _JOBS.c.state == "running",
            _JOBS.c.claimed_until < now,
            _JOBS.c.attempts >= max_attempts,
        )
        .values(
            state="failed",
            error_code="abandoned",
            error_message=(
                f"gave up after {max_attempts} attempts: every worker that claimed the job "
                "stopped before finishing it (crashed or was killed)"
            ),
            claimed_until=None,
            finished_at=now,
        )
    )
    with database.write() as connection:
        return int(connection.execute(statement).rowcount)


__all__ = ["DEFAULT_MAX_ATTEMPTS", "Clock", "abandon_exhausted", "claim_job", "renew_lease"]
