"""E5 (issue 14): peg-in-hole with a start position and tilt error, against three baselines.

Learning: :data:`N_DEMOS` demonstrations of the human-like teacher (a
:class:`~services.sim.params.StyledTeacher` of ``--teacher``'s style, as ``cprim sim
record --teacher human``) on ``peg-chamfer`` from the scene's default starts (2.5 mm off
the axis, tilted 8 degrees about the offset's direction, the offsets 90 degrees apart),
written as MCAP files and read back, learned with
:func:`pipeline.learn_6d.analyse_6d` about the peg's tip with
:func:`services.sim.peg_session.rotation_params_for`.

Reproduction, ``Settings.e5_starts`` random starts (:func:`draw_starts`): the tip up to
:data:`OFFSET_M` = 5 mm off the hole's axis (uniform over the disc) and the peg tilted up to
:data:`TILT_DEG` = 10 degrees about a random horizontal axis, placed on the chamfer; the
same starts for every controller, each run on the peg cell with a robot's hand
(:mod:`services.sim.peg_backend`):

- the learned 6-D primitive (:func:`services.executor.run6d.run_local_6d`);
- the 3-D primitive: the same record's translation, the orientation held stiff at the
  start (no rotational compliant axis), what a version-1 executor does;
- the stiff controller: neither translational nor rotational compliant axes;
- a Cartesian DMP of one demonstration, the translation and the orientation replayed
  (:mod:`bench.paper.e5_dmp`).

Success is seated (:func:`services.executor.results.judge_6d`): a normal stop with the tip
within 1 mm of its seated position and the peg's axis within 1 degree of the hole's.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time
from dataclasses import dataclass

import numpy as np

from bench.paper import Advance, Claim, Outcome, Settings, TableData
from bench.paper.e5_dmp import PoseDmp, PoseTracker
from cprim.pipeline.learn_6d import Learning6D, analyse_6d
from cprim.pipeline.logs import read_demonstration
from cprim.pipeline.segmentation import cut_span
from cprim.pipeline.synthetic.person import TeachingStyle
from cprim.schemas import Demonstration
from cprim.schemas.arrays import FloatArray
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.schemas.rotation import RotationalPart
from cprim.services.executor.backend6d import Pose
from cprim.services.executor.results import SEATED_ANGLE_DEG, SEATED_RADIUS_M, RunResult
from cprim.services.executor.run6d import run_controller_6d, run_local_6d
from cprim.services.sim.params import STYLED_MAX_DURATION_S, StyledTeacher
from cprim.services.sim.peg_backend import PegBackend, open_peg_backend
from cprim.services.sim.peg_scenes import CHAMFER_M, HOLE_DEPTH_M, build_peg_scene
from cprim.services.sim.peg_session import record_peg_demonstrations, rotation_params_for

SCENE = "peg-chamfer"
N_DEMOS = 3
OFFSET_M = 0.005
TILT_DEG = 10.0
GOAL_SUCCESS = 0.95
SIX_D = "6-D primitive (learned)"
SIX_D_PRECISE = "6-D primitive (learned from the precise teacher)"
THREE_D = "3-D primitive (orientation held stiff)"
STIFF = "stiff (0 axes, orientation held)"
DMP = "DMP (1 demo, position and orientation)"
BOTH_AXES = "reference: the learned record, compliant about both horizontal axes (hand-made)"


#: Why a tilt about a stiff rotational axis jams (the physics behind the table).
JAM_NOTE = (
    "Why a run jams: about a stiff rotational axis the executor holds the start orientation "
    "at K_r = 10 N m/rad, so a peg tilted theta about it is straightened only by a contact "
    "torque K_r theta about the tip (the chamfer's push on the round tip passes through the "
    "tip and makes none). The walls push on the peg's side at most 30-34 mm from the tip "
    "with about the set-point's force cap (10 N; it bounds the spring, the contact peaks "
    "reached 13 N): 0.3-0.5 N m, so a tilt above 1.7-2.9 degrees about a stiff axis stalls "
    "the peg in the hole's mouth. Measured on the full run's 50 starts with the human "
    "teacher's record (compliant about x alone): every start tilted less than 2.9 degrees "
    "about the stiff horizontal axis seated, every one tilted more jammed (0.5 N m)."
)


@dataclass(frozen=True)
class E5Runs:
    """One controller from every start."""

    controller: str
    results: list[RunResult]
    wall_s: float

    @property
    def rate(self) -> float:
        return float(np.mean([r.success for r in self.results]))

    def values(self, name: str) -> FloatArray:
        return np.array([float(getattr(r, name)) for r in self.results])


def work_units(settings: Settings) -> int:
    return 6 * settings.e5_starts + 2


def learn(settings: Settings, style: TeachingStyle | None) -> Learning6D:
    """The demonstrations (through MCAP files) and the 6-D primitive learned about the tip.

    ``style`` ``None``: the precise teacher (``--teacher precise``: fixed, slowed to 1 cm/s).
    """
    scene = build_peg_scene(SCENE)
    teacher = (
        None if style is None else StyledTeacher(style, {"max_duration_s": STYLED_MAX_DURATION_S})
    )
    with tempfile.TemporaryDirectory(prefix="cprim-e5-") as directory:
        written = record_peg_demonstrations(
            SCENE, directory, count=N_DEMOS, seed=settings.seed + 5, teacher=teacher
        )
        demos = [read_demonstration(path).demonstration for path, _ in written]
    return analyse_6d(
        demos, reference_point_m=scene.peg.tip_in_tool_m, rotation_params=rotation_params_for(scene)
    )


def draw_starts(backend: PegBackend, count: int, rng: np.random.Generator) -> list[Pose]:
    """``count`` tool-origin poses on the chamfer: up to 5 mm off the axis, 10 deg tilted."""
    above = HOLE_DEPTH_M + CHAMFER_M + 0.01
    poses = []
    for _ in range(count):
        radius = OFFSET_M * math.sqrt(rng.uniform())
        azimuth, tilt_azimuth = rng.uniform(0.0, 2.0 * math.pi, 2)
        tilt = math.radians(TILT_DEG) * rng.uniform()
        tip = np.array([radius * math.cos(azimuth), radius * math.sin(azimuth), above])
        axis = np.array([math.cos(tilt_azimuth), math.sin(tilt_azimuth), 0.0])
        half = 0.5 * tilt
        quat = np.array([*(math.sin(half) * axis), math.cos(half)])
        poses.append(backend.place(tip, quat))
    return poses


def held(record: PrimitiveRecordV2, *, translational_axes: bool) -> PrimitiveRecordV2:
    """The record with its orientation held stiff (and, without ``translational_axes``, no
    translational compliant axis either): the 3-D primitive, the stiff controller."""
    assert record.rotation is not None
    rotation = RotationalPart(
        reference_point_m=record.rotation.reference_point_m,
        direction=None,
        compliant_axes=[],
        execution=record.rotation.execution,
    )
    axes = record.compliant_axes if translational_axes else []
    return record.model_copy(update={"rotation": rotation, "compliant_axes": axes})


def dmp_demonstration(learned: Learning6D) -> Demonstration:
    """The first demonstration (referred to the tip) from its start to its deepest tip.

    The DMP goes to the end of what it imitates: the insertion without the hand's retreat,
    ending where the tip was seated. (E4 cuts its DMP's demonstration at the span the
    learning used; here that span can end at the chamfer, 15 mm above the seat.)
    """
    demo = learned.demonstrations[0]
    deepest = int(np.argmin(np.asarray(demo.position_m)[:, 2]))
    return cut_span(demo, int(demo.pose_t_ns[0]), int(demo.pose_t_ns[max(deepest, 1)]))


def both_horizontal(record: PrimitiveRecordV2) -> PrimitiveRecordV2:
    """The record with its rotation held but compliant about x and y (not learned: the
    compliance the hole's physics asks for, to tell the executor from the learning)."""
    assert record.rotation is not None
    axes = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
    rotation = record.rotation.model_copy(update={"direction": None, "compliant_axes": axes})
    return record.model_copy(update={"rotation": rotation})


def _dmp_runs(
    learned: Learning6D, backend: PegBackend, starts: list[Pose], advance: Advance
) -> list[RunResult]:
    record = learned.record
    demo = dmp_demonstration(learned)
    dmp = PoseDmp.learn(demo)
    results = []
    for pose in starts:
        tip = backend.tip_of(*pose)
        times, path, quats = dmp.reference(tip, pose[1])
        tracker = PoseTracker(
            times, path, quats, record=record, mass_kg=backend.mass_kg, period_s=backend.period_s
        )
        results += run_controller_6d(tracker, backend, [pose])
        advance()
    return [dataclasses.replace(r, index=i) for i, r in enumerate(results)]


def collect(
    settings: Settings, advance: Advance, style: TeachingStyle
) -> tuple[Learning6D, Learning6D, list[E5Runs]]:
    learned = learn(settings, style)
    advance()
    precise = learn(settings, None)
    advance()
    backend = open_peg_backend(SCENE)
    starts = draw_starts(backend, settings.e5_starts, settings.rng(5))
    runs = []
    for label, record in (
        (SIX_D, learned.record),
        (SIX_D_PRECISE, precise.record),
        (THREE_D, held(learned.record, translational_axes=True)),
        (STIFF, held(learned.record, translational_axes=False)),
        (BOTH_AXES, both_horizontal(learned.record)),
    ):
        began = time.perf_counter()
        results = run_local_6d(record, backend, starts=starts, on_result=lambda _: advance())
        runs.append(E5Runs(label, results, time.perf_counter() - began))
    began = time.perf_counter()
    dmp = _dmp_runs(learned, backend, starts, advance)
    runs.append(E5Runs(DMP, dmp, time.perf_counter() - began))
    return learned, precise, runs


def _stops(results: list[RunResult]) -> str:
    kinds, counts = np.unique([str(r.stop_reason) for r in results], return_counts=True)
    return ", ".join(f"{k} {c}" for k, c in zip(kinds.tolist(), counts.tolist(), strict=True))


def results_table(runs: list[E5Runs]) -> TableData:
    rows = []
    for r in runs:
        distance, angle = 1e3 * r.values("distance_to_goal_m"), r.values("angle_to_goal_deg")
        force, torque = r.values("peak_force_n"), r.values("peak_torque_nm")
        rows.append(
            [
                r.controller,
                f"{sum(x.success for x in r.results)}/{len(r.results)} ({r.rate:.0%})",
                f"{np.median(distance):.2f} / {np.percentile(distance, 90):.2f}",
                f"{np.median(angle):.2f} / {np.percentile(angle, 90):.2f}",
                f"{np.median(force):.1f} / {force.max():.1f}",
                f"{np.median(torque):.3f} / {torque.max():.3f}",
                f"{np.median(r.values('duration_s')):.2f}",
                _stops(r.results),
            ]
        )
    header = [
        "controller",
        "seated",
        "tip from seat mm med/p90",
        "tilt deg med/p90",
        "peak force N med/max",
        "peak torque N m med/max",
        "time s",
        "stops",
    ]
    return TableData(f"E5: {SCENE}, the same random starts", header, rows)


def _vector(values: object) -> str:
    return "(" + ", ".join(f"{float(v):+.2f}" for v in values) + ")"  # type: ignore[attr-defined]


def _record_text(record: PrimitiveRecordV2) -> str:
    rotation = record.rotation
    assert rotation is not None
    held = "no angular direction (held)"
    angular = held if rotation.direction is None else "direction " + _vector(rotation.direction)
    return (
        f"direction {_vector(record.direction)}, {record.n_compliant_axes} translational "
        f"compliant axes; rotation: {angular}, {rotation.n_compliant_axes} rotational "
        + " ".join(["compliant axes", *(_vector(a) for a in rotation.compliant_axes)])
    )


def _evidence_text(record: PrimitiveRecordV2) -> str:
    """The rotational BIC and each demonstration's contact-explained turn, degrees."""
    assert record.rotation is not None
    evidence = record.rotation.evidence
    if evidence is None:
        return "no rotational evidence"
    turns = [
        f"{math.degrees(float(np.linalg.norm(d.contact_rotation_rad))):.1f}"
        for d in evidence.demonstrations
    ]
    drift = math.degrees(math.sqrt(evidence.params.hold_sigma_rad2))
    return (
        "BIC of 0-3 rotational axes "
        + ", ".join(f"{b:.1f}" for b in evidence.bic)
        + f"; the turn the contact explains per demonstration {', '.join(turns)} degrees "
        f"against a held tool's drift of {drift:.0f} degrees"
    )


def _learned_note(learned: Learning6D, precise: Learning6D, teacher: str) -> str:
    record = learned.record
    rotation = record.rotation
    assert rotation is not None
    ex = rotation.execution
    return (
        f"Learned from {N_DEMOS} {teacher}-teacher demonstrations about the tip "
        f"{_vector(rotation.reference_point_m)} m: {_record_text(record)} "
        f"({_evidence_text(record)}); from the precise teacher: "
        f"{_record_text(precise.record)} ({_evidence_text(precise.record)}). Rotational "
        "gains: stiff "
        f"{ex.stiffness_nm_rad:g} N m/rad, damping {ex.damping_nms_rad:g} N m s/rad, "
        f"torque limit {ex.torque_limit_nm:g} N m (set-point cap half of it). Starts: the tip "
        f"up to {1e3 * OFFSET_M:g} mm off the axis (uniform over the disc), tilted up to "
        f"{TILT_DEG:g} degrees about a random horizontal axis, on the chamfer. The 3-D "
        "primitive and the stiff controller hold the start orientation at 10 N m/rad about "
        "the tip; the DMP tracks its pose path with the same stiff gains and caps."
    )


def outcome(
    learned: Learning6D, precise: Learning6D, runs: list[E5Runs], seconds: float, teacher: str
) -> Outcome:
    by = {r.controller: r for r in runs}
    result = Outcome("e5", f"E5 - peg-in-hole from a position and tilt error ({SCENE})")
    result.tables.append(results_table(runs))
    six = by[SIX_D]
    seated = f"within {1e3 * SEATED_RADIUS_M:g} mm and {SEATED_ANGLE_DEG:g} degree"
    result.claims.append(
        Claim(
            "E5",
            f"issue 14: after {N_DEMOS} demonstrations the 6-D primitive seats a peg that starts "
            f"up to {1e3 * OFFSET_M:g} mm off and {TILT_DEG:g} degrees tilted ({seated})",
            f"{six.rate:.0%} of {len(six.results)}, peak torque max "
            f"{six.values('peak_torque_nm').max():.3f} N m",
            f">= {GOAL_SUCCESS:.0%}",
            six.rate >= GOAL_SUCCESS,
        )
    )
    three, dmp = by[THREE_D], by[DMP]
    result.claims.append(
        Claim(
            "E5",
            "issue 14: the rotational part is what seats it: the 3-D primitive (orientation "
            "held) and the DMP do not reach the goal",
            f"3-D primitive {three.rate:.0%}, DMP {dmp.rate:.0%}",
            f"both < {GOAL_SUCCESS:.0%}",
            three.rate < GOAL_SUCCESS and dmp.rate < GOAL_SUCCESS,
        )
    )
    stiff = by[STIFF]
    result.claims.append(
        Claim(
            "E5",
            "a stiff controller (no compliant axis at all)",
            f"{stiff.rate:.0%}",
            "baseline, reported",
            None,
        )
    )
    result.claims.append(
        Claim(
            "E5",
            "the 6-D primitive learned from the precise teacher, on the same starts",
            f"{by[SIX_D_PRECISE].rate:.0%}",
            "reference, reported",
            None,
        )
    )
    result.claims.append(
        Claim(
            "E5",
            "the 6-D executor with the compliance the hole asks for (both horizontal axes, "
            "hand-made from the learned record), on the same starts",
            f"{by[BOTH_AXES].rate:.0%}",
            "reference, reported",
            None,
        )
    )
    result.notes += [_learned_note(learned, precise, teacher), JAM_NOTE]
    result.seconds = seconds
    result.claims = [dataclasses.replace(c, teacher=teacher) for c in result.claims]
    return result


def run(settings: Settings, style: TeachingStyle, advance: Advance) -> Outcome:
    """E5 with ``style``'s teacher."""
    began = time.perf_counter()
    learned, precise, runs = collect(settings, advance, style)
    return outcome(learned, precise, runs, time.perf_counter() - began, style.name)
