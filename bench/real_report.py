"""``report.md`` of ``bench.real_recordings``: the tables, and what they do and do not show."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from bench.real_metrics import OFFSET_DEG, CompensationRow, Fold, Trial, placement_groups
from bench.real_peg6d import markdown_section


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _loading(trials: Sequence[Trial]) -> str:
    rows = []
    for t in trials:
        seconds = t.demo.duration_s
        rows.append(
            [
                t.name,
                str(t.streams.n_rows),
                f"{t.streams.n_rows / seconds:.0f}",
                f"{len(t.streams.pose_t_ns)} ({len(t.streams.pose_t_ns) / seconds:.1f} Hz)",
                f"{len(t.streams.wrench_t_ns)} ({len(t.streams.wrench_t_ns) / seconds:.1f} Hz)",
                f"{seconds:.2f}",
            ]
        )
    header = ["trial", "rows", "rows/s", "pose changes", "wrench changes", "s"]
    return _table(header, rows)


def _compensation(rows: Sequence[CompensationRow]) -> str:
    return _table(
        [
            "trial",
            "tilt deg",
            "mass kg",
            "k_xy raw",
            "k_xy comp",
            "k_tq raw",
            "k_tq comp",
            "median abs F raw",
            "comp",
        ],
        [
            [
                r.name,
                f"{r.tilt_deg[0]:.0f}-{r.tilt_deg[1]:.0f}",
                f"{r.mass_kg:.3f}",
                *(f"{v:+.3f}" for v in (*r.k_xy, *r.k_torque)),
                *(f"{v:.1f}" for v in r.force_median_n),
            ]
            for r in rows
        ],
    )


def _segments(trials: Sequence[Trial], segments: dict[str, list[Any]]) -> str:
    rows = []
    for t in trials:
        t0 = int(t.demo.pose_t_ns[0])
        spans = "; ".join(
            f"{(s.start_ns - t0) * 1e-9:.2f}-{(s.end_ns - t0) * 1e-9:.2f} s {s.label} "
            f"(ends: {s.reason.value})"
            for s in segments[t.name]
        )
        rows.append([t.name, f"{t.demo.duration_s:.2f}", str(len(segments[t.name])), spans])
    return _table(["trial", "s", "segments", "spans"], rows)


def _placements(trials: Sequence[Trial]) -> str:
    groups = placement_groups(trials)
    rows = []
    for t in trials:
        start = t.demo.position_m[0]
        travel = t.demo.position_m[-1] - start
        rows.append(
            [
                t.name,
                groups[t.name],
                "(" + ", ".join(f"{v:+.2f}" for v in start) + ")",
                "(" + ", ".join(f"{v:+.2f}" for v in travel / np.linalg.norm(travel)) + ")",
                f"{np.linalg.norm(travel):.2f}",
            ]
        )
    return _table(["trial", "placement", "tip start, m", "travel direction", "travel, m"], rows)


def _learned(learned: dict[str, dict[str, Any]]) -> str:
    rows = []
    for pool, v in learned.items():
        if "error" in v:
            rows.append([pool, "-", "-", "-", "-", "-", v["error"][:80]])
            continue
        d = v["direction"]
        rows.append(
            [
                pool,
                "(" + ", ".join(f"{c:+.3f}" for c in d) + ")",
                str(v["axes"]),
                f"{v['margin_deg']:.2f}",
                f"{v['inliers']:.2f}",
                str(v["windows"]),
                "",
            ]
        )
    header = ["learned from", "direction (base)", "axes", "margin deg", "inliers", "windows", ""]
    return _table(header, rows)


def _folds(folds: Sequence[Fold]) -> str:
    rows = [
        [
            f.name,
            f.pool,
            str(f.n_windows),
            str(f.n_contain),
            f"{f.share:.2f}" if f.n_windows else "-",
            f"{f.offset_share:.2f}" if f.n_windows else "-",
            f"{f.train_share:.2f}" if f.direction is not None else "-",
            str(f.n_axes) if f.direction is not None else "-",
            f.error,
        ]
        for f in folds
    ]
    header = ["left out", "learned from", "windows", "holding", "share",
              f"{OFFSET_DEG:.0f} deg off", "train share", "axes", "note"]  # fmt: skip
    return _table(header, rows)


def _median(values: Sequence[float]) -> str:
    return f"{float(np.median(values)):+.3f}"


def _pool_share(folds: Sequence[Fold], pool: str, names: Sequence[str] | None = None) -> str:
    chosen = [f for f in folds if f.pool == pool and f.n_windows and (not names or f.name in names)]
    if not chosen:
        return "-"
    return f"{sum(f.n_contain for f in chosen) / sum(f.n_windows for f in chosen):.2f}"


def _reflow(text: str, width: int = 92) -> str:
    """Re-wrap paragraphs and ``- `` items (the f-string substitutions leave ragged lines)."""
    blocks = []
    for block in text.strip().split("\n\n"):
        items = block.replace("\n- ", "\n\x00- ").split("\n\x00")
        blocks.append(
            "\n".join(
                textwrap.fill(
                    " ".join(item.split()),
                    width,
                    subsequent_indent="  " if item.startswith("- ") else "",
                    break_on_hyphens=False,
                )
                for item in items
            )
        )
    return "\n\n".join(blocks)


def _offset_share(folds: Sequence[Fold], pools: Sequence[str]) -> str:
    chosen = [f for f in folds if f.pool in pools and f.n_windows]
    if not chosen:
        return "-"
    weights = np.array([f.n_windows for f in chosen], dtype=float)
    return f"{np.average([f.offset_share for f in chosen], weights=weights):.2f}"


def _findings(contour: dict[str, Any], peg: dict[str, Any]) -> str:
    c_rows, p_rows = contour["rows"], peg["rows"]
    c_mass, p_mass = c_rows[0].mass_kg, p_rows[0].mass_kg
    small_peg = sum(abs(r.k_xy[0]) < p_mass / 3 for r in p_rows)
    c_folds, p_folds = contour["folds"], peg["folds"]
    placement_pools = [p for p in contour["pools"] if "placement" in p]
    per_placement = ", ".join(f"{p}: {_pool_share(c_folds, p)}" for p in placement_pools)
    groups = placement_groups(contour["trials"])
    members: dict[str, list[str]] = {}
    for name, group in groups.items():
        members.setdefault(group, []).append(name)
    largest = max(members, key=lambda g: len(members[g]))
    singles = [names[0] for names in members.values() if len(names) == 1]
    all_pool = f"all {contour['trials'][0].kind}"
    k_spread = [r.k_xy[0] for r in c_rows]
    forces = [r.force_median_n[1] for r in c_rows]
    return f"""
**Compensation.** The weight the sensor carries is small against the contact: contour
{c_mass * 9.81:.2f} N against a median contact of
{np.median([r.force_median_n[1] for r in c_rows]):.1f} N, peg {p_mass * 9.81:.2f} N against
{np.median([r.force_median_n[1] for r in p_rows]):.1f} N. Compensation changes the median
contour force by {np.median([r.force_median_n[0] - r.force_median_n[1] for r in c_rows]):.2f} N.

- *Contour*: the apparent mass in the sensor's x-y plane goes from a median of
  {_median([r.k_xy[0] for r in c_rows])} kg (raw) to {_median([r.k_xy[1] for r in c_rows])} kg
  (compensated), spread over {min(k_spread):+.2f}..{max(k_spread):+.2f} kg from trial to
  trial: the contact force ({min(forces):.0f}-{max(forces):.0f} N median) turns with the
  tool (the sensor tilts by up to {max(r.tilt_deg[1] for r in c_rows):.0f} degrees along
  the contour, and the push stays along the tool), and that swamps the {c_mass:.2f} kg of
  the weight. The torque estimator scatters as much (raw
  {min(r.k_torque[0] for r in c_rows):+.2f}..{max(r.k_torque[0] for r in c_rows):+.2f}
  kg): the contour wrench is not a point contact at the documented tool tip. These
  recordings can neither confirm nor refute the contour compensation; it subtracts the
  documented weight exactly (tests).
- *Peg*: here the data do speak, and they disagree with the documented mass. While the peg
  turns from about {np.median([r.tilt_deg[1] for r in p_rows]):.0f} degrees of tilt to
  upright, its raw force in the sensor's x-y plane
  does not follow gravity: median apparent mass {_median([r.k_xy[0] for r in p_rows])} kg,
  below a third of the documented {p_mass:.3f} kg in {small_peg} of {len(p_rows)} trials.
  Compensated with the documented mass it follows gravity the other way:
  {_median([r.k_xy[1] for r in p_rows])} kg. The torque estimator, which does not care
  about the contact force, agrees in sign and order: {_median([r.k_torque[0] for r in p_rows])}
  kg raw, {_median([r.k_torque[1] for r in p_rows])} kg compensated. So after compensation
  the peg force follows the orientation *more*, by about as much as the raw one follows it
  less than the model expects: the peg files behave as if the weight were already (mostly)
  removed by the recording software, or the documented mass does not apply to them. Until
  that is settled, read the peg files with a tool model of mass 0 (`--tool`), or
  re-calibrate; the default keeps the README's numbers.
- *Free parts*: no stretch of these recordings is known to be contact-free independently
  of the compensation (the contour raw force never drops below 5 N; the peg's state is
  itself decided by the compensated force), so "force magnitude in free space before vs
  after" would be circular and is not reported.

**Segments.** Every contour trial gives one contact segment covering the slide (the
recordings were already cut around it, so the segment starts when the tip speeds past
1 cm/s and ends at the final stop or the end of the file). The peg trials give a short
contact segment while the peg turns (the tip moves at about 1 cm/s; the motion is a
rotation, which the translational primitive does not describe) and usually a free segment
at the end when the peg is moved away.

**Leave-one-out.** Learned from the other {len(c_rows) - 1} contour trials, the direction is
held by {_pool_share(c_folds, all_pool)} of the left-out windows' polygons, but that pools
{len(members)} placements of the workpiece (table in section 4: the trials start in
different places and slide different ways, and the primitive's direction is in the base
frame). Learned within a placement: {per_placement}. Learned from all, the largest
placement ({largest}, {len(members[largest])} trials) fits
{_pool_share(c_folds, all_pool, members[largest])} and dominates the pooled direction;
the others fit less (trials alone in their placement: {", ".join(singles) or "none"},
{_pool_share(c_folds, all_pool, singles) if singles else "-"}). How specific is the test?
Directions {OFFSET_DEG:.0f} degrees off the learned one, all around it, pass
{_offset_share(c_folds, placement_pools)} of the same polygons (learned within a placement):
the polygons are wide (alpha = 20 degrees plus the angle between motion and push), so
containment shows that the trials agree to within roughly that angle, not more. Peg:
pooled {_pool_share(p_folds, "all peg")}, within the one placement with more than two
trials {", ".join(f"{p}: {_pool_share(p_folds, p)}" for p in peg["pools"] if "placement" in p)},
with {min(f.n_windows for f in p_folds)}-{max(f.n_windows for f in p_folds)} windows per
trial (the tip barely translates: the peg motion is a rotation about the tip).
"""


def write_report(report: dict[str, Any]) -> Path:
    """Write ``report.md`` into ``report["out"]``; return its path."""
    out = Path(report["out"])
    contour, peg = report["contour"], report["peg"]
    parts = [
        "# Real recordings (invariants_mat): compensation, segments, leave-one-out",
        (
            f"Data: `{report['data']}` (12 contour, 12 peg trials). Made by "
            "`.venv/bin/python -m bench.real_recordings`. There is no ground truth in these files."
        ),
        "## Findings",
        _reflow(_findings(contour, peg)),
        "## 1. Loading: repeated rows removed, one stream per signal",
        _loading(contour["trials"] + peg["trials"]),
        "## 2. Compensation: how much of the force follows the orientation",
        (
            "Apparent mass `k` (kg), least squares, seen from the sensor. `k_xy`: "
            "`F_xy = k g_xy + offset` in the sensor's x-y plane; `k_tq`: the torque left after "
            "taking a point contact at the tool tip out, `T - p_tip x F = k (c - p_tip) x g + "
            "offset`. With a contact force unrelated to the orientation, k is the tool's mass "
            "before compensation and 0 after. Median |F| in N."
        ),
        _compensation(contour["rows"]),
        _compensation(peg["rows"]),
        "![contour](compensation_contour.png)\n![peg](compensation_peg.png)",
        "## 3. Segments (automatic; the files carry no teach events)",
        _segments(contour["trials"], contour["segments"]),
        _segments(peg["trials"], peg["segments"]),
        (
            "One figure per trial: `segments_<kind>_<trial>.png` (speed, raw and compensated "
            "force, states, sensor tilt; segments shaded)."
        ),
        "## 4. Leave-one-out",
        (
            "Learn (`pipeline.analyse`, default parameters) from the contact segments of every "
            "other trial of a pool; cut the left-out trial's segments into windows, build their "
            "polygons with the learning's own projection rotation (`project_regions`) and count "
            "the polygons that contain the learned direction (`Polygons.contains`). "
            "'train share': the same share on the training windows (the consensus)."
        ),
        _placements(contour["trials"]),
        _learned(contour["learned"]),
        _folds(contour["folds"]),
        "![contour](loo_contour.png)",
        _placements(peg["trials"]),
        _learned(peg["learned"]),
        _folds(peg["folds"]),
        "![peg](loo_peg.png)",
    ]
    if "peg6d" in report:
        parts.append(markdown_section(report["peg6d"]))
    path = out / "report.md"
    path.write_text("\n\n".join(parts) + "\n", encoding="utf-8")
    return path
