"""The typed client (services.client) against live servers, SQLite and PostgreSQL: logs,
segments, learning, jobs, versions with ETags, aliases, figures, executions and tokens."""

import json

import pytest
from api_helpers import ADMIN_TOKEN, unique
from client_helpers import HOUR_NS, T0_NS, write_taught_mcap

from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas import LearningParams, PrimitiveRecord
from cprim.schemas.api import DemonstrationRef, ExecutionReport
from cprim.services.client import (
    Client,
    ForbiddenError,
    NotFoundError,
    NotModified,
    UnauthorizedError,
    VersionRecord,
)

_UPLOADED: dict[str, list] = {}
_LEARNED: dict[str, VersionRecord] = {}


@pytest.fixture(scope="module")
def taught(tmp_path_factory):
    """A robot's two teaching sessions an hour apart (funnel, two sides), as MCAP files."""
    folder = tmp_path_factory.mktemp("taught")
    robot = unique("teacher").replace("-", "_")
    demos = (funnel_set([0.0])[0], funnel_set([90.0], seed=1)[0])
    files = [
        write_taught_mcap(folder / f"funnel-{i}.mcap", demo, robot=robot, label="funnel", t0_ns=t0)
        for i, (demo, t0) in enumerate(zip(demos, (T0_NS, T0_NS + HOUR_NS), strict=True))
    ]
    return robot, files


@pytest.fixture
def api(server):
    with Client(server.url, ADMIN_TOKEN, timeout_s=60.0) as client:
        yield client


@pytest.fixture
def uploaded(api, taught):
    """The robot and its two logs, uploaded once per server."""
    robot, files = taught
    if api.url not in _UPLOADED:
        _UPLOADED[api.url] = [api.logs.upload(path) for path in files]
    return robot, _UPLOADED[api.url]


@pytest.fixture
def learned(api, uploaded):
    """A primitive learned (and waited for) from the robot's teach segments, once per server."""
    robot, _logs = uploaded
    if api.url not in _LEARNED:
        segments = api.logs.taught_segments(robot)
        _LEARNED[api.url] = api.primitives.learn(unique("funnel"), segments, wait_s=120.0)
    return _LEARNED[api.url]


def test_logs_upload_list_show_and_segments(api, uploaded):
    robot, logs = uploaded
    assert [log.robot for log in logs] == [robot, robot]
    assert [log.start_ns for log in logs] == [T0_NS, T0_NS + HOUR_NS]
    assert {log.status for log in logs} == {"closed"}
    listed = api.logs.list(robot=robot)
    assert [log.id for log in listed.logs] == [log.id for log in logs]
    assert api.logs.list(robot=robot, status="recording").logs == []
    assert len(api.logs.list(robot=robot, limit=1).logs) == 1
    assert api.logs.get(logs[1].id) == listed.logs[1]

    (segment,) = api.logs.segments(logs[0].id).segments
    assert (segment.log_id, segment.label, segment.reason) == (logs[0].id, "funnel", "teach_events")
    assert segment.start_ns == T0_NS  # the discarded try after it made none

    taught = api.logs.taught_segments(robot)
    assert [s.log_id for s in taught] == [log.id for log in logs]
    half = T0_NS + HOUR_NS // 2
    assert [s.log_id for s in api.logs.taught_segments(robot, since_ns=half)] == [logs[1].id]
    assert [s.log_id for s in api.logs.taught_segments(robot, until_ns=half)] == [logs[0].id]
    assert api.logs.taught_segments(robot, label="groove") == []


def test_learn_waits_for_the_version_and_pulls_it_with_etags(api, learned):
    version = learned
    assert version.number == 1
    assert version.job_id
    assert version.record.n_compliant_axes == 2  # two sides of a funnel
    assert version.record.direction[2] < -0.99
    assert PrimitiveRecord.model_validate_json(version.body) == version.record
    assert version.created_at is not None

    assert api.primitives.fetch(version.name, etag=version.etag) == NotModified(
        version.name, 1, version.etag
    )
    again = api.primitives.version(version.name, 1)
    assert again.body == version.body
    assert again.etag == version.etag
    assert api.primitives.fetch(version.name, version=1, etag=version.etag).number == 1

    primitive = api.primitives.get(version.name)
    assert primitive.aliases == {"latest": 1}
    assert [v.number for v in api.primitives.versions(version.name)] == [1]
    sources = [s["segment_id"] for s in primitive.versions[0].sources]
    assert all(sources)  # learned from segments, each named in the provenance
    assert version.name in {p.name for p in api.primitives.list().primitives}


def test_aliases_and_figures(api, learned):
    name = learned.name
    view = api.primitives.set_alias(name, "production", 1)
    assert (view.name, view.alias, view.version) == (name, "production", 1)
    assert api.primitives.alias(name, "production") == view
    assert api.primitives.by_alias(name, "production").body == learned.body
    api.primitives.delete_alias(name, "production")
    with pytest.raises(NotFoundError, match="has no alias 'production'") as caught:
        api.primitives.alias(name, "production")
    assert caught.value.status == 404

    if "figure" in api.primitives.get(name).versions[0].links:
        assert api.primitives.figure(name, 1).startswith(b"\x89PNG\r\n\x1a\n")
    else:  # the PostgreSQL server draws no figures
        with pytest.raises(NotFoundError):
            api.primitives.figure(name, 1)


def test_submit_then_wait_for_the_job(api, uploaded):
    _robot, logs = uploaded
    name = unique("funnel")
    whole = logs[0]  # a whole log, as listed
    span = DemonstrationRef(log_id=logs[1].id, start_ns=T0_NS + HOUR_NS, end_ns=logs[1].end_ns)
    params = LearningParams(alpha_deg=25.0)
    job = api.primitives.submit(name, [whole, span], params=params)
    assert job.name == name
    assert job.state in ("queued", "running", "done")
    assert [d["log_id"] for d in job.demonstrations] == [logs[0].id, logs[1].id]

    seen = []
    done = api.jobs.wait(job.id, timeout_s=120.0, on_change=seen.append)
    assert (done.state, done.version) == ("done", 1)
    states = [j.state for j in seen]
    assert states[-1] == "done"
    assert len(states) == len(set(states))  # told once per state
    assert api.jobs.get(job.id) == done
    assert [j.id for j in api.jobs.list(name=name).jobs] == [job.id]
    assert job.id in {j.id for j in api.jobs.list(state="done").jobs}

    record = api.primitives.version(name, 1).record
    assert record.provenance.params.alpha_deg == 25.0
    # Only the parameters set were sent: the API still checked the window lengths.
    assert record.evidence.window_stability is not None


def test_executions_are_reported_and_listed(api, learned):
    report = ExecutionReport(
        success=True,
        final_position_m=(0.01, 0.0, 0.02),
        peak_force_n=4.5,
        duration_s=2.5,
        stop_reason="stall",
        robot="robot_client",
    )
    stored = api.executions.report(learned.name, 1, report)
    assert (stored.name, stored.version, stored.robot) == (learned.name, 1, "robot_client")
    listed = api.executions.list(learned.name, 1)
    assert stored.id in {e.id for e in listed.executions}
    assert api.executions.list(learned.name, 1, limit=1).executions[0].id == listed.executions[0].id
    version = api.primitives.get(learned.name).versions[0]
    assert version.runs >= 1
    assert version.successes >= 1


def test_tokens_are_made_listed_and_revoked(api, server):
    made = api.tokens.create(["primitives:read"], label="client test", robot="robot_client")
    assert made.token
    assert (made.scopes, made.robot) == (["primitives:read"], "robot_client")
    listed = {t.id: t for t in api.tokens.list().tokens}
    assert listed[made.id].token is None  # shown once
    with Client(server.url, made.token) as robot:
        robot.primitives.list()
        with pytest.raises(ForbiddenError) as caught:
            robot.tokens.list()
        assert (caught.value.status, caught.value.code) == (403, "forbidden")
        revoked = api.tokens.revoke(made.id)
        assert revoked.revoked_at is not None
        with pytest.raises(UnauthorizedError):
            robot.primitives.list()


def test_a_model_serialises_back_to_the_apis_body(api, client, uploaded):
    robot, logs = uploaded
    body = client.get("/logs", params={"robot": robot}).content
    assert api.logs.list(robot=robot).model_dump_json().encode() == body
    assert len(json.loads(body)["logs"]) == 2
    segments = client.get(f"/logs/{logs[0].id}/segments").content
    assert api.logs.segments(logs[0].id).model_dump_json().encode() == segments
