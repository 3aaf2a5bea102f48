"""Ready-made demonstration sets of the analytic scenes, with their ground truth.

Used by the tests of the learning method and by ``cprim demo``. Every set takes either one
``teacher`` for all its demonstrations or a ``style``
(:class:`~pipeline.synthetic.person.TeachingStyle`, e.g. ``HUMAN``): then each
demonstration draws its own teacher (:meth:`Teacher.from_draw`) from the set's generator,
before the demonstration's own draws.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cprim.pipeline.synthetic.person import TeachingStyle
from cprim.pipeline.synthetic.scenes import Cone, FreeSpace, Scene, VGroove, Wall
from cprim.pipeline.synthetic.teacher import Teacher, demonstrate
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray

#: Straight down: the ground truth of the funnel, the groove and the free-space sets.
DOWN = np.array([0.0, 0.0, -1.0])

#: Sliding along a vertical wall (normal -y, tool on the y < 0 side) in +x while pressing
#: into it: the push is 40 degrees from the motion towards the wall.
WALL_PUSH = np.array([np.cos(np.radians(40.0)), np.sin(np.radians(40.0)), 0.0])

#: Time limit of a stroke to a goal with a drawn teacher, seconds: a person may slide at
#: 1 cm/s on a 45-degree wall (half of it) with pauses, after a 4 cm approach.
STYLE_MAX_DURATION_S = 60.0


def _demonstrate(
    scene: Scene,
    start_m: FloatArray,
    direction: FloatArray,
    rng: np.random.Generator,
    *,
    teacher: Teacher | None,
    style: TeachingStyle | None,
    max_duration_s: float,
    source: str,
) -> Demonstration:
    """One demonstration by ``teacher``, or by a teacher drawn from ``style``."""
    if style is not None:
        if teacher is not None:
            raise ValueError("give a teacher or a style, not both")
        teacher = Teacher.from_draw(style.draw(rng))
    return demonstrate(
        scene,
        start_m,
        direction,
        teacher or Teacher(),
        rng,
        max_duration_s=max_duration_s,
        source=source,
    )


def funnel_set(
    azimuths_deg: Sequence[float],
    seed: int = 0,
    teacher: Teacher | None = None,
    radius_m: float = 0.06,
    style: TeachingStyle | None = None,
) -> list[Demonstration]:
    """Slide down a 45-degree straight funnel from ``radius_m``, one demonstration per azimuth."""
    cone = Cone(slope_deg=45.0)
    rng = np.random.default_rng(seed)
    return [
        _demonstrate(
            cone,
            cone.surface_point_m(radius_m, a),
            DOWN,
            rng,
            teacher=teacher,
            style=style,
            max_duration_s=10.0 if style is None else STYLE_MAX_DURATION_S,
            source=f"funnel-{a:g}deg",
        )
        for a in azimuths_deg
    ]


def groove_set(
    seed: int = 0,
    teacher: Teacher | None = None,
    y_m: float = 0.05,
    style: TeachingStyle | None = None,
) -> list[Demonstration]:
    """Slide down each wall of a 90-degree V-groove (groove line along x) to its bottom."""
    scene = VGroove()
    rng = np.random.default_rng(seed)
    return [
        _demonstrate(
            scene,
            scene.surface_point_m(0.0, y),
            DOWN,
            rng,
            teacher=teacher,
            style=style,
            max_duration_s=10.0 if style is None else STYLE_MAX_DURATION_S,
            source=f"groove-{side}",
        )
        for side, y in (("a", y_m), ("b", -y_m))
    ]


def free_space_set(
    count: int = 2,
    seed: int = 0,
    teacher: Teacher | None = None,
    direction: FloatArray = DOWN,
    style: TeachingStyle | None = None,
) -> list[Demonstration]:
    """Push through free space along ``direction`` for 3 s."""
    rng = np.random.default_rng(seed)
    return [
        _demonstrate(
            FreeSpace(),
            np.zeros(3),
            direction,
            rng,
            teacher=teacher,
            style=style,
            max_duration_s=3.0,
            source=f"free-{i}",
        )
        for i in range(count)
    ]


def wall_slide_set(
    count: int = 2,
    seed: int = 0,
    teacher: Teacher | None = None,
    style: TeachingStyle | None = None,
) -> list[Demonstration]:
    """Slide along a vertical wall in +x while pressing into it (push :data:`WALL_PUSH`)."""
    scene = Wall(point_m=(0.0, 0.0, 0.0), normal=(0.0, -1.0, 0.0))
    rng = np.random.default_rng(seed)
    return [
        _demonstrate(
            scene,
            np.zeros(3),
            WALL_PUSH,
            rng,
            teacher=teacher,
            style=style,
            max_duration_s=3.0,
            source=f"wall-{i}",
        )
        for i in range(count)
    ]
