"""Execution reports: they reach the API, wait in the outbox while it is down, and a report
the API refuses is set aside with its reason."""

import json

import numpy as np
from api_helpers import ADMIN_TOKEN, start_server, unique
from executor_helpers import cprim, dead_url

from cprim.services.cell_run import reproduce
from cprim.services.client import Client
from cprim.services.executor.pull import pull
from cprim.services.executor.reports import post_reports
from cprim.services.executor.run import reports_of
from cprim.services.sim.scenes import build_scene

EXPIRED = "expired-" + "token"


def test_runs_are_reported(api, funnel, tmp_path):
    result = cprim(
        tmp_path,
        *("execute", funnel, "--api", api.url, "--token", api.token, "--json"),
        *("--backend", "sim", "--scene", "funnel-shifted", "--starts", "2", "--seed", "4"),
    )
    assert result.returncode == 0, result.stderr
    rows = [json.loads(line) for line in result.stdout.splitlines()]
    assert [row["index"] for row in rows] == [0, 1]
    for row in rows:
        assert (row["primitive"], row["version"], row["source"]) == (funnel, 1, "pulled")
        assert row["success"] is True
        assert row["stop_reason"] == "stall"
        assert row["distance_to_goal_m"] < 0.002
    assert "2/2 runs successful" in result.stderr
    assert "2 reports posted" in result.stderr
    stored = sorted(api.executions(funnel), key=lambda e: e["duration_s"])
    assert len(stored) == 2
    by_duration = sorted(rows, key=lambda r: r["duration_s"])
    for execution, row in zip(stored, by_duration, strict=True):
        assert execution["robot"] == "cell/funnel-shifted"
        assert execution["success"] is True
        assert execution["final_position_m"] == row["final_m"]
        assert execution["peak_force_n"] == row["peak_force_n"]

    start = build_scene("funnel-shifted").random_starts_m(1, np.random.default_rng(9))[0]
    table = cprim(
        tmp_path,
        *("execute", funnel, "--api", api.url, "--token", api.token),
        *("--backend", "sim", "--scene", "funnel-shifted", "--start", ",".join(map(str, start))),
    )
    assert table.returncode == 0, table.stderr
    assert "stall" in table.stdout
    assert f"1/1 runs successful: {funnel} version 1 ({funnel}@latest, revalidated)" in (
        table.stdout
    )


def test_with_the_api_down_reports_wait_in_the_outbox(own_api, tmp_path, cache_dir):
    name = own_api.learn(unique("funnel"))
    token = own_api.token
    pulled = pull(name, own_api.url, token=token, cache_dir=cache_dir)
    pull(f"{name}/1", own_api.url, token=token, cache_dir=cache_dir)
    own_api.server.stop()  # the API goes away

    numbered = pull(f"{name}/1", own_api.url, token=token, cache_dir=cache_dir, warn=print)
    assert numbered.source == "cached"
    warnings = []
    offline = pull(name, own_api.url, token=token, cache_dir=cache_dir, warn=warnings.append)
    assert offline.source == "offline"
    assert offline.record == pulled.record
    assert "connection refused" in warnings[0]

    results = reproduce(offline.record, "funnel", count=2, seed=5)
    warnings.clear()
    reports = reports_of(results, "robot_a")
    delivery = post_reports(
        own_api.url, name, 1, reports, token=token, cache_dir=cache_dir, warn=warnings.append
    )
    assert delivery.posted == []
    assert len(delivery.queued) == 2
    assert sorted(p.name for p in (cache_dir / "_outbox").iterdir()) == sorted(
        p.name for p in delivery.queued
    )
    assert "2 report(s) wait in the outbox" in warnings[-1]

    server = start_server(tmp_path / "serve", env={"CPRIM_FIGURES": "false"})  # back, new port
    try:
        later = reproduce(offline.record, "funnel", count=1, seed=6)
        delivery = post_reports(
            server.url, name, 1, reports_of(later, "robot_a"), token=token, cache_dir=cache_dir
        )
        assert delivery.flushed == 2
        assert len(delivery.posted) == 1
        assert delivery.queued == []
        assert list((cache_dir / "_outbox").iterdir()) == []
        with Client(server.url, ADMIN_TOKEN) as admin:
            stored = admin.executions.list(name, 1).executions
        assert len(stored) == 3
        assert {e.robot for e in stored} == {"robot_a"}
    finally:
        server.stop()


def test_a_refused_report_is_set_aside_with_the_reason(api, funnel, cache_dir):
    record = pull(funnel, api.url, token=api.token, cache_dir=cache_dir).record
    reports = reports_of(reproduce(record, "funnel", count=1), "robot_b")
    warnings = []
    delivery = post_reports(
        api.url, funnel, 7, reports, token=api.token, cache_dir=cache_dir, warn=warnings.append
    )
    assert delivery.posted == []
    assert delivery.queued == []
    (rejected,) = delivery.rejected
    entry = json.loads(rejected.read_text())
    assert f"primitive '{funnel}' has no version 7" in entry["reason"]
    assert entry["report"]["robot"] == "robot_b"
    assert "rejected by the API" in warnings[0]
    assert not (cache_dir / "_outbox").exists() or not list((cache_dir / "_outbox").iterdir())
    again = post_reports(api.url, funnel, 1, [], token=api.token, cache_dir=cache_dir)
    assert again.flushed == 0  # not retried


def test_a_refused_token_keeps_reports_for_later(api, funnel, cache_dir):
    record = pull(funnel, api.url, token=api.token, cache_dir=cache_dir).record
    reports = reports_of(reproduce(record, "funnel", count=1), "robot_c")
    warnings = []
    queued = post_reports(
        api.url,
        funnel,
        1,
        reports,
        token=EXPIRED,
        cache_dir=cache_dir,
        warn=warnings.append,
    )
    assert len(queued.queued) == 1
    assert "refused the token" in warnings[-1]
    unreachable = post_reports(dead_url(), funnel, 1, [], token=api.token, cache_dir=cache_dir)
    assert unreachable.flushed == 0
    delivered = post_reports(api.url, funnel, 1, [], token=api.token, cache_dir=cache_dir)
    assert delivered.flushed == 1
    assert [e["robot"] for e in api.executions(funnel)] == ["robot_c"]
