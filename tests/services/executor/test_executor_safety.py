"""The executor's safety rules and remote control, pure logic (a fake backend), and on the cell.

Force cap, workspace, stale state, interruption, ``advance``'s measured ``dt``; then the
same rules through :func:`services.cell_run.reproduce` on the real MuJoCo cell.
"""

import math

import numpy as np
import pytest
from executor_helpers import FakeState
from pydantic import ValidationError

from cprim.schemas import ExecutionParams, PrimitiveRecord
from cprim.services.cell_run import reproduce
from cprim.services.executor.backend import execute
from cprim.services.executor.control import ControllerOptions, ImpedanceController, StopReason
from cprim.services.executor.results import judge
from cprim.services.executor.robot_state import velocity_fit
from cprim.services.executor.run import StopSignal

DOWN = (0.0, 0.0, -1.0)
ZERO = np.zeros(3)


def record(axes=(), **execution):
    return PrimitiveRecord(
        frame_id="base",
        direction=DOWN,
        compliant_axes=list(axes),
        execution=ExecutionParams(**execution),
    )


def controller(prim, **options):
    return ImpedanceController(
        prim, mass_kg=0.5, period_s=0.001, options=ControllerOptions(**options)
    )


class Blocked:
    """A tool that never moves, pressed by a constant contact force; can stop its controller."""

    def __init__(self, contact_force_n=(0.0, 0.0, 0.0), position_m=(0.0, 0.0, 0.0)):
        self.state = FakeState(
            0.0, np.array(position_m, float), ZERO.copy(), np.array(contact_force_n, float)
        )
        self.on_step = None

    mass_kg = 0.5
    period_s = 0.001

    def read_state(self):
        return self.state

    def command(self, force_n):
        pass

    def step(self):
        self.state.time_s += self.period_s
        if self.on_step is not None:
            self.on_step(self.state.time_s)


def test_advance_moves_the_setpoint_by_the_measured_time():
    prim = record(speed_m_s=0.02, stall_time_s=100.0, time_limit_s=100.0)
    c = controller(prim)
    c.start(0.0, ZERO)
    rng = np.random.default_rng(0)
    times = np.cumsum(rng.uniform(0.004, 0.016, size=200))  # 100 Hz with heavy jitter
    velocity = np.array([0.0, 0.0, -0.02])
    setpoint = ZERO
    for t in times:
        setpoint = c.advance(t, setpoint, velocity, ZERO)  # the tool follows the set-point
    assert setpoint[2] == pytest.approx(-0.02 * times[-1], rel=1e-12)
    assert c.held_periods == 0
    assert c.stop_reason is None


def test_advance_ignores_repeated_stamps_and_stops_on_a_gap():
    c = controller(record(), stale_s=0.1)
    c.start(0.0, ZERO)
    first = c.advance(0.01, ZERO, ZERO, ZERO)
    np.testing.assert_array_equal(c.advance(0.01, ZERO, ZERO, ZERO), first)  # same stamp
    np.testing.assert_array_equal(c.advance(0.005, ZERO, ZERO, ZERO), first)  # reordered
    assert c.advance(0.02, ZERO, ZERO, ZERO)[2] < first[2]
    assert c.advance(0.1201, ZERO, ZERO, ZERO) is None  # 100.1 ms since the last
    assert c.stop_reason is StopReason.STALE_STATE
    assert c.advance(0.13, ZERO, ZERO, ZERO) is None  # stays stopped


def test_advance_caps_the_spring_and_keeps_the_setpoint_in_the_workspace():
    c = controller(record(force_limit_n=20.0, stall_time_s=100.0, time_limit_s=100.0))
    c.start(0.0, ZERO)
    velocity = np.array([0.0, 0.0, -0.01])  # not a stall
    for k in range(1, 500):
        setpoint = c.advance(0.01 * k, ZERO, velocity, ZERO)  # the tool is blocked at 0
    spring = np.linalg.norm(c.gains.stiffness_n_m @ (setpoint - ZERO))
    assert spring <= 10.0 + 1e-9  # 0.5 x 20 N
    assert spring == pytest.approx(10.0, abs=500 * 0.03 * 0.01)
    assert c.held_periods > 400

    c = controller(record(), workspace_min_m=(-1.0, -1.0, -0.01))
    c.start(0.0, ZERO)
    setpoint = ZERO
    for k in range(1, 200):
        setpoint = c.advance(0.01 * k, setpoint, velocity, ZERO)
        assert setpoint[2] >= -0.01
    assert setpoint[2] == pytest.approx(-0.01, abs=0.03 * 0.01)
    assert c.advance(2.0, np.array([0.0, 0.0, -0.0101]), velocity, ZERO) is None
    assert c.stop_reason is StopReason.WORKSPACE


def test_the_executor_force_cap_is_the_smaller_limit():
    assert controller(record(force_limit_n=40.0), max_force_n=10.0).force_limit_n == 10.0
    assert controller(record(force_limit_n=40.0), max_force_n=100.0).force_limit_n == 40.0
    run = execute(
        Blocked((0.0, 0.0, 12.0)), controller(record(force_limit_n=40.0), max_force_n=10.0)
    )
    assert run.stop_reason is StopReason.FORCE_LIMIT
    assert run.periods == 0
    assert run.peak_force_n == pytest.approx(12.0)
    # Below the executor's cap nothing stops; the spring waits at half of it.
    prim = record(force_limit_n=40.0, stall_time_s=0.5, time_limit_s=5.0)
    c = controller(prim, max_force_n=10.0)
    run = execute(Blocked((0.0, 0.0, 9.0)), c)
    assert run.stop_reason is StopReason.STALL
    assert abs(c.setpoint_m[2]) * 500.0 <= 5.0 + 1e-9


def test_update_stops_outside_the_workspace_and_holds_the_setpoint_at_its_edge():
    run = execute(
        Blocked(position_m=(0.0, 0.0, 0.2)), controller(record(), workspace_max_m=(1.0, 1.0, 0.1))
    )
    assert run.stop_reason is StopReason.WORKSPACE
    assert run.periods == 0
    prim = record(stall_time_s=0.2, time_limit_s=5.0)
    c = controller(prim, workspace_min_m=(-1.0, -1.0, -0.002))
    run = execute(Blocked(), c)
    assert run.stop_reason is StopReason.STALL
    assert c.setpoint_m[2] >= -0.002
    assert c.setpoint_m[2] == pytest.approx(-0.002, abs=0.03 * 0.001)


def test_stop_interrupts_the_loop():
    c = controller(record(time_limit_s=10.0, stall_time_s=10.0))
    backend = Blocked()
    backend.on_step = lambda t: c.stop(StopReason.INTERRUPTED) if t >= 0.25 else None
    run = execute(backend, c)
    assert run.stop_reason is StopReason.INTERRUPTED
    assert run.duration_s == pytest.approx(0.25, abs=0.002)
    c.stop(StopReason.STALE_STATE)  # the first reason stays
    assert c.stop_reason is StopReason.INTERRUPTED


def test_options_are_checked():
    with pytest.raises(ValidationError, match=r"workspace_min_m\[2\]=0 is not below"):
        ControllerOptions(workspace_min_m=(0.0, 0.0, 0.0), workspace_max_m=(1.0, 1.0, 0.0))
    with pytest.raises(ValidationError):
        ControllerOptions(max_force_n=0.0)
    with pytest.raises(ValidationError):
        ControllerOptions(stale_s=float("nan"))


def test_velocity_fit():
    times = np.arange(9) * -0.01
    line = np.outer(times, [0.01, -0.02, 0.03])
    np.testing.assert_allclose(velocity_fit(times, line), [0.01, -0.02, 0.03], atol=1e-12)
    noisy = line + np.random.default_rng(1).normal(scale=5e-5, size=line.shape)
    assert np.linalg.norm(velocity_fit(times, noisy) - [0.01, -0.02, 0.03]) < 2e-3
    np.testing.assert_array_equal(velocity_fit(times[:1], line[:1]), 0.0)


def test_judge():
    assert judge(StopReason.STALL, 0.001, True)
    assert not judge(StopReason.STALL, 0.003, True)
    assert not judge(StopReason.INTERRUPTED, 0.0, True)
    assert judge(StopReason.TRAVEL, None, False)
    assert not judge(StopReason.STALL, None, False)
    assert judge(StopReason.STALL, None, None)  # a real robot: a normal stop
    assert not judge(StopReason.FORCE_LIMIT, None, None)


def test_on_the_cell_the_force_cap_and_the_workspace_hold(funnel_record):
    capped = reproduce(
        funnel_record, "funnel", count=2, seed=3, options=ControllerOptions(max_force_n=6.0)
    )
    for result in capped:
        assert result.success
        assert result.peak_force_n <= 6.0
    boxed = reproduce(
        funnel_record,
        "funnel",
        count=2,
        seed=3,
        options=ControllerOptions(workspace_min_m=(-1.0, -1.0, 0.02)),
    )
    for result in boxed:
        assert not result.success
        # The set-point waited at the floor; the tool, lagging it, stopped on it or just
        # crossed it (the workspace rule).
        assert result.final_m[2] >= 0.02 - 1e-3
        assert result.stop_reason in (StopReason.STALL, StopReason.WORKSPACE)
    (outside,) = reproduce(
        funnel_record,
        "funnel",
        count=1,
        seed=3,
        options=ControllerOptions(workspace_max_m=(1.0, 1.0, 0.01)),
    )
    assert outside.stop_reason is StopReason.WORKSPACE
    assert outside.duration_s == 0.0


def test_a_stop_signal_skips_the_remaining_starts(funnel_record):
    stop = StopSignal()
    seen = []

    def first_then_stop(result):
        seen.append(result)
        stop.trigger()

    results = reproduce(
        funnel_record, "funnel", count=3, seed=1, stop=stop, on_result=first_then_stop
    )
    assert len(results) == len(seen) == 1
    assert results[0].success
    assert math.isfinite(results[0].distance_to_goal_m)
