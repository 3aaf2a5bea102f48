"""E4 over the whole workpiece: its starts, success by start distance, a direction off.

- :func:`draw_starts`: random starts over the whole workpiece, wider than the scenes' own
  random starts (which leave out the first 3 cm of a funnel and 1.5 cm of a groove): a
  funnel from 1 cm off its axis to the rim at 8 cm at any azimuth, either groove wall from
  1 cm off the line to its top at 5.66 cm (within 2 cm of the middle along the line), each
  with its distance from the funnel's axis or the groove's line: that of the surface point
  the tool touches, in the workpiece's own frame (so a tilted funnel's rim is at 8 cm).
- :func:`band_table`: success per start-distance band (:data:`FUNNEL_BANDS_M`,
  :data:`GROOVE_BANDS_M`; the demonstrations started at 6 and 5 cm, and the learned travel
  bound alone stopped funnel runs short from 7.5 cm out).
- :func:`turned`: a record whose direction (and axes with it) is turned by a given angle,
  the size of a person's teaching error (up to about 6 degrees off the truth).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bench.paper import TableData
from cprim.schemas import PrimitiveRecord
from cprim.schemas.arrays import FloatArray
from cprim.services.sim.plates import Pose, rotation_about
from cprim.services.sim.scene import Scene, envelope_point
from cprim.services.sim.scenes import FUNNEL_RIM_M, GROOVE_SLANT_M, GROOVE_WALL_DEG

#: Band edges of the start distance from a funnel's axis, metres (the last: the rim).
FUNNEL_BANDS_M = (0.01, 0.02, 0.04, 0.06, 0.07, FUNNEL_RIM_M)
#: The top of a groove wall, distance from the groove's line, metres.
GROOVE_TOP_M = GROOVE_SLANT_M * math.cos(math.radians(GROOVE_WALL_DEG))
#: Band edges of the start distance from the groove's line, metres (the last: the top).
GROOVE_BANDS_M = (0.01, 0.02, 0.04, 0.05, GROOVE_TOP_M)
#: The direction error E4 runs with: a person's teaching is up to about 6 degrees off.
DIRECTION_ERROR_DEG = 5.0
#: Azimuths the error points to, degrees; the starts take them in turn.
ERROR_AZIMUTHS_DEG = (0.0, 90.0, 180.0, 270.0)


@dataclass(frozen=True)
class Starts:
    """Random starts of one scene.

    Attributes
    ----------
    tool_centres_m
        Shape (N, 3): the tool centres, base frame, metres.
    distance_m
        Shape (N,): distance of the touched surface point from the funnel's axis or the
        groove's line, the workpiece's own frame, metres.
    """

    tool_centres_m: FloatArray
    distance_m: FloatArray


def is_groove(scene_name: str) -> bool:
    """Whether the scene is a groove (its starts measured from the line, not an axis)."""
    return scene_name.startswith("groove")


def bands_m(scene_name: str) -> tuple[float, ...]:
    """The band edges of the scene's start distances, metres."""
    return GROOVE_BANDS_M if is_groove(scene_name) else FUNNEL_BANDS_M


def draw_starts(scene: Scene, count: int, rng: np.random.Generator) -> Starts:
    """``count`` random starts over the whole workpiece of ``scene`` (module docstring).

    Uniform in the distance from the axis (line), so that every band gets its share.
    """
    rotation = scene.pose.rotation.T
    local_from_base = Pose(rotation, -rotation @ scene.pose.translation_m)
    plates = [plate.placed(local_from_base) for plate in scene.plates]
    edges = bands_m(scene.name)
    centres, distances = [], []
    for _ in range(count):
        distance = float(rng.uniform(edges[0], edges[-1]))
        if is_groove(scene.name):
            x, y = float(rng.uniform(-0.02, 0.02)), float(rng.choice([-1.0, 1.0])) * distance
        else:
            azimuth = float(rng.uniform(0.0, 2.0 * math.pi))
            x, y = distance * math.cos(azimuth), distance * math.sin(azimuth)
        surface = scene.pose.point(envelope_point(plates, x, y))
        centres.append(scene.tool_centre_m(surface))
        distances.append(distance)
    return Starts(np.array(centres).reshape(count, 3), np.array(distances))


def band_counts(
    distance_m: FloatArray, success: np.ndarray, edges_m: Sequence[float]
) -> list[tuple[int, int]]:
    """``(successes, runs)`` per band ``[edges[i], edges[i + 1])`` (the last one closed)."""
    counts = []
    for i, (low, high) in enumerate(itertools.pairwise(edges_m)):
        last = i == len(edges_m) - 2
        inside = (distance_m >= low) & ((distance_m <= high) if last else (distance_m < high))
        counts.append((int(success[inside].sum()), int(inside.sum())))
    return counts


def _band_label(low: float, high: float) -> str:
    return f"{100 * low:.3g}-{100 * high:.3g} cm"


def band_table(
    title: str,
    edges_m: Sequence[float],
    rows: Sequence[tuple[str, str, FloatArray, np.ndarray]],
) -> TableData:
    """Success per start-distance band; ``rows`` are ``(scene, controller, distance, ok)``."""
    header = [
        "scene",
        "controller",
        *(_band_label(lo, hi) for lo, hi in itertools.pairwise(edges_m)),
        "all",
    ]
    body = []
    for scene, controller, distance, success in rows:
        cells = [f"{k}/{n}" for k, n in band_counts(distance, success, edges_m)]
        body.append([scene, controller, *cells, f"{int(success.sum())}/{len(success)}"])
    return TableData(title, header, body)


def worst_band(distance_m: FloatArray, success: np.ndarray, edges_m: Sequence[float]) -> str:
    """The band with the lowest success rate (the nearest of equals), ``"k/n in LO-HI cm"``."""
    counts = [(k, n, i) for i, (k, n) in enumerate(band_counts(distance_m, success, edges_m)) if n]
    if all(k == n for k, n, _ in counts):
        return "every band 100%"
    # Compare k1/n1 < k2/n2 as k1*n2 < k2*n1: integers, no ties broken by rounding.
    worst = counts[0]
    for candidate in counts[1:]:
        if candidate[0] * worst[1] < worst[0] * candidate[1]:
            worst = candidate
    k, n, i = worst
    return f"{k}/{n} in {_band_label(edges_m[i], edges_m[i + 1])}"


def turned(record: PrimitiveRecord, angle_deg: float, azimuth_deg: float) -> PrimitiveRecord:
    """``record`` with its direction and compliant axes turned ``angle_deg`` as one.

    The direction tips towards ``azimuth_deg``, measured about the direction from a fixed
    perpendicular (the base x axis made orthogonal to it, or y if x is too close).
    """
    d = np.asarray(record.direction, dtype=np.float64)
    reference = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    first = reference - (reference @ d) * d
    first /= np.linalg.norm(first)
    azimuth = math.radians(azimuth_deg)
    towards = math.cos(azimuth) * first + math.sin(azimuth) * np.cross(d, first)
    rotation = rotation_about(np.cross(d, towards), math.radians(angle_deg))
    data = record.model_dump()
    data["direction"] = tuple(float(v) for v in rotation @ d)
    data["compliant_axes"] = [
        tuple(float(v) for v in rotation @ np.asarray(axis)) for axis in record.compliant_axes
    ]
    return PrimitiveRecord.model_validate(data)


__all__ = [
    "DIRECTION_ERROR_DEG",
    "ERROR_AZIMUTHS_DEG",
    "FUNNEL_BANDS_M",
    "GROOVE_BANDS_M",
    "GROOVE_TOP_M",
    "Starts",
    "band_counts",
    "band_table",
    "bands_m",
    "draw_starts",
    "turned",
    "worst_band",
]
