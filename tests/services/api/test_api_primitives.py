"""POST /primitives to versions that robots pull, against live servers (SQLite, PostgreSQL)."""

from api_helpers import assert_error, unique
from helpers import wait_until

from cprim.schemas import PrimitiveRecord


def learn(client, name, demonstrations, wait=60, **extra):
    return client.post(
        "/primitives",
        params={"wait": wait},
        json={"name": name, "demonstrations": demonstrations, **extra},
    )


def test_learn_and_pull_with_etags(client, logs):
    name = unique("funnel")
    answer = learn(client, name, [{"log_id": logs["funnel-0"]}, {"log_id": logs["funnel-90"]}])
    assert answer.status_code == 201, answer.text
    body = answer.json()
    assert set(body) >= {"direction", "compliant_axes", "execution", "evidence", "provenance"}
    record = PrimitiveRecord.model_validate(body)  # the body is exactly a primitive record
    assert record.direction[2] < -0.99  # the funnel's axis: straight down
    assert record.n_compliant_axes == 2  # two sides of a funnel: compliant in the plane
    # Checked at the window lengths, as cprim learn does, without being asked.
    stability = record.evidence.window_stability
    assert stability is not None
    assert sorted(run.window_s for run in stability.runs) == [0.1, 0.2, 0.5, 1.0]
    assert stability.axis_counts_agree
    sources = [s["source"] for s in body["provenance"]["sources"]]
    assert sources == [f"log:{logs['funnel-0']}", f"log:{logs['funnel-90']}"]
    assert answer.headers["cprim-version"] == "1"
    assert answer.headers["location"] == f"/primitives/{name}/versions/1"

    latest = client.get(f"/primitives/{name}@latest")
    assert latest.status_code == 200
    assert latest.content == answer.content
    etag = latest.headers["etag"]
    assert etag == answer.headers["etag"]
    assert latest.headers["cache-control"] == "private, no-cache"
    again = client.get(f"/primitives/{name}@latest", headers={"If-None-Match": etag})
    assert again.status_code == 304
    assert again.content == b""
    assert again.headers["etag"] == etag
    numbered = client.get(f"/primitives/{name}/versions/1", headers={"If-None-Match": "W/" + etag})
    assert numbered.status_code == 304
    assert "immutable" in numbered.headers["cache-control"]

    summary = client.get(f"/primitives/{name}")
    assert summary.status_code == 200
    info = summary.json()
    assert info["latest"] == 1
    assert info["aliases"] == {"latest": 1}
    (version,) = info["versions"]
    assert [s["log_id"] for s in version["sources"]] == [logs["funnel-0"], logs["funnel-90"]]
    assert version["params"]["alpha_deg"] == 20.0
    assert version["package_version"]
    assert (
        client.get(
            f"/primitives/{name}", headers={"If-None-Match": summary.headers["etag"]}
        ).status_code
        == 304
    )
    listing = client.get("/primitives")
    assert name in {p["name"] for p in listing.json()["primitives"]}
    assert (
        client.get("/primitives", headers={"If-None-Match": listing.headers["etag"]}).status_code
        == 304
    )

    if "figure" not in version["links"]:  # the PostgreSQL server draws no figures
        assert_error(client.get(f"/primitives/{name}/versions/1/figure.png"), 404, "not_found")
        return
    figure = client.get(version["links"]["figure"])
    assert figure.status_code == 200
    assert figure.headers["content-type"] == "image/png"
    assert figure.content.startswith(b"\x89PNG")
    assert (
        client.get(
            version["links"]["figure"], headers={"If-None-Match": figure.headers["etag"]}
        ).status_code
        == 304
    )


def test_a_request_that_names_no_window_lengths_is_not_checked(client, logs):
    name = unique("unchecked")
    demonstrations = [{"log_id": logs["funnel-0"]}, {"log_id": logs["funnel-90"]}]
    answer = learn(client, name, demonstrations, params={"stability_windows_s": []})
    assert answer.status_code == 201, answer.text
    assert PrimitiveRecord.model_validate(answer.json()).evidence.window_stability is None


def test_versions_and_aliases(client, logs):
    name = unique("groove")
    demos = [{"log_id": logs["groove-a"]}, {"log_id": logs["groove-b"]}]
    first = learn(client, name, demos)
    second = learn(client, name, demos, params={"alpha_deg": 25})
    assert (first.status_code, second.status_code) == (201, 201)
    assert second.headers["cprim-version"] == "2"
    groove = PrimitiveRecord.model_validate(second.json())
    assert groove.n_compliant_axes == 1  # a groove: compliant along its line only
    # across the groove (y): docs/algorithm.md#compliant-axes
    assert abs(groove.compliant_axes[0][1]) > 0.99
    assert client.get(f"/primitives/{name}@latest").headers["cprim-version"] == "2"

    moved = client.put(f"/primitives/{name}/aliases/production", json={"version": 1})
    assert moved.status_code == 200
    assert moved.json() == {"name": name, "alias": "production", "version": 1}
    production = client.get(f"/primitives/{name}@production")
    assert production.content == first.content
    assert production.headers["etag"] != second.headers["etag"]
    client.put(f"/primitives/{name}/aliases/production", json={"version": 2})
    assert client.get(f"/primitives/{name}@production").content == second.content
    assert client.get(f"/primitives/{name}").json()["aliases"] == {"latest": 2, "production": 2}
    assert_error(
        client.put(f"/primitives/{name}/aliases/latest", json={"version": 1}),
        409,
        "conflict",
        "alias",
    )
    assert_error(
        client.put(f"/primitives/{name}/aliases/x", json={"version": 9}), 404, field="version"
    )
    assert client.delete(f"/primitives/{name}/aliases/production").status_code == 204
    assert_error(client.get(f"/primitives/{name}@production"), 404, "not_found", "alias")


def test_job_without_wait_then_poll(client, logs):
    name = unique("funnel")
    answer = client.post(
        "/primitives", json={"name": name, "demonstrations": [{"log_id": logs["funnel-0"]}]}
    )
    assert answer.status_code == 202, answer.text
    job = answer.json()
    assert job["state"] in ("queued", "running", "done")
    assert answer.headers["location"] == f"/jobs/{job['id']}"

    def finished():
        polled = client.get(f"/jobs/{job['id']}").json()
        return polled if polled["state"] not in ("queued", "running") else None

    job = wait_until(finished, what=f"job {job['id']} to finish")
    assert job["state"] == "done", job
    assert job["version"] == 1
    assert job["links"]["version"] == f"/primitives/{name}/versions/1"
    assert client.get(job["links"]["version"]).status_code == 200
    assert job["id"] in {j["id"] for j in client.get("/jobs", params={"name": name}).json()["jobs"]}


def test_segments_and_spans(client, logs):
    segments = client.get(f"/logs/{logs['funnel-0']}/segments")
    assert segments.status_code == 200, segments.text
    (segment,) = segments.json()["segments"]  # one slide down the funnel
    assert segment["duration_s"] > 4
    assert client.get(f"/logs/{logs['funnel-0']}/segments").json() == segments.json()  # stored
    name = unique("funnel")
    span = {"log_id": logs["funnel-90"], "start_ns": 500_000_000, "end_ns": 4_500_000_000}
    answer = learn(client, name, [{"segment_id": segment["id"]}, span])
    assert answer.status_code == 201, answer.text
    sources = client.get(f"/primitives/{name}").json()["versions"][0]["sources"]
    assert sources[0]["segment_id"] == segment["id"]
    assert (sources[0]["start_ns"], sources[0]["end_ns"]) == (
        segment["start_ns"],
        segment["end_ns"],
    )
    assert (sources[1]["start_ns"], sources[1]["end_ns"]) == (500_000_000, 4_500_000_000)
    used = answer.json()["provenance"]["sources"][1]
    assert 500_000_000 <= used["start_ns"] < used["end_ns"] <= 4_500_000_000


def test_a_span_outside_its_log_is_refused_at_submission(client, logs):
    name = unique("late")
    log = client.get(f"/logs/{logs['funnel-0']}").json()
    span = {"log_id": log["id"], "start_ns": log["end_ns"] + 1, "end_ns": log["end_ns"] + 10**9}
    answer = learn(client, name, [span])
    error = assert_error(answer, 422, "span_out_of_range", "demonstrations[0].start_ns")
    assert f"holds [{log['start_ns']}, {log['end_ns']}] ns" in error["message"]
    assert client.get("/jobs", params={"name": name}).json()["jobs"] == []


def test_learning_failure_is_recorded(client, logs):
    name = unique("short")
    log = client.get(f"/logs/{logs['funnel-0']}").json()
    span = {"log_id": log["id"], "start_ns": log["start_ns"] + 1, "end_ns": log["start_ns"] + 2}
    answer = learn(client, name, [span])
    error = assert_error(answer, 422, "invalid_demonstration")
    assert "holds 0 pose" in error["message"]
    job = client.get(answer.headers["location"]).json()
    assert job["state"] == "failed"
    assert job["error"]["code"] == "invalid_demonstration"
    assert_error(client.get(f"/primitives/{name}"), 404, "not_found", "name")


def test_executions(client, logs):
    name = unique("funnel")
    assert learn(client, name, [{"log_id": logs["funnel-0"]}]).status_code == 201
    report = {
        "success": True,
        "final_position_m": [0.01, 0.0, 0.02],
        "peak_force_n": 12.5,
        "duration_s": 3.2,
        "stop_reason": "stall",
        "robot": "robot_7",
    }
    answer = client.post(f"/primitives/{name}/versions/1/executions", json=report)
    assert answer.status_code == 201, answer.text
    stored = answer.json()
    assert stored["version"] == 1
    assert stored["peak_force_n"] == 12.5
    listed = client.get(f"/primitives/{name}/versions/1/executions").json()["executions"]
    assert [e["id"] for e in listed] == [stored["id"]]
    failed = {**report, "success": False, "stop_reason": "force_limit"}
    assert client.post(f"/primitives/{name}/versions/1/executions", json=failed).status_code == 201
    # The version accumulates its record from the field.
    (version,) = client.get(f"/primitives/{name}").json()["versions"]
    assert (version["runs"], version["successes"]) == (2, 1)
    assert version["last_run_at"] is not None
    assert version["links"]["executions"] == f"/primitives/{name}/versions/1/executions"
    assert_error(
        client.post(f"/primitives/{name}/versions/5/executions", json=report),
        404,
        "not_found",
        "number",
    )
    bad = {**report, "peak_force_n": float("inf")}
    assert_error(
        client.post(
            f"/primitives/{name}/versions/1/executions",
            content=str(bad).replace("'", '"').replace("inf", "Infinity").replace("True", "true"),
            headers={"content-type": "application/json"},
        ),
        422,
        "invalid_request",
        "peak_force_n",
    )
