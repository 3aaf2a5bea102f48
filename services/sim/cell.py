"""The robot cell: a MuJoCo model of a spherical tool on three slide joints in a scene.

The tool is a sphere on three slide joints along the base frame's x, y and z (a free joint
rolls and the friction reading collapses), with ``gravcomp="1"`` and motors of gear 1 on
the joints, so ``ctrl`` is the force on the tool in newtons, base frame. Contacts use the
elliptic friction cone (Coulomb's model exactly), the default ``solref`` and margin 0
(docs/architecture.md#the-simulated-cell). With the joints on the base axes and the body at the
origin, ``qpos`` is the tool centre, ``qvel`` its velocity and ``qfrc_constraint`` the total
contact force of the environment on the tool (the sum of ``mj_contactForce`` over the
contacts, about 100x cheaper).

:class:`Cell` exposes these as numpy views into ``mjData`` (valid for the cell's life;
copy them to keep a value), plus ``reset``, ``step`` and ``apply_force``.
"""

from __future__ import annotations

import math

import mujoco  # type: ignore[import-untyped]
import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray
from cprim.services.errors import SimulationError
from cprim.services.sim.params import CellParams
from cprim.services.sim.scene import Scene


def cell_xml(scene: Scene, params: CellParams) -> str:
    """The MJCF of the cell: the scene's plates and the tool, as an XML string."""
    geoms = "\n    ".join(plate.mjcf(f"plate{i}") for i, plate in enumerate(scene.plates))
    friction = f"{params.mu:.9g} 0 0"
    return f"""<mujoco model="cprim-cell-{scene.name}">
  <option timestep="{params.timestep_s:.9g}" cone="elliptic"/>
  <default>
    <geom condim="3" margin="0" friction="{friction}"/>
    <default class="scene">
      <geom rgba="0.6 0.6 0.65 1"/>
    </default>
  </default>
  <worldbody>
    {geoms}
    <body name="tool" pos="0 0 0" gravcomp="1">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <geom name="tool" type="sphere" size="{params.tool_radius_m:.9g}"
            mass="{params.tool_mass_kg:.9g}" rgba="0.9 0.4 0.1 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="fx" joint="x" gear="1"/>
    <motor name="fy" joint="y" gear="1"/>
    <motor name="fz" joint="z" gear="1"/>
  </actuator>
</mujoco>
"""


class Cell:
    """A compiled robot cell for one scene (see the module docstring).

    Parameters
    ----------
    scene
        The scene; its tool radius should be ``params.tool_radius_m``.
    params
        The cell parameters.

    Attributes
    ----------
    model, data
        The MuJoCo model and data.
    position_m, velocity_m_s
        Views, shape (3,): tool centre (m) and velocity (m/s), base frame.
    contact_force_n
        View, shape (3,): force of the environment on the tool, newtons, base frame.
    force_command_n
        View, shape (3,): the force applied to the tool during the next step, newtons.
    """

    def __init__(self, scene: Scene, params: CellParams) -> None:
        self.scene = scene
        self.params = params
        self.model = mujoco.MjModel.from_xml_string(cell_xml(scene, params))
        self.data = mujoco.MjData(self.model)
        self.position_m: FloatArray = self.data.qpos
        self.velocity_m_s: FloatArray = self.data.qvel
        self.contact_force_n: FloatArray = self.data.qfrc_constraint
        self.force_command_n: FloatArray = self.data.ctrl

    @property
    def timestep_s(self) -> float:
        """Physics time step, seconds."""
        return float(self.model.opt.timestep)

    @property
    def mass_kg(self) -> float:
        """Mass of the tool, kilograms."""
        return self.params.tool_mass_kg

    @property
    def time_s(self) -> float:
        """Simulated time since the last reset, seconds."""
        return float(self.data.time)

    def reset(self, position_m: npt.ArrayLike) -> None:
        """Put the tool at rest at ``position_m`` (its centre, metres) with no force applied."""
        position = np.asarray(position_m, dtype=np.float64).reshape(3)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = position
        mujoco.mj_forward(self.model, self.data)

    def apply_force(self, force_n: npt.ArrayLike) -> None:
        """Set the force on the tool for the following steps, newtons, base frame."""
        self.data.ctrl[:] = force_n

    def step(self, nstep: int = 1) -> None:
        """Advance the physics by ``nstep`` time steps."""
        mujoco.mj_step(self.model, self.data, nstep)

    def check(self) -> None:
        """Raise if the physics diverged since the last reset.

        Raises
        ------
        SimulationError
            If MuJoCo reported a bad acceleration, or the state is not finite.
        """
        bad = int(self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
        state = (*self.data.qpos, *self.data.qvel)
        if bad or not all(math.isfinite(v) for v in state):
            raise SimulationError(
                f"the simulation of scene {self.scene.name!r} diverged at t = "
                f"{self.data.time:.3f} s (time step {self.timestep_s:g} s): reduce the time "
                "step, the stiffness or the speed"
            )

    def contacts(self) -> int:
        """Number of active contacts."""
        return int(self.data.ncon)
