"""A demonstration session in the cell: several demonstrations of one scene, as MCAP files.

:func:`record_demonstrations` builds the scene and the cell, picks the starts (chosen
surface points, the scene's spread-out defaults, or random ones), lets the simulated
teacher demonstrate from each, and writes every demonstration as a ROS 2 MCAP file with
``/<robot>/ft_sensor/wrench`` (WrenchStamped) and ``/<robot>/tcp_pose`` (PoseStamped), the
layout a robot recorded by ``services/ingest`` has.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.schemas.arrays import FloatArray
from cprim.services.errors import InvalidArgumentError
from cprim.services.sim.cell import Cell
from cprim.services.sim.params import CellParams, SensorParams, StyledTeacher, TeacherParams
from cprim.services.sim.peg_scenes import PEG_SCENES
from cprim.services.sim.scene import Scene
from cprim.services.sim.scenes import build_scene
from cprim.services.sim.teacher import DemonstrationRun, demonstrate


@dataclass(frozen=True)
class WrittenDemonstration:
    """A demonstration of the session and the file it was written to.

    Attributes
    ----------
    path
        The MCAP file.
    run
        The demonstration and what happened in it.
    """

    path: Path
    run: DemonstrationRun


def wrench_topic(robot: str) -> str:
    """The F/T topic of a robot, ``/<robot>/ft_sensor/wrench``."""
    return f"/{robot}/ft_sensor/wrench"


def pose_topic(robot: str) -> str:
    """The tool-pose topic of a robot, ``/<robot>/tcp_pose``."""
    return f"/{robot}/tcp_pose"


def session_starts_m(
    scene: Scene,
    count: int,
    rng: np.random.Generator,
    *,
    surface_points_m: Sequence[npt.ArrayLike] = (),
    random_starts: bool = False,
) -> FloatArray:
    """Tool centres of the session's starts, shape (count, 3).

    Chosen surface points come first (converted with :meth:`Scene.tool_centre_m`, which
    rejects points off the surfaces); the rest are random (``random_starts``) or the
    scene's spread-out defaults (perpendicular sides of a funnel, both walls of a groove).
    """
    chosen = [scene.tool_centre_m(point) for point in surface_points_m]
    if len(chosen) > count:
        raise InvalidArgumentError(
            f"invalid count={count}: fewer than the {len(chosen)} chosen starts"
        )
    rest = count - len(chosen)
    extra = (
        scene.random_starts_m(rest, rng) if random_starts else scene.demonstration_starts_m(rest)
    )
    return np.vstack([np.array(chosen).reshape(-1, 3), extra]).reshape(count, 3)


def record_demonstrations(
    scene_name: str,
    out_dir: str | Path,
    *,
    count: int = 2,
    seed: int = 0,
    cell_params: CellParams | None = None,
    teacher: TeacherParams | StyledTeacher | None = None,
    sensor: SensorParams | None = None,
    surface_points_m: Sequence[npt.ArrayLike] = (),
    random_starts: bool = False,
    direction: npt.ArrayLike | None = None,
    robot: str = "sim",
) -> list[WrittenDemonstration]:
    """Demonstrate ``count`` times in a scene and write ``<out_dir>/<scene>-NN.mcap``.

    Parameters
    ----------
    scene_name
        A name of :data:`services.sim.scenes.SCENES`, or of
        :data:`services.sim.peg_scenes.PEG_SCENES` (the cell with orientation,
        :mod:`services.sim.peg_session`: the peg's own shape; ``mu`` and ``timestep_s``
        are taken from ``cell_params``; no chosen starts or direction).
    out_dir
        Directory for the files (created if missing; files of the same name are replaced).
    count
        Number of demonstrations, at least 1.
    seed
        Seeds the random starts and each demonstration's own generator (push deviation,
        bias, sensor noise): the same seed gives the same files' data.
    cell_params, teacher, sensor
        The cell, the teacher and the sensor (defaults if ``None``). A
        :class:`~services.sim.params.StyledTeacher` (``--teacher human``) draws each
        demonstration's teacher and sensor first from the demonstration's generator; then
        ``sensor`` must be ``None`` (its overrides are the style's ``sensor_overrides``).
    surface_points_m
        Chosen start points on the scene's surfaces, used first.
    random_starts
        Draw the remaining starts at random instead of the scene's spread-out defaults.
    direction
        Shape (3,): the teacher's desired direction; the scene's if ``None``.
    robot
        The robot's name: the topics' namespace and the file's metadata.

    Raises
    ------
    ServiceError
        An unknown scene, a start off the surfaces, a non-physical parameter, diverged
        physics (subclasses of :class:`~services.errors.ServiceError`).
    """
    if count < 1:
        raise InvalidArgumentError(f"invalid count={count}: must be at least 1")
    if isinstance(teacher, StyledTeacher) and sensor is not None:
        raise InvalidArgumentError("a styled teacher draws its sensor: give no sensor")
    if not robot or "/" in robot:
        raise InvalidArgumentError(f"invalid robot={robot!r}: a non-empty name without '/'")
    params = cell_params or CellParams()
    if scene_name in PEG_SCENES:
        return _peg_session(
            scene_name,
            out_dir,
            count=count,
            seed=seed,
            cell_params=params,
            teacher=teacher,
            sensor=sensor,
            given=bool(surface_points_m) or direction is not None,
            random_starts=random_starts,
            robot=robot,
        )
    scene = build_scene(scene_name, params.tool_radius_m)
    cell = Cell(scene, params)
    seeds = np.random.SeedSequence(seed).spawn(count + 1)
    starts = session_starts_m(
        scene,
        count,
        np.random.default_rng(seeds[0]),
        surface_points_m=surface_points_m,
        random_starts=random_starts,
    )
    directory = Path(out_dir)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for index, start in enumerate(starts):
        path = directory / f"{scene.name}-{index:02d}.mcap"
        rng = np.random.default_rng(seeds[index + 1])
        fixed: TeacherParams | None = None
        this_sensor: SensorParams | None = sensor
        if isinstance(teacher, StyledTeacher):
            fixed, this_sensor = teacher.draw(rng)
        else:
            fixed = teacher
        run = demonstrate(
            cell,
            start,
            rng,
            teacher=fixed,
            sensor=this_sensor,
            direction=direction,
            source=str(path),
        )
        write_demonstration_mcap(
            path,
            run.demonstration,
            wrench_topic=wrench_topic(robot),
            pose_topic=pose_topic(robot),
            robot=robot,
        )
        written.append(WrittenDemonstration(path, run))
    return written


def _peg_session(
    scene_name: str,
    out_dir: str | Path,
    *,
    count: int,
    seed: int,
    cell_params: CellParams,
    teacher: TeacherParams | StyledTeacher | None,
    sensor: SensorParams | None,
    given: bool,
    random_starts: bool,
    robot: str,
) -> list[WrittenDemonstration]:
    """A session of a scene with orientation (:mod:`services.sim.peg_session`)."""
    from cprim.services.sim.peg import PegCellParams  # noqa: PLC0415 - MuJoCo model on use
    from cprim.services.sim.peg_session import record_peg_demonstrations  # noqa: PLC0415

    if given:
        raise InvalidArgumentError(
            f"scene {scene_name!r} has its own starts and push: --start and --direction "
            "are for the scenes of the spherical tool"
        )
    peg_params = PegCellParams(
        mu=cell_params.mu, timestep_s=cell_params.timestep_s, frame_id=cell_params.frame_id
    )
    written = record_peg_demonstrations(
        scene_name,
        out_dir,
        count=count,
        seed=seed,
        cell_params=peg_params,
        teacher=teacher,
        sensor=sensor,
        random_starts=random_starts,
        robot=robot,
    )
    return [WrittenDemonstration(path, run) for path, run in written]
