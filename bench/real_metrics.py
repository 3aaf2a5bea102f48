"""Numbers behind ``bench.real_recordings``: compensation checks, segments, leave-one-out.

Compensation is judged by how much of the force follows the orientation, seen from the
sensor. The weight of the tool is ``m g_sensor``; two least-squares "apparent masses" say
how strongly a force follows ``g_sensor``:

- ``k_xy``: ``F_xy = k g_xy + offset`` in the sensor's x-y plane (kg). For a reading that
  is weight + bias + a contact force unrelated to the orientation, k = m before
  compensation and 0 after. A contact force that turns with the tool shifts both.
- ``k_torque``: the residual ``T - p_tip x F`` of a point contact at the tool tip leaves
  only the weight's torque ``(c - p_tip) x m g_sensor`` (plus a constant), whatever the
  contact force is; fitting k there is independent of the contact, if the contact is a
  point at the tip.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from cprim.pipeline import analyse
from cprim.pipeline.constraints import project_regions
from cprim.pipeline.errors import PipelineError
from cprim.pipeline.frames import interpolate_rotations, rotations
from cprim.pipeline.geometry import angle_between_deg, vectors_to_angles
from cprim.pipeline.logs.invariants import (
    INVARIANTS_TOOLS,
    InvariantsStreams,
    configuration_of,
    read_demonstration_invariants,
    read_invariants_streams,
)
from cprim.pipeline.segmentation import cut_demonstration, segment_automatic
from cprim.pipeline.windows import make_windows
from cprim.schemas import Demonstration, LearningParams
from cprim.schemas.segmentation import Segment, SegmentationParams
from cprim.schemas.tool import ToolModel

G = 9.81
#: The leave-one-out baseline: directions this far from the learned one, all around it.
OFFSET_DEG = 15.0
_OFFSET_AZIMUTHS = 36


@dataclass(frozen=True)
class Trial:
    """One recording, loaded raw and compensated."""

    path: Path
    kind: str
    name: str
    tool: ToolModel
    streams: InvariantsStreams
    demo: Demonstration
    sensor_from_base: Rotation  # at the wrench times

    @property
    def gravity_sensor(self) -> np.ndarray:
        return np.asarray(self.sensor_from_base.apply([0.0, 0.0, -G]))


def load_trial(path: Path) -> Trial:
    key = configuration_of(path)
    tool = INVARIANTS_TOOLS[key]
    demo = read_demonstration_invariants(path).demonstration
    streams = read_invariants_streams(path)
    tool_at_wrench = interpolate_rotations(
        demo.pose_t_ns, np.asarray(demo.orientation_xyzw), demo.wrench_t_ns
    )
    base_from_sensor = rotations(tool_at_wrench) * rotations(tool.sensor_from_tool_xyzw).inv()
    kind = "peg" if key == "peg" else "contour"
    name = f"{kind} {path.stem.removeprefix('data_demo_')}"
    return Trial(path, kind, name, tool, streams, demo, base_from_sensor.inv())


def apparent_mass_xy(force_sensor: np.ndarray, gravity_sensor: np.ndarray) -> float:
    design = np.zeros((2 * len(force_sensor), 3))
    design[0::2, 0], design[1::2, 0] = gravity_sensor[:, 0], gravity_sensor[:, 1]
    design[0::2, 1], design[1::2, 2] = 1.0, 1.0
    solution = np.linalg.lstsq(design, force_sensor[:, :2].reshape(-1), rcond=None)[0]
    return float(solution[0])


def apparent_mass_torque(
    residual_nm: np.ndarray, gravity_sensor: np.ndarray, lever_m: np.ndarray
) -> float:
    """k in ``residual = k (lever x g) + constant`` over all three axes, kg."""
    regressor = np.cross(lever_m, gravity_sensor)
    design = np.zeros((3 * len(residual_nm), 4))
    design[:, 0] = regressor.reshape(-1)
    for axis in range(3):
        design[axis::3, 1 + axis] = 1.0
    return float(np.linalg.lstsq(design, residual_nm.reshape(-1), rcond=None)[0][0])


@dataclass(frozen=True)
class CompensationRow:
    name: str
    tilt_deg: tuple[float, float]
    mass_kg: float
    k_xy: tuple[float, float]  # before, after
    k_torque: tuple[float, float]
    force_median_n: tuple[float, float]


def compensation_row(trial: Trial) -> CompensationRow:
    gravity = trial.gravity_sensor
    tip = np.asarray(trial.tool.sensor_from_tool_m)
    lever = np.asarray(trial.tool.center_of_gravity_m) - tip
    raw_force, raw_torque = trial.streams.force_sensor_n, trial.streams.torque_sensor_nm
    force_after = np.asarray(trial.sensor_from_base.apply(np.array(trial.demo.force_n)))
    assert trial.demo.torque_nm is not None
    # The compensated torque is about the tip already: it is the residual itself.
    torque_after = np.asarray(trial.sensor_from_base.apply(np.array(trial.demo.torque_nm)))
    tilt = np.degrees(np.arccos(np.clip(-gravity[:, 2] / G, -1.0, 1.0)))
    return CompensationRow(
        name=trial.name,
        tilt_deg=(float(tilt.min()), float(tilt.max())),
        mass_kg=trial.tool.mass_kg,
        k_xy=(apparent_mass_xy(raw_force, gravity), apparent_mass_xy(force_after, gravity)),
        k_torque=(
            apparent_mass_torque(raw_torque - np.cross(tip, raw_force), gravity, lever),
            apparent_mass_torque(torque_after, gravity, lever),
        ),
        force_median_n=(
            float(np.median(np.linalg.norm(raw_force, axis=1))),
            float(np.median(np.linalg.norm(force_after, axis=1))),
        ),
    )


def segments_of(trial: Trial, params: SegmentationParams) -> list[Segment]:
    return segment_automatic(trial.demo, params)


def placement_groups(trials: Sequence[Trial], tolerance_deg: float = 20.0) -> dict[str, str]:
    """Group trials that slid the same way from the same place (greedy, by travel)."""
    groups: list[tuple[np.ndarray, np.ndarray, list[str]]] = []
    for trial in trials:
        start = trial.demo.position_m[0]
        travel = trial.demo.position_m[-1] - start
        for anchor, way, members in groups:
            close = np.linalg.norm(start - anchor) < 0.1
            if close and angle_between_deg(travel, way) < tolerance_deg:
                members.append(trial.name)
                break
        else:
            groups.append((start, travel, [trial.name]))
    return {name: f"P{index + 1}" for index, (_, _, names) in enumerate(groups) for name in names}


@dataclass(frozen=True)
class Fold:
    name: str
    pool: str  # which trials were learned from
    n_windows: int
    n_contain: int
    train_share: float  # share of the training windows holding the learned direction
    n_axes: int
    direction: tuple[float, float, float] | None
    error: str = ""
    offset_share: float = float("nan")  # the same test for directions OFFSET_DEG away

    @property
    def share(self) -> float:
        return self.n_contain / self.n_windows if self.n_windows else float("nan")


def offset_directions(direction: np.ndarray, offset_deg: float = OFFSET_DEG) -> np.ndarray:
    """Unit vectors ``offset_deg`` from ``direction``, evenly around it: (K, 3)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(direction[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(direction, helper)
    u /= np.linalg.norm(u)
    w = np.cross(direction, u)
    phase = np.linspace(0.0, 2.0 * np.pi, _OFFSET_AZIMUTHS, endpoint=False)
    angle = np.radians(offset_deg)
    around = np.cos(phase)[:, None] * u + np.sin(phase)[:, None] * w
    return np.cos(angle) * direction + np.sin(angle) * around


def contact_parts(trial: Trial, segments: Sequence[Segment]) -> list[Demonstration]:
    return [cut_demonstration(trial.demo, s) for s in segments if s.label == "contact"]


def leave_one_out(
    parts: dict[str, list[Demonstration]],
    pools: dict[str, list[str]],
    params: LearningParams,
) -> list[Fold]:
    """For each trial: learn from the other trials of its pool, test on its windows.

    The left-out trial's windows are projected with the learning's own projection rotation
    (``pipeline.constraints.project_regions``) and each polygon is asked whether it holds
    the learned direction (``Polygons.contains``) - the test every training window's polygon
    faced when the consensus was found.
    """
    folds = []
    for pool_name, names in pools.items():
        for name in names:
            train = [d for other in names if other != name for d in parts[other]]
            if not parts[name] or not train:
                folds.append(Fold(name, pool_name, 0, 0, float("nan"), 0, None, "no segments"))
                continue
            try:
                result = analyse(train, params)
            except PipelineError as exc:
                folds.append(Fold(name, pool_name, 0, 0, float("nan"), 0, None, str(exc)[:80]))
                continue
            direction = np.asarray(result.record.direction)
            theta = vectors_to_angles(result.projection_from_base @ direction)
            offsets = vectors_to_angles(
                offset_directions(direction) @ result.projection_from_base.T
            )
            n_windows = n_contain = 0
            offset_hits = 0
            for demo in parts[name]:
                try:
                    windows = make_windows(demo, params)
                except PipelineError:
                    continue
                polygons = project_regions(
                    windows.direction,
                    windows.force_n,
                    windows.free_space,
                    result.projection_from_base,
                    params,
                )
                inside = polygons.contains(theta)
                n_windows += len(inside)
                n_contain += int(inside.sum())
                offset_hits += sum(int(polygons.contains(point).sum()) for point in offsets)
            folds.append(
                Fold(
                    name=name,
                    pool=pool_name,
                    n_windows=n_windows,
                    n_contain=n_contain,
                    train_share=float(result.inliers.mean()),
                    n_axes=len(result.record.compliant_axes),
                    direction=(float(direction[0]), float(direction[1]), float(direction[2])),
                    offset_share=offset_hits / (n_windows * len(offsets)) if n_windows else np.nan,
                )
            )
    return folds
