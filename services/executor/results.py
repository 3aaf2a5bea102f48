"""How a run of a primitive ended, the one success rule, and many runs in one line.

:class:`RunResult` is one run from one start, on any backend (the in-process cell, a robot
over Zenoh); :func:`summarize` condenses many into a :class:`ReproductionSummary`.

**Success** (:func:`judge`, the one rule). Where the goal is known (a scene with one:
funnels, grooves) a run succeeds when it ended by a normal stop rule (stall or travel, not
the force or time limit) with the tool's centre within :data:`SUCCESS_RADIUS_M` = 2 mm of
the goal: the rest point at the funnel's bottom, or the rest line along the groove's bottom
(rigid-contact positions: at the executor's 10 N the soft contact sinks the tool about
0.15 mm deeper in a funnel, 0.7 mm in the groove). In a scene without a goal (free space, a
wall) a run succeeds when it ended by the travel rule: it went the primitive's whole way
without stalling or hitting a limit. On a robot that cannot say whether there is a goal (a
real one, without ``sim/status``) a run succeeds by a normal stop.

**Seated** (:func:`judge_6d`, a 6-D run on a cell with a goal pose: the peg-in-hole of
issue 14): a normal stop (stall, travel, or the turn rule) with the tool within
:data:`SEATED_RADIUS_M` = 1 mm of its goal position and :data:`SEATED_ANGLE_DEG` = 1 degree
of its goal orientation (the round hole's play lets a seated peg tilt 0.66 degrees).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from cprim.schemas.api import ExecutionReport
from cprim.schemas.arrays import FloatArray
from cprim.services.executor.backend import Trace
from cprim.services.executor.backend6d import Trace6D
from cprim.services.executor.control import StopReason

#: A run in a scene with a goal succeeds within this distance of it, metres.
SUCCESS_RADIUS_M = 0.002
#: Stop rules that end a motion normally.
NORMAL_STOPS = (StopReason.STALL, StopReason.TRAVEL, StopReason.TURN)
#: A 6-D run with a goal pose is seated within this distance and angle of it.
SEATED_RADIUS_M = 0.001
SEATED_ANGLE_DEG = 1.0


@dataclass(frozen=True)
class RunResult:
    """One run of a primitive from one start (on the cell, or on a robot over Zenoh).

    Attributes
    ----------
    index
        Position of the start in the list.
    start_m, final_m
        Shape (3,): tool centre at the start and at the stop, metres, base frame.
    success
        See the module docstring.
    distance_to_goal_m
        Final distance of the tool centre to the scene's goal, metres (``nan``: no goal,
        or not known).
    peak_force_n
        Largest measured contact force, newtons.
    duration_s
        Time until the stop, seconds (simulated time, or the robot's stamps).
    stop_reason
        The stop rule that ended the run.
    held_periods
        Control periods in which the set-point waited at its force cap.
    scene
        The scene, if known.
    final_orientation_xyzw
        Shape (4,): the tool's orientation at the stop, if the backend measures it.
    trace
        The sampled motion, if asked for (a 3-D ``Trace``, or a 6-D ``Trace6D``).
    angle_to_goal_deg
        A 6-D run: the tool's final angle from the goal orientation, degrees (``nan``: no
        goal); ``None`` for a 3-D run.
    peak_torque_nm
        A 6-D run: the largest measured torque about the reference point, N m; ``None``
        for a 3-D run.
    """

    index: int
    start_m: FloatArray
    final_m: FloatArray
    success: bool
    distance_to_goal_m: float
    peak_force_n: float
    duration_s: float
    stop_reason: StopReason
    held_periods: int
    scene: str | None = None
    final_orientation_xyzw: FloatArray | None = None
    trace: Trace | Trace6D | None = None
    angle_to_goal_deg: float | None = None
    peak_torque_nm: float | None = None

    def report(self, robot: str) -> ExecutionReport:
        """The execution report of this run by ``robot`` (``POST .../executions``)."""
        x, y, z = (float(v) for v in self.final_m)
        orientation = self.final_orientation_xyzw
        return ExecutionReport(
            success=self.success,
            final_position_m=(x, y, z),
            final_orientation_xyzw=None
            if orientation is None
            else (
                float(orientation[0]),
                float(orientation[1]),
                float(orientation[2]),
                float(orientation[3]),
            ),
            peak_force_n=self.peak_force_n,
            duration_s=max(0.0, self.duration_s),
            stop_reason=str(self.stop_reason),
            robot=robot,
        )

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (no trace; ``null`` for an unknown distance or orientation).

        A 6-D run adds ``angle_to_goal_deg`` and ``peak_torque_nm`` (a 3-D run's dict is
        as before).
        """
        distance = None if math.isnan(self.distance_to_goal_m) else self.distance_to_goal_m
        orientation = self.final_orientation_xyzw
        extra: dict[str, Any] = {}
        if self.angle_to_goal_deg is not None:
            angle = self.angle_to_goal_deg
            extra["angle_to_goal_deg"] = None if math.isnan(angle) else angle
        if self.peak_torque_nm is not None:
            extra["peak_torque_nm"] = self.peak_torque_nm
        return {
            "index": self.index,
            "scene": self.scene,
            "start_m": self.start_m.tolist(),
            "final_m": self.final_m.tolist(),
            "final_orientation_xyzw": None if orientation is None else orientation.tolist(),
            "success": self.success,
            "distance_to_goal_m": distance,
            "peak_force_n": self.peak_force_n,
            "duration_s": self.duration_s,
            "stop_reason": str(self.stop_reason),
            "held_periods": self.held_periods,
            **extra,
        }


@dataclass(frozen=True)
class ReproductionSummary:
    """The results of many starts in one line.

    Attributes
    ----------
    n_starts, n_success
        Runs, and successful runs.
    median_distance_m
        Median final distance to the goal, metres (``nan`` without a goal).
    max_peak_force_n
        Largest peak contact force over the runs, newtons.
    """

    n_starts: int
    n_success: int
    median_distance_m: float
    max_peak_force_n: float

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        median = None if math.isnan(self.median_distance_m) else self.median_distance_m
        return {
            "n_starts": self.n_starts,
            "n_success": self.n_success,
            "median_distance_m": median,
            "max_peak_force_n": self.max_peak_force_n,
        }


def judge(stop_reason: StopReason, distance_to_goal_m: float | None, has_goal: bool | None) -> bool:
    """Whether a run that ended so is a success (module docstring).

    ``has_goal`` ``None``: not known (a real robot); ``distance_to_goal_m`` ``None``: not
    known.
    """
    if has_goal is None:
        return stop_reason in NORMAL_STOPS
    if not has_goal or distance_to_goal_m is None:
        return stop_reason is StopReason.TRAVEL
    return stop_reason in NORMAL_STOPS and distance_to_goal_m <= SUCCESS_RADIUS_M


def judge_6d(
    stop_reason: StopReason,
    distance_to_goal_m: float | None,
    angle_to_goal_deg: float | None,
    has_goal: bool | None,
) -> bool:
    """Whether a 6-D run that ended so is a success (seated: the module docstring).

    ``has_goal`` ``None``: not known (a real robot: a normal stop succeeds). A goal known
    in position, orientation or both (a plate has no position goal, ``distance_to_goal_m``
    ``None``): a normal stop within :data:`SEATED_RADIUS_M` and :data:`SEATED_ANGLE_DEG`
    of what is known; neither known, or no goal: :func:`judge`'s travel rule.
    """
    if has_goal is None:
        return stop_reason in NORMAL_STOPS
    if not has_goal or (distance_to_goal_m is None and angle_to_goal_deg is None):
        return stop_reason is StopReason.TRAVEL
    return (
        stop_reason in NORMAL_STOPS
        and (distance_to_goal_m is None or distance_to_goal_m <= SEATED_RADIUS_M)
        and (angle_to_goal_deg is None or angle_to_goal_deg <= SEATED_ANGLE_DEG)
    )


def summarize(results: list[RunResult]) -> ReproductionSummary:
    """Success count, median final distance and the largest peak force of ``results``."""
    distances = [r.distance_to_goal_m for r in results if not math.isnan(r.distance_to_goal_m)]
    return ReproductionSummary(
        n_starts=len(results),
        n_success=sum(r.success for r in results),
        median_distance_m=float(np.median(distances)) if distances else math.nan,
        max_peak_force_n=max((r.peak_force_n for r in results), default=0.0),
    )


__all__ = [
    "NORMAL_STOPS",
    "SEATED_ANGLE_DEG",
    "SEATED_RADIUS_M",
    "SUCCESS_RADIUS_M",
    "ReproductionSummary",
    "RunResult",
    "judge",
    "judge_6d",
    "summarize",
]
