"""Schemathesis against the live server's OpenAPI schema: no request may get a 5xx.

Every operation of ``/openapi.json`` gets a bounded number of generated requests, valid
(positive) and invalid (negative) ones, sent with the admin token to a real server; the
answer must never be a 5xx, and every error must have the JSON error body (a HEAD: no body).
"""

import httpx
import pytest
import schemathesis
from api_helpers import ADMIN, start_server, upload
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode

EXAMPLES_PER_OPERATION = 5


@pytest.fixture(scope="module")
def fuzzed_server(tmp_path_factory, mcap_files):
    server = start_server(tmp_path_factory.mktemp("serve-fuzz"))
    with httpx.Client(base_url=server.url, headers=ADMIN, timeout=60.0) as client:
        log_id = upload(client, mcap_files["funnel-0"])
        answer = client.post(
            "/primitives",
            params={"wait": 60},
            json={"name": "funnel", "demonstrations": [{"log_id": log_id}]},
        )
        assert answer.status_code == 201, answer.text
    yield server
    server.stop()


@pytest.mark.parametrize("mode", [GenerationMode.POSITIVE, GenerationMode.NEGATIVE])
def test_no_server_errors(fuzzed_server, mode):
    schema = schemathesis.openapi.from_url(fuzzed_server.url + "/openapi.json")
    failures: list[str] = []
    calls = 0
    for result in schema.get_all_operations():
        operation = result.ok()

        @given(case=operation.as_strategy(generation_mode=mode))
        @settings(
            max_examples=EXAMPLES_PER_OPERATION,
            deadline=None,
            database=None,
            suppress_health_check=list(HealthCheck),
        )
        def check(case):
            nonlocal calls
            calls += 1
            response = case.call(headers=ADMIN, timeout=30)
            if response.status_code >= 500:
                failures.append(
                    f"{case.method} {case.formatted_path} -> "
                    f"{response.status_code}: {response.text[:200]}"
                )
            elif case.method == "HEAD":  # the GET's status and headers, never a body
                assert response.content == b"", response.content[:200]
            elif response.status_code >= 400 and response.status_code != 405:
                error = response.json()["error"]
                assert {"code", "message"} <= set(error), response.text

        try:
            check()
        except Unsatisfiable:  # nothing to make invalid (no parameters, no body)
            assert mode is GenerationMode.NEGATIVE
    assert calls >= 20
    assert failures == []
    assert "Traceback" not in fuzzed_server.output()
