"""`cprim logs|segments|primitives|jobs` as subprocesses against a live server: tables for
people, the API's bodies unchanged with --json, and every failure in one line (exit 2)."""

import json
import subprocess
import sys

import httpx
import pytest
from api_helpers import ADMIN, ADMIN_TOKEN, unique
from client_helpers import HOUR_NS, T0_NS, cprim, dead_url, write_taught_mcap
from helpers import assert_one_line_error

from cprim.pipeline.synthetic.sets import funnel_set
from cprim.services.client.cli_primitives import parse_time
from cprim.services.errors import InvalidArgumentError


@pytest.fixture(scope="module")
def taught(tmp_path_factory):
    """A robot's two teaching sessions, at T0 and an hour later (funnel, two sides)."""
    folder = tmp_path_factory.mktemp("taught-cli")
    robot = unique("teacher").replace("-", "_")
    demos = (funnel_set([0.0])[0], funnel_set([90.0], seed=1)[0])
    files = [
        write_taught_mcap(folder / f"funnel-{i}.mcap", demo, robot=robot, label="funnel", t0_ns=t0)
        for i, (demo, t0) in enumerate(zip(demos, (T0_NS, T0_NS + HOUR_NS), strict=True))
    ]
    return robot, files


@pytest.fixture(scope="module")
def env(sqlite_server):
    return {"CPRIM_API_URL": sqlite_server.url, "CPRIM_TOKEN": ADMIN_TOKEN}


@pytest.fixture
def http(sqlite_server):
    with httpx.Client(base_url=sqlite_server.url, headers=ADMIN, timeout=60.0) as client:
        yield client


def ok(result) -> str:
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    return result.stdout


def test_from_upload_to_a_learned_primitive(tmp_path, taught, env, http):
    robot, files = taught
    lines = ok(cprim(tmp_path, "logs", "upload", *map(str, files), "--json", env=env))
    uploaded = [json.loads(line) for line in lines.splitlines()]
    assert [log["robot"] for log in uploaded] == [robot, robot]
    ids = [log["id"] for log in uploaded]

    listed = ok(cprim(tmp_path, "logs", "list", "--robot", robot, "--json", env=env))
    assert listed.encode() == http.get("/logs", params={"robot": robot}).content + b"\n"
    table = ok(cprim(tmp_path, "logs", "list", "--robot", robot, env=env))
    for log_id in ids:  # whole ids, one row each, readable
        (row,) = [line for line in table.splitlines() if log_id in line]
        assert robot in row
        assert "closed" in row
        assert "2026-01-01" in row or "2025-12-31" in row  # the local date of T0

    segments = ok(cprim(tmp_path, "segments", ids[0], "--json", env=env))
    assert segments.encode() == http.get(f"/logs/{ids[0]}/segments").content + b"\n"
    (segment,) = json.loads(segments)["segments"]
    table = ok(cprim(tmp_path, "segments", ids[0], env=env))
    assert segment["id"] in table
    assert "teach_events" in table

    name = unique("funnel")
    learned = cprim(
        tmp_path, "primitives", "learn", name, "--robot", robot, "--wait", "--json", env=env
    )
    record = ok(learned)
    assert f"2 demonstration(s) marked by teach events in {robot}'s closed logs" in learned.stderr
    assert record.encode() == http.get(f"/primitives/{name}/versions/1").content + b"\n"
    assert len(json.loads(record)["compliant_axes"]) == 2

    # The later session alone, queued: then the job is waited for.
    since = "2026-01-01T00:30:00+00:00"
    queued = cprim(
        tmp_path, "primitives", "learn", name, "--robot", robot, "--since", since, "--json", env=env
    )
    job = json.loads(ok(queued))
    assert [d["log_id"] for d in job["demonstrations"]] == [ids[1]]
    done = json.loads(ok(cprim(tmp_path, "jobs", "show", job["id"], "--wait", "--json", env=env)))
    assert (done["state"], done["version"]) == ("done", 2)
    jobs = json.loads(ok(cprim(tmp_path, "jobs", "list", "--name", name, "--json", env=env)))
    assert [j["id"] for j in jobs["jobs"]] == [job["id"], learned_job(http, name)]

    versions = ok(cprim(tmp_path, "primitives", "versions", name, env=env))
    assert f"{name}: 2 version(s); latest -> 2" in versions
    shown = ok(cprim(tmp_path, "primitives", "show", name, env=env))
    assert f"{name} version 2" in shown
    assert "direction" in shown
    alias = ok(cprim(tmp_path, "primitives", "alias", name, "production", "1", env=env))
    assert alias.strip() == f"{name}@production -> version 1"
    pointed = cprim(tmp_path, "primitives", "show", f"{name}@production", "--json", env=env)
    assert ok(pointed) == record
    listing = json.loads(ok(cprim(tmp_path, "primitives", "list", "--json", env=env)))
    (entry,) = [p for p in listing["primitives"] if p["name"] == name]
    assert (entry["latest"], entry["n_versions"]) == (2, 2)


def learned_job(http, name) -> str:
    """The job that made version 1 of ``name``."""
    return http.get(f"/primitives/{name}").json()["versions"][0]["job_id"]


def test_flags_name_the_api_and_the_token(tmp_path, sqlite_server):
    flags = ("--url", sqlite_server.url, "--token", ADMIN_TOKEN)
    assert json.loads(ok(cprim(tmp_path, "primitives", "list", "--json", *flags)))["primitives"]


def test_failures_are_one_line(tmp_path, taught, sqlite_server, env):
    robot, _files = taught
    url = sqlite_server.url
    assert_one_line_error(
        cprim(tmp_path, "logs", "show", "no-such-log", env=env),
        "GET /logs/no-such-log: HTTP 404 not_found (field log_id): no log 'no-such-log'",
    )
    assert_one_line_error(
        cprim(tmp_path, "primitives", "list", "--url", url),
        "HTTP 401 unauthorized",
        "give a token with --token or CPRIM_TOKEN",
    )
    dead = dead_url()
    assert_one_line_error(
        cprim(tmp_path, "logs", "list", "--url", dead, "--token", ADMIN_TOKEN),
        f"cannot reach the API at {dead}: connection refused",
    )
    assert_one_line_error(
        cprim(tmp_path, "logs", "upload", str(tmp_path / "missing.mcap"), env=env),
        "missing.mcap: No such file or directory",
    )
    assert_one_line_error(
        cprim(
            tmp_path, "primitives", "learn", "funnel", "--robot", robot, "--since", "soon", env=env
        ),
        "--since 'soon': expected an ISO 8601 time",
    )
    # Nothing was taught before 2025.
    early = ("--until", "2025-01-01T00:00:00+00:00")
    assert_one_line_error(
        cprim(tmp_path, "primitives", "learn", "funnel", "--robot", robot, *early, env=env),
        f"robot {robot!r} has no demonstrations marked by teach events in its closed logs until",
    )
    assert_one_line_error(
        cprim(tmp_path, "primitives", "show", "Funnel", env=env),
        "invalid primitive reference 'Funnel'",
    )
    assert_one_line_error(
        cprim(tmp_path, "logs", "list", "--url", "localhost:8000"),
        "setting api_url (CPRIM_API_URL): 'localhost:8000' is not an http:// or https:// URL",
    )


def test_times_ago_and_iso_times():
    now_ns = T0_NS
    assert parse_time(None, "--since", now_ns) is None
    assert parse_time("2h", "--since", now_ns) == T0_NS - 2 * HOUR_NS
    assert parse_time("90s", "--since", now_ns) == T0_NS - 90 * 10**9
    assert parse_time("1.5 d", "--since", now_ns) == T0_NS - 36 * HOUR_NS
    assert parse_time("2026-01-01T01:00:00Z", "--until", now_ns) == T0_NS + HOUR_NS
    assert parse_time("2026-01-01T02:00:00+01:00", "--until", now_ns) == T0_NS + HOUR_NS
    with pytest.raises(InvalidArgumentError, match="--until 'later'"):
        parse_time("later", "--until", now_ns)


def test_the_commands_load_no_http_stack_for_help():
    probe = (
        "import sys, services.cli; "
        "print([m for m in ('httpx', 'cprim.services.client.client') if m in sys.modules])"
    )
    loaded = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True
    ).stdout
    assert loaded.strip() == "[]"
