"""The simulated robot's teaching session: N scripted demonstrations, in real time.

The same demonstrations as ``cprim sim demonstrate --count N --seed S`` with the scene's
default starts: demonstration ``i`` starts at ``scene.demonstration_starts_m(N)[i]`` and its
push schedule comes from ``default_rng(SeedSequence(S).spawn(N + 1)[i + 1])``, the generator
:func:`services.sim.session.record_demonstrations` gives it (so the true motion is the same;
the robot's sensor noise has its own generator). The teacher is a
:class:`~services.sim.teacher.Lesson`: ``F = push(t) - c v``, ended by the goal, a stall or
the time limit, after a free-space approach and followed by a retreat if the teacher has
them; the ``start`` and ``stop`` events bracket all three. With a person's style
(``cprim sim robot --teacher human``, a :class:`~services.sim.params.StyledTeacher`) each
demonstration draws its own teacher and sensor first from that generator, as
``cprim sim demonstrate --teacher human`` does, and the robot's sensor takes the drawn
offsets (its drift from 0) when the demonstration starts, and its own sensor back after
the session.

:class:`TeachSession` only keeps the programme and its clock (robot seconds): before the
first demonstration it waits until someone subscribes to the teach events (a recorder),
at most ``wait_s``, then pauses ``pause_s``; it pauses ``pause_s`` after each
demonstration, and is done after the pause following the last. The physics loop
(:mod:`services.sim.robot`) resets the tool, runs the lesson and publishes the events.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cprim.schemas.arrays import FloatArray
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import SensorParams, StyledTeacher, TeacherParams
from cprim.services.sim.teacher import DemonstrationEnd, Lesson


@dataclass(frozen=True)
class TaughtDemonstration:
    """One demonstration the robot's teacher gave.

    Attributes
    ----------
    index, count
        Its position in the session (from 0) and the session's length.
    label
        The label of its teach events.
    end
        Why it ended (goal, stall, time).
    start_stamp_ns, stop_stamp_ns
        Stamps of its ``start`` and ``stop`` events, robot clock.
    start_m, end_m
        Shape (3,): true tool centre at the start and at the end of the stroke (before the
        retreat), metres, base frame.
    distance_to_goal_m
        Distance of ``end_m`` to the scene's goal, metres (``nan`` without a goal).
    """

    index: int
    count: int
    label: str
    end: DemonstrationEnd
    start_stamp_ns: int
    stop_stamp_ns: int
    start_m: FloatArray
    end_m: FloatArray
    distance_to_goal_m: float

    @property
    def duration_s(self) -> float:
        """From the start event to the stop event, seconds."""
        return (self.stop_stamp_ns - self.start_stamp_ns) / 1e9


class TeachSession:
    """The programme of a teaching session (module docstring).

    Parameters
    ----------
    starts_m
        Shape (N, 3): the tool centres the demonstrations start from.
    label
        The label of every teach event.
    seed
        Seeds the push schedules (as ``record_demonstrations``).
    teacher
        How the teacher pushes: the same parameters for every demonstration, or a style
        each demonstration draws from.
    rate_hz
        The sensor rate (the push is held over each sample period).
    wait_s, pause_s
        Longest wait for a subscriber of the teach events; pause before, between and after
        the demonstrations; robot seconds.
    """

    def __init__(
        self,
        starts_m: FloatArray,
        *,
        label: str,
        seed: int,
        teacher: TeacherParams | StyledTeacher,
        rate_hz: float,
        wait_s: float,
        pause_s: float,
    ) -> None:
        self.starts_m = np.asarray(starts_m, dtype=np.float64).reshape(-1, 3)
        self.count = len(self.starts_m)
        self.label = label
        self.teacher = teacher
        self.rate_hz = rate_hz
        self.wait_s = wait_s
        self.pause_s = pause_s
        self._seeds = np.random.SeedSequence(seed).spawn(self.count + 1)[1:]
        self.next_index = 0
        self.lesson: Lesson | None = None
        self.sensor: SensorParams | None = None
        self.start_stamp_ns = 0
        self._subscribed_at_s: float | None = None
        self._resume_at_s = math.inf
        self.taught: list[TaughtDemonstration] = []

    def due(self, now_s: float, subscribed: bool) -> bool:
        """Whether the next demonstration begins now (robot time ``now_s``)."""
        if self.lesson is not None or self.next_index >= self.count:
            return False
        if self._subscribed_at_s is None:
            if not (subscribed or now_s >= self.wait_s):
                return False
            self._subscribed_at_s = now_s
            self._resume_at_s = now_s + self.pause_s
        return now_s >= self._resume_at_s - 1e-9

    def done(self, now_s: float) -> bool:
        """Whether the last demonstration ended and its pause is over."""
        return self.next_index >= self.count and now_s >= self._resume_at_s - 1e-9

    def begin(self, cell: Cell, stamp_ns: int) -> Lesson:
        """The next demonstration's lesson; the caller resets the tool to its ``reset_m``.

        With a style, :attr:`sensor` is the demonstration's drawn sensor for the caller to
        take; otherwise ``None``.
        """
        index = self.next_index
        rng = np.random.default_rng(self._seeds[index])
        teacher = self.teacher
        self.sensor = None
        if isinstance(teacher, StyledTeacher):
            teacher, self.sensor = teacher.draw(rng)
        self.lesson = Lesson(cell, self.starts_m[index], rng, teacher=teacher, rate_hz=self.rate_hz)
        self.start_stamp_ns = stamp_ns
        return self.lesson

    def finish(self, end: DemonstrationEnd, stamp_ns: int, now_s: float) -> TaughtDemonstration:
        """Close the running demonstration, ended by ``end`` at ``stamp_ns``."""
        lesson = self.lesson
        assert lesson is not None
        cell = lesson.cell
        end_m = cell.position_m.copy() if lesson.end_m is None else lesson.end_m.copy()
        taught = TaughtDemonstration(
            index=self.next_index,
            count=self.count,
            label=self.label,
            end=end,
            start_stamp_ns=self.start_stamp_ns,
            stop_stamp_ns=stamp_ns,
            start_m=lesson.start_m.copy(),
            end_m=end_m,
            distance_to_goal_m=cell.scene.goal.distance_m(end_m),
        )
        self.taught.append(taught)
        self.lesson = None
        self.next_index += 1
        self._resume_at_s = now_s + self.pause_s
        return taught

    def abort(self, now_s: float) -> None:
        """Give up the running demonstration (the physics diverged); the next follows."""
        self.lesson = None
        self.next_index += 1
        self._resume_at_s = now_s + self.pause_s


__all__ = ["TaughtDemonstration", "TeachSession"]
