"""The demo's peg lesson: how it is learned (6-D, about the tip) and how its row reads.

The peg robot (``cprim sim robot --scene peg-chamfer --teach 2``) teaches like the others;
the demo asks the API for a version-2 record about the peg's tip with the thresholds of
the peg's size (:func:`learn_options`: the reference point and
:func:`services.sim.peg_session.rotation_params_for`), pulls it with the 6-D law accepted
and runs it on a peg robot over Zenoh from random offset and tilted starts. Its row
(:func:`peg_row`) has the tip's distance to its seated position and the angle to a seated
orientation of each run, and the rotational axes learned.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cprim.schemas import PrimitiveRecord
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.demo.report import Row
from cprim.services.executor.results import RunResult
from cprim.services.sim.peg_scenes import build_peg_scene
from cprim.services.sim.peg_session import rotation_params_for

if TYPE_CHECKING:
    from cprim.services.demo.run import Lesson


def learn_options(scene_name: str) -> dict[str, Any]:
    """The learning request's 6-D options for a peg scene: the tip and its thresholds."""
    scene = build_peg_scene(scene_name)
    tip = tuple(float(v) for v in scene.peg.tip_in_tool_m)
    return {"reference_point_m": tip, "rotation_params": rotation_params_for(scene)}


def peg_row(  # noqa: PLR0917 - one call site, names in order
    lesson: Lesson,
    record: PrimitiveRecord | PrimitiveRecordV2,
    version: int,
    scene_name: str,
    results: list[RunResult],
    reports: int,
) -> Row:
    """The row of a peg lesson's runs (positions: the tip's; angles from the 6-D results)."""
    scene = build_peg_scene(scene_name)
    rotation = record.rotation if isinstance(record, PrimitiveRecordV2) else None
    angles = tuple(float(getattr(result, "angle_to_goal_deg", np.nan)) for result in results)
    goal = scene.goal_tip_m if scene.goal_tip_m is not None else np.full(3, np.nan)
    return Row(
        primitive=lesson.name,
        version=version,
        direction=record.direction,
        axes=len(record.compliant_axes),
        expected_axes=lesson.expected_axes,
        scene=scene_name,
        successes=tuple(result.success for result in results),
        distances_m=tuple(result.distance_to_goal_m for result in results),
        peak_force_n=max((result.peak_force_n for result in results), default=0.0),
        reports=reports,
        starts_m=np.array([result.start_m for result in results]).reshape(-1, 3),
        finals_m=np.array([result.final_m for result in results]).reshape(-1, 3),
        goal_m=np.asarray(goal, dtype=np.float64),
        angles_deg=angles,
        rotational_axes=None if rotation is None else len(rotation.compliant_axes),
    )


__all__ = ["learn_options", "peg_row"]
