"""The client's errors against a live server: each status its class, with the API's code,
message and field in one line; no answer, a failed job and a wait that ends too soon."""

import httpx
import pytest
from api_helpers import ADMIN, ADMIN_TOKEN, start_server, unique, upload
from client_helpers import dead_url

from cprim.schemas.api import DemonstrationRef
from cprim.services.client import (
    ApiError,
    Client,
    ConflictError,
    InvalidRequestError,
    JobTimeoutError,
    LearningFailedError,
    NotFoundError,
    UnauthorizedError,
    UnreachableError,
)
from cprim.services.client.errors import ServerError, error_for


@pytest.fixture
def api(sqlite_server):
    with Client(sqlite_server.url, ADMIN_TOKEN, timeout_s=60.0) as client:
        yield client


@pytest.fixture
def funnel_log(sqlite_server, mcap_files):
    """The id of a funnel demonstration's log on the SQLite server."""
    with httpx.Client(base_url=sqlite_server.url, headers=ADMIN, timeout=60.0) as client:
        return upload(client, mcap_files["funnel-0"])


@pytest.fixture(scope="module")
def idle_server(tmp_path_factory):
    """A server without a worker: its jobs stay queued."""
    server = start_server(tmp_path_factory.mktemp("serve-idle"), flags=["--no-worker"])
    yield server
    server.stop()


def test_a_token_missing_or_unknown_is_401(sqlite_server):
    with Client(sqlite_server.url) as anonymous, pytest.raises(UnauthorizedError) as caught:
        anonymous.logs.list()
    error = caught.value
    assert (error.status, error.code, error.method, error.path) == (
        401,
        "unauthorized",
        "GET",
        "/logs",
    )
    assert str(error).startswith("GET /logs: HTTP 401 unauthorized: ")
    secret = "not-a-" + "known-token"
    with Client(sqlite_server.url, secret) as stranger, pytest.raises(UnauthorizedError) as caught:
        stranger.primitives.list()
    assert secret not in str(caught.value)


def test_an_unknown_thing_is_404_naming_the_field(api):
    with pytest.raises(NotFoundError) as caught:
        api.logs.get("no-such-log")
    assert str(caught.value) == (
        "GET /logs/no-such-log: HTTP 404 not_found (field log_id): no log 'no-such-log'"
    )
    assert caught.value.field == "log_id"
    with pytest.raises(NotFoundError, match="no primitive named 'nothing-here'"):
        api.primitives.by_alias("nothing-here")
    with pytest.raises(NotFoundError) as caught:
        api.primitives.submit(unique("funnel"), [DemonstrationRef(segment_id="no-such-segment")])
    assert caught.value.field == "demonstrations[0].segment_id"


def test_a_conflict_is_409(api):
    with pytest.raises(ConflictError) as caught:
        api.primitives.set_alias("anything", "latest", 1)
    assert (caught.value.status, caught.value.code, caught.value.field) == (
        409,
        "conflict",
        "alias",
    )


def test_an_invalid_request_is_422_naming_the_field(api, funnel_log):
    log_id = funnel_log
    with pytest.raises(InvalidRequestError) as caught:
        api.primitives.submit("Not A Name", [DemonstrationRef(log_id=log_id)])
    assert (caught.value.status, caught.value.code, caught.value.field) == (
        422,
        "invalid_request",
        "name",
    )
    late = DemonstrationRef(log_id=log_id, start_ns=2**62)
    with pytest.raises(InvalidRequestError) as caught:
        api.primitives.submit(unique("funnel"), [late])
    assert caught.value.code == "span_out_of_range"
    assert caught.value.field == "demonstrations[0].start_ns"
    assert "(field demonstrations[0].start_ns)" in str(caught.value)


def test_a_failed_learning_job_names_its_reason_and_job(api, funnel_log):
    too_short = DemonstrationRef(log_id=funnel_log, start_ns=0, end_ns=20_000_000)
    with pytest.raises(LearningFailedError) as caught:
        api.primitives.learn(unique("funnel"), [too_short], wait_s=120.0)
    error = caught.value
    assert error.status == 422
    assert error.job_id
    assert f"learning failed (job {error.job_id})" in error.message
    job = api.jobs.get(error.job_id)
    assert job.state == "failed"
    assert job.error.code == error.code


def test_no_answer_says_why():
    url = dead_url()
    with Client(url, ADMIN_TOKEN) as client, pytest.raises(UnreachableError) as caught:
        client.logs.list()
    assert str(caught.value) == f"cannot reach the API at {url}: connection refused"


def test_a_wait_that_ends_before_the_job_is_a_timeout(idle_server, mcap_files):
    with Client(idle_server.url, ADMIN_TOKEN, timeout_s=60.0) as client:
        log = client.logs.upload(mcap_files["funnel-0"])
        name = unique("funnel")
        job = client.primitives.submit(name, [log])
        seen = []
        with pytest.raises(JobTimeoutError) as caught:
            client.jobs.wait(job.id, timeout_s=0.3, on_change=seen.append)
        assert caught.value.job.state == "queued"
        assert [j.state for j in seen] == ["queued"]
        assert f"job {job.id} ({name}) is still queued after 0.3 s" in str(caught.value)
        with pytest.raises(JobTimeoutError):
            client.primitives.learn(name, [log], wait_s=0.2)  # the API's wait, then polls


def test_an_answer_without_the_error_body_keeps_its_status():
    page = httpx.Response(502, text="<html>bad gateway</html>")
    error = error_for(page, "GET", "/logs")
    assert isinstance(error, ServerError)
    assert (error.status, error.code, error.field) == (502, "http_502", None)
    assert str(error) == "GET /logs: HTTP 502 http_502: Bad Gateway"
    teapot = error_for(
        httpx.Response(418, json={"error": {"code": "x", "message": "m"}}), "GET", "/"
    )
    assert type(teapot) is ApiError
