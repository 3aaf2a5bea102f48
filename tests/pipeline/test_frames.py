"""Frames and compensation: round trips, synthetic tools with known answers, tool files.

The synthetic readings are generated with rotation matrices written out here (scipy's
``as_matrix`` and plain products), not with the functions under test.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from cprim.pipeline.compensation import (
    apply_tool,
    compensate_demonstration,
    estimate_bias,
    gravity_wrench,
    wrench_at_tool,
)
from cprim.pipeline.errors import InvalidDemonstrationError, ToolConfigError
from cprim.pipeline.frames import (
    check_quaternions,
    check_vectors,
    compose_poses,
    compose_rotations,
    continuous_quaternions,
    interpolate_rotations,
    invert_poses,
    invert_rotations,
    quaternions_from_wxyz,
    rotate_vectors,
    transform_points,
)
from cprim.pipeline.tool_file import load_tool
from cprim.schemas import Demonstration
from cprim.schemas.tool import ToolModel, quaternion_from_axes

G = 9.81
# A tool with every frame non-trivial: y-up world, tracker offset, tilted sensor, bias.
TOOL = ToolModel(
    name="test tool",
    mass_kg=0.8,
    center_of_gravity_m=(0.004, -0.002, -0.04),
    sensor_from_tool_xyzw={"axes": "ZX", "degrees": [-90.0, 225.0]},
    sensor_from_tool_m=(0.0, 0.0, -0.12),
    tracked_from_tool_xyzw={"axes": "YX", "degrees": [90.0, 135.0]},
    tracked_from_tool_m=(0.0, -0.26, 0.035),
    force_bias_n=(0.3, -1.2, 2.5),
    torque_bias_nm=(0.01, 0.02, -0.03),
    base_from_world_xyzw={"axes": "X", "degrees": [90.0]},
)


def matrix(xyzw: object) -> np.ndarray:
    return Rotation.from_quat(np.asarray(xyzw, dtype=float)).as_matrix()


def synthetic_reading(
    world_from_tracked: Rotation,
    contact_force_base: np.ndarray,
    contact_torque_tip_base: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Raw sensor readings (N, 3) for the given tracker orientations and contact wrench."""
    base_from_world = matrix(TOOL.base_from_world_xyzw)
    tracked_from_tool = matrix(TOOL.tracked_from_tool_xyzw)
    sensor_from_tool = matrix(TOOL.sensor_from_tool_xyzw)
    base_from_sensor = (
        base_from_world @ world_from_tracked.as_matrix() @ tracked_from_tool @ sensor_from_tool.T
    )
    sensor_from_base = np.transpose(base_from_sensor, (0, 2, 1))
    gravity_sensor = sensor_from_base @ np.array([0.0, 0.0, -G])
    weight = TOOL.mass_kg * gravity_sensor
    cog = np.array(TOOL.center_of_gravity_m)
    contact_sensor = sensor_from_base @ contact_force_base
    tip = np.array(TOOL.sensor_from_tool_m)
    torque_sensor = (
        sensor_from_base @ contact_torque_tip_base
        + np.cross(tip, contact_sensor)
        + np.cross(cog, weight)
    )
    force = contact_sensor + weight + np.array(TOOL.force_bias_n)
    return force, torque_sensor + np.array(TOOL.torque_bias_nm)


def run_tool(world_from_tracked: Rotation, force: np.ndarray, torque: np.ndarray, tool=TOOL):
    n = len(force)
    t_ns = np.arange(n, dtype=np.int64) * 5_000_000
    return apply_tool(
        tool,
        pose_t_ns=t_ns,
        position_world_m=np.zeros((n, 3)),
        orientation_world_xyzw=world_from_tracked.as_quat(),
        wrench_t_ns=t_ns,
        force_sensor_n=force,
        torque_sensor_nm=torque,
    )


def test_tool_turned_through_many_orientations_without_contact_compensates_to_zero() -> None:
    orientations = Rotation.random(2000, random_state=4)
    force, torque = synthetic_reading(orientations, np.zeros(3), np.zeros(3))
    # The raw reading swings with the orientation by the full weight...
    assert np.ptp(np.linalg.norm(force - TOOL.force_bias_n, axis=1)) < 1e-9
    assert np.ptp(force[:, 0]) > 1.8 * TOOL.mass_kg * G
    # ...and the compensated one is zero.
    out = run_tool(orientations, force, torque)
    assert np.abs(out.force_base_n).max() < 1e-9
    assert np.abs(out.torque_base_nm).max() < 1e-9


def test_known_contact_wrench_is_recovered_in_the_base_frame_at_the_tip() -> None:
    orientations = Rotation.random(500, random_state=5)
    contact = np.array([1.5, -2.0, 12.0])
    contact_torque = np.array([0.05, 0.1, -0.02])
    force, torque = synthetic_reading(orientations, contact, contact_torque)
    out = run_tool(orientations, force, torque)
    np.testing.assert_allclose(out.force_base_n, np.broadcast_to(contact, (500, 3)), atol=1e-9)
    np.testing.assert_allclose(
        out.torque_base_nm, np.broadcast_to(contact_torque, (500, 3)), atol=1e-9
    )


def test_tool_tip_position_and_orientation_compose_world_tracker_and_tool() -> None:
    world_from_tracked = Rotation.random(50, random_state=6)
    position = np.random.default_rng(6).uniform(-1, 1, (50, 3))
    out = apply_tool(
        TOOL,
        pose_t_ns=np.arange(50, dtype=np.int64),
        position_world_m=position,
        orientation_world_xyzw=world_from_tracked.as_quat(),
        wrench_t_ns=np.arange(50, dtype=np.int64),
        force_sensor_n=np.zeros((50, 3)),
        torque_sensor_nm=np.zeros((50, 3)),
    )
    base_from_world = matrix(TOOL.base_from_world_xyzw)
    tip_world = position + world_from_tracked.apply(TOOL.tracked_from_tool_m)
    np.testing.assert_allclose(out.position_base_m, tip_world @ base_from_world.T, atol=1e-12)
    expected = (
        base_from_world @ world_from_tracked.as_matrix() @ matrix(TOOL.tracked_from_tool_xyzw)
    )
    np.testing.assert_allclose(matrix(out.orientation_base_xyzw), expected, atol=1e-12)


def test_wrench_at_wrench_times_uses_slerped_orientation() -> None:
    # Constant-rate turn about one axis: slerp between 30 Hz poses is exact at 200 Hz.
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    pose_t_ns = np.arange(0, 2_000_000_000, 33_333_333, dtype=np.int64)
    wrench_t_ns = np.arange(0, 1_990_000_000, 5_000_000, dtype=np.int64)
    rate = 1.2  # rad/s

    def turn(t_ns: np.ndarray) -> Rotation:
        return Rotation.from_rotvec(np.outer(t_ns * 1e-9 * rate, axis))

    contact = np.array([0.0, 4.0, 9.0])
    force, torque = synthetic_reading(turn(wrench_t_ns), contact, np.zeros(3))
    out = apply_tool(
        TOOL,
        pose_t_ns=pose_t_ns,
        position_world_m=np.zeros((len(pose_t_ns), 3)),
        orientation_world_xyzw=turn(pose_t_ns).as_quat(),
        wrench_t_ns=wrench_t_ns,
        force_sensor_n=force,
        torque_sensor_nm=torque,
    )
    np.testing.assert_allclose(out.force_base_n, np.broadcast_to(contact, force.shape), atol=1e-9)


def test_bias_is_estimated_from_a_still_contact_free_start() -> None:
    n = 400  # 2 s at 200 Hz; still and free for the first 0.5 s, then pressed
    t_ns = np.arange(n, dtype=np.int64) * 5_000_000
    angle = np.clip((t_ns - 600_000_000) * 1e-9, 0.0, None)  # turns only after the still part
    orientations = Rotation.from_rotvec(np.outer(angle, [1.0, 0.0, 0.0]))
    contact = np.where((t_ns < 600_000_000)[:, None], 0.0, [0.0, 0.0, 8.0])
    force, torque = synthetic_reading(orientations, np.zeros(3), np.zeros(3))
    force = force + np.einsum(
        "nij,nj->ni", np.transpose(_base_from_sensor(orientations), (0, 2, 1)), contact
    )
    tool = TOOL.model_copy(update={"force_bias_n": (0, 0, 0), "bias_from_still_s": 0.5})
    out = apply_tool(
        tool,
        pose_t_ns=t_ns,
        position_world_m=np.zeros((n, 3)),
        orientation_world_xyzw=orientations.as_quat(),
        wrench_t_ns=t_ns,
        force_sensor_n=force,
        torque_sensor_nm=torque,
    )
    np.testing.assert_allclose(out.force_bias_n, TOOL.force_bias_n, atol=1e-9)
    np.testing.assert_allclose(out.torque_bias_nm, TOOL.torque_bias_nm, atol=1e-9)
    np.testing.assert_allclose(out.force_base_n, contact, atol=1e-9)


def _base_from_sensor(world_from_tracked: Rotation) -> np.ndarray:
    return (
        matrix(TOOL.base_from_world_xyzw)
        @ world_from_tracked.as_matrix()
        @ matrix(TOOL.tracked_from_tool_xyzw)
        @ matrix(TOOL.sensor_from_tool_xyzw).T
    )


def test_bias_from_a_moving_start_is_refused() -> None:
    n = 200
    t_ns = np.arange(n, dtype=np.int64) * 5_000_000
    tool = TOOL.model_copy(update={"bias_from_still_s": 0.5})
    with pytest.raises(InvalidDemonstrationError, match=r"the tool moves .* mm"):
        apply_tool(
            tool,
            pose_t_ns=t_ns,
            position_world_m=np.outer(np.arange(n) * 1e-3, [1.0, 0.0, 0.0]),
            orientation_world_xyzw=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
            wrench_t_ns=t_ns,
            force_sensor_n=np.zeros((n, 3)),
            torque_sensor_nm=np.zeros((n, 3)),
        )
    with pytest.raises(InvalidDemonstrationError, match="no sample"):
        estimate_bias(
            np.zeros((3, 3)),
            np.zeros((3, 3)),
            np.zeros((3, 3)),
            np.zeros(3, dtype=bool),
            mass_kg=1.0,
            center_of_gravity_m=(0, 0, 0),
        )


def test_gravity_wrench_and_lever_arm_by_hand() -> None:
    force, torque = gravity_wrench(np.array([[0.0, 0.0, -G]]), 2.0, (0.1, 0.0, 0.0))
    np.testing.assert_allclose(force, [[0.0, 0.0, -2 * G]])
    np.testing.assert_allclose(torque, [[0.0, 2 * G * 0.1, 0.0]])  # (0.1,0,0) x (0,0,-2g)
    # A push of 10 N along sensor x, applied 0.2 m down the sensor's -z at the tip: about
    # the tip there is no torque; in a tool frame turned 90 degrees about z, x becomes -y.
    tool_quat = quaternion_from_axes("z", [90.0])
    f_tool, t_tool = wrench_at_tool(
        np.array([[10.0, 0.0, 0.0]]), np.array([[0.0, -2.0, 0.0]]), tool_quat, (0, 0, -0.2)
    )
    np.testing.assert_allclose(f_tool, [[0.0, -10.0, 0.0]], atol=1e-12)
    np.testing.assert_allclose(t_tool, [[0.0, 0.0, 0.0]], atol=1e-12)


def test_compensate_demonstration_needs_orientations() -> None:
    demo = Demonstration(
        pose_t_ns=[0, 1],
        position_m=[[0, 0, 0], [0, 0, 1]],
        wrench_t_ns=[0, 1],
        force_n=[[0, 0, 0], [0, 0, 0]],
    )
    with pytest.raises(InvalidDemonstrationError, match="without orientations"):
        compensate_demonstration(demo, TOOL)


quaternion = (
    st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=4, max_size=4)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: np.asarray(q) / np.linalg.norm(q))
)
vector = st.lists(st.floats(-10.0, 10.0, allow_nan=False), min_size=3, max_size=3).map(np.asarray)


@given(quaternion, vector, quaternion, vector, vector)
def test_pose_composition_round_trips(qa, ta, qb, tb, point) -> None:
    ab = (qa, ta)
    inverse = invert_poses(*ab)
    identity_q, identity_t = compose_poses(*ab, *inverse)
    np.testing.assert_allclose(matrix(identity_q[0]), np.eye(3), atol=1e-9)
    np.testing.assert_allclose(identity_t[0], 0.0, atol=1e-9)
    # a_from_c applied to a point equals applying b_from_c then a_from_b.
    ac = compose_poses(qa, ta, qb, tb)
    step = transform_points(qa, ta, transform_points(qb, tb, point))
    np.testing.assert_allclose(transform_points(*ac, point), step, atol=1e-9)
    back = transform_points(*inverse, transform_points(qa, ta, point))
    np.testing.assert_allclose(back[0], point, atol=1e-9)


@given(quaternion, quaternion, quaternion, vector)
def test_rotation_composition_is_associative_and_inverts(qa, qb, qc, v) -> None:
    left = compose_rotations(compose_rotations(qa, qb), qc)
    right = compose_rotations(qa, compose_rotations(qb, qc))
    np.testing.assert_allclose(matrix(left[0]), matrix(right[0]), atol=1e-9)
    there = rotate_vectors(qa, v)
    np.testing.assert_allclose(rotate_vectors(invert_rotations(qa), there)[0], v, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(there), np.linalg.norm(v), rtol=1e-12, atol=1e-12)


def test_axes_tables_match_scipy_intrinsic_euler_and_wxyz_reorders() -> None:
    ours = quaternion_from_axes("ZX", [-90.0, 225.0])
    theirs = Rotation.from_euler("ZX", [-90.0, 225.0], degrees=True)
    np.testing.assert_allclose(matrix(ours), theirs.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(quaternions_from_wxyz([[4, 1, 2, 3]]), [[1, 2, 3, 4]])
    with pytest.raises(ValueError, match="letters x, y, z"):
        quaternion_from_axes("ZQ", [1.0, 2.0])


def test_interpolation_holds_the_ends_and_continuous_signs() -> None:
    q = Rotation.from_rotvec([[0, 0, 0], [0, 0, 1.0]]).as_quat()
    at = interpolate_rotations(np.array([0, 10]), q, np.array([-5, 5, 20]))
    np.testing.assert_allclose(Rotation.from_quat(at).as_rotvec()[:, 2], [0.0, 0.5, 1.0])
    flipped = continuous_quaternions(np.array([[0, 0, 0, 1.0], [0, 0, 0, -1.0], [0, 0, 0, -1.0]]))
    np.testing.assert_allclose(flipped[:, 3], [1.0, 1.0, 1.0])


def test_checks_name_the_bad_sample() -> None:
    with pytest.raises(InvalidDemonstrationError, match=r"force: expected shape \(N, 3\)"):
        check_vectors(np.zeros((4, 2)), "force")
    with pytest.raises(InvalidDemonstrationError, match="force: sample 2 is not finite"):
        check_vectors([[0, 0, 0], [1, 1, 1], [np.nan, 0, 0]], "force")
    with pytest.raises(InvalidDemonstrationError, match="q: sample 1 is not a unit quaternion"):
        check_quaternions([[0, 0, 0, 1], [0, 0, 0, 2]], "q")
    with pytest.raises(InvalidDemonstrationError, match="expected 3 samples"):
        check_vectors(np.zeros((2, 3)), "p", length=3)


TOML_TOOL = """
name = "contour tool"
mass_kg = 0.2
center_of_gravity_m = [0.0018, 0.0008, -0.0274]
sensor_from_tool_xyzw = { axes = "ZX", degrees = [-90, 225] }
sensor_from_tool_m = [0.0, 0.0, -0.05517]
base_from_world_xyzw = { axes = "X", degrees = [90] }
"""


def test_tool_files_in_toml_and_json_give_the_same_model(tmp_path: Path) -> None:
    toml_path = tmp_path / "tool.toml"
    toml_path.write_text(TOML_TOOL, encoding="utf-8")
    from_toml = load_tool(toml_path)
    json_path = tmp_path / "tool.json"
    json_path.write_text(from_toml.model_dump_json(), encoding="utf-8")
    assert load_tool(json_path) == from_toml
    assert from_toml.gravity_base_m_s2 == (0.0, 0.0, -9.81)
    np.testing.assert_allclose(
        matrix(from_toml.base_from_world_xyzw) @ [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], atol=1e-12
    )


@pytest.mark.parametrize(
    ("name", "text", "message"),
    [
        (
            "tool.json",
            '{"mass_kg": 0.2,\n "oops"}',
            r"tool\.json: line 2, column 8: not valid JSON",
        ),
        ("tool.toml", "mass_kg = = 2", r"tool\.toml: not valid TOML"),
        ("tool.json", '{"mass_kg": 0.2, "colour": "red"}', r"tool\.json: colour: Extra inputs"),
        ("tool.json", "{}", r"tool\.json: mass_kg: Field required"),
        ("tool.json", '{"mass_kg": -1}', r"mass_kg: Input should be greater than or equal to 0"),
        (
            "tool.json",
            '{"mass_kg": 1, "sensor_from_tool_xyzw": [0, 0, 0, 2]}',
            r"sensor_from_tool_xyzw: a rotation quaternion must be unit, its norm is 2",
        ),
        (
            "tool.toml",
            'mass_kg = 1\nsensor_from_tool_xyzw = { axes = "ZW", degrees = [1, 2] }',
            r"sensor_from_tool_xyzw: axes must be letters x, y, z",
        ),
        ("tool.json", "[1, 2]", r"tool\.json: a tool file holds one table of fields, got list"),
        ("tool.yaml", "mass_kg: 1", r"unknown tool file format '\.yaml'"),
    ],
)
def test_bad_tool_files_name_the_file_and_the_field(
    tmp_path: Path, name: str, text: str, message: str
) -> None:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ToolConfigError, match=message):
        load_tool(path)


def test_missing_tool_file(tmp_path: Path) -> None:
    with pytest.raises(ToolConfigError, match=r"gone\.toml: no such file"):
        load_tool(tmp_path / "gone.toml")


def test_json_round_trip_of_the_model_keeps_unit_quaternions() -> None:
    dumped = json.loads(TOOL.model_dump_json())
    back = ToolModel.model_validate(dumped).model_dump()
    for name, value in TOOL.model_dump().items():
        if isinstance(value, tuple):
            np.testing.assert_allclose(back[name], value, rtol=0, atol=1e-15)
        else:
            assert back[name] == value
    assert abs(np.linalg.norm(dumped["sensor_from_tool_xyzw"]) - 1.0) < 1e-12
