"""E4 (Fig. 12): reproduction from random starts, on the funnel and on changed funnels.

Learning: 2 perpendicular demonstrations on ``funnel`` (the scene's default starts, at
azimuths 0 and 90 degrees), each going all the way to the bottom (teacher goal radius
0.5 mm, so the DMP's learned goal is the bottom, not 3 mm short of it) -> the 2-axis
primitive. For the groove, its own primitive from 2 groove demonstrations (one from each
wall); the funnel primitive is run there too.

Reproduction: ``Settings.e4_starts`` random starts per scene over the whole workpiece
(:func:`bench.paper.e4_workpiece.draw_starts`: 1 cm from a funnel's axis up to its rim at
8 cm, any azimuth, beyond the demonstrations' 6 cm; 1 cm from the groove's line up to the
top of either wall at 5.66 cm), the same starts for every controller:

- the learned primitive (``services.cell_run.reproduce``);
- the same primitive with its direction (and axes) turned 5 degrees, the size of a
  person's teaching error, towards 0, 90, 180 and 270 degrees in turn over the starts;
- the same primitive with 0 compliant axes (``axes=0``: stiff on every axis);
- a DMP learned on ONE of the demonstrations, tracked by a stiff impedance
  (:mod:`bench.paper.dmp`) through the same ``execute`` loop and MuJoCo backend.

Every run is judged by ``services.executor.results.judge``: a stall or travel stop
within 2 mm of the funnel's rest point (the groove's rest line). Success is tabled by
start distance band too (:func:`bench.paper.e4_workpiece.band_table`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from bench.paper import Advance, Claim, Outcome, Settings, TableData
from bench.paper.e4_runs import (
    FUNNEL_OFF,
    FUNNELS,
    GROOVE_OFF,
    SCENES,
    E4Data,
    Runs,
    controllers,
    error_rows,
    learn_all,
    measure,
    traces_of,
)
from bench.paper.e4_workpiece import (
    DIRECTION_ERROR_DEG,
    FUNNEL_BANDS_M,
    GROOVE_BANDS_M,
    band_table,
    bands_m,
    draw_starts,
    worst_band,
)
from cprim.pipeline.synthetic.person import TeachingStyle
from cprim.schemas import PrimitiveRecord
from cprim.schemas.arrays import FloatArray
from cprim.services.executor.backend import Trace
from cprim.services.executor.travel import TravelRule
from cprim.services.sim.params import CellParams
from cprim.services.sim.scenes import build_scene

GOAL_SUCCESS = 0.95
DOCS_WITHIN_M = 0.25e-3
DOCS_DMP_MISS_M = (0.017, 0.028)


def work_units(settings: Settings) -> int:
    per_scene = {name: 6 if name == "groove" else 4 for name in SCENES}
    return settings.e4_starts * sum(per_scene.values()) + len(SCENES)


def collect(settings: Settings, advance: Advance, style: TeachingStyle) -> E4Data:
    learned = learn_all(settings, style)
    starts: dict[str, FloatArray] = {}
    distances: dict[str, FloatArray] = {}
    runs: list[Runs] = []
    traces: dict[tuple[str, str], list[Trace]] = {}
    for index, name in enumerate(SCENES):
        scene = build_scene(name, CellParams().tool_radius_m)
        drawn = draw_starts(scene, settings.e4_starts, settings.rng(4, index))
        starts[name], distances[name] = drawn.tool_centres_m, drawn.distance_m
        for label, record, how in controllers(name, learned) + error_rows(name, learned):
            runs.append(measure(scene, label, record, how, starts=starts[name], advance=advance))
        traces.update(traces_of(scene, learned))
        advance()
    return E4Data(style.name, learned, starts, distances, runs, traces)


def band_tables(data: E4Data) -> list[TableData]:
    """Success by start distance band: the funnel variants, and the groove."""
    tables = []
    for title, edges, names in (
        ("the funnel's axis (demonstrations: 6 cm, rim: 8 cm)", FUNNEL_BANDS_M, FUNNELS),
        ("the groove's line (demonstrations: 5 cm, tops: 5.66 cm)", GROOVE_BANDS_M, ("groove",)),
    ):
        rows = [
            (r.scene, r.controller, data.start_distance_m[r.scene], r.success)
            for r in data.runs
            if r.scene in names
        ]
        tables.append(band_table(f"E4: success by the start's distance from {title}", edges, rows))
    return tables


def _worst(data: E4Data, runs: Runs) -> str:
    return worst_band(data.start_distance_m[runs.scene], runs.success, bands_m(runs.scene))


def _stops(stops: list[str]) -> str:
    kinds, counts = np.unique(np.array(stops), return_counts=True)
    return ", ".join(f"{k} {c}" for k, c in zip(kinds.tolist(), counts.tolist(), strict=True))


def _mm(values: FloatArray, q: float) -> str:
    return f"{1e3 * float(np.percentile(values, q)):.2f}"


def results_table(data: E4Data) -> TableData:
    rows = [
        [
            r.scene,
            r.controller,
            f"{int(r.success.sum())}/{len(r.success)} ({r.rate:.0%})",
            _mm(r.distance_m, 50),
            _mm(r.distance_m, 90),
            _mm(r.distance_m, 100),
            f"{np.median(r.peak_force_n):.1f} / {r.peak_force_n.max():.1f}",
            f"{np.median(r.duration_s):.1f}",
            _stops(r.stops),
        ]
        for r in data.runs
    ]
    header = [
        "scene",
        "controller",
        "success",
        "median mm",
        "p90 mm",
        "max mm",
        "peak force N med/max",
        "time s",
        "stops",
    ]
    return TableData("E4: reproduction from the same random starts", header, rows)


def _travel_text(record: PrimitiveRecord) -> str:
    rule = TravelRule(record.execution, record.direction)
    return (
        f"learned travel {1e3 * record.execution.travel_m:.0f} mm (bound "
        f"{1e3 * rule.bound_m:.0f} mm, hard cap in contact {1e3 * rule.cap_m:.0f} mm)"
    )


def _learned_note(data: E4Data) -> str:
    funnel, groove = data.learned.funnel, data.learned.groove
    bottom = build_scene("funnel").goal
    miss = 1e3 * bottom.distance_m(data.learned.funnel_dmp.learned_goal_m)
    return (
        f"Funnel primitive: direction ({', '.join(f'{v:+.3f}' for v in funnel.direction)}), "
        f"{funnel.n_compliant_axes} compliant axes, speed "
        f"{1e3 * funnel.execution.speed_m_s:.0f} mm/s, force limit "
        f"{funnel.execution.force_limit_n:.0f} N (set-point cap half of it), "
        f"{_travel_text(funnel)}. Groove primitive: direction "
        f"({', '.join(f'{v:+.3f}' for v in groove.direction)}), "
        f"{groove.n_compliant_axes} compliant axis, {_travel_text(groove)}. A start farther "
        "from the goal than the learned bound goes on past it while it progresses along "
        "the direction under contact (services.executor.travel). The DMP's learned goal "
        f"(the end of demonstration 1) is {miss:.2f} mm from the funnel's rest point. The DMP is "
        "tracked with F = clip(K(x_ref - x), cap) + D(xdot_ref - xdot), K = 500 N/m, "
        "zeta = 0.7, the same force cap, force limit, stall rule and time limit as the "
        "primitive. On the groove the funnel primitive (2 axes, straight down) is run as "
        "well as the groove's own primitive; the stiff row there is the funnel primitive "
        "with axes=0."
    )


def _dmp_note(data: E4Data) -> str:
    goal = data.learned.funnel_dmp.learned_goal_m
    offsets = {s: 1e3 * build_scene(s).goal.distance_m(goal) for s in FUNNELS}
    reached = {
        s: 1e3 * float(np.median(data.get(s, "DMP (1 funnel demo)").distance_m)) for s in FUNNELS
    }
    return (
        "The DMP goes back to the goal it learned, wherever the funnel is: its learned goal "
        "is "
        + ", ".join(f"{offsets[s]:.1f} mm" for s in FUNNELS)
        + " from the rest point of "
        + ", ".join(FUNNELS)
        + ", and it ends "
        + ", ".join(f"{reached[s]:.2f} mm" for s in FUNNELS)
        + " from it. On the curved funnel the learned goal hovers above its shallower "
        "bottom (within 2 mm, so counted a success, with almost no contact force); on the "
        "tilted funnel the learned goal lies inside the material under the +x wall, and "
        "the capped tracker holds the tool against that wall, which is why the miss is "
        "smaller than the goal's offset; on the shifted funnel it stays on the wall above "
        "the learned goal. From starts on the other side the DMP first swings over to the "
        "side it was shown (the forcing term reproduces the demonstrated path, Fig. 12a). "
        "The stiff controller descends until it touches a wall and stops there, its "
        "spring at the cap."
    )


def _in_range(distance_m: float) -> str:
    if DOCS_DMP_MISS_M[0] <= distance_m <= DOCS_DMP_MISS_M[1]:
        return "in the docs' range"
    return "below the docs' range" if distance_m < DOCS_DMP_MISS_M[0] else "above it"


def outcome(data: E4Data, figures: list[tuple[Path, str]], seconds: float) -> Outcome:
    result = Outcome(
        "e4", "E4 - reproduction on the funnel, changed funnels and the groove (Fig. 12)"
    )
    result.figures += figures
    result.tables += [results_table(data), *band_tables(data)]
    primitive = [data.get(s, "2-axis primitive (funnel)") for s in FUNNELS]
    result.claims.append(
        Claim(
            "E4",
            "2 perpendicular demonstrations suffice: the funnel motion is reproduced from "
            "starts anywhere over the funnel up to its rim (the demonstrations started at "
            "6 of its 8 cm), also tilted 15° (and shifted, curved)",
            ", ".join(f"{r.scene} {r.rate:.0%}" for r in primitive)
            + "; lowest band: "
            + ", ".join(f"{r.scene} {_worst(data, r)}" for r in primitive),
            f">= {GOAL_SUCCESS:.0%} on every funnel variant",
            all(r.rate >= GOAL_SUCCESS for r in primitive),
        )
    )
    off = [data.get(s, FUNNEL_OFF) for s in FUNNELS] + [data.get("groove", GROOVE_OFF)]
    result.claims.append(
        Claim(
            "E4",
            f"the runs survive a person's teaching error: the learned direction (and axes) "
            f"turned {DIRECTION_ERROR_DEG:g}° (towards 4 azimuths in turn), from the same starts",
            ", ".join(f"{r.scene} {r.rate:.0%} (lowest band: {_worst(data, r)})" for r in off),
            f">= {GOAL_SUCCESS:.0%} on every variant",
            all(r.rate >= GOAL_SUCCESS for r in off),
        )
    )
    p90 = max(float(np.percentile(r.distance_m, 90)) for r in primitive)
    result.claims.append(
        Claim(
            "E4",
            "docs: the 2-axis primitive ends within 0.25 mm of the funnel's bottom",
            f"worst p90 over the funnel variants {1e3 * p90:.2f} mm (median "
            + ", ".join(f"{1e3 * np.median(r.distance_m):.2f}" for r in primitive)
            + " mm)",
            "p90 <= 0.25 mm",
            p90 <= DOCS_WITHIN_M,
        )
    )
    dmp = [data.get(s, "DMP (1 funnel demo)") for s in ("funnel-shifted", "funnel-tilted")]
    result.claims.append(
        Claim(
            "E4",
            "docs: a DMP from one demonstration misses a shifted or rim-tilted funnel's "
            "bottom by 17-28 mm",
            "; ".join(
                f"{r.scene}: median {1e3 * np.median(r.distance_m):.1f} mm "
                f"({_in_range(float(np.median(r.distance_m)))}), success {r.rate:.0%}"
                for r in dmp
            )
            + "; on the same funnel "
            + f"{data.get('funnel', 'DMP (1 funnel demo)').rate:.0%} success",
            "baseline, reported",
            None,
        )
    )
    stiff = [data.get(s, "stiff, 0 axes (funnel, axes=0)") for s in FUNNELS]
    result.claims.append(
        Claim(
            "E4",
            "a stiff (0-axis) controller cannot use the funnel's walls",
            ", ".join(f"{r.scene} {r.rate:.0%}" for r in stiff)
            + f" success; median miss {1e3 * np.median([r.distance_m for r in stiff]):.1f} mm",
            "baseline, reported",
            None,
        )
    )
    groove = data.get("groove", "groove primitive (1 axis)")
    result.claims.append(
        Claim(
            "E4",
            "reproduction down the valley after two demonstrations, from both walls up to "
            "their top",
            f"groove primitive {groove.rate:.0%}, lowest band: {_worst(data, groove)} (median "
            f"{1e3 * np.median(groove.distance_m):.2f} mm); funnel primitive on the groove "
            f"{data.get('groove', '2-axis primitive (funnel)').rate:.0%}",
            f">= {GOAL_SUCCESS:.0%}",
            groove.rate >= GOAL_SUCCESS,
        )
    )
    result.notes += [_learned_note(data), _dmp_note(data)]
    result.seconds = seconds
    result.claims = [dataclasses.replace(c, teacher=data.teacher) for c in result.claims]
    return result
