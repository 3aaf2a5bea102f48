"""Bad input gets 4xx with the JSON error body naming the field; a database outage gets 503."""

import httpx
import pytest
from api_helpers import ADMIN, assert_error, start_server


@pytest.mark.parametrize(
    ("body", "field", "fragment"),
    [
        ({"name": "Funnel", "demonstrations": [{"log_id": "x"}]}, "name", "pattern"),
        ({"name": "-x", "demonstrations": [{"log_id": "x"}]}, "name", "pattern"),
        ({"name": "a" * 65, "demonstrations": [{"log_id": "x"}]}, "name", "pattern"),
        ({"name": "ok", "demonstrations": []}, "demonstrations", "at least 1"),
        ({"name": "ok"}, "demonstrations", "required"),
        ({"name": "ok", "demonstrations": [{}]}, "demonstrations[0]", "log_id"),
        (
            {"name": "ok", "demonstrations": [{"log_id": "a", "segment_id": "b"}]},
            "demonstrations[0]",
            "either",
        ),
        (
            {"name": "ok", "demonstrations": [{"log_id": "a", "start_ns": 5, "end_ns": 5}]},
            "demonstrations[0]",
            "after",
        ),
        (
            {"name": "ok", "demonstrations": [{"log_id": "a", "start_ns": -1}]},
            "demonstrations[0].start_ns",
            "greater",
        ),
        (
            {"name": "ok", "demonstrations": [{"log_id": "a"}], "params": {"alpha_deg": 90}},
            "params.alpha_deg",
            "less than 60",
        ),
        (
            {"name": "ok", "demonstrations": [{"log_id": "a"}], "params": {"speed": 1}},
            "params.speed",
            "Extra",
        ),
        ({"name": "ok", "demonstrations": [{"log_id": "a"}], "colour": "red"}, "colour", "Extra"),
    ],
)
def test_invalid_requests_name_the_field(sqlite_server, body, field, fragment):
    answer = httpx.post(sqlite_server.url + "/primitives", json=body, headers=ADMIN)
    error = assert_error(answer, 422, "invalid_request", field)
    assert fragment in error["message"]


def test_every_problem_of_a_request_is_named(sqlite_server):
    body = {
        "name": "Bad Name",
        "demonstrations": [{"log_id": "a", "start_ns": -1}],
        "params": {"alpha_deg": 90},
    }
    answer = httpx.post(sqlite_server.url + "/primitives", json=body, headers=ADMIN)
    error = assert_error(answer, 422, "invalid_request", "name")  # the first one's field
    problems = error["message"].split("; ")
    assert [problem.partition(":")[0] for problem in problems] == [
        "name",
        "demonstrations[0].start_ns",
        "params.alpha_deg",
    ]
    assert "more problem" not in error["message"]


def test_past_twenty_problems_the_rest_are_named_by_field(sqlite_server):
    body = {"name": "ok", "demonstrations": [{"log_id": "a", "start_ns": -1}] * 25}
    answer = httpx.post(sqlite_server.url + "/primitives", json=body, headers=ADMIN)
    message = assert_error(answer, 422, "invalid_request")["message"]
    assert message.count("greater than or equal to 0") == 20
    assert message.endswith(
        "; and 5 more problems, at "
        + ", ".join(f"demonstrations[{i}].start_ns" for i in range(20, 25))
    )


def test_nan_and_not_json(sqlite_server):
    url = sqlite_server.url + "/primitives"
    headers = {**ADMIN, "content-type": "application/json"}
    nan = '{"name": "ok", "demonstrations": [{"log_id": "a"}], "params": {"sigma_rad2": NaN}}'
    error = assert_error(
        httpx.post(url, content=nan, headers=headers), 422, "invalid_request", "params.sigma_rad2"
    )
    assert "finite" in error["message"]
    assert_error(httpx.post(url, content="{not json", headers=headers), 422, "invalid_json")
    assert_error(httpx.post(url, params={"wait": "-1"}, json={}, headers=ADMIN), 422, field="wait")


def test_unknown_things_are_404_naming_them(sqlite_server):
    with httpx.Client(base_url=sqlite_server.url, headers=ADMIN) as client:
        error = assert_error(
            client.post(
                "/primitives", json={"name": "ok", "demonstrations": [{"log_id": "no-such-log"}]}
            ),
            404,
            "not_found",
            "demonstrations[0].log_id",
        )
        assert "no-such-log" in error["message"]
        assert_error(
            client.post(
                "/primitives",
                json={"name": "ok", "demonstrations": [{"segment_id": "no-such-segment"}]},
            ),
            404,
            "not_found",
            "demonstrations[0].segment_id",
        )
        assert (
            "'ghost'" in assert_error(client.get("/primitives/ghost"), 404, field="name")["message"]
        )
        assert_error(client.get("/primitives/ghost@latest"), 404, "not_found", "name")
        assert_error(client.get("/primitives/ghost/versions/1"), 404, "not_found", "name")
        assert_error(client.get("/primitives/Bad@latest"), 422, "invalid_request", "name")
        assert_error(client.get("/primitives/ok@Bad"), 422, "invalid_request", "alias")
        assert_error(client.get("/primitives/ok/versions/0"), 422, field="number")
        assert_error(client.get("/primitives/ok/versions/99999999999"), 422, field="number")
        assert_error(client.get("/jobs/no-such-job"), 404, "not_found", "job_id")
        assert_error(client.get("/no/such/route"), 404, "not_found")
        assert_error(client.delete("/primitives"), 405, "method_not_allowed")


def test_oversized_upload_is_413(tmp_path, mcap_files):
    server = start_server(tmp_path, env={"CPRIM_MAX_UPLOAD_BYTES": "4096"})
    try:
        data = mcap_files["funnel-0"].read_bytes()
        assert len(data) > 4096
        url = server.url + "/logs"
        error = assert_error(
            httpx.post(url, files={"file": ("big.mcap", data)}, headers=ADMIN),
            413,
            "payload_too_large",
        )
        assert "4096" in error["message"]

        def chunks():  # no Content-Length: cut off while streaming
            for start in range(0, len(data), 1024):
                yield data[start : start + 1024]

        assert_error(
            httpx.post(
                url, content=chunks(), headers={**ADMIN, "content-type": "application/octet-stream"}
            ),
            413,
            "payload_too_large",
        )
        assert not list((tmp_path / "uploads" / ".incoming").glob("*/*"))  # nothing left over
    finally:
        server.stop()


def test_database_down_is_503_with_retry_after(tmp_path):
    down = "postgresql://postgres@127.0.0.1:1/cprim_nowhere"
    server = start_server(tmp_path, flags=["--database-url", down], ready=False)
    try:
        assert httpx.get(server.url + "/healthz").status_code == 200
        ready = httpx.get(server.url + "/readyz")
        assert_error(ready, 503, "not_ready")
        assert ready.headers["retry-after"] == "5"
        for answer in (
            httpx.get(server.url + "/primitives/funnel@latest", headers=ADMIN),
            httpx.get(server.url + "/primitives", headers=ADMIN),
            httpx.post(
                server.url + "/primitives",
                headers=ADMIN,
                json={"name": "ok", "demonstrations": [{"log_id": "a"}]},
            ),
        ):
            assert_error(answer, 503, "database_unavailable")
            assert answer.headers["retry-after"] == "5"
    finally:
        server.stop()
    assert "Traceback" not in server.output()
