"""A 6-D primitive on the simulated peg cell: where the 6-D executor and the sim meet.

The 6-D sibling of :mod:`services.cell_run` (outside both packages for the same reason: a
composition imports both, and either package importing it would import the other):

- :func:`reproduce_peg` ``(record, scene, *, starts, count, seed, cell_params, options,
  rotation_options, trace_period_s, on_result) -> list[RunResult]``: the peg cell of a
  scene (by name or built, with a robot's hand: :func:`services.sim.peg_backend.
  open_peg_backend`), the version-2 record run from each start with
  :func:`services.executor.run6d.run_local_6d` and judged seated or not
  (:func:`services.executor.results.judge_6d`).
"""

from __future__ import annotations

from collections.abc import Callable

from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.executor.backend6d import Pose
from cprim.services.executor.options import ControllerOptions, RotationOptions
from cprim.services.executor.results import RunResult
from cprim.services.executor.run6d import run_local_6d
from cprim.services.sim.peg import PegCellParams
from cprim.services.sim.peg_backend import open_peg_backend
from cprim.services.sim.peg_scenes import PegScene


def reproduce_peg(
    record: PrimitiveRecordV2,
    scene: PegScene | str,
    *,
    starts: list[Pose] | None = None,
    count: int = 20,
    seed: int = 0,
    cell_params: PegCellParams | None = None,
    options: ControllerOptions | None = None,
    rotation_options: RotationOptions | None = None,
    trace_period_s: float | None = None,
    on_result: Callable[[RunResult], None] | None = None,
) -> list[RunResult]:
    """Run ``record`` on the peg cell of ``scene`` from each start and judge every run.

    Parameters
    ----------
    record
        A version-2 record with a rotational part; checked before any motion.
    scene
        A peg scene, or its name in :data:`services.sim.peg_scenes.PEG_SCENES`.
    starts
        Tool-origin poses (the F/T sensor's position and the orientation) above the work,
        placed on it straight below; ``None`` draws ``count`` of the scene's own starts
        with ``seed``.
    cell_params
        The cell (friction, time step); the hand is always the robot's.
    options, rotation_options, trace_period_s, on_result
        As :func:`services.executor.run6d.run_local_6d`.

    Raises
    ------
    UnknownSceneError, InvalidRecordError, SimulationError
        An unknown scene; a record that cannot run here; a start that cannot be placed, or
        diverged physics.
    """
    backend = open_peg_backend(scene, cell_params)
    return run_local_6d(
        record,
        backend,
        starts=starts,
        count=count,
        seed=seed,
        options=options,
        rotation_options=rotation_options,
        on_result=on_result,
        trace_period_s=trace_period_s,
    )


__all__ = ["reproduce_peg"]
