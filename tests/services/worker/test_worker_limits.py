"""A runaway learning job cannot take the API down: it fails once, on its limit (live server).

The embedded worker learns in a child process whose address space is capped with
``CPRIM_LEARN_MEMORY_BYTES``. Capped at the smallest allowed value (256 MiB), the child
cannot even load the numeric stack (about 420 MB of address space): its ``MemoryError``
fails the job once, with ``memory_limit``, while the API process keeps its memory and keeps
answering. Parameters whose work has no bound are refused at submission.
"""

import sys
from pathlib import Path

import httpx
import pytest
from harness.launch import ServerProcess
from helpers import STARTUP_TIMEOUT_S

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas.api import DemonstrationRef
from cprim.services.client import Client, LearningFailedError

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "api"))

from api_helpers import assert_error, peak_rss_bytes, reset_peak_rss

TOKEN = "limits-test-admin-token-0123456789"  # noqa: S105 - a test server's
HEADERS = {"Authorization": f"Bearer {TOKEN}"}
CAP_BYTES = 256 * 1024 * 1024


@pytest.fixture(scope="module")
def capped(tmp_path_factory):
    data_dir = tmp_path_factory.mktemp("capped")
    env = {"CPRIM_ADMIN_TOKEN": TOKEN, "CPRIM_LEARN_MEMORY_BYTES": str(CAP_BYTES)}
    server = ServerProcess(data_dir, env=env).start(timeout_s=STARTUP_TIMEOUT_S)
    log = write_demonstration_mcap(data_dir / "funnel.mcap", funnel_set([0.0])[0])
    with Client(server.url, TOKEN, timeout_s=180.0) as client:
        yield server, client, client.logs.upload(log).id
    server.stop()


def test_a_job_over_the_memory_cap_fails_once_and_the_api_lives(capped):
    server, client, log_id = capped
    reset_peak_rss(server.pid)
    before = peak_rss_bytes(server.pid)
    demonstrations = [DemonstrationRef(log_id=log_id)]
    with pytest.raises(LearningFailedError) as failed:
        client.primitives.learn("runaway", demonstrations, wait_s=150.0)
    assert (failed.value.status, failed.value.code) == (422, "memory_limit")
    assert f"the limit of {CAP_BYTES} bytes (CPRIM_LEARN_MEMORY_BYTES)" in failed.value.message
    assert failed.value.job_id is not None
    job = client.jobs.get(failed.value.job_id)
    assert (job.state, job.attempts) == ("failed", 1)  # not retried: the limit is the limit
    assert job.error is not None
    assert job.error.code == "memory_limit"
    assert peak_rss_bytes(server.pid) - before < CAP_BYTES  # the learning was elsewhere
    # Raw HTTP: the client has no route for /healthz (the harness's readiness probe).
    assert httpx.get(f"{server.url}/healthz", timeout=30.0).status_code == 200
    client.logs.list()  # answers (the client raises on an error status)
    with pytest.raises(LearningFailedError) as again:
        client.primitives.learn("runaway", demonstrations, wait_s=150.0)
    assert again.value.code == "memory_limit"  # a fresh child, the same honest answer


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"grid_deg": 0.02}, "params.grid_deg"),
        ({"grid_deg": 0.01}, "params.grid_deg"),
        ({"edge_samples": 10_000}, "params.edge_samples"),
    ],
)
def test_unbounded_parameters_are_refused_at_submission(capped, params, field):
    server, client, log_id = capped
    body = {"name": "fine", "demonstrations": [{"log_id": log_id}], "params": params}
    # Raw HTTP: the typed client builds LearningParams, whose bounds refuse these values
    # before a request is sent; this test is about the API refusing them on the wire.
    answer = httpx.post(f"{server.url}/primitives", json=body, headers=HEADERS, timeout=60.0)
    error = assert_error(answer, 422, "invalid_request", field)
    assert error["message"].startswith(f"{field}: ")
    assert client.jobs.list(name="fine").jobs == []
