"""Execution reports bound to a robot: a robot-bound token reports for its robot only."""

import httpx
from api_helpers import assert_error, unique

REPORT = {
    "success": True,
    "final_position_m": [0.01, 0.0, 0.02],
    "peak_force_n": 12.5,
    "duration_s": 3.2,
    "stop_reason": "stall",
}


def _token(client, **fields):
    answer = client.post("/tokens", json={"scopes": ["primitives:read"], **fields})
    assert answer.status_code == 201, answer.text
    return answer.json()


def test_a_robot_bound_token_reports_for_its_robot_only(client, server, logs):
    name = unique("bound")
    answer = client.post(
        "/primitives",
        params={"wait": 60},
        json={"name": name, "demonstrations": [{"log_id": logs["funnel-0"]}]},
    )
    assert answer.status_code == 201, answer.text
    made = _token(client, label="robot b1", robot="fleet/robot_b1")
    assert made["robot"] == "fleet/robot_b1"
    path = f"/primitives/{name}/versions/1/executions"
    headers = {"Authorization": f"Bearer {made['token']}"}
    with httpx.Client(base_url=server.url, headers=headers, timeout=60) as robot:
        own = robot.post(path, json=REPORT)  # no robot given: the token's
        assert own.status_code == 201, own.text
        assert own.json()["robot"] == "fleet/robot_b1"
        assert "deprecation" not in own.headers
        named = robot.post(path, json={**REPORT, "robot": "fleet/robot_b1"})
        assert named.status_code == 201, named.text
        other = robot.post(path, json={**REPORT, "robot": "robot_a1"})
        error = assert_error(other, 403, "forbidden", "robot")
        assert "'fleet/robot_b1' only, not 'robot_a1'" in error["message"]
    unbound = _token(client, label="legacy")
    with httpx.Client(
        base_url=server.url, headers={"Authorization": f"Bearer {unbound['token']}"}, timeout=60
    ) as legacy:
        answer = legacy.post(path, json={**REPORT, "robot": "robot_a1"})
        assert answer.status_code == 201, answer.text
        assert answer.headers["deprecation"] == "true"
    robots = [e["robot"] for e in client.get(path).json()["executions"]]
    assert sorted(robots) == ["fleet/robot_b1", "fleet/robot_b1", "robot_a1"]


def test_bad_robot_names_in_tokens_and_long_ones_in_reports_are_422(client):
    assert_error(
        client.post("/primitives/x/versions/1/executions", json={**REPORT, "robot": "r" * 256}),
        422,
        "invalid_request",
        "robot",
    )
    bad = client.post("/tokens", json={"scopes": ["primitives:read"], "robot": "../x"})
    assert_error(bad, 422, "invalid_request", "robot")
