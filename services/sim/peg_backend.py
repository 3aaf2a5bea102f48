"""The cell with orientation as a 6-D executor backend: a controller drives the peg in-process.

:class:`PegBackend` implements the executor's 6-D protocols
(:class:`services.executor.backend6d.Backend6D` and ``CellBackend6D``) structurally, as
:class:`services.sim.backend.MujocoBackend` does the 3-D ones: the sim never imports the
executor; :mod:`services.cell_run` puts the two together.

- **State**: the tool origin (the F/T sensor's site, :attr:`PegCell.sensor_m`), the peg's
  orientation, the origin's velocity ``v_tip + omega x (s - tip)``, the angular velocity,
  and the measurement: :meth:`PegCell.sensor_wrench`, the compensated reading, the torque
  about the sensor (the executor refers it to the record's reference point).
- **Command** ``(F, tau_o)``, the torque about the tool origin: applied on the hand at the
  tip (its centre of mass, where MuJoCo's ``xfrc_applied`` acts) as ``F`` and
  ``tau_o + (s - tip) x F``. The hand's own damping is off: the law's damping is all.
- **The robot's hand**: the 3-D cell's tool mass (:data:`ROBOT_HAND_MASS_KG` plus the
  peg's 0.2 kg = 0.5 kg) and a wrist's rotational inertia, :data:`ROBOT_HAND_INERTIA_KG_M2`
  about each axis at the tip. A person's hand adds almost none (the teacher's cell), but
  then the peg alone is 2.5e-6 kg m^2 about its own axis, and no explicit 1 kHz loop can
  apply a rotational damping of 0.2 N m s/rad to it (``d dt / I`` = 80, the executor's
  check refuses above 1): a robot's flange and wrist carry far more. 2e-3 kg m^2 is the
  inertia the record's default rotational gains are set for (docs/algorithm.md,
  rotational execution parameters: damping ratio 0.7 with 10 N m/rad).
- **Starts and goal**: a start is placed :data:`~services.sim.peg_scenes.START_GAP_M` above
  the work straight below where it was given (:meth:`PegCell.lowered`); the goal is the
  seated tip (:meth:`PegScene.goal_distance_m`) and the goal axis, for the square peg also
  its yaw (:meth:`angle_to_goal_deg`).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation

from cprim.schemas.arrays import FloatArray
from cprim.services.errors import InvalidArgumentError
from cprim.services.robotbus import pose_law
from cprim.services.sim.peg import PegCell, PegCellParams
from cprim.services.sim.peg_scenes import PegScene, build_peg_scene

#: The robot's flange without the peg, kilograms (with the 0.2 kg peg: the 3-D tool's 0.5 kg).
ROBOT_HAND_MASS_KG = 0.3
#: The robot's wrist inertia at the tip, each axis, kg m^2 (module docstring).
ROBOT_HAND_INERTIA_KG_M2 = 2e-3
#: A pose: position (3,) metres and orientation (4,) ``(x, y, z, w)``.
Pose = tuple[FloatArray, FloatArray]


def robot_cell_params(params: PegCellParams | None = None) -> PegCellParams:
    """``params`` (or the defaults) with the robot's hand (module docstring)."""
    params = params or PegCellParams()
    return params.model_copy(
        update={
            "hand_mass_kg": ROBOT_HAND_MASS_KG,
            "hand_inertia_kg_m2": ROBOT_HAND_INERTIA_KG_M2,
        }
    )


class PegState:
    """The tool origin's measured state (the executor's ``Backend6DState``), base frame."""

    __slots__ = (
        "angular_velocity_rad_s",
        "force_n",
        "orientation_xyzw",
        "position_m",
        "time_s",
        "torque_nm",
        "velocity_m_s",
    )

    def __init__(self) -> None:
        self.time_s = 0.0
        self.position_m: FloatArray = np.zeros(3)
        self.orientation_xyzw: FloatArray = np.array([0.0, 0.0, 0.0, 1.0])
        self.velocity_m_s: FloatArray = np.zeros(3)
        self.angular_velocity_rad_s: FloatArray = np.zeros(3)
        self.force_n: FloatArray = np.zeros(3)
        self.torque_nm: FloatArray = np.zeros(3)


class PegBackend:
    """The executor's 6-D backend on a :class:`~services.sim.peg.PegCell` (module docstring).

    Parameters
    ----------
    cell
        The cell, built with a robot's hand (:func:`robot_cell_params`) for the record
        checks to pass.
    """

    def __init__(self, cell: PegCell) -> None:
        self.cell = cell
        self._scene: PegScene = cell.scene
        self._length_m = cell.scene.peg.length_m
        cell.set_damping(0.0, 0.0)
        peg = cell.model.body("peg").id
        hand = cell.model.body("hand").id
        self._mass_kg = float(cell.model.body_mass[peg] + cell.model.body_mass[hand])
        self._inertia = float(
            cell.model.body_inertia[hand].min() + cell.model.body_inertia[peg].min()
        )
        self._state = PegState()

    @property
    def mass_kg(self) -> float:
        """Mass of the hand and the peg, kilograms."""
        return self._mass_kg

    @property
    def inertia_kg_m2(self) -> float:
        """A lower bound of the rotational inertia about the tip, kg m^2 (the smallest axes)."""
        return self._inertia

    @property
    def period_s(self) -> float:
        """Control period: one physics step, seconds."""
        return self.cell.timestep_s

    @property
    def frame_id(self) -> str:
        """The cell's base frame."""
        return self.cell.params.frame_id

    @property
    def scene(self) -> str:
        """The scene's name."""
        return self._scene.name

    @property
    def has_goal(self) -> bool:
        """Whether the scene has a seated position (the holes; not the tilted plate)."""
        return self._scene.goal_tip_m is not None

    def read_state(self) -> PegState:
        """The tool origin's state (fresh arrays each call)."""
        cell, state = self.cell, self._state
        omega = cell.angular_velocity_rad_s
        sensor = cell.sensor_m
        state.time_s = cell.time_s
        state.position_m = sensor
        state.orientation_xyzw = cell.orientation_xyzw
        state.velocity_m_s = cell.velocity_m_s + pose_law.cross(omega, sensor - cell.tip_m)
        state.angular_velocity_rad_s = omega
        state.force_n, state.torque_nm = cell.sensor_wrench()
        return state

    def command(self, force_n: npt.ArrayLike, torque_nm: npt.ArrayLike) -> None:
        """Apply the force and the torque about the tool origin (moved to the tip)."""
        force = np.asarray(force_n, dtype=np.float64)
        lever = self.cell.sensor_m - self.cell.tip_m
        self.cell.apply_wrench(
            force, np.asarray(torque_nm, dtype=np.float64) + pose_law.cross(lever, force)
        )

    def step(self) -> None:
        """Advance one physics step."""
        self.cell.step()

    def tip_of(self, position_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike) -> FloatArray:
        """The tip of the tool origin at that pose, metres."""
        rotation = Rotation.from_quat(np.asarray(orientation_xyzw, dtype=np.float64))
        tip: FloatArray = np.asarray(position_m, dtype=np.float64) + rotation.apply(
            [0.0, 0.0, -self._length_m]
        )
        return tip

    def pose_of_tip(self, tip_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike) -> Pose:
        """The tool-origin pose whose tip is at ``tip_m`` (metres), oriented so."""
        q = np.asarray(orientation_xyzw, dtype=np.float64).reshape(4)
        q = q / np.linalg.norm(q)
        origin = np.asarray(tip_m, dtype=np.float64) + Rotation.from_quat(q).apply(
            [0.0, 0.0, self._length_m]
        )
        return origin, q

    def place(self, tip_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike) -> Pose:
        """The pose at rest on the work below a tip above it (:meth:`PegCell.lowered`).

        Raises
        ------
        SimulationError
            If the peg penetrates the work there, or nothing is below it.
        """
        lowered = self.cell.lowered(tip_m, orientation_xyzw)
        return self.pose_of_tip(lowered, orientation_xyzw)

    def starts(self, poses: list[Pose] | None, *, count: int, seed: int) -> list[Pose]:
        """Tool-origin poses placed on the work: ``poses``, or ``count`` of the scene's draw.

        Raises
        ------
        InvalidArgumentError
            A negative count.
        SimulationError
            If a given pose's peg penetrates the work, or nothing is below it.
        """
        if poses is None:
            if count < 0:
                raise InvalidArgumentError(f"count {count}: must be at least 0")
            rng = np.random.default_rng(seed)
            return [self.place(*self._scene.sample(rng)) for _ in range(count)]
        return [self.place(self.tip_of(p, q), q) for p, q in poses]

    def reset(self, position_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike) -> None:
        """Put the tool origin at rest at that pose (not placed: see :meth:`starts`)."""
        self.cell.reset(self.tip_of(position_m, orientation_xyzw), orientation_xyzw)

    def check(self) -> None:
        """Raise if the physics diverged since the last reset.

        Raises
        ------
        SimulationError
            If it did.
        """
        self.cell.check()

    def distance_to_goal_m(
        self, position_m: npt.ArrayLike, orientation_xyzw: npt.ArrayLike
    ) -> float:
        """Distance of the tip at that pose to its seated position, metres (``nan``: none)."""
        return self._scene.goal_distance_m(self.tip_of(position_m, orientation_xyzw))

    def angle_to_goal_deg(self, orientation_xyzw: npt.ArrayLike) -> float:
        """The peg's axis from the goal axis, degrees (with the square peg's yaw: the larger)."""
        q = np.asarray(orientation_xyzw, dtype=np.float64)
        return max(self._scene.tilt_deg(q), self._scene.yaw_error_deg(q))


def open_peg_backend(scene: PegScene | str, params: PegCellParams | None = None) -> PegBackend:
    """The backend of a new peg cell with a robot's hand in ``scene`` (or its name).

    Raises
    ------
    UnknownSceneError
        If no peg scene has that name.
    """
    built = build_peg_scene(scene) if isinstance(scene, str) else scene
    return PegBackend(PegCell(built, robot_cell_params(params)))


__all__ = [
    "ROBOT_HAND_INERTIA_KG_M2",
    "ROBOT_HAND_MASS_KG",
    "PegBackend",
    "PegState",
    "open_peg_backend",
    "robot_cell_params",
]
