"""The executor's travel rule: the learned bound, guided progress past it, the hard cap.

Up to the *learned bound* ``travel_m * (1 + travel_margin)`` of net displacement from the
start (the longest demonstration + 25 %) the rule does nothing; the stall rule counts a tool
slower than ``stall_speed_m_s`` as slow. Past it only *guided progress* goes on: the tool's
speed along the direction at least ``stall_speed_m_s`` and, across it, at least
``stall_speed_m_s`` too.

- **Free space ends at the learned bound.** The set-point moves on the line through the
  start, and the tool starts at rest on it, so in free space the law pushes the tool along
  that line and only contact deflects it. A tool moving along the direction with nothing
  deflecting it is in free space, where the learned travel is all we know: the run ends
  there (``travel``). (A stiff axis that pulls a deflected tool back to the line after it
  left the workpiece also moves it across; the hard cap bounds that.)
- **No progress is a stall.** Past the bound the stall rule counts a tool that makes no
  progress along the direction (below ``stall_speed_m_s``) as slow: one that slides off the
  motion, pushes into a wall, or comes to rest at the goal ends by stall after
  ``stall_time_s``, so it settles as any run does.
- **The hard cap** ``travel_m * (1 + contact_travel_margin)`` (twice the learned travel by
  default) ends a run that keeps progressing under contact. In contact the tool moves over
  the workpiece's surfaces, which end at the goal (a funnel's bottom, a groove's line), so
  the workpiece, not the demonstrations, bounds the motion: a start farther out than the
  teacher's (a funnel's rim at 8 cm when the teacher started at 6) needs more travel than
  was shown. The cap assumes that the teacher started at least half-way out on the
  workpiece (the cell's teacher: 6 of the funnel's 8 cm, 5 of the groove's 5.7 cm); a tool
  that leaves the workpiece is in free space, which the learned bound ends at once.

Contact is judged by the motion, not by the force: sliding down a wall the executor presses
only as hard as the damping asks, measured in the cell at 0.75-1.5 N with the reading at 0
for up to 36 ms at a time (the soft contact skips). A record without a stall rule
(``stall_speed_m_s = 0``) cannot tell progress: its learned bound ends the run, as before.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from cprim.schemas import ExecutionParams
from cprim.schemas.arrays import Vec3


class TravelRule:
    """The travel rule of one primitive (module docstring); plain floats, no allocation.

    Parameters
    ----------
    execution
        The record's execution parameters (travel, margins, stall speed).
    direction
        Shape (3,): the unit desired direction, base frame.
    """

    def __init__(self, execution: ExecutionParams, direction: npt.ArrayLike) -> None:
        unit = np.asarray(direction, dtype=np.float64).reshape(3)
        self._unit: Vec3 = (float(unit[0]), float(unit[1]), float(unit[2]))
        self._stall_m_s = execution.stall_speed_m_s
        self._stall2 = execution.stall_speed_m_s**2
        self._bound2 = (execution.travel_m * (1.0 + execution.travel_margin)) ** 2
        cap_margin = max(execution.travel_margin, execution.contact_travel_margin)
        if execution.stall_speed_m_s == 0.0:
            cap_margin = execution.travel_margin
        self._cap2 = (execution.travel_m * (1.0 + cap_margin)) ** 2

    @property
    def bound_m(self) -> float:
        """The learned bound, ``travel_m * (1 + travel_margin)``, metres."""
        return math.sqrt(self._bound2)

    @property
    def cap_m(self) -> float:
        """The hard cap, ``travel_m * (1 + contact_travel_margin)``, metres.

        Never below :attr:`bound_m`; equal to it for a record without a stall rule.
        """
        return math.sqrt(self._cap2)

    def check(self, start_m: Vec3, position_m: Vec3, velocity_m_s: Vec3) -> tuple[bool, bool]:
        """Whether the rule ends the run now, and whether the tool counts as slow.

        Parameters
        ----------
        start_m, position_m, velocity_m_s
            The tool's start and current position (m) and its velocity (m/s), base frame.

        Returns
        -------
        tuple of bool
            ``(ends, slow)``: ``ends`` stops the run with ``travel``; ``slow`` feeds the
            stall rule.
        """
        vx, vy, vz = velocity_m_s
        speed2 = vx * vx + vy * vy + vz * vz
        x0, y0, z0 = start_m
        px, py, pz = position_m
        travel2 = (px - x0) ** 2 + (py - y0) ** 2 + (pz - z0) ** 2
        if travel2 < self._bound2:
            return False, speed2 < self._stall2
        if travel2 >= self._cap2:
            return True, False
        ux, uy, uz = self._unit
        progress_m_s = vx * ux + vy * uy + vz * uz
        slow = progress_m_s < self._stall_m_s
        unguided = not slow and speed2 - progress_m_s * progress_m_s < self._stall2
        return unguided, slow


__all__ = ["TravelRule"]
