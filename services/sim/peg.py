"""The cell with orientation: a rigid peg on a free joint, with a wrist F/T sensor.

The MJCF has two bodies. The **hand** (the robot's flange, or the person's grip) is a
free body of small mass whose origin is the peg's tip: the teacher's force acts there and
its torque on it (``xfrc_applied``), and the hand's damping is the free joint's
``dof_damping`` (MuJoCo's Euler integrator applies it implicitly; a free joint's
translational ``qvel`` is the origin's velocity, base frame). The **peg** is welded to the
hand; MuJoCo's ``force`` and ``torque`` sensors on the site ``sensor`` at its top measure
the wrench the hand exerts on the peg through the sensor (in the site's frame, the torque
about the site). Both bodies have ``gravcomp="1"``, so the peg floats; the sensor still
carries the peg's weight (measured: +1.962 N for 0.2 kg at rest), which the reading
removes as a wrist sensor's tool model does.

:meth:`PegCell.sensor_wrench` is the project's convention: the wrench of the environment
on the tool, base frame, the torque about the sensor's origin (the tool origin):
``f = -R f_s - W``, ``tau = -R tau_s - (c - s) x W`` with ``W = -m g z`` the peg's weight at
its centre of mass ``c`` and ``s`` the sensor. At rest it equals the contact forces moved to
the sensor, ``sum f_i`` and ``sum (p_i - s) x f_i`` (:meth:`PegCell.contact_wrench`, tested);
moving, it also holds the peg's inertia (``m a``: 0.02 N at 0.1 m/s^2).
"""

from __future__ import annotations

import math

import mujoco  # type: ignore[import-untyped]
import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field

from cprim.schemas.arrays import FloatArray
from cprim.services.errors import SimulationError
from cprim.services.robotbus import pose_law
from cprim.services.sim.peg_scenes import START_GAP_M, PegScene

GRAVITY_M_S2 = 9.81


class PegCellParams(BaseModel):
    """The cell with orientation.

    Attributes
    ----------
    mu
        Coulomb friction of every peg-workpiece contact (elliptic cone).
    timestep_s
        Physics time step, seconds.
    hand_mass_kg
        Mass of the hand body (the flange), kilograms; small beside the peg's.
    hand_inertia_kg_m2
        Rotational inertia of the hand body about the tip, each axis, kg m^2: a person's
        hand adds almost none (the default); a robot's flange adds its wrist's
        (:mod:`services.sim.peg_backend`).
    solref_s
        Time constant of the contacts (MuJoCo's ``solref``, critically damped), seconds:
        0.004 s sinks the tip 0.05 mm under a 7 N push where the default 0.02 s sinks it
        0.76 mm, more than the hole's clearance; at least twice the time step.
    frame_id
        The base frame's name.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    mu: float = Field(0.25, ge=0.0, le=2.0, allow_inf_nan=False)
    timestep_s: float = Field(0.001, gt=0.0, le=0.005, allow_inf_nan=False)
    hand_mass_kg: float = Field(0.01, gt=0.0, le=1.0, allow_inf_nan=False)
    hand_inertia_kg_m2: float = Field(1e-7, gt=0.0, le=1.0, allow_inf_nan=False)
    solref_s: float = Field(0.004, gt=0.0, le=0.1, allow_inf_nan=False)
    frame_id: str = Field("base", min_length=1)


def peg_cell_xml(scene: PegScene, params: PegCellParams) -> str:
    """The MJCF of the cell: the workpiece, the hand and the peg with its sensors."""
    peg = scene.peg
    inertia = " ".join([f"{params.hand_inertia_kg_m2:.9g}"] * 3)
    return f"""<mujoco model="cprim-peg-{scene.name}">
  <option timestep="{params.timestep_s:.9g}" cone="elliptic" gravity="0 0 {-GRAVITY_M_S2}"/>
  <default>
    <geom condim="3" margin="0" friction="{params.mu:.9g} 0 0" solref="{params.solref_s:.9g} 1"/>
    <default class="scene"><geom rgba="0.6 0.6 0.65 1"/></default>
  </default>
  <worldbody>
    {scene.mjcf()}
    <body name="hand" gravcomp="1">
      <freejoint name="hand"/>
      <inertial pos="0 0 0" mass="{params.hand_mass_kg:.9g}" diaginertia="{inertia}"/>
      <body name="peg" gravcomp="1">
        {peg.mjcf()}
        <site name="sensor" pos="0 0 {peg.length_m:.9g}"/>
      </body>
    </body>
  </worldbody>
  <sensor>
    <force name="force" site="sensor"/>
    <torque name="torque" site="sensor"/>
  </sensor>
</mujoco>
"""


class PegCell:
    """A compiled cell with orientation for one scene (module docstring).

    Attributes
    ----------
    tip_m, velocity_m_s
        Views, shape (3,): the tip (the hand's origin) and its velocity, base frame.
    """

    def __init__(self, scene: PegScene, params: PegCellParams | None = None) -> None:
        self.scene = scene
        self.params = params or PegCellParams()
        self.model = mujoco.MjModel.from_xml_string(peg_cell_xml(scene, self.params))
        self.data = mujoco.MjData(self.model)
        self._hand = self.model.body("hand").id
        self._peg = self.model.body("peg").id
        self._peg_geom = self.model.geom("peg").id
        self._site = self.model.site("sensor").id
        self.tip_m: FloatArray = self.data.qpos[0:3]
        self.velocity_m_s: FloatArray = self.data.qvel[0:3]
        self._weight_n = np.array([0.0, 0.0, -scene.peg.mass_kg * GRAVITY_M_S2])

    @property
    def timestep_s(self) -> float:
        """Physics time step, seconds."""
        return float(self.model.opt.timestep)

    @property
    def time_s(self) -> float:
        """Simulated time since the last reset, seconds."""
        return float(self.data.time)

    @property
    def orientation_xyzw(self) -> FloatArray:
        """The peg's orientation (tool frame in base), unit quaternion x, y, z, w (a copy)."""
        w, x, y, z = self.data.qpos[3:7]
        return np.array([x, y, z, w])

    @property
    def angular_velocity_rad_s(self) -> FloatArray:
        """Angular velocity, base frame, rad/s (a copy)."""
        local = self.data.qvel[3:6]
        return np.asarray(self.data.xmat[self._hand].reshape(3, 3) @ local, dtype=np.float64)

    @property
    def axis(self) -> FloatArray:
        """The peg's axis (tool z, tip to sensor), unit, base frame (a copy)."""
        return np.array(self.data.xmat[self._hand].reshape(3, 3)[:, 2])

    @property
    def sensor_m(self) -> FloatArray:
        """The sensor's origin (the tool origin), base frame, metres (a copy)."""
        return np.array(self.data.site_xpos[self._site])

    def reset(self, tip_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike) -> None:
        """Put the peg at rest: its tip at ``tip_m`` (metres), oriented ``orientation_xyzw``."""
        x, y, z, w = np.asarray(orientation_xyzw, dtype=np.float64).reshape(4)
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[0:3] = np.asarray(tip_m, dtype=np.float64).reshape(3)
        self.data.qpos[3:7] = np.array([w, x, y, z]) / norm
        mujoco.mj_forward(self.model, self.data)

    def lowered(self, tip_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike) -> FloatArray:
        """The tip straight below ``tip_m`` where the peg is :data:`START_GAP_M` above the work.

        Raises
        ------
        SimulationError
            If the peg already penetrates the workpiece there, or nothing is below it.
        """
        above = np.asarray(tip_m, dtype=np.float64).reshape(3)
        self.reset(above, orientation_xyzw)
        gap = min(
            float(mujoco.mj_geomDistance(self.model, self.data, self._peg_geom, geom, 1.0, None))
            for geom in range(self.model.ngeom)
            if geom != self._peg_geom
        )
        if not 0.0 < gap < 1.0:
            raise SimulationError(
                f"scene {self.scene.name!r}: the peg at {np.round(above, 4).tolist()} is "
                f"{gap:.4f} m from the workpiece: no start there"
            )
        tip: FloatArray = above - (gap - START_GAP_M) * np.array([0.0, 0.0, 1.0])
        self.reset(tip, orientation_xyzw)
        return tip

    def apply_wrench(self, force_n: npt.ArrayLike, torque_nm: npt.ArrayLike) -> None:
        """The hand's force at the tip and its torque, base frame, for the following steps."""
        self.data.xfrc_applied[self._hand, 0:3] = force_n
        self.data.xfrc_applied[self._hand, 3:6] = torque_nm

    def set_damping(self, linear_n_s_m: float, angular_nm_s_rad: float) -> None:
        """The hand's viscous damping of the tip's velocity and of the turn."""
        self.model.dof_damping[0:3] = linear_n_s_m
        self.model.dof_damping[3:6] = angular_nm_s_rad

    def step(self, nstep: int = 1) -> None:
        """Advance the physics by ``nstep`` time steps."""
        mujoco.mj_step(self.model, self.data, nstep)

    def sensor_wrench(self) -> tuple[FloatArray, FloatArray]:
        """The compensated F/T reading: force (N) and torque about the sensor (N m), base frame.

        Of the state the last step started from (MuJoCo computes sensors before it
        integrates).
        """
        rotation = self.data.site_xmat[self._site].reshape(3, 3)
        reading = self.data.sensordata
        lever = self.data.xipos[self._peg] - self.data.site_xpos[self._site]
        force = -(rotation @ reading[0:3]) - self._weight_n
        torque = -(rotation @ reading[3:6]) - pose_law.cross(lever, self._weight_n)
        return force, torque

    def contact_wrench(self) -> tuple[FloatArray, FloatArray]:
        """The contact forces on the peg moved to the sensor: ``sum f``, ``sum (p - s) x f``."""
        force, torque = np.zeros(3), np.zeros(3)
        sensor = self.data.site_xpos[self._site]
        local = np.zeros(6)
        for index in range(self.data.ncon):
            contact = self.data.contact[index]
            if self._peg_geom not in (contact.geom1, contact.geom2):
                continue
            mujoco.mj_contactForce(self.model, self.data, index, local)
            on_geom2 = contact.frame.reshape(3, 3).T @ local[0:3]
            on_peg = -on_geom2 if contact.geom1 == self._peg_geom else on_geom2
            force += on_peg
            torque += np.cross(contact.pos - sensor, on_peg)
        return force, torque

    def check(self) -> None:
        """Raise if the physics diverged since the last reset.

        Raises
        ------
        SimulationError
            If MuJoCo reported a bad acceleration, or the state is not finite.
        """
        bad = int(self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
        if bad or not (np.isfinite(self.data.qpos).all() and np.isfinite(self.data.qvel).all()):
            raise SimulationError(
                f"the simulation of scene {self.scene.name!r} diverged at t = "
                f"{self.data.time:.3f} s: reduce the time step or the push"
            )
