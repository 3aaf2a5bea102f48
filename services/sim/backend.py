"""The robot cell as an executor backend: a controller runs on the simulated tool in-process.

:class:`MujocoBackend` implements the executor's backend protocols
(:class:`services.executor.backend.Backend` and ``CellBackend``) structurally: the sim
never imports the executor, the executor never imports the sim; whoever runs a primitive on
the cell puts the two together (:mod:`services.cell_run`, the demo, the benchmarks).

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

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray, Vec3
from cprim.services.errors import InvalidArgumentError
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams
from cprim.services.sim.scene import GoalKind, Scene
from cprim.services.sim.scenes import build_scene


@dataclass
class CellState:
    """The tool's measured state (the executor's ``BackendState``): views into ``mjData``.

    Attributes
    ----------
    time_s
        Simulated time since the last reset, seconds.
    position_m, velocity_m_s
        Shape (3,): tool centre (m) and velocity (m/s), base frame.
    force_n
        Shape (3,): contact force of the environment on the tool, newtons, base frame.
    """

    time_s: float
    position_m: FloatArray
    velocity_m_s: FloatArray
    force_n: FloatArray


class MujocoBackend:
    """The executor's backend on a :class:`~services.sim.cell.Cell` (module docstring).

    Parameters
    ----------
    cell
        The cell; :meth:`reset` places the tool.
    physics_steps_per_period
        Physics steps per control period (see the module docstring).
    """

    def __init__(self, cell: Cell, *, physics_steps_per_period: int = 1) -> None:
        if physics_steps_per_period < 1:
            raise InvalidArgumentError(
                f"invalid backend parameter physics_steps_per_period={physics_steps_per_period}:"
                " must be at least 1"
            )
        self.cell = cell
        self._nstep = physics_steps_per_period
        self._state = CellState(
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

    @property
    def frame_id(self) -> str:
        """The cell's base frame."""
        return self.cell.params.frame_id

    @property
    def scene(self) -> str:
        """The scene's name."""
        return self.cell.scene.name

    @property
    def has_goal(self) -> bool:
        """Whether the scene has a goal (funnels, grooves; not free space or a wall)."""
        return self.cell.scene.goal.kind is not GoalKind.NONE

    def read_state(self) -> CellState:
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

    def starts_m(self, starts_m: npt.ArrayLike | None, *, count: int, seed: int) -> FloatArray:
        """The checked tool centres ``starts_m``, or ``count`` random ones drawn with ``seed``.

        Raises
        ------
        StartOffSurfaceError
            If a given start is not on the scene's surfaces.
        """
        scene = self.cell.scene
        if starts_m is None:
            return scene.random_starts_m(count, np.random.default_rng(seed))
        starts = np.asarray(starts_m, dtype=np.float64).reshape(-1, 3)
        return np.array([scene.check_tool_centre(start) for start in starts]).reshape(-1, 3)

    def reset(self, start_m: npt.ArrayLike) -> None:
        """Put the tool at rest at ``start_m`` (not checked: see :meth:`starts_m`)."""
        self.cell.reset(start_m)

    def check(self) -> None:
        """Raise if the physics diverged since the last reset.

        Raises
        ------
        SimulationError
            If it did.
        """
        self.cell.check()

    def distance_to_goal_m(self, position_m: npt.ArrayLike) -> float:
        """Distance of a tool centre to the scene's goal, metres (``nan`` without a goal)."""
        return self.cell.scene.goal.distance_m(position_m)


def open_backend(
    scene: Scene | str,
    cell_params: CellParams | None = None,
    *,
    physics_steps_per_period: int = 1,
) -> MujocoBackend:
    """The backend of a new cell in ``scene`` (a scene, or its name, built for the tool).

    Raises
    ------
    UnknownSceneError
        If no scene has that name.
    """
    params = cell_params or CellParams()
    if isinstance(scene, str):
        scene = build_scene(scene, params.tool_radius_m)
    return MujocoBackend(Cell(scene, params), physics_steps_per_period=physics_steps_per_period)


__all__ = ["CellState", "MujocoBackend", "open_backend"]
