"""Figures of ``bench.real_recordings``: segments per trial, compensation, leave-one-out.

Each figure is drawn on an Agg canvas of its own (no ``pyplot`` state) and written as PNG.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from bench.real_metrics import OFFSET_DEG, CompensationRow, Fold, Trial
from cprim.pipeline.segmentation import MotionSignals
from cprim.schemas.segmentation import Segment, SegmentationParams

_SHADE = {"contact": "tab:orange", "free": "tab:blue"}


def _save(figure: Figure, path: Path) -> Path:
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=90)
    return path


def segments_figure(
    trial: Trial,
    signals: MotionSignals,
    segments: Sequence[Segment],
    params: SegmentationParams,
    path: Path,
) -> Path:
    """Speed, force (raw and compensated), states and sensor tilt, segments shaded."""
    figure = Figure(figsize=(11.0, 8.5), layout="constrained")
    axes = figure.subplots(4, 1, sharex=True)
    t0 = int(trial.demo.pose_t_ns[0])
    t_s = (signals.t_ns - t0) * 1e-9
    speed, force, states, tilt = axes
    speed.plot(t_s, signals.speed_m_s * 100.0, color="black", lw=1.0)
    for value, style in ((params.speed_on_m_s, "--"), (params.speed_off_m_s, ":")):
        speed.axhline(value * 100.0, color="grey", ls=style, lw=0.8)
    speed.set_ylabel("tip speed, cm/s")
    wrench_s = (trial.streams.wrench_t_ns - t0) * 1e-9
    raw = np.linalg.norm(trial.streams.force_sensor_n, axis=1)
    force.plot(wrench_s, raw, color="grey", lw=0.6, label="raw reading |F|")
    force.plot(t_s, signals.force_n, color="black", lw=1.0, label="compensated |F| (smoothed)")
    for value, style in ((params.contact_on_n, "--"), (params.contact_off_n, ":")):
        force.axhline(value, color="tab:red", ls=style, lw=0.8)
    force.set_ylabel("force, N")
    force.legend(loc="upper right", fontsize=8)
    states.step(t_s, signals.moving.astype(float) + 2.0, where="post", color="black")
    states.step(t_s, signals.contact.astype(float), where="post", color="tab:red")
    states.set_yticks([0, 1, 2, 3], ["free", "contact", "still", "moving"])
    states.set_ylim(-0.3, 3.3)
    states.set_ylabel("state")
    gravity = trial.gravity_sensor
    tilt.plot(wrench_s, np.degrees(np.arccos(np.clip(-gravity[:, 2] / 9.81, -1, 1))), "k-")
    tilt.set_ylabel("sensor tilt, deg")
    tilt.set_xlabel("time, s")
    for segment in segments:
        start, end = (segment.start_ns - t0) * 1e-9, (segment.end_ns - t0) * 1e-9
        for axis in axes:
            axis.axvspan(start, end, color=_SHADE.get(segment.label, "tab:green"), alpha=0.18)
        speed.annotate(
            f"{segment.label}, ends: {segment.reason.value}",
            xy=(start, 1.0),
            xycoords=("data", "axes fraction"),
            va="top",
            fontsize=8,
        )
    figure.suptitle(f"{trial.name}: {len(segments)} segment(s) (dashed: on, dotted: off)")
    return _save(figure, path)


def compensation_figure(rows: Sequence[CompensationRow], path: Path) -> Path:
    """Apparent mass before and after compensation, per trial, for both estimators."""
    figure = Figure(figsize=(11.0, 6.5), layout="constrained")
    axes = figure.subplots(2, 1, sharex=True)
    x = np.arange(len(rows))
    for axis, attribute, title in (
        (axes[0], "k_xy", "force in the sensor's x-y plane vs gravity seen by the sensor"),
        (axes[1], "k_torque", "tip-contact torque residual vs weight torque"),
    ):
        before = np.array([getattr(r, attribute)[0] for r in rows])
        after = np.array([getattr(r, attribute)[1] for r in rows])
        axis.plot(x, before, "o", color="grey", label="raw reading")
        axis.plot(x, after, "s", color="tab:red", label="compensated")
        axis.step(
            np.r_[x - 0.5, x[-1] + 0.5],
            np.r_[[r.mass_kg for r in rows], rows[-1].mass_kg],
            where="post",
            color="black",
            lw=0.8,
            label="documented mass",
        )
        axis.axhline(0.0, color="black", lw=0.5)
        axis.set_ylabel("apparent mass, kg")
        axis.set_title(title, fontsize=10)
        axis.legend(fontsize=8, loc="upper left")
    axes[1].set_xticks(x, [r.name for r in rows], rotation=60, ha="right", fontsize=8)
    figure.suptitle("How much of the force follows the tool's orientation (0: none)")
    return _save(figure, path)


def loo_figure(folds: Sequence[Fold], path: Path) -> Path:
    """Share of the left-out trial's windows whose polygon holds the learned direction."""
    figure = Figure(figsize=(11.0, 4.5), layout="constrained")
    axis = figure.subplots()
    pools = sorted({f.pool for f in folds})
    colours = dict(zip(pools, ("tab:blue", "tab:orange", "tab:green", "tab:purple"), strict=False))
    x = np.arange(len(folds))
    shares = np.array([f.share for f in folds])
    axis.bar(x, np.nan_to_num(shares), color=[colours.get(f.pool, "grey") for f in folds])
    for pool in pools:
        axis.bar([np.nan], [np.nan], color=colours.get(pool, "grey"), label=f"learned from: {pool}")
    axis.set_xticks(x, [f"{f.name}" for f in folds], rotation=60, ha="right", fontsize=8)
    offsets = np.array([f.offset_share for f in folds])
    axis.plot(x, offsets, "k_", markersize=14, label=f"same test, {OFFSET_DEG:.0f} deg off")
    axis.set_ylim(0, 1.3)
    axis.set_ylabel("left-out windows holding it")
    axis.legend(fontsize=8, loc="upper center", ncols=4)
    figure.suptitle("Leave-one-out: does the direction learned from the others fit the trial?")
    return _save(figure, path)
