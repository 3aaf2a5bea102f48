"""A demonstration session in the cell with orientation, as ROS 2 MCAP files.

:func:`record_peg_demonstrations` is :func:`services.sim.session.record_demonstrations`
for the scenes of :data:`services.sim.peg_scenes.PEG_SCENES` (that function hands them
here): the same files (``/<robot>/tcp_pose`` PoseStamped with the orientation,
``/<robot>/ft_sensor/wrench`` WrenchStamped with the torque), the pose the sensor's (the
tool origin) and the torque about it, base frame. Learn them with
:func:`pipeline.learn_6d.learn_6d` and ``reference_point_m = (0, 0, -length)``, the tip
(:attr:`PegRun.reference_point_m`), and :func:`rotation_params_for`.

:func:`peg_plans` is the session's one code path of starts, seeds and teacher draws: the
files here and the peg robot's teaching (:mod:`services.sim.robot_peg_teach`) demonstrate
the same plans.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.schemas.rotation import RotationParams
from cprim.services.sim.params import SensorParams, StyledTeacher, TeacherParams
from cprim.services.sim.peg import PegCell, PegCellParams
from cprim.services.sim.peg_scenes import PegScene, PegStart, build_peg_scene
from cprim.services.sim.peg_teacher import PegHandParams, PegRun, demonstrate_peg

#: The precise teacher's free-space speed in these scenes, m/s: a person inserting a peg
#: goes slowly (at the 3-D cell's 5 cm/s the chamfer's turn is over in one window).
PEG_SPEED_M_S = 0.01
#: The learner's contact torque threshold is its contact force (2 N) at the peg's radius.
CONTACT_FORCE_N = 2.0


def rotation_params_for(scene: PegScene) -> RotationParams:
    """The rotational thresholds for a scene's peg: 2 N at its radius, half for the residual.

    :class:`schemas.rotation.RotationParams` defaults to 2 N at 25 mm (0.05 N m), a
    hand-held tool's radius; a 5-8 mm peg's contacts give 0.01-0.1 N m about its tip.
    """
    threshold = CONTACT_FORCE_N * scene.peg.size_m
    return RotationParams(contact_torque_nm=threshold, torque_residual_nm=0.5 * threshold)


def peg_teacher(teacher: TeacherParams | None) -> TeacherParams:
    """The teacher, slowed to :data:`PEG_SPEED_M_S` unless its speed was given."""
    if teacher is None:
        return TeacherParams(speed_m_s=PEG_SPEED_M_S)
    if "speed_m_s" in teacher.model_fields_set:
        return teacher
    return teacher.model_copy(update={"speed_m_s": PEG_SPEED_M_S})


@dataclass(frozen=True)
class PegPlan:
    """One demonstration of a session before its physics: where it starts, who teaches.

    Attributes
    ----------
    index
        Its position in the session, from 0.
    start
        The tip above the work and the orientation (:data:`~.peg_scenes.PegStart`).
    rng
        The demonstration's own generator, the teacher's draw (if styled) already taken.
    teacher, sensor
        The teacher and the sensor it demonstrates with (``sensor`` ``None``: defaults).
    """

    index: int
    start: PegStart
    rng: np.random.Generator
    teacher: TeacherParams
    sensor: SensorParams | None

    def demonstrate(
        self, cell: PegCell, *, hand: PegHandParams | None = None, source: str = "sim-peg"
    ) -> PegRun:
        """Its physics in ``cell`` (:func:`~.peg_teacher.demonstrate_peg`); once per plan.

        Raises
        ------
        SimulationError
            The start is inside the work or above nothing, or the physics diverged.
        """
        return demonstrate_peg(
            cell,
            self.start,
            self.rng,
            teacher=self.teacher,
            sensor=self.sensor,
            hand=hand,
            source=source,
        )


def peg_plans(
    scene: PegScene,
    *,
    count: int,
    seed: int,
    teacher: TeacherParams | StyledTeacher | None = None,
    sensor: SensorParams | None = None,
    random_starts: bool = False,
) -> Iterator[PegPlan]:
    """The ``count`` demonstrations of a session, in order (the one code path of its seeds).

    ``SeedSequence(seed).spawn(count + 1)``: the first generator draws the random starts
    (``random_starts``; else ``scene.spread(i)``), demonstration ``i`` has the ``i + 1``-th,
    from which a :class:`~services.sim.params.StyledTeacher` first draws its teacher and
    sensor; a fixed teacher is slowed by :func:`peg_teacher`. Used by
    :func:`record_peg_demonstrations` and by the peg robot's teaching
    (:mod:`services.sim.robot_peg_teach`), so both give the same demonstrations.

    Raises
    ------
    InvalidArgumentError
        A styled teacher's override does not fit its draw.
    """
    seeds = np.random.SeedSequence(seed).spawn(count + 1)
    start_rng = np.random.default_rng(seeds[0])
    starts = [scene.sample(start_rng) if random_starts else scene.spread(i) for i in range(count)]
    for index, start in enumerate(starts):
        rng = np.random.default_rng(seeds[index + 1])
        this_sensor = sensor
        if isinstance(teacher, StyledTeacher):
            fixed, this_sensor = teacher.draw(rng)
        else:
            fixed = peg_teacher(teacher)
        yield PegPlan(index, start, rng, fixed, this_sensor)


def record_peg_demonstrations(
    scene_name: str,
    out_dir: str | Path,
    *,
    count: int,
    seed: int,
    cell_params: PegCellParams | None = None,
    teacher: TeacherParams | StyledTeacher | None = None,
    sensor: SensorParams | None = None,
    hand: PegHandParams | None = None,
    random_starts: bool = False,
    robot: str = "sim",
) -> list[tuple[Path, PegRun]]:
    """Demonstrate ``count`` times and write ``<out_dir>/<scene>-NN.mcap``; checked by the caller.

    The demonstrations are :func:`peg_plans`' (seeds as
    :func:`services.sim.session.record_demonstrations`: the starts from the first spawned
    generator, each demonstration from its own).
    """
    scene = build_peg_scene(scene_name)
    cell = PegCell(scene, cell_params)
    directory = Path(out_dir)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    plans = peg_plans(
        scene, count=count, seed=seed, teacher=teacher, sensor=sensor, random_starts=random_starts
    )
    for plan in plans:
        path = directory / f"{scene.name}-{plan.index:02d}.mcap"
        run = plan.demonstrate(cell, hand=hand, source=str(path))
        write_demonstration_mcap(
            path,
            run.demonstration,
            wrench_topic=f"/{robot}/ft_sensor/wrench",
            pose_topic=f"/{robot}/tcp_pose",
            robot=robot,
        )
        written.append((path, run))
    return written
