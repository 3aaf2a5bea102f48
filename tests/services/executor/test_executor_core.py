"""The executor's control core on its own: gains, set-point, stop rules (a fake backend).

The fake backend is a point mass in free space or held still, integrated in numpy; it is
here only to drive the pure-logic core. The MuJoCo backend is tested in
test_executor_reproduce.py.
"""

import math

import numpy as np
import pytest
from executor_helpers import FakeState

from cprim.schemas import ExecutionParams, PrimitiveRecord
from cprim.services.executor.backend import execute
from cprim.services.executor.control import (
    ControllerOptions,
    ImpedanceController,
    StopReason,
    frame_basis,
    impedance_gains,
)

DOWN = (0.0, 0.0, -1.0)


def record(axes=((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), direction=DOWN, **execution):
    return PrimitiveRecord(
        frame_id="base",
        direction=direction,
        compliant_axes=list(axes),
        execution=ExecutionParams(**execution),
    )


class FakeBackend:
    """A point mass (semi-implicit Euler) that is free, or blocked (never moves)."""

    def __init__(self, *, mass_kg=0.5, period_s=0.001, blocked=False, contact_force_n=(0, 0, 0)):
        self._mass = mass_kg
        self._period = period_s
        self.blocked = blocked
        self.state = FakeState(0.0, np.zeros(3), np.zeros(3), np.array(contact_force_n, float))
        self.force = np.zeros(3)
        self.commands = []

    @property
    def mass_kg(self):
        return self._mass

    @property
    def period_s(self):
        return self._period

    def read_state(self):
        return self.state

    def command(self, force_n):
        self.force = np.array(force_n)
        self.commands.append(self.force)

    def step(self):
        state = self.state
        if not self.blocked:
            state.velocity_m_s = state.velocity_m_s + self.force / self._mass * self._period
            state.position_m = state.position_m + state.velocity_m_s * self._period
        state.time_s += self._period


def random_frame(seed):
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    axis = np.cross(direction, rng.normal(size=3))
    axis /= np.linalg.norm(axis)
    return direction, axis, np.cross(direction, axis)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("n_axes", [0, 1, 2])
def test_stiffness_has_the_right_eigenvectors_and_values(seed, n_axes):
    direction, first, second = random_frame(seed)
    axes = [tuple(first), tuple(second)][:n_axes]
    prim = record(axes=axes, direction=tuple(direction), compliant_stiffness_n_m=20.0)
    gains = impedance_gains(prim, mass_kg=0.5)
    k = gains.stiffness_n_m
    np.testing.assert_allclose(k, k.T, atol=1e-12)
    np.testing.assert_allclose(k @ direction, 500.0 * direction, atol=1e-9)
    for axis in axes:
        np.testing.assert_allclose(k @ np.array(axis), 20.0 * np.array(axis), atol=1e-9)
    eigenvalues = np.sort(np.linalg.eigvalsh(k))
    np.testing.assert_allclose(eigenvalues, sorted([20.0] * n_axes + [500.0] * (3 - n_axes)))
    stiff_damping = 2.0 * 0.7 * math.sqrt(500.0 * 0.5)
    d = gains.damping_n_s_m
    np.testing.assert_allclose(d, d.T, atol=1e-12)
    np.testing.assert_allclose(np.linalg.eigvalsh(d), stiff_damping)  # compliant share 1


def test_compliant_damping_share():
    gains = impedance_gains(record(), 0.5, ControllerOptions(compliant_damping_share=0.25))
    stiff = 2.0 * 0.7 * math.sqrt(500.0 * 0.5)
    np.testing.assert_allclose(gains.damping_diag_n_s_m, [0.25 * stiff, 0.25 * stiff, stiff])
    np.testing.assert_allclose(gains.stiffness_diag_n_m, [0.0, 0.0, 500.0])


def test_frame_basis_is_a_rotation_with_the_direction_last():
    direction, first, second = random_frame(9)
    for axes in ([], [first], [first, second]):
        basis = frame_basis(direction, axes)
        np.testing.assert_allclose(basis.T @ basis, np.eye(3), atol=1e-12)
        assert np.linalg.det(basis) == pytest.approx(1.0)
        np.testing.assert_allclose(basis[:, 2], direction, atol=1e-12)
        if axes:
            np.testing.assert_allclose(basis[:, 0], first, atol=1e-12)
    assert abs(frame_basis(direction, [first, second])[:, 1] @ second) == pytest.approx(1.0)


def test_setpoint_advances_by_speed_times_period():
    prim = record(speed_m_s=0.02)
    controller = ImpedanceController(prim, mass_kg=0.5, period_s=0.001)
    controller.start(0.0, np.zeros(3))
    zero = np.zeros(3)
    for k in range(1, 6):
        force = controller.update(k * 0.001, zero, zero, zero)
        np.testing.assert_allclose(controller.setpoint_m, [0, 0, -0.02 * 0.001 * k])
        assert force[2] == pytest.approx(-500.0 * 0.02 * 0.001 * k)
        assert force[0] == force[1] == 0.0  # compliant axes: no spring
    assert controller.held_periods == 0


def test_setpoint_waits_at_its_force_cap():
    prim = record(axes=[], force_limit_n=20.0, stall_time_s=100.0, time_limit_s=100.0)
    controller = ImpedanceController(prim, mass_kg=0.5, period_s=0.001)
    controller.start(0.0, np.zeros(3))
    zero = np.zeros(3)
    springs = [controller.update(k * 0.001, zero, zero, zero)[2] for k in range(1, 3000)]
    assert min(springs) >= -10.0 - 1e-9  # cap = 0.5 * 20 N
    assert springs[-1] == pytest.approx(-10.0, abs=500.0 * 0.03 * 0.001)
    assert controller.setpoint_m[2] == pytest.approx(-10.0 / 500.0, abs=3e-5)
    assert controller.held_periods > 2000


def test_free_motion_ends_by_travel():
    prim = record(travel_m=0.02, travel_margin=0.5)
    backend = FakeBackend()
    run = execute(backend, ImpedanceController(prim, mass_kg=0.5, period_s=0.001))
    assert run.stop_reason is StopReason.TRAVEL
    travel = np.linalg.norm(run.final_m - run.start_m)
    assert 0.03 <= travel < 0.0301
    assert run.final_m[2] < 0.0
    assert abs(run.final_m[0]) < 1e-12
    np.testing.assert_array_equal(backend.commands[-1], 0.0)  # released at the end
    # It moved at about the set-point speed.
    assert run.duration_s == pytest.approx(0.03 / 0.03, rel=0.1)


def test_blocked_tool_ends_by_stall():
    prim = record(stall_time_s=0.5, time_limit_s=10.0)
    run = execute(FakeBackend(blocked=True), ImpedanceController(prim, mass_kg=0.5, period_s=0.001))
    assert run.stop_reason is StopReason.STALL
    assert run.duration_s == pytest.approx(0.5, abs=0.002)


def test_contact_force_above_the_limit_stops_at_once():
    prim = record(force_limit_n=20.0)
    backend = FakeBackend(contact_force_n=(0.0, 15.0, 15.0))  # 21.2 N
    run = execute(backend, ImpedanceController(prim, mass_kg=0.5, period_s=0.001))
    assert run.stop_reason is StopReason.FORCE_LIMIT
    assert run.periods == 0
    assert run.peak_force_n == pytest.approx(math.hypot(15.0, 15.0))


def test_time_limit():
    prim = record(time_limit_s=0.3, stall_time_s=5.0)
    run = execute(FakeBackend(blocked=True), ImpedanceController(prim, mass_kg=0.5, period_s=0.001))
    assert run.stop_reason is StopReason.TIME_LIMIT
    assert run.duration_s == pytest.approx(0.3, abs=0.002)


def test_trace_samples_the_motion():
    prim = record(travel_m=0.01, travel_margin=0.0)
    run = execute(
        FakeBackend(), ImpedanceController(prim, mass_kg=0.5, period_s=0.001), trace_period_s=0.01
    )
    trace = run.trace
    assert trace is not None
    assert len(trace.time_s) == pytest.approx(run.duration_s / 0.01, abs=2)
    np.testing.assert_allclose(np.diff(trace.time_s), 0.01, atol=1e-9)
    assert trace.position_m.shape == trace.command_n.shape == (len(trace.time_s), 3)


def test_controller_restarts_cleanly():
    prim = record(stall_time_s=0.2)
    controller = ImpedanceController(prim, mass_kg=0.5, period_s=0.001)
    first = execute(FakeBackend(blocked=True), controller)
    second = execute(FakeBackend(blocked=True), controller)
    assert first.stop_reason is second.stop_reason is StopReason.STALL
    assert first.periods == second.periods
