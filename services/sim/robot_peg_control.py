"""The peg robot's controller side: version-1 and version-2 commands and the 6-D law.

:class:`PegCommandInbox` is :class:`~services.sim.robot_control.CommandInbox` for the cell
with orientation: on Zenoh's threads it tells the versions apart from the bytes
(:func:`~services.robotbus.messages.command_version`), decodes, checks and keeps the latest
accepted command as a :class:`PoseLaw`. Rejected, counted by kind and logged once per kind:
``bad_payload`` (does not decode), ``wrong_frame`` (not the robot's base frame),
``unstable_gains`` (below).

:class:`PoseLaw` is what the controller applies at every physics step: the bus contract's
``(F, tau) = K (x* - p, log(q* q^-1)) - D (pdot, omega)`` at the point ``p = x_tool + R(q)
p_ref`` (:mod:`services.robotbus.pose_law`), the force applied at the peg's tip (the hand's
origin, its centre of mass) with the torque moved there, ``tau_tip = tau + (p - tip) x F``.
``p``, ``q`` and the twist are the true state: the controller reads its own joints.

- **Version 2** (``ImpedanceCommandV2``): its set-point pose, reference point, ``K``, ``D``.
- **Version 1** (``ImpedanceCommand``, a 3-D executor): the point is the tool origin (the
  ``tcp_pose`` the executor sees), ``K``, ``D`` its 3x3 ones, and the orientation is held
  where it was when the robot began to follow (:data:`HOLD_STIFFNESS_NM_RAD`,
  :data:`HOLD_DAMPING_NMS_RAD`): a version-1 executor knows no rotation, and a robot that
  let the tool turn freely under it would do something that executor never asked for.

**Stability at 1 kHz.** The round peg's inertia about its own axis is 2.6e-6 kg m^2; an
explicit 0.2 N m s/rad damping would need ``d dt / I`` = 77 < 1. So the isotropic part of
the rotational damping, ``d_i = max(0, lambda_min(D_rr))``, is MuJoCo's joint damping of
the free joint's rotation (integrated implicitly by the Euler integrator, a pure couple:
the same about every point), the rest of ``D`` explicitly. Semi-implicit Euler on
``I theta'' = -k theta - d_i theta'`` is stable for ``k dt^2 < 4 I + 2 d_i dt``; the check
keeps the translational rule's factor 4 of margin: with ``S = diag(m^-1/2 (x3),
(I + d_i dt / 2)^-1/2 (x3))`` (``m`` the moving mass, ``I`` the smallest rotational
inertia about the tip) a command is refused when ``|S K S|_2 dt^2 > 1`` or, with ``S'``
of ``m`` and ``I``, ``|S' D_explicit S'|_2 dt > 1`` (spectral norms; for a 3-D command
on the 3-D cell this is its ``|K| dt^2 / m`` and ``|D| dt / m``).
"""

from __future__ import annotations

import copy
import logging
import threading
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from cprim.schemas.arrays import FloatArray
from cprim.schemas.rotation import RotationalExecution
from cprim.services.robotbus import pose_law
from cprim.services.robotbus.errors import BadMessageError
from cprim.services.robotbus.messages import (
    COMMAND_V2,
    CommandMode,
    command_version,
    deserialize_command,
    deserialize_command_v2,
)
from cprim.services.sim.peg import PegCell

logger = logging.getLogger("cprim.sim.robot")

#: The rotational hold of a version-1 command and of a stop: the record's default stiff
#: rotational axes (schemas.rotation.RotationalExecution), N m/rad and N m s/rad.
HOLD_STIFFNESS_NM_RAD = float(RotationalExecution.model_fields["stiffness_nm_rad"].default)
HOLD_DAMPING_NMS_RAD = float(RotationalExecution.model_fields["damping_nms_rad"].default)
#: The translational stop hold (services.sim.robot_control.hold_law's), N/m, critical.
HOLD_STIFFNESS_N_M = 500.0
_UP = np.array([0.0, 0.0, 1.0])


class PoseLaw:
    """The 6-D impedance law of one command, applied at every physics step (module docstring).

    Parameters
    ----------
    mode
        The command's mode (HOLD: the robot's own stop, also counted as holding).
    setpoint_m, setpoint_xyzw
        The point's set-point position (m) and orientation (x, y, z, w), base frame.
    point_in_tool_m
        Shape (3,): the point in the tool frame (origin at the sensor), metres.
    stiffness, damping
        Shape (6, 6): ``K`` and ``D`` about the point, base frame.
    version
        The command's version (1 or 2), for the status.
    """

    def __init__(
        self,
        mode: CommandMode,
        *,
        setpoint_m: npt.ArrayLike,
        setpoint_xyzw: npt.ArrayLike,
        point_in_tool_m: npt.ArrayLike,
        stiffness: FloatArray,
        damping: FloatArray,
        version: int,
        stamp_ns: int = 0,
    ) -> None:
        self.mode = mode
        self.version = version
        self.stamp_ns = stamp_ns
        self.setpoint_m = np.asarray(setpoint_m, dtype=np.float64).reshape(3)
        self.setpoint_xyzw = pose_law.unit_quaternion(setpoint_xyzw, "setpoint_xyzw")
        self.point_in_tool_m = np.asarray(point_in_tool_m, dtype=np.float64).reshape(3)
        self.stiffness = np.asarray(stiffness, dtype=np.float64).reshape(6, 6)
        damping = np.asarray(damping, dtype=np.float64).reshape(6, 6)
        rotational = 0.5 * (damping[3:, 3:] + damping[3:, 3:].T)
        self.implicit_damping_nms_rad = max(0.0, float(np.linalg.eigvalsh(rotational)[0]))
        explicit = damping.copy()
        explicit[3:, 3:] -= self.implicit_damping_nms_rad * np.eye(3)
        self.explicit_damping = explicit

    def holding(self, orientation_xyzw: npt.ArrayLike) -> PoseLaw:
        """The same law with its orientation set-point at ``orientation_xyzw`` (a version-1 one)."""
        law = copy.copy(self)
        law.setpoint_xyzw = pose_law.unit_quaternion(orientation_xyzw, "orientation_xyzw")
        return law

    def run_period(self, cell: PegCell, steps: int, accumulate: Callable[[], None]) -> None:
        """Run ``steps`` physics steps, the wrench recomputed before each, then ``accumulate()``."""
        cell.set_damping(0.0, self.implicit_damping_nms_rad)
        lever = self.point_in_tool_m + cell.scene.peg.length_m * _UP  # tip -> point, tool frame
        k, d = self.stiffness, self.explicit_damping
        error, twist = np.empty(6), np.empty(6)
        for _ in range(steps):
            q = cell.orientation_xyzw
            tip_to_point = pose_law.rotate(q, lever)
            omega = cell.angular_velocity_rad_s
            error[:3] = self.setpoint_m - (cell.tip_m + tip_to_point)
            error[3:] = pose_law.orientation_error(self.setpoint_xyzw, q)
            twist[:3] = cell.velocity_m_s + np.cross(omega, tip_to_point)
            twist[3:] = omega
            wrench = k @ error - d @ twist
            force = wrench[:3]
            cell.apply_wrench(force, wrench[3:] + np.cross(tip_to_point, force))
            cell.step()
            accumulate()


def _block_diag(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    out = np.zeros((6, 6))
    out[:3, :3] = np.asarray(a, dtype=np.float64).reshape(3, 3)
    out[3:, 3:] = np.asarray(b, dtype=np.float64).reshape(3, 3)
    return out


def hold_pose_law(cell: PegCell, stamp_ns: int) -> PoseLaw:
    """The robot's own stop: hold the tool's pose where it is now (a protective stop).

    About the tool origin: ``HOLD_STIFFNESS_N_M`` critically damped for the moving mass, and
    the rotational hold (:data:`HOLD_STIFFNESS_NM_RAD`, :data:`HOLD_DAMPING_NMS_RAD`).
    """
    mass = moving_mass_kg(cell)
    d = 2.0 * float(np.sqrt(HOLD_STIFFNESS_N_M * mass))
    return PoseLaw(
        CommandMode.HOLD,
        setpoint_m=cell.sensor_m,
        setpoint_xyzw=cell.orientation_xyzw,
        point_in_tool_m=np.zeros(3),
        stiffness=_block_diag(HOLD_STIFFNESS_N_M * np.eye(3), HOLD_STIFFNESS_NM_RAD * np.eye(3)),
        damping=_block_diag(d * np.eye(3), HOLD_DAMPING_NMS_RAD * np.eye(3)),
        version=0,
        stamp_ns=stamp_ns,
    )


def moving_mass_kg(cell: PegCell) -> float:
    """The mass the controller moves: the peg and the hand, kilograms."""
    return float(cell.scene.peg.mass_kg + cell.params.hand_mass_kg)


def smallest_inertia_kg_m2(cell: PegCell) -> float:
    """The smallest rotational inertia of the peg and hand about the tip, kg m^2.

    The free joint's rotational block of MuJoCo's mass matrix (about the joint's origin, the
    tip, in the body frame: the same in every orientation).
    """
    import mujoco  # type: ignore[import-untyped]  # noqa: PLC0415 - the cell has it loaded

    matrix = np.zeros((cell.model.nv, cell.model.nv))
    mujoco.mj_forward(cell.model, cell.data)
    mujoco.mj_fullM(cell.model, cell.data, matrix)
    return float(np.linalg.eigvalsh(matrix[3:6, 3:6])[0])


class PegCommandInbox:
    """The latest accepted command of either version, written on Zenoh's threads.

    Parameters
    ----------
    frame_id
        The robot's base frame; commands in another frame are rejected.
    mass_kg, inertia_kg_m2, timestep_s
        Moving mass, smallest inertia about the tip and physics time step (the check).

    Attributes
    ----------
    version
        Number of commands accepted so far (the loop compares it without the lock).
    teaching
        Set by the loop while the teacher holds the peg; commands are then rejected.
    """

    def __init__(
        self, frame_id: str, mass_kg: float, inertia_kg_m2: float, timestep_s: float
    ) -> None:
        self.frame_id = frame_id
        self.mass_kg = mass_kg
        self.inertia_kg_m2 = inertia_kg_m2
        self.timestep_s = timestep_s
        self._lock = threading.Lock()
        self._latest: PoseLaw | None = None
        self._rejected: dict[str, int] = {}
        self.version = 0
        self.teaching = False

    def _decode(self, payload: bytes) -> tuple[str, PoseLaw]:
        if command_version(payload) == COMMAND_V2:
            v2 = deserialize_command_v2(payload)
            law = PoseLaw(
                v2.mode,
                setpoint_m=v2.setpoint_m,
                setpoint_xyzw=v2.setpoint_xyzw,
                point_in_tool_m=v2.reference_point_m,
                stiffness=np.reshape(v2.stiffness, (6, 6)),
                damping=np.reshape(v2.damping, (6, 6)),
                version=COMMAND_V2,
                stamp_ns=v2.stamp_ns,
            )
            return v2.frame_id, law
        v1 = deserialize_command(payload)
        law = PoseLaw(
            v1.mode,
            setpoint_m=v1.setpoint_m,
            setpoint_xyzw=(0.0, 0.0, 0.0, 1.0),  # the held orientation, when taken up
            point_in_tool_m=np.zeros(3),
            stiffness=_block_diag(v1.stiffness_n_m, HOLD_STIFFNESS_NM_RAD * np.eye(3)),
            damping=_block_diag(v1.damping_n_s_m, HOLD_DAMPING_NMS_RAD * np.eye(3)),
            version=1,
            stamp_ns=v1.stamp_ns,
        )
        return v1.frame_id, law

    def unstable(self, law: PoseLaw) -> str | None:
        """Why the controller cannot follow ``law`` stably at its time step, or ``None``."""
        dt, m, inertia = self.timestep_s, self.mass_kg, self.inertia_kg_m2
        effective = inertia + 0.5 * law.implicit_damping_nms_rad * dt
        scale_k = np.array([m] * 3 + [effective] * 3) ** -0.5
        scale_d = np.array([m] * 3 + [inertia] * 3) ** -0.5
        k_step = float(np.linalg.norm(scale_k[:, None] * law.stiffness * scale_k, ord=2)) * dt**2
        d_step = (
            float(np.linalg.norm(scale_d[:, None] * law.explicit_damping * scale_d, ord=2)) * dt
        )
        if k_step > 1.0 or d_step > 1.0:
            return (
                f"mass-normalised |K| dt^2 = {k_step:.3g}, |D| dt = {d_step:.3g} exceed 1 for "
                f"{m:g} kg and {inertia:.3g} kg m^2 at a {1e3 * dt:g} ms step"
            )
        return None

    def receive(self, payload: bytes) -> None:
        """Decode, check and keep one command (a Zenoh callback: never raises, never waits)."""
        try:
            frame_id, law = self._decode(payload)
        except (BadMessageError, ValueError) as exc:
            self._reject("bad_payload", str(exc))
            return
        if frame_id != self.frame_id:
            self._reject(
                "wrong_frame",
                f"command in frame {frame_id!r}, the robot's base frame is {self.frame_id!r}",
            )
            return
        why = self.unstable(law)
        if why is not None:
            self._reject("unstable_gains", why)
            return
        if self.teaching:
            self._reject("teaching", "the simulated teacher holds the peg")
            return
        with self._lock:
            self._latest = law
            self.version += 1

    def _reject(self, kind: str, message: str) -> None:
        with self._lock:
            count = self._rejected.get(kind, 0) + 1
            self._rejected[kind] = count
        if count == 1:
            logger.warning("sim robot: command rejected (%s): %s", kind, message)

    def latest(self) -> tuple[int, PoseLaw | None]:
        """The number of accepted commands and the latest of them."""
        with self._lock:
            return self.version, self._latest

    def rejected(self) -> dict[str, int]:
        """Rejected commands so far, by kind."""
        with self._lock:
            return dict(self._rejected)


__all__ = [
    "HOLD_DAMPING_NMS_RAD",
    "HOLD_STIFFNESS_NM_RAD",
    "HOLD_STIFFNESS_N_M",
    "PegCommandInbox",
    "PoseLaw",
    "hold_pose_law",
    "moving_mass_kg",
    "smallest_inertia_kg_m2",
]
