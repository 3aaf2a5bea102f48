"""6-D primitives over Zenoh: the executor against the peg robot (services.sim.robot_peg).

The robot runs twice real time on its own loopback endpoint; the record is learned from
two demonstrations of the peg cell's teacher (``peg-chamfer``: down, two compliant
translational axes, the orientation held with two compliant tilt axes), with one value
changed by hand: its travel. The teacher's demonstrations are cut to an 11 mm span, and
from the scene's starts (the tip lowered onto the chamfer, about 32 mm above its seated
position) the travel rule would end the run in the hole; 40 mm covers the chamfer and the
30 mm hole.
"""

import json

import numpy as np
import pytest
from executor_helpers import ROBOT, Observer, cprim, error_line, free_endpoint, sim_robot

from cprim.pipeline.learn_6d import learn_6d
from cprim.services.executor.control import ControllerOptions
from cprim.services.executor.errors import RobotLinkError
from cprim.services.executor.results import NORMAL_STOPS
from cprim.services.executor.results import SEATED_ANGLE_DEG as SEATED_DEG
from cprim.services.executor.results import SEATED_RADIUS_M as SEATED_M
from cprim.services.executor.run import run_zenoh
from cprim.services.executor.zenoh_backend import ZenohRobot
from cprim.services.sim.params import RobotParams
from cprim.services.sim.peg_scenes import START_TILT_DEG, build_peg_scene
from cprim.services.sim.peg_session import record_peg_demonstrations, rotation_params_for
from cprim.services.sim.robot_peg import PegRobot

# The machine is shared: a late state sample must not end a run (staleness has its own
# tests in test_executor_zenoh.py).
OPTIONS = ControllerOptions(stale_s=2.0)


@pytest.fixture(scope="module")
def peg_record(tmp_path_factory):
    scene = build_peg_scene("peg-chamfer")
    runs = record_peg_demonstrations("peg-chamfer", tmp_path_factory.mktemp("peg"), count=2, seed=0)
    record = learn_6d(
        [run.demonstration for _, run in runs],
        reference_point_m=scene.peg.tip_in_tool_m,
        rotation_params=rotation_params_for(scene),
    )
    assert record.rotation is not None
    execution = record.execution.model_copy(update={"travel_m": 0.04, "time_limit_s": 15.0})
    return record.model_copy(update={"execution": execution})


@pytest.fixture
def peg_robot():
    endpoint = free_endpoint()
    robot = PegRobot(
        ROBOT, "peg-chamfer", params=RobotParams(real_time_factor=2.0), listen=[endpoint]
    )
    robot.open()
    robot.start()
    try:
        yield endpoint
    finally:
        robot.close()


def test_a_6d_record_seats_a_tilted_peg_over_zenoh(peg_record, peg_robot):
    scene = build_peg_scene("peg-chamfer")
    tip, orientation = scene.spread(0)  # 2.5 mm off the axis, tilted 8 degrees
    assert scene.tilt_deg(orientation) == pytest.approx(START_TILT_DEG)
    with ZenohRobot.connect(ROBOT, connect=[peg_robot]) as link:
        (result,) = run_zenoh(
            peg_record, link, starts_m=[tip], orientations_xyzw=[orientation], options=OPTIONS
        )
        status = link.status()
    assert result.angle_to_goal_deg is not None
    assert result.stop_reason in NORMAL_STOPS, result.as_dict()
    assert result.success, result.as_dict()
    # Seated: the hole's 0.15 mm clearance lets a seated peg tilt at most 0.66 degrees.
    assert status["distance_to_goal_m"] < SEATED_M
    assert status["angle_to_goal_deg"] < SEATED_DEG
    assert status["rejected"] == {}
    assert status["mode"] == "hold"  # the run ended with HOLD
    assert result.final_m[2] < result.start_m[2] - 0.02  # the tip went down the hole


def test_cprim_execute_runs_a_6d_record_file(peg_record, peg_robot, tmp_path):
    path = tmp_path / "peg.json"
    path.write_text(peg_record.model_dump_json(), encoding="utf-8")
    result = cprim(
        tmp_path,
        *("execute", "--record", str(path), "--robot", ROBOT, "--connect", peg_robot),
        *("--starts", "1", "--seed", "4", "--stale-ms", "2000"),
    )
    assert result.returncode == 0, result.stderr
    assert "to goal deg" in result.stdout
    assert "peak N m" in result.stdout
    assert "1/1 runs successful" in result.stdout
    as_json = cprim(
        tmp_path,
        *("execute", "--record", str(path), "--robot", ROBOT, "--connect", peg_robot),
        *("--starts", "1", "--seed", "4", "--stale-ms", "2000", "--json"),
    )
    assert as_json.returncode == 0, as_json.stderr
    (row,) = [json.loads(line) for line in as_json.stdout.splitlines()]
    assert row["success"] is True, row
    assert row["angle_to_goal_deg"] < SEATED_DEG
    assert row["distance_to_goal_m"] < SEATED_M
    assert row["peak_torque_nm"] > 0.0
    assert np.linalg.norm(row["final_orientation_xyzw"]) == pytest.approx(1.0)


def test_a_3d_robot_refuses_a_6d_record_in_one_line(peg_record, tmp_path):
    path = tmp_path / "peg.json"
    path.write_text(peg_record.model_dump_json(), encoding="utf-8")
    observer = Observer(free_endpoint())
    try:
        with sim_robot(free_endpoint(), scene="funnel") as funnel:
            result = cprim(
                tmp_path,
                *("execute", "--record", str(path), "--robot", ROBOT),
                *("--connect", funnel.endpoint, "--connect", observer.endpoint),
            )
            refused = pytest.raises(RobotLinkError, match="follows version-1 impedance commands")
            with ZenohRobot.connect(ROBOT, connect=[funnel.endpoint]) as link, refused:
                run_zenoh(peg_record, link, count=1)
            assert funnel.status()["commands"] == 0
        assert observer.seen() == ([], [])  # refused before any motion
    finally:
        observer.close()
    assert result.returncode == 2
    assert error_line(result) == (
        f"cprim: error: robot {ROBOT} (scene funnel) follows version-1 impedance commands "
        "only: a 6-D primitive needs one that follows ImpedanceCommandV2 (e.g. cprim sim "
        "robot --scene peg-chamfer)"
    )


def test_the_3d_cell_backend_still_refuses_a_6d_record(peg_record, tmp_path):
    path = tmp_path / "peg.json"
    path.write_text(peg_record.model_dump_json(), encoding="utf-8")
    result = cprim(
        tmp_path, "execute", "--record", str(path), "--backend", "sim", "--scene", "funnel"
    )
    assert result.returncode == 2
    assert "a version-2 record with a rotational part" in error_line(result)
