"""The teacher of the cell with orientation: a hand pushing a peg, with a person's errors.

The force is the 3-D teacher's (:mod:`services.sim.teacher`, the same
:class:`~services.sim.params.TeacherParams` and schedule: a push wandering around the
desired direction with a bias, and a person's varying push, pauses, tremor, approach and
retreat), applied at the peg's tip, with the hand's translational damping
``c = |push| / speed_m_s``. The torque is the grip (:class:`PegHandParams`): the hand holds
the start orientation with a compliant wrist, ``-k_r theta`` (``theta`` the rotation
vector from the start orientation, base frame; ``k_t`` about the peg's axis) and damping
``c_r``, and it does not push quite through the tip: the push's line passes
``aim_offset_m`` from it (a random direction across the push, per demonstration), a
torque ``offset x push`` that wanders, pauses and trembles with the push. So a turn comes
from the contact (a chamfer, a wall, a plate) against the grip, or from the aim error; the
teacher never means to turn.

The sensor (:mod:`services.sim.peg`) is averaged over each sample period; the pose is the
sensor's (the tool origin), the torque about it. A demonstration ends as in the 3-D cell:
the goal (the tip within ``min(goal_radius_m, SEATED_M)`` of its seated position), a stall
(tip and turn both slow while the hand pushes) or the time limit; then the retreat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy.spatial.transform import Rotation

from cprim.pipeline.synthetic.hand import drift_walk_n
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray
from cprim.services.robotbus import pose_law
from cprim.services.sim.params import SensorParams, TeacherParams
from cprim.services.sim.peg import PegCell
from cprim.services.sim.peg_scenes import PegStart
from cprim.services.sim.sensor import add_noise, mean_force_n, steps_per_sample
from cprim.services.sim.teacher import DemonstrationEnd, DemonstrationRun, _hand

#: The tip is seated when it is this close to its seated position, metres.
SEATED_M = 0.001


class PegHandParams(BaseModel):
    """The teacher's grip and the sensor's torque and orientation noise.

    Attributes
    ----------
    hold_stiffness_nm_rad
        Stiffness of the grip about the start orientation, N m/rad: a relaxed wrist. A
        chamfer's contact torque (0.02-0.05 N m) must overcome it to straighten a peg.
    twist_stiffness_nm_rad
        Stiffness of the grip about the peg's own axis, N m/rad: a forearm twists more
        easily than a wrist bends (a square peg's chamfer gives 0.02-0.04 N m of yaw torque).
    angular_damping_nms_rad
        The grip's damping of the turn, N m s/rad.
    aim_offset_m
        The push's line passes this far from the tip, metres (0.5 mm: 3.5 mN m at 7 N).
    stall_rate_deg_s
        A stall also needs the peg to turn slower than this, degrees per second.
    torque_noise_nm
        White noise of the torque reading per axis, N m.
    angle_noise_rad
        White noise of the orientation per axis (a rotation vector), radians.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    hold_stiffness_nm_rad: float = Field(0.3, ge=0.0, le=100.0, allow_inf_nan=False)
    twist_stiffness_nm_rad: float = Field(0.15, ge=0.0, le=100.0, allow_inf_nan=False)
    angular_damping_nms_rad: float = Field(0.03, gt=0.0, le=10.0, allow_inf_nan=False)
    aim_offset_m: float = Field(0.0005, ge=0.0, le=0.01, allow_inf_nan=False)
    stall_rate_deg_s: float = Field(1.0, ge=0.0, allow_inf_nan=False)
    torque_noise_nm: float = Field(0.002, ge=0.0, le=1.0, allow_inf_nan=False)
    angle_noise_rad: float = Field(5e-4, ge=0.0, le=0.1, allow_inf_nan=False)


@dataclass(frozen=True)
class PegRun(DemonstrationRun):
    """A demonstration of the cell with orientation (positions are the tip's).

    Attributes
    ----------
    start_tilt_deg, end_tilt_deg
        The peg's axis from the goal axis at the start and the end of the stroke, degrees.
    end_yaw_deg
        The square peg's yaw error at the end (0 for a round peg), degrees.
    reference_point_m
        Shape (3,): the tip in the tool frame (learn with it), metres.
    """

    start_tilt_deg: float = math.nan
    end_tilt_deg: float = math.nan
    end_yaw_deg: float = math.nan
    reference_point_m: FloatArray | None = None


def _across(direction: FloatArray, rng: np.random.Generator) -> FloatArray:
    helper = np.array([1.0, 0.0, 0.0]) if abs(direction[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(direction, helper)
    u /= np.linalg.norm(u)
    w = np.cross(direction, u)
    angle = rng.uniform(0.0, 2.0 * math.pi)
    return np.asarray(math.cos(angle) * u + math.sin(angle) * w, dtype=np.float64)


def demonstrate_peg(  # noqa: PLR0915 - one loop over the phases, its state kept local
    cell: PegCell,
    start: PegStart,
    rng: np.random.Generator,
    *,
    teacher: TeacherParams | None = None,
    sensor: SensorParams | None = None,
    hand: PegHandParams | None = None,
    source: str = "sim-peg",
) -> PegRun:
    """Give one demonstration in the cell's scene from a start (tip above the work, xyzw).

    Parameters
    ----------
    cell
        The cell.
    start
        The tip above the workpiece and the orientation; the peg is lowered onto it
        (:meth:`PegCell.lowered`).
    rng
        Every random draw: the push's schedule, the aim offset, then the sensor noise.
    teacher, sensor, hand
        The push, the sensor, the grip (defaults if ``None``).
    source
        The demonstration's ``source``.

    Raises
    ------
    SimulationError
        The start is inside the work or above nothing, or the physics diverged.
    InvalidParameterError
        The sensor rate does not fit the time step.
    """
    teacher = teacher or TeacherParams()
    sensor = sensor or SensorParams()
    hand = hand or PegHandParams()
    scene = cell.scene
    rate = sensor.rate_hz
    per_sample = steps_per_sample(rate, cell.timestep_s)
    stroke_samples = math.floor((teacher.max_duration_s or scene.duration_s) * rate + 1e-9) + 1
    pusher = _hand(teacher, rate)
    samples = stroke_samples + pusher.retreat_samples()
    schedule = pusher.schedule(scene.push_direction, np.arange(samples) / rate, rng)
    offset = hand.aim_offset_m * _across(schedule.direction[0], rng)
    pushes, lifts = schedule.forces_n(), schedule.forces_n(-1.0)
    start_tip = cell.lowered(start[0], start[1])
    q0 = np.asarray(start[1], dtype=np.float64)
    q0_inv = pose_law.conjugate(q0) / float(np.linalg.norm(q0))
    cell.reset(start_tip - teacher.approach_m * schedule.direction[0], q0)
    goal_radius = min(teacher.goal_radius_m, SEATED_M)
    stall_samples = math.ceil(teacher.stall_time_s * rate - 1e-9)
    stall_rate = math.radians(hand.stall_rate_deg_s)
    times, positions, quats, forces, torques = [], [], [], [], []

    def take(force_sum: FloatArray, torque_sum: FloatArray, steps: int) -> None:
        times.append(cell.time_s)
        positions.append(cell.sensor_m)
        quats.append(cell.orientation_xyzw)
        if steps:
            forces.append(force_sum / steps)
            torques.append(torque_sum / steps)
        else:
            force, torque = cell.sensor_wrench()
            forces.append(force.copy())
            torques.append(torque.copy())

    take(np.zeros(3), np.zeros(3), 0)
    end: DemonstrationEnd | None = None
    end_tip: FloatArray | None = None
    end_quat = q0
    slow_for = 0
    for index in range(samples - 1):
        push = (pushes if end is None else lifts)[index]
        aim = np.cross(offset, push)
        cell.set_damping(float(schedule.damping_n_s_m[index]), hand.angular_damping_nms_rad)
        force_sum, torque_sum = np.zeros(3), np.zeros(3)
        for _ in range(per_sample):
            turn = pose_law.log(pose_law.multiply(cell.orientation_xyzw, q0_inv))
            axis = cell.axis
            twist = float(turn @ axis) * axis
            grip = hand.hold_stiffness_nm_rad * (turn - twist) + hand.twist_stiffness_nm_rad * twist
            cell.apply_wrench(push, aim - grip)
            cell.step()
            force, torque = cell.sensor_wrench()
            force_sum += force
            torque_sum += torque
        take(force_sum, torque_sum, per_sample)
        if end is not None:
            assert end_tip is not None
            if float(np.linalg.norm(cell.tip_m - end_tip)) >= teacher.retreat_m:
                break
            continue
        slow = (
            float(np.linalg.norm(cell.velocity_m_s)) < teacher.stall_speed_m_s
            and float(np.linalg.norm(cell.angular_velocity_rad_s)) < stall_rate
        )
        slow_for = slow_for + 1 if slow and not schedule.paused[index] else 0
        if scene.goal_distance_m(cell.tip_m) < goal_radius:
            end = DemonstrationEnd.GOAL
        elif slow_for >= stall_samples:
            end = DemonstrationEnd.STALL
        elif index + 1 >= stroke_samples - 1:
            end = DemonstrationEnd.TIME
        if end is not None:
            end_tip, end_quat = cell.tip_m.copy(), cell.orientation_xyzw
            if teacher.retreat_m <= 0.0:
                break
    cell.check()
    if end is None:
        end = DemonstrationEnd.TIME
    if end_tip is None:
        end_tip, end_quat = cell.tip_m.copy(), cell.orientation_xyzw
    count = len(times)
    position, force_n = add_noise(sensor, np.array(positions), np.array(forces), rng)
    force_n += drift_walk_n(count, rate, sensor.force_drift_n, rng)
    torque_n = np.array(torques) + rng.normal(0.0, hand.torque_noise_nm, (count, 3))
    jitter = Rotation.from_rotvec(rng.normal(0.0, hand.angle_noise_rad, (count, 3)))
    orientation = (jitter * Rotation.from_quat(np.array(quats))).as_quat()
    t_ns = np.round(np.array(times) * 1e9).astype(np.int64)
    t_ns -= t_ns[0]
    demo = Demonstration(
        frame_id=cell.params.frame_id,
        source=source,
        pose_t_ns=t_ns,
        position_m=position,
        orientation_xyzw=orientation,
        wrench_t_ns=t_ns.copy(),
        force_n=force_n,
        torque_nm=torque_n,
    )
    return PegRun(
        demonstration=demo,
        start_m=start_tip,
        end_m=end_tip,
        end=end,
        distance_to_goal_m=scene.goal_distance_m(end_tip),
        travel_m=float(np.linalg.norm(end_tip - start_tip)),
        mean_force_n=mean_force_n(demo.force_n),
        duration_s=float(demo.duration_s),
        start_tilt_deg=scene.tilt_deg(q0),
        end_tilt_deg=scene.tilt_deg(end_quat),
        end_yaw_deg=scene.yaw_error_deg(end_quat),
        reference_point_m=scene.peg.tip_in_tool_m,
    )
