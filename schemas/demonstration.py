"""One demonstration: a tool-pose stream and a force/torque stream in one base frame."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from cprim.schemas.arrays import UNIT_TOLERANCE, QuatArray, TimeArray, Vec3Array


def _check_increasing(t_ns: np.ndarray, name: str) -> None:
    if t_ns.size < 2:
        raise ValueError(f"{name}: needs at least 2 samples, got {t_ns.size}")
    steps = np.diff(t_ns)
    if (steps <= 0).any():
        index = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ValueError(
            f"{name}: timestamps must increase; sample {index} ({int(t_ns[index])} ns) "
            f"follows {int(t_ns[index - 1])} ns"
        )


class Demonstration(BaseModel):
    """A kinesthetic demonstration in the robot's base frame.

    Attributes
    ----------
    frame_id
        The base frame that positions, orientations and forces are expressed in.
    source
        Where the demonstration came from (file, log id, channel), used in messages.
    pose_t_ns
        Shape (N,), int64: timestamps of the pose samples in nanoseconds, strictly increasing.
    position_m
        Shape (N, 3): tool position in metres.
    orientation_xyzw
        Shape (N, 4) or None: tool orientation as unit quaternions (x, y, z, w).
    wrench_t_ns
        Shape (M,), int64: timestamps of the wrench samples in nanoseconds, strictly increasing.
    force_n
        Shape (M, 3): force the environment exerts on the tool, newtons, base frame
        (gravity-compensated).
    torque_nm
        Shape (M, 3) or None: torque in newton-metres.
    """

    model_config = ConfigDict(frozen=True, arbitrary_types_allowed=True)

    frame_id: str = Field(default="base", min_length=1)
    source: str = ""
    pose_t_ns: TimeArray
    position_m: Vec3Array
    orientation_xyzw: QuatArray | None = None
    wrench_t_ns: TimeArray
    force_n: Vec3Array
    torque_nm: Vec3Array | None = None

    @model_validator(mode="after")
    def _check_streams(self) -> Demonstration:
        _check_increasing(self.pose_t_ns, "pose_t_ns")
        _check_increasing(self.wrench_t_ns, "wrench_t_ns")
        pairs = [
            ("position_m", self.position_m, self.pose_t_ns),
            ("orientation_xyzw", self.orientation_xyzw, self.pose_t_ns),
            ("force_n", self.force_n, self.wrench_t_ns),
            ("torque_nm", self.torque_nm, self.wrench_t_ns),
        ]
        for name, values, stamps in pairs:
            if values is not None and len(values) != len(stamps):
                raise ValueError(f"{name}: {len(values)} samples but {len(stamps)} timestamps")
        if self.orientation_xyzw is not None:
            norms = np.linalg.norm(self.orientation_xyzw, axis=1)
            bad = np.abs(norms - 1.0) > UNIT_TOLERANCE
            if bad.any():
                index = int(np.flatnonzero(bad)[0])
                raise ValueError(
                    f"orientation_xyzw: sample {index} is not a unit quaternion "
                    f"(norm {norms[index]:.6g})"
                )
            unit = self.orientation_xyzw / norms[:, None]
            unit.setflags(write=False)
            object.__setattr__(self, "orientation_xyzw", unit)
        return self

    @property
    def duration_s(self) -> float:
        """Length of the time span both streams cover, seconds (0 if they do not overlap)."""
        start = max(self.pose_t_ns[0], self.wrench_t_ns[0])
        end = min(self.pose_t_ns[-1], self.wrench_t_ns[-1])
        return max(0.0, float(end - start) * 1e-9)
