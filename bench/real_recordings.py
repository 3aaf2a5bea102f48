"""The real invariants_mat recordings: compensation, segments and leave-one-out learning.

Run as ``.venv/bin/python -m bench.real_recordings [--out bench/results/real] [--data DIR]``.
Prints the tables, writes ``report.md`` and PNG figures into the output folder. There is no
ground truth in these files; the report says what the numbers show and what they cannot.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from bench.real_figures import compensation_figure, loo_figure, segments_figure
from bench.real_metrics import (
    OFFSET_DEG,
    CompensationRow,
    Fold,
    Trial,
    compensation_row,
    contact_parts,
    leave_one_out,
    load_trial,
    placement_groups,
    segments_of,
)
from bench.real_peg6d import peg_rows, peg_table
from bench.real_report import write_report
from cprim.pipeline import analyse
from cprim.pipeline.errors import PipelineError
from cprim.pipeline.segmentation import motion_signals
from cprim.schemas import Demonstration, LearningParams
from cprim.schemas.segmentation import Segment, SegmentationParams

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data" / "invariants_mat"


def compensation_table(rows: Sequence[CompensationRow]) -> Table:
    table = Table(title="Compensation: apparent mass (kg) of what follows the orientation")
    for column in (
        "trial", "tilt deg", "mass", "k_xy raw", "k_xy comp", "k_tq raw", "k_tq comp",
        "|F| raw", "|F| comp",
    ):  # fmt: skip
        table.add_column(column, justify="right")
    for r in rows:
        table.add_row(
            r.name,
            f"{r.tilt_deg[0]:.0f}-{r.tilt_deg[1]:.0f}",
            f"{r.mass_kg:.3f}",
            *(f"{v:+.3f}" for v in (*r.k_xy, *r.k_torque)),
            *(f"{v:.1f}" for v in r.force_median_n),
        )
    return table


def segment_table(trials: Sequence[Trial], segments: dict[str, list[Segment]]) -> Table:
    table = Table(title="Automatic segments (s from the first sample)")
    for column in ("trial", "duration", "segments", "spans"):
        table.add_column(column)
    for trial in trials:
        t0 = int(trial.demo.pose_t_ns[0])
        spans = "; ".join(
            f"{(s.start_ns - t0) * 1e-9:.2f}-{(s.end_ns - t0) * 1e-9:.2f} {s.label} "
            f"({s.reason.value})"
            for s in segments[trial.name]
        )
        table.add_row(
            trial.name, f"{trial.demo.duration_s:.2f}", str(len(segments[trial.name])), spans
        )
    return table


def loo_table(folds: Sequence[Fold], reference: dict[str, np.ndarray]) -> Table:
    table = Table(title="Leave-one-out: left-out windows whose polygon holds the learned direction")
    offset = f"{OFFSET_DEG:.0f} deg off"
    for column in ("trial", "learned from", "windows", "holding", "share", offset,
                   "train share", "axes", "deg to pool", "note"):  # fmt: skip
        table.add_column(column, justify="right")
    for f in folds:
        angle = ""
        if f.direction is not None and f.pool in reference:
            cosine = float(np.clip(np.dot(f.direction, reference[f.pool]), -1.0, 1.0))
            angle = f"{np.degrees(np.arccos(cosine)):.1f}"
        table.add_row(
            f.name,
            f.pool,
            str(f.n_windows),
            str(f.n_contain),
            f"{f.share:.2f}" if f.n_windows else "-",
            f"{f.offset_share:.2f}" if f.n_windows else "-",
            f"{f.train_share:.2f}" if f.direction is not None else "-",
            str(f.n_axes) if f.direction is not None else "-",
            angle,
            f.error,
        )
    return table


def pools_of(trials: Sequence[Trial]) -> dict[str, list[str]]:
    """All trials of a kind; and each placement of at least three trials on its own."""
    pools: dict[str, list[str]] = {f"all {trials[0].kind}": [t.name for t in trials]}
    groups = placement_groups(trials)
    for group in sorted(set(groups.values())):
        members = [name for name, g in groups.items() if g == group]
        if 3 <= len(members) < len(trials):
            pools[f"{trials[0].kind} placement {group}"] = members
    return pools


def learn_pools(
    parts: dict[str, list[Demonstration]], pools: dict[str, list[str]], params: LearningParams
) -> dict[str, dict[str, object]]:
    learned: dict[str, dict[str, object]] = {}
    for pool, names in pools.items():
        try:
            result = analyse([d for n in names for d in parts[n]], params)
        except PipelineError as exc:
            learned[pool] = {"error": str(exc)}
            continue
        learned[pool] = {
            "direction": np.asarray(result.record.direction),
            "axes": len(result.record.compliant_axes),
            "margin_deg": float(np.degrees(result.margin_rad)),
            "inliers": float(result.inliers.mean()),
            "windows": len(result.polygons),
        }
    return learned


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "real")
    parser.add_argument("--data", type=Path, default=DATA)
    args = parser.parse_args(argv)
    console = Console(width=160)
    if not args.data.is_dir():
        console.print(f"[red]no recordings at {args.data}[/]")
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    seg_params, params = SegmentationParams(), LearningParams()
    report: dict[str, object] = {"out": args.out, "data": args.data}
    for kind in ("contour", "peg"):
        trials = [load_trial(p) for p in sorted((args.data / kind).glob("*.dat"))]
        rows = [compensation_row(t) for t in trials]
        segments = {t.name: segments_of(t, seg_params) for t in trials}
        for trial in trials:
            signals = motion_signals(trial.demo, seg_params)
            name = trial.name.replace(" ", "_")
            segments_figure(
                trial, signals, segments[trial.name], seg_params, args.out / f"segments_{name}.png"
            )
        compensation_figure(rows, args.out / f"compensation_{kind}.png")
        parts = {t.name: contact_parts(t, segments[t.name]) for t in trials}
        pools = pools_of(trials)
        learned = learn_pools(parts, pools, params)
        folds = leave_one_out(parts, pools, params)
        loo_figure(folds, args.out / f"loo_{kind}.png")
        reference = {p: v["direction"] for p, v in learned.items() if "direction" in v}
        console.print(compensation_table(rows))
        console.print(segment_table(trials, segments))
        console.print(loo_table(folds, reference))  # type: ignore[arg-type]
        report[kind] = {
            "trials": trials, "rows": rows, "segments": segments, "pools": pools,
            "learned": learned, "folds": folds,
        }  # fmt: skip
    report["peg6d"] = peg_rows(args.data)
    console.print(peg_table(report["peg6d"]))  # type: ignore[arg-type]
    path = write_report(report)
    console.print(f"report: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
