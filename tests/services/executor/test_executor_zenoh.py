"""The Zenoh backend against the simulated robot (services.sim.robot.SimRobot) on loopback.

The robot runs twice real time on its own endpoint; an observer peer listens on another
endpoint, which the executor also connects to, and keeps every command it publishes.
"""

import json
import signal
import threading
import time

import numpy as np
import pytest
from executor_helpers import (
    ROBOT,
    Observer,
    StatePublisher,
    cprim,
    cprim_process,
    error_line,
    free_endpoint,
    wait_until,
)

from cprim.services.executor.control import ControllerOptions, StopReason
from cprim.services.executor.errors import RobotLinkError
from cprim.services.executor.pull import pull
from cprim.services.executor.results import NORMAL_STOPS
from cprim.services.executor.run import run_zenoh
from cprim.services.executor.zenoh_backend import ZenohRobot
from cprim.services.robotbus.keys import POSE, publish_key
from cprim.services.robotbus.messages import CommandMode
from cprim.services.robotbus.session import open_session
from cprim.services.sim.scenes import build_scene


@pytest.fixture
def observer():
    watcher = Observer(free_endpoint())
    yield watcher
    watcher.close()


@pytest.fixture
def record(api, funnel, cache_dir):
    return pull(funnel, api.url, token=api.token, cache_dir=cache_dir).record


def test_runs_on_the_simulated_robot_and_reports(api, funnel, robot, observer, tmp_path):
    result = cprim(
        tmp_path,
        *("execute", funnel, "--api", api.url, "--token", api.token, "--json"),
        *("--backend", "zenoh", "--robot", ROBOT),
        *("--connect", robot.endpoint, "--connect", observer.endpoint),
        *("--starts", "2", "--seed", "1", "--scene", "funnel-shifted"),
        # The robot's stale-state stop (its own test below) at 100 ms ends a run whose robot
        # process a starved machine did not schedule for that long (seen under a CPU hog on
        # one core); this test is about running and reporting, so it allows 2 s.
        *("--stale-ms", "2000"),
    )
    assert result.returncode == 0, result.stderr
    rows = [json.loads(line) for line in result.stdout.splitlines()]
    assert len(rows) == 2
    for row in rows:
        assert row["success"] is True, json.dumps(row)
        # Which normal stop ends a run over Zenoh depends on when the robot's states
        # arrive: at the funnel's bottom the tool comes to rest (stall) or, past the
        # learned bound, its last state still moves along the direction (travel).
        assert row["stop_reason"] in {str(reason) for reason in NORMAL_STOPS}
        assert row["scene"] == "funnel-shifted"
        assert row["distance_to_goal_m"] < 0.002
        assert row["final_orientation_xyzw"] == [0.0, 0.0, 0.0, 1.0]
        assert row["peak_force_n"] < 40.0
        assert row["duration_s"] > 1.0
    commands, _ = observer.seen()
    impedance = [c for c in commands if c.mode is CommandMode.IMPEDANCE]
    assert len(impedance) > 100
    assert {c.frame_id for c in commands} == {"base"}
    assert len({c.execution_id for c in impedance}) == 2  # one id per run
    assert commands[-1].mode is CommandMode.HOLD
    status = robot.status()
    assert status["rejected"] == {}
    assert status["commands"] >= len(impedance)
    stored = api.executions(funnel)
    assert len(stored) == 2
    assert {e["robot"] for e in stored} == {ROBOT}
    assert sorted(e["stop_reason"] for e in stored) == sorted(row["stop_reason"] for row in rows)
    assert "2/2 runs successful" in result.stderr


def test_a_robot_that_stops_publishing_ends_the_run_as_stale(record, robot, observer):
    options = ControllerOptions(stale_s=0.1)
    results = []
    with ZenohRobot.connect(ROBOT, connect=[robot.endpoint, observer.endpoint]) as link:
        runner = threading.Thread(
            target=lambda: results.extend(
                run_zenoh(record, link, count=1, seed=2, scene="funnel", options=options)
            )
        )
        runner.start()
        observer.wait_for(20)  # moving
        stopped_at = time.monotonic()
        robot.request_stop()  # the loop ends: no more state
        runner.join(60)
        assert not runner.is_alive()
    (result,) = results
    assert result.stop_reason is StopReason.STALE_STATE
    assert not result.success
    commands, arrivals = observer.seen()
    holds = [t for c, t in zip(commands, arrivals, strict=True) if c.mode is CommandMode.HOLD]
    assert holds, "no HOLD after the state went stale"
    # The HOLD follows the silence. How soon (stale_s after the last sample) is the rule
    # test_executor_safety checks on injected stamps; a wall clock here would measure the load.
    assert holds[0] > stopped_at
    assert commands[-1].mode is CommandMode.HOLD


def test_sigint_holds_the_robot_reports_and_exits_130(api, funnel, robot, observer, tmp_path):
    process = cprim_process(
        tmp_path,
        *("execute", funnel, "--api", api.url, "--token", api.token, "--json"),
        *("--connect", robot.endpoint, "--connect", observer.endpoint),
        *("--starts", "3", "--scene", "funnel"),
    )
    try:
        observer.wait_for(10)
        process.send_signal(signal.SIGINT)
        out, err = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, err
    (row,) = [json.loads(line) for line in out.splitlines()]  # the other starts skipped
    assert row["stop_reason"] == "interrupted"
    assert row["success"] is False
    commands, _ = observer.seen()
    assert commands[-1].mode is CommandMode.HOLD
    (stored,) = api.executions(funnel)
    assert stored["stop_reason"] == "interrupted"
    assert "interrupted" in err


def test_no_state_from_the_robot_is_one_line(api, funnel, observer, tmp_path):
    result = cprim(
        tmp_path,
        *("execute", funnel, "--api", api.url, "--token", api.token),
        *("--connect", observer.endpoint, "--state-timeout-s", "1"),
    )
    assert result.returncode == 2
    assert error_line(result) == (
        f"cprim: error: no state from robot {ROBOT} on {observer.endpoint} within 1 s: is it "
        "running, and publishing ft_sensor/wrench and tcp_pose?"
    )
    assert observer.seen() == ([], [])


def test_a_robot_without_the_sim_services(record, observer):
    endpoint = free_endpoint()
    publisher = StatePublisher(endpoint)
    try:
        with ZenohRobot.connect(ROBOT, connect=[endpoint, observer.endpoint]) as link:
            with pytest.raises(RobotLinkError, match=f"robot {ROBOT} has no {ROBOT}/sim/reset"):
                run_zenoh(record, link, count=2)
            assert observer.seen() == ([], [])  # refused before any motion
            assert link.status() is None
            fast = record.model_copy(
                update={"execution": record.execution.model_copy(update={"stall_time_s": 0.3})}
            )
            (result,) = run_zenoh(fast, link)  # once, from where the tool is
    finally:
        publisher.close()
    assert result.stop_reason is StopReason.STALL  # it cannot move: a stall
    assert result.success  # a normal stop; the goal is not known without sim/status
    assert result.scene is None
    commands, _ = observer.seen()
    assert commands[-1].mode is CommandMode.HOLD


def test_the_workspace_on_the_robot(record, robot):
    # Staleness is tested above; here a loaded machine's late state must not end the run.
    floor = ControllerOptions(workspace_min_m=(-1.0, -1.0, 0.025), stale_s=10.0)
    ceiling = ControllerOptions(workspace_max_m=(1.0, 1.0, 0.01), stale_s=10.0)
    with ZenohRobot.connect(ROBOT, connect=[robot.endpoint]) as link:
        (held,) = run_zenoh(record, link, count=1, seed=3, scene="funnel", options=floor)
        (outside,) = run_zenoh(record, link, count=1, seed=3, options=ceiling)
        assert link.decode_errors == 0
    assert held.stop_reason in (StopReason.STALL, StopReason.WORKSPACE)
    assert held.final_m[2] >= 0.025 - 1.5e-3
    assert not held.success
    assert outside.stop_reason is StopReason.WORKSPACE
    assert outside.duration_s < 0.05


def test_bad_state_samples_are_counted_not_fatal(robot):
    listen = free_endpoint()
    with ZenohRobot.connect(ROBOT, connect=[robot.endpoint], listen=[listen]) as link:
        noise = open_session("peer", [], [listen])  # a peer of the executor's
        try:
            bad = noise.declare_publisher(publish_key(ROBOT, POSE))
            wait_until(lambda: bad.matching_status.matching, what="the executor's subscriber")
            for _ in range(5):
                bad.put(b"\x00\x01\x00\x00garbage")
            wait_until(lambda: link.decode_errors == 5, what="5 decode errors")
            state = link.first_state(5.0, after_stamp_ns=time.time_ns())
        finally:
            noise.close()
    assert state.frame_id == "base"


def test_from_the_rim_over_zenoh(record, robot):
    # The same travel rule on the remote loop: past the learned bound the run goes on
    # while it progresses down the wall, and ends at the bottom (a normal stop).
    rim = [[0.08, 0.0, 0.08], [0.0, -0.08, 0.08]]
    scene = build_scene("funnel")
    starts = [scene.tool_centre_m(point) for point in rim]
    with ZenohRobot.connect(ROBOT, connect=[robot.endpoint]) as link:
        results = run_zenoh(record, link, starts_m=starts, scene="funnel")
    bound = record.execution.travel_m * (1.0 + record.execution.travel_margin)
    for result in results:
        assert result.success, result.as_dict()
        assert result.stop_reason in NORMAL_STOPS
        assert result.distance_to_goal_m < 0.002
        assert np.linalg.norm(result.final_m - result.start_m) > bound
