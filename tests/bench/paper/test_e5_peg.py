"""bench.paper.e5_peg: E5 on a few starts: every controller on the same starts, claims as run.

The numbers of so few starts are not the report's; what is asserted is that the starts
keep to their ranges, every controller ran from each of them, and each claim's verdict is
what its measured rates say.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bench.paper import Settings, e5_peg
from cprim.pipeline.synthetic.person import HUMAN
from cprim.schemas import ExecutionParams
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.schemas.rotation import RotationalPart
from cprim.services.sim.peg_backend import open_peg_backend


def test_the_starts_keep_to_5_mm_and_10_degrees_on_the_chamfer():
    backend = open_peg_backend(e5_peg.SCENE)
    starts = e5_peg.draw_starts(backend, 40, np.random.default_rng(1))
    tips = np.array([backend.tip_of(*pose) for pose in starts])
    offsets = np.hypot(tips[:, 0], tips[:, 1])
    tilts = [math.degrees(np.linalg.norm(Rotation.from_quat(q).as_rotvec())) for _, q in starts]
    assert offsets.max() <= e5_peg.OFFSET_M
    assert offsets.max() > 0.8 * e5_peg.OFFSET_M  # the range is used, not only its centre
    assert max(tilts) <= e5_peg.TILT_DEG + 1e-9
    assert max(tilts) > 0.8 * e5_peg.TILT_DEG
    assert np.all(tips[:, 2] > 0.02)  # resting on the chamfer, above the hole's bottom


def test_e5_runs_every_controller_from_the_same_starts_and_claims_what_it_measured():
    settings = dataclasses.replace(Settings.quick_run(), e5_starts=1)
    outcome = e5_peg.run(settings, HUMAN, lambda: None)
    [table] = outcome.tables
    assert [row[0] for row in table.rows] == [
        e5_peg.SIX_D,
        e5_peg.SIX_D_PRECISE,
        e5_peg.THREE_D,
        e5_peg.STIFF,
        e5_peg.BOTH_AXES,
        e5_peg.DMP,
    ]
    rates = {row[0]: int(row[1].split("/")[0]) for row in table.rows}
    assert all(row[1].split(" ")[0].endswith("/1") for row in table.rows)
    goal, apart = outcome.claims[0], outcome.claims[1]
    assert goal.met is (rates[e5_peg.SIX_D] >= 0.95)
    assert apart.met is (rates[e5_peg.THREE_D] < 0.95 and rates[e5_peg.DMP] < 0.95)
    assert [c.met for c in outcome.claims[2:]] == [None, None, None]
    assert all(c.teacher == "human" and c.experiment == "E5" for c in outcome.claims)
    assert any("jam" in note for note in outcome.notes)
    assert e5_peg.work_units(settings) == 6 * 1 + 2


@pytest.mark.parametrize("translational_axes", [True, False])
def test_the_held_baselines_keep_the_translation_and_drop_the_rotational_axes(translational_axes):
    record = PrimitiveRecordV2(
        frame_id="base",
        direction=(0.0, 0.0, -1.0),
        compliant_axes=[(1.0, 0.0, 0.0)],
        execution=ExecutionParams(),
        rotation=RotationalPart(
            reference_point_m=(0.0, 0.0, -0.06),
            direction=None,
            compliant_axes=[(0.0, 1.0, 0.0)],
        ),
    )
    held = e5_peg.held(record, translational_axes=translational_axes)
    assert held.rotation is not None
    assert held.rotation.compliant_axes == []
    assert held.rotation.reference_point_m == (0.0, 0.0, -0.06)
    assert held.compliant_axes == ([(1.0, 0.0, 0.0)] if translational_axes else [])
    both = e5_peg.both_horizontal(record)
    assert both.rotation is not None
    assert both.rotation.compliant_axes == [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
