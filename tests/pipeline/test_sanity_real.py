"""Passivity and phases on the real hand-held recordings of ``../shared/data/invariants_mat``.

Each file is read as ``cprim learn`` reads it (``read_demonstration``: y-up world turned
z-up, tracker to tool frames, gravity compensation with the tool's mass), then learned
alone: as recorded, with the force negated, with the compensated force left in the load
cell's frame, and turned 180 degrees about x. Without the data the tests skip, except under
``CI=true``, where they fail.

What was measured (share of contact windows doing clearly positive work, per file):

- as recorded: contour 0-1 of 19-32, peg 0-1 of 1-10 except peg a_6 (4 of 4);
- negated: contour 0-7 of 19-32 (the contour's friction leans the force only 1-3 degrees
  from the perpendicular, below the 5 degrees of noise: invisible), peg all of them;
- in the load cell's frame: contour 9-18 of 19-32, peg 4-8 of 4-9 except peg a_1 (0 of 10).
"""

import functools

import numpy as np
import pytest
from helpers import shared_data, shared_data_path
from scipy.spatial.transform import Rotation

from cprim.pipeline import analyse
from cprim.pipeline.errors import ImplausibleForceError, PipelineError
from cprim.pipeline.frames import interpolate_rotations, rotations
from cprim.pipeline.logs import read_demonstration
from cprim.pipeline.logs.invariants import INVARIANTS_TOOLS, configuration_of
from cprim.schemas import Demonstration

DATA = shared_data_path("invariants_mat")
CONTOUR = [f"contour/data_demo_{letter}_{n}.dat" for letter in "abcdef" for n in (1, 2)]
PEG = [f"peg/data_demo_a_{n}.dat" for n in range(1, 8)] + [
    f"peg/data_demo_b_{n}.dat" for n in range(1, 6)
]


@pytest.fixture(scope="module", autouse=True)
def _needs_data() -> None:
    shared_data("invariants_mat")  # skips without the data, fails under CI=true


@functools.cache
def recorded(name: str) -> Demonstration:
    return read_demonstration(DATA / name).demonstration


def variant(name: str, how: str) -> Demonstration:
    demo = recorded(name)
    force = np.array(demo.force_n)
    if how == "negated":
        force = -force
    elif how == "sensor":  # the compensated force left in the load cell's frame
        tool = INVARIANTS_TOOLS[configuration_of(DATA / name)]
        tool_at_wrench = interpolate_rotations(
            demo.pose_t_ns, np.asarray(demo.orientation_xyzw), demo.wrench_t_ns
        )
        base_from_sensor = rotations(tool_at_wrench) * rotations(tool.sensor_from_tool_xyzw).inv()
        force = base_from_sensor.inv().apply(force)
    elif how == "x180":
        force = Rotation.from_euler("x", 180.0, degrees=True).apply(force)
    return demo.model_copy(update={"force_n": force})


@functools.cache
def decision(name: str, how: str) -> str:
    """``accepted``, ``accepted, doubtful`` (a force_doubtful warning) or the error."""
    try:
        result = analyse([variant(name, how)])
    except PipelineError as exc:
        return f"{type(exc).__name__}: {exc}"
    codes = {w.code for w in result.record.evidence.warnings}
    return "accepted, doubtful" if "force_doubtful" in codes else "accepted"


def refused(name: str, how: str) -> bool:
    return decision(name, how).startswith(ImplausibleForceError.__name__)


def test_the_recordings_as_recorded_are_accepted_but_one():
    # Peg a_6 is refused: its only contact (0.4-1.2 s) lifts the peg at 1-7 cm/s while the
    # force, 2.1-2.8 N upwards, pushes it up: the peg files carry a compensation residual
    # of about the tool's weight, 1.8 N (tests/pipeline/logs/test_logs_invariants.py). It
    # was not learnable before either ("the constraints do not intersect").
    decisions = {name: decision(name, "recorded") for name in CONTOUR + PEG}
    assert {n for n, d in decisions.items() if not d.startswith("accepted")} == {
        "peg/data_demo_a_6.dat"
    }
    assert all(d == "accepted" for d in decisions.values() if d.startswith("accepted"))
    assert "the force does positive work on the tool" in decisions["peg/data_demo_a_6.dat"]


@pytest.mark.parametrize("name", [n for n in PEG if not n.endswith("a_6.dat")])
def test_a_negated_peg_recording_is_refused_with_the_convention(name):
    message = decision(name, "negated")
    assert message.startswith(f"ImplausibleForceError: {DATA / name}: the force does positive")
    assert "it looks negated or in the wrong frame" in message
    assert "the force of the environment on the tool" in message


def test_a_negated_contour_recording_is_mostly_flagged_but_seldom_refused():
    # A limit, pinned: the contour's friction (mu about 0.05) is small against the 0.5 N
    # residual the check allows, so few windows show the flipped sign beyond it; the
    # direction learned from a negated contour stays within 90 degrees of its motion.
    flagged = [
        refused(n, "negated") or decision(n, "negated") == "accepted, doubtful" for n in CONTOUR
    ]
    assert sum(flagged) >= 7
    assert sum(refused(n, "negated") for n in CONTOUR) <= 2


def test_a_force_left_in_the_sensor_frame_is_refused_or_warned():
    contour = {name: decision(name, "sensor") for name in CONTOUR}
    assert all(refused(n, "sensor") or d == "accepted, doubtful" for n, d in contour.items())
    assert sum(refused(n, "sensor") for n in CONTOUR) >= 7
    assert sum(refused(n, "sensor") for n in PEG) >= 10


def test_a_force_turned_upside_down_is_refused_on_the_peg():
    assert sum(refused(n, "x180") for n in PEG) >= 9
