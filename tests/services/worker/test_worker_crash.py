"""`kill -9` of a worker mid-job: the job is claimed again after its lease; one version results.

A real ``cprim serve --no-worker`` takes the upload and the job; real ``cprim worker``
processes run it: the first is killed with SIGKILL while the job is ``running``, the second
takes the job over once the lease has run out.
"""

import pytest
from harness.launch import ServerProcess, worker_process
from helpers import STARTUP_TIMEOUT_S, wait_until

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas.api import DemonstrationRef
from cprim.services.client import Client

TOKEN = "worker-test-admin-token-0123456789"  # noqa: S105 - a test server's
LEASE_S = 2.0


def wait_for(client, job_id, states):
    """The job once it is in one of ``states`` (the wait includes a worker's start-up)."""

    def reached():
        job = client.jobs.get(job_id)
        return job if job.state in states else None

    return wait_until(reached, STARTUP_TIMEOUT_S, f"job {job_id} to reach {states}")


@pytest.fixture(params=["sqlite", "postgresql"])
def database_flags(request):
    if request.param == "sqlite":
        return []
    return ["--database-url", request.getfixturevalue("postgres_url")]


def test_a_killed_worker_leaves_exactly_one_version(tmp_path, database_flags):
    env = {"CPRIM_ADMIN_TOKEN": TOKEN}
    server = ServerProcess(tmp_path, flags=["--no-worker", *database_flags], env=env)
    server.start(timeout_s=STARTUP_TIMEOUT_S)
    # No figures: this test is about the claim, and matplotlib is seconds of CPU a worker.
    flags = [*database_flags, "--lease-s", str(LEASE_S), "--poll-s", "0.05", "--no-figures"]
    doomed = worker_process(tmp_path, flags, name="worker-doomed")
    rescuer = worker_process(tmp_path, flags, name="worker-rescuer")
    try:
        with Client(server.url, TOKEN, timeout_s=60.0) as client:
            ids = []
            for index, demo in enumerate(funnel_set([0.0, 90.0])):
                path = write_demonstration_mcap(tmp_path / f"funnel-{index}.mcap", demo)
                ids.append(client.logs.upload(path).id)
            job = client.primitives.submit("funnel", [DemonstrationRef(log_id=i) for i in ids])
            assert job.state == "queued"
            doomed.spawn()
            running = wait_for(client, job.id, ("running", "done", "failed"))
            doomed.kill()  # SIGKILL, and reaped: it writes nothing more
            assert running.state == "running", "the worker finished before it could be killed"
            assert running.attempts == 1
            orphaned = client.jobs.get(job.id)  # no worker is left to change it
            assert (orphaned.state, orphaned.attempts) == ("running", 1)
            rescuer.spawn()
            done = wait_for(client, job.id, ("done", "failed"))
            assert done.state == "done", done
            assert done.attempts == 2
            versions = client.primitives.versions("funnel")
            assert [v.number for v in versions] == [1]
            assert versions[0].job_id == job.id
            assert client.primitives.by_alias("funnel").number == 1
            assert done.finished_at is not None
            assert done.started_at is not None
            assert done.finished_at >= done.started_at
    finally:
        rescuer.stop()
        doomed.kill()
        server.stop()
    assert "-> funnel version 1" in rescuer.output()
