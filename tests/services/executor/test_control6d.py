"""The 6-D impedance law as pure computation: SO(3) error, gains, set-point, caps, stop rules.

Pure logic: the states are made up here (a tool that follows its set-point, one held still,
one turned by hand); the rigid body of the energy test is integrated in numpy.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, seed, settings
from hypothesis import strategies as st

from cprim.schemas import ExecutionParams
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.schemas.rotation import RotationalExecution, RotationalPart
from cprim.services.executor.control6d import ImpedanceController6D, PoseState, at_reference_point
from cprim.services.executor.errors import InvalidRecordError
from cprim.services.executor.gains6d import impedance_gains_6d, rotation_basis
from cprim.services.executor.options import RotationOptions, StopReason
from cprim.services.executor.records import check_record_6d
from cprim.services.robotbus import pose_law
from cprim.services.robotbus.messages import (
    CommandMode,
    deserialize_command_v2,
    serialize_command_v2,
)

DOWN = (0.0, 0.0, -1.0)
UP = (0.0, 0.0, 1.0)
IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
PERIOD_S = 0.001


def record6(
    *,
    axes=((1.0, 0.0, 0.0),),
    angular=UP,
    rotational_axes=((1.0, 0.0, 0.0),),
    execution=None,
    rotation=None,
):
    return PrimitiveRecordV2(
        frame_id="base",
        direction=DOWN,
        compliant_axes=list(axes),
        execution=ExecutionParams(**(execution or {})),
        rotation=RotationalPart(
            reference_point_m=(0.0, 0.0, -0.1),
            direction=angular,
            compliant_axes=list(rotational_axes),
            execution=RotationalExecution(**({"travel_rad": 0.5} | (rotation or {}))),
        ),
    )


def state(
    position=(0, 0, 0),
    orientation=IDENTITY,
    velocity=(0, 0, 0),
    spin=(0, 0, 0),
    *,
    force=(0, 0, 0),
    torque=(0, 0, 0),
):
    return PoseState(
        np.asarray(position, float),
        np.asarray(orientation, float),
        np.asarray(velocity, float),
        np.asarray(spin, float),
        np.asarray(force, float),
        np.asarray(torque, float),
    )


finite = st.floats(-1.0, 1.0, allow_nan=False)
quaternions = (
    st.tuples(finite, finite, finite, finite)
    .map(np.array)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: q / np.linalg.norm(q))
)
vectors = st.tuples(finite, finite, finite).map(np.array)
#: Half a turn is a tie (both ways round are shortest): the properties hold off it.
OFF_HALF_TURN = 0.05


def off_half_turn(a, b=None):
    return abs(float(a @ (IDENTITY if b is None else b))) > OFF_HALF_TURN


def matrix(q):
    return np.column_stack([pose_law.rotate(q, e) for e in np.eye(3)])


# ---------------------------------------------------------------------------------- SO(3)
@seed(61)
@settings(max_examples=200, deadline=None)
@given(quaternions)
def test_log_is_the_shortest_path_and_exp_inverts_it(q):
    assume(off_half_turn(q))
    r = pose_law.log(q)
    assert np.linalg.norm(r) <= math.pi + 1e-12
    np.testing.assert_allclose(pose_law.log(-q), r, atol=1e-12)
    back = pose_law.exp(r)
    assert pose_law.angle_between(back, q) < 1e-6
    np.testing.assert_allclose(matrix(back), matrix(q), atol=1e-9)


@seed(62)
@settings(max_examples=200, deadline=None)
@given(quaternions, quaternions, quaternions)
def test_the_orientation_error_is_frame_invariant(q_set, q, g):
    assume(off_half_turn(q_set, q))
    error = pose_law.orientation_error(q_set, q)
    # a change of base frame rotates the error with it ...
    moved = pose_law.orientation_error(pose_law.multiply(g, q_set), pose_law.multiply(g, q))
    np.testing.assert_allclose(moved, matrix(g) @ error, atol=1e-8)
    # ... and a change of tool frame (the same offset on both) changes nothing
    offset = pose_law.orientation_error(pose_law.multiply(q_set, g), pose_law.multiply(q, g))
    np.testing.assert_allclose(offset, error, atol=1e-8)
    # it is the turn that takes q onto q*, about a base-frame axis
    turned = pose_law.multiply(pose_law.exp(error), q)
    assert pose_law.angle_between(turned, q_set) < 1e-6


@seed(63)
@settings(max_examples=200, deadline=None)
@given(quaternions, quaternions, st.floats(0.1, 100.0), st.floats(0.0, 100.0))
def test_the_torque_is_frame_invariant_and_the_same_for_q_and_minus_q(q_set, q, k, k2):
    assume(off_half_turn(q_set, q))
    stiffness = np.diag([k, k2, k]) + 0.0
    g = pose_law.exp([0.3, -1.1, 0.7])
    rotation = matrix(g)
    torque = stiffness @ pose_law.orientation_error(q_set, q)
    for a, b in ((q_set, -q), (-q_set, q), (-q_set, -q)):
        np.testing.assert_allclose(stiffness @ pose_law.orientation_error(a, b), torque, atol=1e-9)
    moved_k = rotation @ stiffness @ rotation.T
    moved = moved_k @ pose_law.orientation_error(
        pose_law.multiply(g, q_set), pose_law.multiply(g, q)
    )
    np.testing.assert_allclose(moved, rotation @ torque, atol=1e-6 * (1 + k + k2))


@seed(64)
@settings(max_examples=100, deadline=None)
@given(quaternions, vectors)
def test_the_wrench_is_zero_at_the_set_point(q, x):
    gains = impedance_gains_6d(record6(), mass_kg=0.5)
    for current in (q, -q):
        error = pose_law.pose_error(x, q, x, current)
        np.testing.assert_allclose(error, np.zeros(6), atol=1e-15)
        wrench = pose_law.command_wrench(gains.stiffness, gains.damping, error, np.zeros(6))
        np.testing.assert_allclose(wrench, np.zeros(6), atol=1e-12)


@seed(65)
@settings(max_examples=200, deadline=None)
@given(quaternions, quaternions)
def test_the_stiff_torque_restores(q_set, q):
    k_r = impedance_gains_6d(record6(rotational_axes=()), 0.5).rotational_stiffness_nm_rad
    error = pose_law.orientation_error(q_set, q)
    if np.linalg.norm(error) > 1e-6:
        assert float((k_r @ error) @ error) > 0.0  # the torque turns toward the set-point


def _energy_run(q0, omega0, k, damping, *, inertia=0.01, dt=1e-3, steps=1000):
    """A free rigid body (isotropic inertia) under the rotational law; energy per step."""
    stiffness, d = k * np.eye(3), damping
    q, omega = q0.copy(), omega0.copy()
    energies = []

    def torque(q, omega):
        return stiffness @ pose_law.orientation_error(IDENTITY, q) - d @ omega

    for _ in range(steps):
        energies.append(
            0.5 * inertia * omega @ omega + 0.5 * k * pose_law.angle_between(IDENTITY, q) ** 2
        )

        # RK4 on (q, omega), q' = 1/2 (omega, 0) q (a base-frame angular velocity)
        def deriv(q, omega):
            dq = 0.5 * pose_law.multiply(np.append(omega, 0.0), q)
            return dq, torque(q, omega) / inertia

        k1 = deriv(q, omega)
        k2 = deriv(q + 0.5 * dt * k1[0], omega + 0.5 * dt * k1[1])
        k3 = deriv(q + 0.5 * dt * k2[0], omega + 0.5 * dt * k2[1])
        k4 = deriv(q + dt * k3[0], omega + dt * k3[1])
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        omega = omega + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        q /= np.linalg.norm(q)
    return np.array(energies)


@seed(66)
@settings(max_examples=12, deadline=None)
@given(
    st.tuples(finite, finite, finite).map(lambda r: 2.5 * np.array(r)),
    vectors,
    st.floats(1.0, 20.0),
    st.floats(0.05, 0.5),
)
def test_energy_decreases_under_the_law_with_damping(rotation_vector, omega0, k, damping):
    # E = 1/2 w^T I w + 1/2 k theta^2: the log-map spring is the gradient of 1/2 k theta^2
    # (about any axis, up to pi), so dE/dt = -w^T D w <= 0.
    assume(np.linalg.norm(rotation_vector) > 0.05 or np.linalg.norm(omega0) > 0.05)
    if np.linalg.norm(rotation_vector) >= math.pi - 0.05:
        rotation_vector = rotation_vector * (2.5 / np.linalg.norm(rotation_vector))
    d = damping * np.diag([1.0, 0.5, 2.0])  # any positive-definite damping
    energies = _energy_run(pose_law.exp(rotation_vector), omega0, k, d)
    assert energies[0] > 0.0
    assert np.all(np.diff(energies) <= 1e-9 * energies[0])
    assert energies[-1] < 0.9 * energies[0]


# ---------------------------------------------------------------------------------- gains
@pytest.mark.parametrize("n_axes", [0, 1, 2, 3])
def test_a_held_orientation_has_an_orthonormal_right_handed_basis(n_axes):
    axes = rotation_basis(None, np.eye(3)[[2, 0, 1][:n_axes]])
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-12)
    assert np.linalg.det(axes) == pytest.approx(1.0)
    for i in range(min(n_axes, 2)):  # the given axes first, in order
        assert abs(axes[:, i] @ np.eye(3)[[2, 0, 1][i]]) == pytest.approx(1.0)


def test_the_gains_are_stiff_off_the_compliant_axes_and_compliant_on_them():
    record = record6(
        axes=((1.0, 0.0, 0.0),),
        rotational_axes=((0.0, 1.0, 0.0),),
        rotation={"stiffness_nm_rad": 12.0, "compliant_stiffness_nm_rad": 0.0},
    )
    gains = impedance_gains_6d(record, mass_kg=0.5)
    k, d = gains.stiffness, gains.damping
    np.testing.assert_allclose(k, k.T, atol=1e-12)
    np.testing.assert_array_equal(k[:3, 3:], np.zeros((3, 3)))
    np.testing.assert_allclose(k[:3, :3], np.diag([0.0, 500.0, 500.0]), atol=1e-9)
    np.testing.assert_allclose(k[3:, 3:], np.diag([12.0, 0.0, 12.0]), atol=1e-12)
    np.testing.assert_allclose(d[3:, 3:], 0.2 * np.eye(3), atol=1e-12)  # every axis damped
    # a turn about the compliant rotational axis, a shift along the compliant one: no wrench
    error = np.array([0.01, 0.0, 0.0, 0.0, 0.3, 0.0])
    np.testing.assert_allclose(k @ error, np.zeros(6), atol=1e-12)
    # a turn about a stiff axis (the angular direction): a torque about it
    np.testing.assert_allclose(k @ np.array([0, 0, 0, 0, 0, 0.1]), [0, 0, 0, 0, 0, 1.2])


@seed(67)
@settings(max_examples=100, deadline=None)
@given(quaternions, st.floats(0.0, math.pi - 0.01))
def test_compliant_axes_give_no_torque_in_any_orientation(q, angle):
    axis = pose_law.rotate(q, [1.0, 0.0, 0.0])  # the compliant axis, anywhere
    direction = pose_law.rotate(q, [0.0, 0.0, 1.0])
    record = record6(angular=tuple(direction), rotational_axes=(tuple(axis),))
    k_r = impedance_gains_6d(record, 0.5).rotational_stiffness_nm_rad
    turned = pose_law.multiply(pose_law.exp(axis * angle), q)
    torque = k_r @ pose_law.orientation_error(turned, q)
    assert np.linalg.norm(torque) < 1e-6


def test_a_record_without_rotation_is_not_a_6d_record():
    bare = record6().model_copy(update={"rotation": None})
    with pytest.raises(ValueError, match="no rotational part"):
        impedance_gains_6d(bare, 0.5)
    with pytest.raises(ValueError, match="no rotational part"):
        ImpedanceController6D(bare, mass_kg=0.5, period_s=PERIOD_S)


def test_a_force_through_the_reference_point_makes_no_torque_about_it():
    q = pose_law.exp([0.2, -0.4, 0.1])
    tip = np.array([0.0, 0.0, -0.1])
    r = pose_law.rotate(q, tip)
    force = np.array([1.0, -2.0, 3.0])
    tool = state(
        (0.1, 0.2, 0.3), q, (0.01, 0, 0), (0, 0, 0.5), force=force, torque=np.cross(r, force)
    )
    moved = at_reference_point(tool, tip)
    np.testing.assert_allclose(moved.torque_nm, np.zeros(3), atol=1e-12)
    np.testing.assert_allclose(moved.position_m, np.array([0.1, 0.2, 0.3]) + r)
    np.testing.assert_allclose(
        moved.velocity_m_s, np.array([0.01, 0, 0]) + np.cross([0, 0, 0.5], r)
    )


# ------------------------------------------------------------------- set-point and caps
def test_the_set_point_advances_along_both_directions_at_their_speeds():
    record = record6(execution={"speed_m_s": 0.02}, rotation={"speed_rad_s": 0.3})
    controller = ImpedanceController6D(record, mass_kg=0.5, period_s=PERIOD_S)
    controller.start(0.0, (0.0, 0.0, 0.0), IDENTITY)
    n = 200
    for i in range(1, n + 1):
        position, orientation = controller.setpoint
        controller.update(i * PERIOD_S, state(position, orientation))  # the tool follows
    position, orientation = controller.setpoint
    np.testing.assert_allclose(position, [0.0, 0.0, -0.02 * n * PERIOD_S], atol=1e-12)
    np.testing.assert_allclose(pose_law.log(orientation), [0, 0, 0.3 * n * PERIOD_S], atol=1e-9)
    assert controller.stop_reason is None
    assert controller.held_periods == controller.held_rotation_periods == 0


def test_the_orientation_set_point_waits_at_its_torque_cap():
    record = record6(rotation={"speed_rad_s": 1.0, "torque_limit_nm": 2.0, "travel_rad": 3.0})
    options = RotationOptions(setpoint_torque_cap_share=0.5)
    controller = ImpedanceController6D(
        record, mass_kg=0.5, period_s=PERIOD_S, rotation_options=options
    )
    controller.start(0.0, (0, 0, 0), IDENTITY)
    held = state()  # the tool does not turn (blocked)
    torques = []
    for i in range(1, 400):
        wrench = controller.update(i * PERIOD_S, held)
        torques.append(np.linalg.norm(wrench[3:]))
    assert max(torques) <= 0.5 * 2.0 + 1e-12  # the spring never passes the cap
    assert max(torques) > 0.5 * 2.0 - 10.0 * 1.0 * PERIOD_S  # it got there, one step short
    assert controller.held_rotation_periods > 0
    assert controller.stop_reason is None


def test_remote_advance_moves_the_orientation_by_the_stamps_dt():
    record = record6(rotation={"speed_rad_s": 0.5})
    controller = ImpedanceController6D(record, mass_kg=0.5, period_s=PERIOD_S)
    controller.start(1.0, (0, 0, 0), IDENTITY)
    for t in (1.002, 1.002, 1.001, 1.010):  # a repeated and a reordered stamp move nothing
        out = controller.advance(t, state(*controller.setpoint))
        assert out is not None
    _, orientation = controller.setpoint
    assert pose_law.angle_between(orientation, IDENTITY) == pytest.approx(0.5 * 0.010)
    assert controller.advance(1.2, state(*controller.setpoint)) is None  # a 190 ms gap
    assert controller.stop_reason is StopReason.STALE_STATE


# ---------------------------------------------------------------------------- stop rules
def test_a_torque_above_the_limit_stops_at_once():
    record = record6(rotation={"torque_limit_nm": 1.5})
    controller = ImpedanceController6D(record, mass_kg=0.5, period_s=PERIOD_S)
    controller.start(0.0, (0, 0, 0), IDENTITY)
    assert controller.update(0.001, state(torque=(0, 1.0, 1.0))) is not None
    assert controller.stop_reason is None
    wrench = controller.update(0.002, state(torque=(0, 1.2, 1.0)))
    assert controller.stop_reason is StopReason.TORQUE_LIMIT
    np.testing.assert_array_equal(wrench, np.zeros(6))
    assert controller.peak_torque_nm == pytest.approx(math.hypot(1.2, 1.0))


def test_the_executor_torque_cap_tightens_the_record_limit():
    options = RotationOptions(max_torque_nm=0.5)
    controller = ImpedanceController6D(
        record6(), mass_kg=0.5, period_s=PERIOD_S, rotation_options=options
    )
    assert controller.torque_limit_nm == 0.5
    controller.start(0.0, (0, 0, 0), IDENTITY)
    controller.update(0.001, state(torque=(0.6, 0, 0)))
    assert controller.stop_reason is StopReason.TORQUE_LIMIT


def test_turning_past_the_learned_angle_and_margin_stops():
    record = record6(rotation={"travel_rad": 0.4}, execution={"travel_margin": 0.25})
    controller = ImpedanceController6D(record, mass_kg=0.5, period_s=PERIOD_S)
    assert controller.turn_limit_rad == pytest.approx(0.5)
    controller.start(0.0, (0, 0, 0), IDENTITY)
    spin = (0.0, 0.0, 0.2)
    controller.update(0.001, state(orientation=pose_law.exp([0, 0, 0.49]), spin=spin))
    assert controller.stop_reason is None
    # net rotation from the start, about any axis (and q or -q alike)
    controller.update(0.002, state(orientation=-pose_law.exp([0.3, 0.0, 0.42]), spin=spin))
    assert controller.stop_reason is StopReason.TURN


def test_a_held_orientation_has_no_turn_rule():
    record = record6(angular=None, rotational_axes=((1, 0, 0), (0, 1, 0)))
    controller = ImpedanceController6D(record, mass_kg=0.5, period_s=PERIOD_S)
    assert controller.turn_limit_rad is None
    controller.start(0.0, (0, 0, 0), IDENTITY)
    controller.update(0.001, state(orientation=pose_law.exp([1.0, 0, 0]), spin=(0.5, 0, 0)))
    assert controller.stop_reason is None
    _, orientation = controller.setpoint  # held: no step
    np.testing.assert_array_equal(orientation, IDENTITY)


def test_a_tool_that_still_turns_is_not_stalled():
    record = record6(
        execution={"stall_time_s": 0.0505, "speed_m_s": 0.02, "stall_speed_m_s": 0.002},
        rotation={"speed_rad_s": 0.2, "travel_rad": 3.0},
    )
    controller = ImpedanceController6D(record, mass_kg=0.5, period_s=PERIOD_S)
    assert controller.stall_rad_s == pytest.approx(0.02)  # the translation's share
    controller.start(0.0, (0, 0, 0), IDENTITY)
    turning = state(spin=(0.0, 0.0, 0.1))  # no translation, turning upright
    for i in range(1, 200):
        controller.update(i * PERIOD_S, turning)
    assert controller.stop_reason is None
    still = state(spin=(0.0, 0.0, 0.01))  # now slow in both
    times = [0.2 + i * PERIOD_S for i in range(100)]
    for t in times:
        controller.update(t, still)
        if controller.stop_reason is not None:
            break
    assert controller.stop_reason is StopReason.STALL
    assert t - times[0] == pytest.approx(0.051)  # the first period at least 50.5 ms slow


def test_force_and_travel_rules_stay_as_in_3d():
    record = record6(execution={"force_limit_n": 10.0, "travel_m": 0.01})
    controller = ImpedanceController6D(record, mass_kg=0.5, period_s=PERIOD_S)
    controller.start(0.0, (0, 0, 0), IDENTITY)
    controller.update(0.001, state(force=(0, 0, 10.5)))
    assert controller.stop_reason is StopReason.FORCE_LIMIT
    controller.start(0.0, (0, 0, 0), IDENTITY)
    controller.update(0.001, state(position=(0, 0, -0.03), velocity=(0, 0, -0.02)))
    assert controller.stop_reason is StopReason.TRAVEL


# ------------------------------------------------------------- command and record checks
def test_the_command_carries_the_set_point_and_the_6x6_gains_through_cdr():
    record = record6(rotation={"speed_rad_s": 0.4})
    controller = ImpedanceController6D(record, mass_kg=0.5, period_s=PERIOD_S)
    controller.start(0.0, (0.1, 0.0, 0.2), pose_law.exp([0.0, 0.1, 0.0]))
    controller.update(0.001, state((0.1, 0.0, 0.2), pose_law.exp([0.0, 0.1, 0.0])))
    command = controller.command(1_000_000, "base", "run-7")
    decoded = deserialize_command_v2(serialize_command_v2(command))
    assert decoded == command
    assert decoded.mode is CommandMode.IMPEDANCE
    assert decoded.reference_point_m == (0.0, 0.0, -0.1)
    np.testing.assert_array_equal(np.reshape(decoded.stiffness, (6, 6)), controller.gains.stiffness)
    np.testing.assert_array_equal(np.reshape(decoded.damping, (6, 6)), controller.gains.damping)
    position, orientation = controller.setpoint
    np.testing.assert_array_equal(decoded.setpoint_m, position)
    np.testing.assert_array_equal(decoded.setpoint_xyzw, orientation)
    assert controller.command(2, "base", hold=True).mode is CommandMode.HOLD


@pytest.mark.parametrize(
    ("rotation", "inertia", "needle"),
    [
        ({}, 2e-3, None),
        ({"stiffness_nm_rad": 1000.0}, 2e-3, r"stiffness_nm_rad=1000 is too stiff for 0.002"),
        ({"damping_nms_rad": 5.0}, 2e-3, r"damping_nms_rad=5 is too much for 0.002 kg m\^2"),
        ({"compliant_stiffness_nm_rad": 10.0}, 2e-3, "the compliant axes would not be compliant"),
    ],
)
def test_the_6d_record_check(rotation, inertia, needle):
    record = record6(rotation=rotation)
    kwargs = {"frame_id": "base", "mass_kg": 0.5, "inertia_kg_m2": inertia, "period_s": 1e-3}
    if needle is None:
        check_record_6d(record, **kwargs)
        return
    with pytest.raises(InvalidRecordError, match=needle) as caught:
        check_record_6d(record, **kwargs)
    assert "\n" not in str(caught.value)


def test_the_6d_record_check_refuses_another_frame_and_no_rotation():
    kwargs = {"mass_kg": 0.5, "inertia_kg_m2": 2e-3, "period_s": 1e-3}
    with pytest.raises(InvalidRecordError, match="is not the robot's base frame 'world'"):
        check_record_6d(record6(), frame_id="world", **kwargs)
    bare = record6().model_copy(update={"rotation": None})
    with pytest.raises(InvalidRecordError, match="no rotational part"):
        check_record_6d(bare, frame_id="base", **kwargs)


def test_in_free_space_a_rigid_peg_follows_both_set_points_and_ends_by_turn():
    # A rigid body (0.5 kg, 2e-3 kg m^2 about the reference point), the law every 1 ms.
    record = record6(
        execution={"speed_m_s": 0.02, "travel_m": 0.02},
        rotation={"speed_rad_s": 0.2, "travel_rad": 0.1},
    )
    mass, inertia, dt = 0.5, 2e-3, PERIOD_S
    controller = ImpedanceController6D(record, mass_kg=mass, period_s=dt)
    position, orientation = np.zeros(3), pose_law.exp([0.05, 0.0, 0.0])
    velocity, spin = np.zeros(3), np.zeros(3)
    controller.start(0.0, position, orientation)
    start = orientation.copy()
    lags = []
    for i in range(1, 5000):
        wrench = controller.update(i * dt, state(position, orientation, velocity, spin))
        if controller.stop_reason is not None:
            break
        velocity = velocity + wrench[:3] / mass * dt  # semi-implicit Euler
        spin = spin + wrench[3:] / inertia * dt
        position = position + velocity * dt
        orientation = pose_law.multiply(pose_law.exp(spin * dt), orientation)
        _, set_orientation = controller.setpoint
        lags.append(pose_law.angle_between(set_orientation, orientation))
    assert controller.stop_reason is StopReason.TURN
    t = i * dt
    # a ramp lags a PD law by speed * d / k: 0.2 rad/s * 0.2 / 10 s and 0.02 m/s * D/K
    d_over_k = 2 * 0.7 * math.sqrt(500.0 * mass) / 500.0
    assert t == pytest.approx(0.125 / 0.2 + 0.2 / 10.0, abs=0.003)  # learned turn + margin
    turned = pose_law.orientation_error(orientation, start)
    assert np.degrees(np.arccos(turned[2] / np.linalg.norm(turned))) < 2.0  # about z
    assert position[2] == pytest.approx(-0.02 * (t - d_over_k), abs=1e-4)  # sank along d
    np.testing.assert_allclose(position[:2], [0.0, 0.0], atol=1e-9)
    assert max(lags[len(lags) // 2 :]) < math.radians(1.0)  # tracking the turning set-point
