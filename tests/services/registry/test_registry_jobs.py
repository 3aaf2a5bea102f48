"""Jobs, leases and versions on a real SQLite file and a real PostgreSQL database."""

import threading
from datetime import timedelta

import pytest
from sqlalchemy import insert, select
from sqlalchemy.exc import IntegrityError

from cprim.services.registry.errors import (
    LeaseLostError,
    RegistryConflictError,
    RegistryNotFoundError,
)
from cprim.services.registry.jobs import NewVersion, complete_job, fail_job, get_job, submit_job
from cprim.services.registry.models import utc_now
from cprim.services.registry.primitives import VersionRow
from cprim.services.registry.versions import get_primitive, resolve, set_alias, version_key
from cprim.services.worker.claim import abandon_exhausted, claim_job, renew_lease


def new_version(tag="a"):
    return NewVersion(
        record_json=f'{{"tag": "{tag}"}}',
        etag=f'"{tag}"',
        n_compliant_axes=1,
        sources=[{"log_id": "L"}],
        params={"alpha_deg": 20.0},
        package_version="0.1.0",
    )


def test_claim_complete_numbers_versions(database):
    first = submit_job(database, "funnel", {"demonstrations": []})
    second = submit_job(database, "funnel", {"demonstrations": []})
    claim = claim_job(database, "w1", lease_s=30)
    assert claim.job_id == first.id  # oldest first
    assert claim.attempt == 1
    assert get_job(database, first.id).state == "running"
    ref = complete_job(database, claim, new_version("a"))
    assert ref.number == 1
    ref2 = complete_job(database, claim_job(database, "w1", lease_s=30), new_version("b"))
    assert ref2.number == 2
    assert claim_job(database, "w1", lease_s=30) is None
    assert get_job(database, second.id).version == 2
    assert resolve(database, "funnel").number == 2  # latest follows the newest
    info = get_primitive(database, "funnel")
    assert [v.number for v in info.versions] == [1, 2]
    assert info.aliases == {"latest": 2}


class SteppedClock:
    """A clock that moves only when told: leases expire without waiting for real time."""

    def __init__(self):
        self.now = utc_now()

    def __call__(self):
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += timedelta(seconds=seconds)


def test_expired_lease_is_claimed_again_and_the_stale_claim_writes_nothing(database):
    clock = SteppedClock()
    job = submit_job(database, "groove", {})
    stale = claim_job(database, "dead-worker", lease_s=30, clock=clock)
    clock.advance(29.9)
    assert claim_job(database, "w2", lease_s=30, clock=clock) is None  # lease still valid
    clock.advance(0.2)
    fresh = claim_job(database, "w2", lease_s=30, clock=clock)
    assert fresh.job_id == job.id
    assert fresh.attempt == 2
    assert not renew_lease(database, stale, 30, clock=clock)
    with pytest.raises(LeaseLostError):
        complete_job(database, stale, new_version("stale"))
    with pytest.raises(LeaseLostError):
        fail_job(database, stale, "x", "y")
    complete_job(database, fresh, new_version("fresh"))
    info = get_primitive(database, "groove")
    assert len(info.versions) == 1
    assert get_job(database, job.id).attempts == 2
    with pytest.raises(LeaseLostError):  # a retry of the completion never adds a version
        complete_job(database, fresh, new_version("again"))
    assert len(get_primitive(database, "groove").versions) == 1


def test_versions_job_id_is_unique(database):
    submit_job(database, "wall", {})
    claim = claim_job(database, "w1", lease_s=30)
    ref = complete_job(database, claim, new_version())
    table = VersionRow.__table__
    with database.engine.connect() as connection:
        row = connection.execute(select(table).where(table.c.id == ref.id)).mappings().one()
        duplicate = insert(table).values({**row, "id": None, "number": 2})
        with pytest.raises(IntegrityError):
            connection.execute(duplicate)


def test_failures_and_abandoned_jobs(database):
    failing = submit_job(database, "bad", {})
    claim = claim_job(database, "w1", lease_s=30)
    fail_job(database, claim, "empty_intersection", "the constraints do not intersect")
    job = get_job(database, failing.id)
    assert (job.state, job.error_code) == ("failed", "empty_intersection")
    crashing = submit_job(database, "crashy", {})
    clock = SteppedClock()
    for attempt in (1, 2):
        claim = claim_job(database, f"w{attempt}", lease_s=30, max_attempts=2, clock=clock)
        assert claim.attempt == attempt
        assert abandon_exhausted(database, max_attempts=2, clock=clock) == 0  # lease valid
        clock.advance(31)
    assert claim_job(database, "w3", lease_s=30, max_attempts=2, clock=clock) is None
    assert abandon_exhausted(database, max_attempts=2, clock=clock) == 1
    job = get_job(database, crashing.id)
    assert (job.state, job.error_code) == ("failed", "abandoned")


def test_aliases_and_not_found(database):
    for _ in range(2):
        submit_job(database, "peg", {})
        complete_job(database, claim_job(database, "w", lease_s=30), new_version())
    assert set_alias(database, "peg", "production", 1).number == 1
    assert resolve(database, "peg", "production").number == 1
    assert set_alias(database, "peg", "production", 2).number == 2
    with pytest.raises(RegistryConflictError):
        set_alias(database, "peg", "latest", 1)
    with pytest.raises(RegistryNotFoundError, match="no version 7"):
        set_alias(database, "peg", "x", 7)
    with pytest.raises(RegistryNotFoundError, match="no primitive named 'nope'"):
        resolve(database, "nope")
    with pytest.raises(RegistryNotFoundError, match="no alias 'staging'"):
        resolve(database, "peg", "staging")
    with pytest.raises(RegistryNotFoundError, match="no version 3"):
        version_key(database, "peg", 3)


def test_two_claimers_never_take_the_same_job(database):
    jobs = {submit_job(database, "many", {}).id for _ in range(30)}
    taken: dict[str, list[str]] = {"a": [], "b": []}
    start = threading.Barrier(2)

    def claimer(name):
        start.wait()
        while (claim := claim_job(database, name, lease_s=60)) is not None:
            taken[name].append(claim.job_id)

    threads = [threading.Thread(target=claimer, args=(name,)) for name in taken]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not set(taken["a"]) & set(taken["b"])
    assert set(taken["a"]) | set(taken["b"]) == jobs
    assert len(taken["a"]) + len(taken["b"]) == len(jobs)
