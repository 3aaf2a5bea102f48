"""The MuJoCo backend of the executor: runs a controller on the simulated robot cell.

The command is written straight into ``ctrl`` (motors of gear 1 on the three slide
joints) and the measured force is ``qfrc_constraint`` of the joints: the total contact
force of the environment on the tool, base frame, noise-free (the executor's force cap
acts on the true force). The state arrays are views into ``mjData``, so reading the state
allocates nothing.

By default the controller runs every physics step (1 kHz at the default 1 ms step). With
``physics_steps_per_period = n`` it runs every ``n`` steps, holding the force in between —
justified only while the period stays far below the impedance's time constants: the stiff
axis at 500 N/m on 0.5 kg has ``sqrt(k/m)`` = 32 rad/s, so 2 ms (``n = 2``) is 0.06 rad per
period; the default stays at 1 because the loop already runs well above 50x real time.
"""

from __future__ import annotations

import numpy.typing as npt

from schemas.arrays import Vec3
from services.errors import InvalidParameterError
from services.executor.backend import BackendState, Controller, Execution, execute
from services.sim.cell import Cell


class MujocoBackend:
    """A :class:`~services.executor.backend.Backend` on a :class:`~services.sim.cell.Cell`.

    Parameters
    ----------
    cell
        The cell; the tool should already be placed with :meth:`Cell.reset`.
    physics_steps_per_period
        Physics steps per control period (see the module docstring).
    """

    def __init__(self, cell: Cell, *, physics_steps_per_period: int = 1) -> None:
        if physics_steps_per_period < 1:
            raise InvalidParameterError(
                f"invalid backend parameter physics_steps_per_period={physics_steps_per_period}:"
                " must be at least 1"
            )
        self.cell = cell
        self._nstep = physics_steps_per_period
        self._state = BackendState(
            cell.time_s, cell.position_m, cell.velocity_m_s, cell.contact_force_n
        )
        self._data = cell.data
        self._ctrl = cell.force_command_n
        self._step = cell.step

    @property
    def mass_kg(self) -> float:
        """Mass of the tool, kilograms."""
        return self.cell.mass_kg

    @property
    def period_s(self) -> float:
        """Control period, seconds."""
        return self.cell.timestep_s * self._nstep

    def read_state(self) -> BackendState:
        """The state; its arrays are views into the cell's ``mjData``."""
        state = self._state
        state.time_s = self._data.time
        return state

    def command(self, force_n: Vec3) -> None:
        """Write the force into ``ctrl``."""
        self._ctrl[:] = force_n

    def step(self) -> None:
        """Advance one control period."""
        self._step(self._nstep)


def run_on_cell(
    backend: MujocoBackend,
    controller: Controller,
    start_m: npt.ArrayLike,
    *,
    trace_period_s: float | None = None,
) -> Execution:
    """Put the tool at rest at ``start_m`` and run ``controller`` on the cell until it stops.

    Parameters
    ----------
    backend
        The backend of the cell to run on.
    controller
        The control law (restarted at the start).
    start_m
        Shape (3,): the tool centre to start from, metres, base frame (not checked here:
        see :meth:`services.sim.scene.Scene.check_tool_centre`).
    trace_period_s
        Sample the motion at this period into the execution's trace; ``None`` for none.

    Raises
    ------
    SimulationError
        If the physics diverged during the run.
    """
    backend.cell.reset(start_m)
    run = execute(backend, controller, trace_period_s=trace_period_s)
    backend.cell.check()
    return run
