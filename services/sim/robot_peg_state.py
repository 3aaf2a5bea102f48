"""The peg robot's state stream, its replay of a demonstration, and its reset requests.

:class:`PegSensorStream` is :class:`~services.sim.streaming.SensorStream` for the cell with
orientation, the same readings as a peg demonstration (:mod:`services.sim.peg_teacher`):
``ft_sensor/wrench`` the mean of :meth:`~services.sim.peg.PegCell.sensor_wrench` over the
physics steps since the previous sample (the environment's wrench on the peg, base frame,
the torque about the sensor, i.e. the tool origin) plus white noise (the sensor's force
noise, :attr:`PegHandParams.torque_noise_nm`); ``tcp_pose`` the tool origin (the sensor,
:attr:`~services.sim.peg_scenes.PegShape.length_m` above the tip) and the peg's orientation
(the tool frame: z along the peg), with the position noise and
:attr:`PegHandParams.angle_noise_rad` of orientation noise. While the robot teaches
(:mod:`services.sim.robot_peg_teach`), :class:`PegReplay` gives the state instead: a
recorded demonstration's samples, one per period, as recorded.

:func:`parse_peg_reset` reads a ``sim/reset`` payload of the peg robot, exactly one of::

    {"start_m": [x, y, z], "orientation_xyzw": [x, y, z, w]}   the tip above the work
                                                              (orientation optional:
                                                              upright, the goal axis)
    {"random": {"count": N, "seed": S, "index": i}}           start i of the scene's
                                                              random starts (offset, tilt)

optionally with ``"scene"`` (another peg scene). The peg is lowered straight down onto the
workpiece (:meth:`~services.sim.peg.PegCell.lowered`), by the loop.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, Strict, StrictInt, ValidationError

from cprim.pipeline.logs.ros2 import serialize_pose_stamped, serialize_wrench_stamped
from cprim.schemas.arrays import FloatArray
from cprim.services.errors import ServiceError
from cprim.services.robotbus import pose_law
from cprim.services.sim.errors import RequestError
from cprim.services.sim.params import SensorParams
from cprim.services.sim.peg import PegCell, PegCellParams
from cprim.services.sim.peg_scenes import PegScene, build_peg_scene
from cprim.services.sim.peg_teacher import PegHandParams, PegRun
from cprim.services.sim.robot_services import MAX_RANDOM_COUNT
from cprim.services.sim.sensor import add_noise, steps_per_sample
from cprim.services.sim.streaming import StateMessages

_Coordinate = Annotated[float, Strict(), Field(allow_inf_nan=False)]


class PegSensorStream:
    """Samples the peg as the robot's F/T sensor and pose stream (module docstring).

    Call :meth:`accumulate` after every physics step, :meth:`sample` once per period, and
    :meth:`restart` after the peg was put elsewhere.
    """

    def __init__(
        self,
        cell: PegCell,
        params: SensorParams,
        frame_id: str,
        rng: np.random.Generator,
        hand: PegHandParams | None = None,
    ) -> None:
        self.cell = cell
        self.params = params
        self.hand = hand or PegHandParams()
        self.frame_id = frame_id
        self.steps_per_sample = steps_per_sample(params.rate_hz, cell.timestep_s)
        self._rng = rng
        self._force_sum, self._torque_sum, self._count = np.zeros(3), np.zeros(3), 0

    def attach(self, cell: PegCell) -> None:
        """Read ``cell`` from now on (same time step), starting a new mean."""
        self.cell = cell
        self.restart()

    def restart(self) -> None:
        """Forget the steps since the last sample (the peg was put elsewhere)."""
        self._force_sum[:] = 0.0
        self._torque_sum[:] = 0.0
        self._count = 0

    def accumulate(self) -> None:
        """Add the wrench of the last physics step to the period's mean."""
        force, torque = self.cell.sensor_wrench()
        self._force_sum += force
        self._torque_sum += torque
        self._count += 1

    def sample(self, stamp_ns: int) -> StateMessages:
        """Take one sample (the mean since the last one, with noise) and serialise it."""
        if self._count:
            force, torque = self._force_sum / self._count, self._torque_sum / self._count
        else:
            force, torque = self.cell.sensor_wrench()
        self.restart()
        rng = self._rng
        position, force = add_noise(self.params, self.cell.sensor_m, force, rng)
        torque = torque + rng.normal(0.0, self.hand.torque_noise_nm, 3)
        jitter = pose_law.exp(rng.normal(0.0, self.hand.angle_noise_rad, 3))
        orientation = pose_law.multiply(jitter, self.cell.orientation_xyzw)
        return StateMessages(
            stamp_ns=stamp_ns,
            wrench=serialize_wrench_stamped(stamp_ns, self.frame_id, force, torque),
            pose=serialize_pose_stamped(stamp_ns, self.frame_id, position, orientation),
        )


class PegReplay:
    """The demonstration being replayed: its samples, one per sample period.

    Parameters
    ----------
    index
        Its position in the session, from 0.
    run
        The recorded demonstration (same sample period as the robot's).
    tip_in_tool_m
        Shape (3,): the tip in the tool frame, metres (to place the cell by its tip).
    frame_id
        The base frame's name.
    """

    def __init__(self, index: int, run: PegRun, tip_in_tool_m: FloatArray, frame_id: str) -> None:
        demo = run.demonstration
        assert demo.orientation_xyzw is not None
        assert demo.torque_nm is not None
        self.index = index
        self.run = run
        self.frame_id = frame_id
        self._position_m = demo.position_m
        self._orientation_xyzw = demo.orientation_xyzw
        self._force_n = demo.force_n
        self._torque_nm = demo.torque_nm
        self._period_s = float(demo.pose_t_ns[1] - demo.pose_t_ns[0]) / 1e9
        self._tip_in_tool_m = tip_in_tool_m
        self.sample = 0

    @property
    def samples(self) -> int:
        """How many samples the demonstration has."""
        return len(self._position_m)

    @property
    def finished(self) -> bool:
        """Whether its last sample is published."""
        return self.sample >= self.samples

    def next_messages(self, stamp_ns: int) -> StateMessages:
        """The next sample, serialised with ``stamp_ns``; it becomes the published one."""
        k = self.sample
        self.sample += 1
        return StateMessages(
            stamp_ns=stamp_ns,
            wrench=serialize_wrench_stamped(
                stamp_ns, self.frame_id, self._force_n[k], self._torque_nm[k]
            ),
            pose=serialize_pose_stamped(
                stamp_ns, self.frame_id, self._position_m[k], self._orientation_xyzw[k]
            ),
        )

    def _tip_m(self, k: int) -> FloatArray:
        turned = pose_law.rotate(self._orientation_xyzw[k], self._tip_in_tool_m)
        return np.asarray(self._position_m[k] + turned, dtype=np.float64)

    def place(self, cell: PegCell) -> None:
        """Put the cell at the published sample's pose, moving as the samples do."""
        k = max(self.sample - 1, 0)
        orientation = self._orientation_xyzw[k]
        cell.reset(self._tip_m(k), orientation)
        if k == 0:
            return
        previous = self._orientation_xyzw[k - 1]
        omega = pose_law.log(pose_law.multiply(orientation, pose_law.conjugate(previous)))
        cell.data.qvel[0:3] = (self._tip_m(k) - self._tip_m(k - 1)) / self._period_s
        # A free joint's angular velocity is in the body frame.
        cell.data.qvel[3:6] = pose_law.rotate(pose_law.conjugate(orientation), omega) / (
            self._period_s
        )


class _RandomStart(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    count: StrictInt = Field(ge=1, le=MAX_RANDOM_COUNT)
    seed: StrictInt = Field(ge=0)
    index: StrictInt = Field(ge=0)


class _PegResetBody(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    start_m: tuple[_Coordinate, _Coordinate, _Coordinate] | None = None
    orientation_xyzw: tuple[_Coordinate, _Coordinate, _Coordinate, _Coordinate] | None = None
    random: _RandomStart | None = None
    scene: str | None = None


@dataclass(frozen=True)
class PegResetTarget:
    """Where a reset puts the peg (lowered onto the work by the loop).

    Attributes
    ----------
    scene
        The scene after the reset.
    cell
        A new cell of ``scene`` if the scene changes, else ``None``.
    tip_m, orientation_xyzw
        Shape (3,) and (4,): the tip above the work (metres) and the orientation, base frame.
    """

    scene: PegScene
    cell: PegCell | None
    tip_m: FloatArray
    orientation_xyzw: FloatArray


def _field(loc: tuple[int | str, ...]) -> tuple[str, str]:
    field = ".".join(str(part) for part in loc if isinstance(part, str)) or "payload"
    path = "".join(f"[{part}]" if isinstance(part, int) else f".{part}" for part in loc)
    return field, path.lstrip(".") or "payload"


def upright_xyzw(scene: PegScene) -> FloatArray:
    """The orientation whose tool z is the scene's goal axis (the shortest turn from z)."""
    axis = np.cross([0.0, 0.0, 1.0], scene.goal_axis)
    sine, cosine = float(np.linalg.norm(axis)), float(scene.goal_axis[2])
    if sine < 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return pose_law.exp(axis / sine * float(np.arctan2(sine, cosine)))


def parse_peg_reset(
    payload: bytes | None, scene: PegScene, params: PegCellParams
) -> PegResetTarget:
    """Check a peg reset payload against the current scene (or the one it names).

    Raises
    ------
    RequestError
        Naming the field: not JSON, an unknown key, not exactly one of ``start_m`` and
        ``random``, ``orientation_xyzw`` with ``random`` or not a unit quaternion, an
        index out of range, a scene that is not a peg scene.
    """
    if not payload:
        raise RequestError(
            'payload: empty; expected {"start_m": [x, y, z], "orientation_xyzw": [x, y, z, w]} '
            'or {"random": {"count": N, "seed": S, "index": i}}',
            "payload",
        )
    try:
        body = _PegResetBody.model_validate_json(payload)
    except ValidationError as exc:
        error = exc.errors()[0]
        field, path = _field(tuple(error["loc"]))
        raise RequestError(f"{path}: {error['msg']}", field) from None
    if (body.start_m is None) == (body.random is None):
        raise RequestError("start_m, random: give exactly one of them", "start_m")
    if body.random is not None and body.orientation_xyzw is not None:
        raise RequestError(
            "orientation_xyzw: only with start_m (a random start has its own)", "orientation_xyzw"
        )
    if body.random is not None and body.random.index >= body.random.count:
        raise RequestError(
            f"random.index: {body.random.index} is not below random.count {body.random.count}",
            "random.index",
        )
    target_scene, cell = scene, None
    if body.scene is not None and body.scene != scene.name:
        try:
            target_scene = build_peg_scene(body.scene)
        except ServiceError as exc:
            raise RequestError(
                f"scene: {exc} (this robot runs the cell with orientation)", "scene"
            ) from None
        cell = PegCell(target_scene, params)
    if body.random is not None:
        rng = np.random.default_rng(body.random.seed)
        for _ in range(body.random.index + 1):  # start i depends on the first i + 1 draws
            tip, orientation = target_scene.sample(rng)
    else:
        assert body.start_m is not None
        tip = np.array(body.start_m, dtype=np.float64)
        orientation = upright_xyzw(target_scene)
        if body.orientation_xyzw is not None:
            try:
                orientation = pose_law.unit_quaternion(body.orientation_xyzw, "orientation_xyzw")
            except ValueError as exc:
                raise RequestError(str(exc), "orientation_xyzw") from None
    return PegResetTarget(target_scene, cell, tip, np.asarray(orientation, dtype=np.float64))


__all__ = ["PegReplay", "PegResetTarget", "PegSensorStream", "parse_peg_reset", "upright_xyzw"]
