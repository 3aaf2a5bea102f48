"""The peg robot's teaching session: the recorded physics, replayed on the robot's clock.

``cprim sim robot --scene peg-chamfer --teach N --seed S [--teacher human]`` gives the
demonstrations of ``cprim sim demonstrate --scene peg-chamfer --count N --seed S`` with the
same teacher: :func:`services.sim.peg_session.peg_plans` (the one code path of their
starts, seeds and draws), each demonstrated by
:func:`~services.sim.peg_teacher.demonstrate_peg` in a cell of the session's own (the
robot's scene and cell parameters), on a thread of its own, one after the other from the
moment the robot starts, ahead of the loop. (That thread shares the interpreter with the
loop: at 1x and 5x real time the loop kept its schedule here (its lag at most 2 ms over a
two-demonstration session), at the tests' 20-50x it may fall behind
while a demonstration is computed and say it cannot keep up; the stamps stay on the robot's
clock either way.)

**The stream is the recorded physics replayed on the robot's clock**, not physics run live
against the bus: when a demonstration is due the robot publishes the ``start`` event, then
one recorded sample per sample period (``ft_sensor/wrench`` and ``tcp_pose``, the readings
as recorded, their noise included, stamped with the robot's clock), the first sample stamped
like the ``start`` event and the last like the ``stop`` event (so start to stop is the
recording's duration, approach and retreat included). Meanwhile the robot's own cell follows
the replayed pose kinematically (for ``sim/status``: the pose as recorded, the velocities from
consecutive samples, the tip's difference and the turn between them over the sample
period), and commands and resets are
refused (``teaching_refusal``). Between demonstrations it reads its own sensor on the peg at
rest where the previous demonstration left it (the recording cell's true state at its end);
after the session the peg is at rest there and the robot follows commands.

The programme and its clock are :class:`~services.sim.robot_teach.TeachSession`'s (robot
seconds): before the first demonstration it waits until someone subscribes to the teach
events, at most ``wait_s``, then pauses ``pause_s``; it pauses ``pause_s`` after each
demonstration, and is done after the pause following the last. A demonstration whose
physics is not computed yet when it is due waits for it (the pause grows); one whose
physics failed is skipped (logged, no events).
"""

from __future__ import annotations

import logging
import math
import threading
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from cprim.schemas.arrays import FloatArray
from cprim.services.errors import InvalidArgumentError, ServiceError
from cprim.services.robotbus.messages import serialize_teach_event
from cprim.services.sim.params import RobotParams, SensorParams, StyledTeacher, TeacherParams
from cprim.services.sim.peg import PegCell, PegCellParams
from cprim.services.sim.peg_scenes import PegScene
from cprim.services.sim.peg_session import PegPlan, peg_plans
from cprim.services.sim.peg_teacher import PegHandParams, PegRun
from cprim.services.sim.robot_peg_state import PegReplay
from cprim.services.sim.robot_teach import TaughtDemonstration
from cprim.services.sim.streaming import StateMessages

logger = logging.getLogger("cprim.sim.robot")


@dataclass(frozen=True)
class PegTaughtDemonstration(TaughtDemonstration):
    """A demonstration the peg robot taught (``start_m``, ``end_m``: the tip's).

    Attributes
    ----------
    start_tilt_deg, end_tilt_deg
        The peg's axis from the goal axis at the start and at the end of the stroke, degrees.
    run
        The recorded demonstration that was replayed.
    """

    start_tilt_deg: float = math.nan
    end_tilt_deg: float = math.nan
    run: PegRun | None = field(default=None, repr=False, compare=False)


class TeachBus(Protocol):
    """What a teaching session publishes on (:class:`~services.sim.robot_bus.RobotBus`)."""

    @property
    def teach_matched(self) -> bool:
        """Whether someone subscribes to the teach events."""

    def put_state(self, messages: StateMessages) -> None:
        """Publish one sample of the state."""

    def put_event(self, payload: bytes) -> None:
        """Publish one teach event (CDR)."""


@dataclass(frozen=True)
class TeachPeriod:
    """What a sample period of the session did.

    Attributes
    ----------
    published
        A replayed sample went out (the robot publishes no state of its own this period).
    skipped
        A demonstration was skipped (its physics failed).
    taught
        The demonstration that ended this period, or ``None``.
    over
        The session is done (the last pause is over).
    """

    published: bool
    skipped: bool
    taught: PegTaughtDemonstration | None
    over: bool


@dataclass(frozen=True)
class _Computed:
    """A plan's physics: the run and the true pose it ended in, or why it failed."""

    run: PegRun | None
    rest: tuple[FloatArray, FloatArray] | None
    error: Exception | None


class PegTeachSession:
    """The programme of a peg teaching session and its computing thread (module docstring).

    Parameters
    ----------
    scene, cell_params
        The robot's scene and cell.
    count, label, seed
        Number of demonstrations, the label of their events, the seed (as
        ``cprim sim demonstrate --count --seed``).
    teacher
        The teacher: fixed parameters (slowed to the peg's speed unless given) or a style.
    sensor
        The robot's sensor: a fixed teacher's demonstrations read with it; a style draws
        its own (with the same rate).
    wait_s, pause_s
        Longest wait for a subscriber of the teach events; pause before, between and after
        the demonstrations; robot seconds.
    hand
        The teacher's grip (defaults if ``None``).

    Raises
    ------
    InvalidArgumentError
        A style's override that does not fit its draw; a sensor rate of the demonstrations
        other than the robot's.
    """

    def __init__(
        self,
        scene: PegScene,
        cell_params: PegCellParams,
        *,
        count: int,
        label: str,
        seed: int,
        teacher: TeacherParams | StyledTeacher | None,
        sensor: SensorParams,
        wait_s: float,
        pause_s: float,
        hand: PegHandParams | None = None,
    ) -> None:
        self.scene = scene
        self.cell_params = cell_params
        self.count = count
        self.label = label
        self.wait_s = wait_s
        self.pause_s = pause_s
        self.hand = hand
        styled = isinstance(teacher, StyledTeacher)
        self._plans: list[PegPlan] = list(
            peg_plans(
                scene, count=count, seed=seed, teacher=teacher, sensor=None if styled else sensor
            )
        )
        for plan in self._plans:
            rate = (plan.sensor or SensorParams()).rate_hz
            if rate != sensor.rate_hz:
                raise InvalidArgumentError(
                    f"invalid sensor parameter rate_hz={rate}: the teacher's sensor must "
                    f"sample at the robot's {sensor.rate_hz:g} Hz"
                )
        self._computed: list[_Computed | None] = [None] * count
        self._lock = threading.Lock()
        self._closing = threading.Event()
        self._thread: threading.Thread | None = None
        self.next_index = 0
        self.replay: PegReplay | None = None
        self.rest: tuple[FloatArray, FloatArray] | None = None
        self.start_stamp_ns = 0
        self._subscribed_at_s: float | None = None
        self._resume_at_s = math.inf

    # -- the computing thread -----------------------------------------------------------

    def start(self) -> None:
        """Begin computing the demonstrations' physics on a thread of its own."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._compute, name="cprim-sim-peg-teach")
            self._thread.start()

    def close(self, timeout_s: float = 60.0) -> None:
        """Stop computing after the demonstration under way and wait for the thread."""
        self._closing.set()
        if self._thread is not None:
            self._thread.join(timeout=timeout_s)
            if self._thread.is_alive():
                logger.warning("sim robot: the teaching thread did not stop in %g s", timeout_s)
            self._thread = None

    def _compute(self) -> None:
        cell = PegCell(self.scene, self.cell_params)
        for plan in self._plans:
            if self._closing.is_set():
                return
            try:
                run = plan.demonstrate(cell, hand=self.hand, source=f"sim robot, {self.label}")
                result = _Computed(run, (cell.tip_m.copy(), cell.orientation_xyzw), None)
            except Exception as exc:  # noqa: BLE001 - for the loop: a ServiceError skips, else fails
                result = _Computed(None, None, exc)
            with self._lock:
                self._computed[plan.index] = result

    def computed(self) -> int:
        """How many demonstrations' physics is computed (or failed) so far."""
        with self._lock:
            return sum(item is not None for item in self._computed)

    def _result(self, index: int) -> _Computed | None:
        with self._lock:
            return self._computed[index]

    # -- the programme (the loop's thread) ----------------------------------------------

    def due(self, now_s: float, subscribed: bool) -> bool:
        """Whether the next demonstration begins now (robot time ``now_s``)."""
        if self.replay is not None or self.next_index >= self.count:
            return False
        if self._subscribed_at_s is None:
            if not (subscribed or now_s >= self.wait_s):
                return False
            self._subscribed_at_s = now_s
            self._resume_at_s = now_s + self.pause_s
        return now_s >= self._resume_at_s - 1e-9 and self._result(self.next_index) is not None

    def done(self, now_s: float) -> bool:
        """Whether the last demonstration ended and its pause is over."""
        return self.next_index >= self.count and now_s >= self._resume_at_s - 1e-9

    def begin(self, stamp_ns: int, now_s: float) -> PegReplay | None:
        """Begin the due demonstration's replay; ``None`` if its physics failed (skipped).

        Raises
        ------
        BaseException
            What the computing thread raised, if it is not a :class:`ServiceError`.
        """
        result = self._result(self.next_index)
        assert result is not None
        if result.run is None:
            if not isinstance(result.error, ServiceError):
                raise RuntimeError("the teaching thread failed") from result.error
            logger.error(
                "sim robot: demonstration %d skipped: %s", self.next_index + 1, result.error
            )
            self.next_index += 1
            self._resume_at_s = now_s + self.pause_s
            return None
        self.replay = PegReplay(
            self.next_index, result.run, self.scene.peg.tip_in_tool_m, self.cell_params.frame_id
        )
        self.rest = result.rest
        self.start_stamp_ns = stamp_ns
        return self.replay

    def finish(self, stamp_ns: int, now_s: float) -> PegTaughtDemonstration:
        """Close the replay whose last sample went out stamped ``stamp_ns``."""
        replay = self.replay
        assert replay is not None
        run = replay.run
        end_m = np.asarray(run.end_m, dtype=np.float64)
        taught = PegTaughtDemonstration(
            index=replay.index,
            count=self.count,
            label=self.label,
            end=run.end,
            start_stamp_ns=self.start_stamp_ns,
            stop_stamp_ns=stamp_ns,
            start_m=np.asarray(run.start_m, dtype=np.float64).copy(),
            end_m=end_m.copy(),
            distance_to_goal_m=run.distance_to_goal_m,
            start_tilt_deg=run.start_tilt_deg,
            end_tilt_deg=run.end_tilt_deg,
            run=run,
        )
        self.replay = None
        self.next_index += 1
        self._resume_at_s = now_s + self.pause_s
        return taught

    def period(self, cell: PegCell, bus: TeachBus, stamp_ns: int, now_s: float) -> TeachPeriod:
        """End a sample period of the session at ``stamp_ns`` (robot time ``now_s``).

        Begins the due demonstration (``start`` event), publishes the replay's next sample
        with the cell placed at it, ends a replay whose last sample went out (``stop``
        event; the cell at rest where the recording ended).
        """
        replay, skipped, taught = self.replay, False, None
        if replay is None and self.due(now_s, bus.teach_matched):
            replay = self.begin(stamp_ns, now_s)
            skipped = replay is None
            if replay is not None:
                bus.put_event(self._event(stamp_ns, "start"))
        if replay is not None:
            messages = replay.next_messages(stamp_ns)
            replay.place(cell)
            bus.put_state(messages)
            if replay.finished:
                taught = self.finish(stamp_ns, now_s)
                bus.put_event(self._event(stamp_ns, "stop"))
                if self.rest is not None:
                    cell.reset(*self.rest)
        over = self.replay is None and self.done(now_s)
        return TeachPeriod(replay is not None, skipped, taught, over)

    def _event(self, stamp_ns: int, event: str) -> bytes:
        return serialize_teach_event(stamp_ns, self.cell_params.frame_id, event, self.label)

    def status(self) -> dict[str, object]:
        """The session for ``sim/status``: counts and the replay's progress."""
        replay = self.replay
        return {
            "count": self.count,
            "computed": self.computed(),
            "demonstration": None if replay is None else replay.index + 1,
            "sample": None if replay is None else replay.sample,
            "samples": None if replay is None else replay.samples,
        }


def teach_session(
    params: RobotParams,
    scene: PegScene,
    cell_params: PegCellParams,
    teacher: TeacherParams | StyledTeacher | None,
    sensor: SensorParams,
) -> PegTeachSession | None:
    """The session the robot's parameters ask for (``None`` without ``teach``)."""
    if not params.teach:
        return None
    return PegTeachSession(
        scene,
        cell_params,
        count=params.teach,
        label=params.label or scene.name,
        seed=params.seed,
        teacher=teacher,
        sensor=sensor,
        wait_s=params.teach_wait_s,
        pause_s=params.teach_pause_s,
    )


__all__ = ["PegTaughtDemonstration", "PegTeachSession", "TeachPeriod", "teach_session"]
