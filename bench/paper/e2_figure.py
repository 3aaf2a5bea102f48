"""The figure of E2 (Figs. 9a-c): BIC of the whole pools, decisions per set size.

Top row: the BIC of the 0/1/2-axis models learned from each scene's whole pool (the
paper's Figs. 9a-c, one bar chart per scene). Bottom row: per set size, how many sets chose
0, 1 and 2 axes. Right: the share of correct decisions per scene and set size, and the
BIC rule.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

if TYPE_CHECKING:
    from bench.paper.e2_axes import SceneDecisions

_NAMES = ("0 axes", "1 axis", "2 axes")
_COLOURS = ("tab:blue", "tab:orange", "tab:green")
_RULE = (
    "lowest BIC wins; dropping the\ncommon -n ln(2 pi sigma):\n\n"
    "1 axis beats 0 when\n  S0 - S1 > sigma ln n\n2 axes beat 1 when\n  S1 > sigma ln n\n\n"
    "S0 = sum |phi_a|^2\nS1 = sum of squared distances\n      to the fitted line\n\n"
    "sets: groove = half per wall,\nfunnel = perpendicular sides"
)


def bic_figure(
    decisions: Sequence[SceneDecisions], sizes: Sequence[int], teacher: str, path: Path
) -> Path:
    """Draw the figure into ``path`` (PNG) and return it."""
    fig = Figure(figsize=(16.0, 8.0), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.subplots(2, len(decisions) + 1, width_ratios=[1.0] * len(decisions) + [0.9])
    for col, d in enumerate(decisions):
        top, bottom = grid[0, col], grid[1, col]
        colours = ["tab:blue" if i == d.full_axes else "0.75" for i in range(3)]
        bars = top.bar(_NAMES, d.full_bic, color=colours, edgecolor="black")
        top.bar_label(bars, labels=[f"{v:.1f}" for v in d.full_bic], padding=3, fontsize=9)
        low, high = min(0.0, float(d.full_bic.min())), max(0.0, float(d.full_bic.max()))
        pad = 0.15 * max(high - low, 1.0)
        top.set_ylim(low - pad, high + pad)
        top.axhline(0.0, color="black", lw=0.7)
        top.set_title(
            f"{d.scene}: all {d.n_demos} demonstrations\n"
            f"truth {d.truth}, chosen {d.full_axes} (lowest BIC)",
            fontsize=10,
        )
        top.set_ylabel("BIC")
        top.grid(visible=True, axis="y", ls=":", color="gray")
        shares = np.array([d.counts(size) / max(len(d.sets[size]), 1) for size in sizes])
        below = np.zeros(len(sizes))
        labels = [str(size) for size in sizes]
        for axes in range(3):
            bottom.bar(
                labels, shares[:, axes], bottom=below, color=_COLOURS[axes], label=_NAMES[axes]
            )
            below += shares[:, axes]
        bottom.set_ylim(0.0, 1.18)
        bottom.set_yticks(np.linspace(0.0, 1.0, 6))
        bottom.set_xlabel("demonstrations per set")
        bottom.set_ylabel("share of sets")
        bottom.set_title(f"{d.scene}: chosen axes (truth {d.truth})", fontsize=10)
        if col == 0:
            bottom.legend(loc="upper center", ncols=3, fontsize=8)
    correct = np.array([[d.correct(size) for size in sizes] for d in decisions])
    ax = grid[0, -1]
    ax.imshow(correct, cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
    for (i, j), value in np.ndenumerate(correct):
        ax.text(j, i, f"{value:.0%}", ha="center", va="center", fontsize=11)
    ax.set_xticks(range(len(sizes)), [str(s) for s in sizes])
    ax.set_yticks(range(len(decisions)), [d.scene for d in decisions])
    ax.set_xlabel("demonstrations per set")
    ax.set_title("correct decisions (goal >= 95 %)", fontsize=10)
    text = grid[1, -1]
    text.set_axis_off()
    text.text(0.0, 0.95, _RULE, va="top", family="monospace", fontsize=9, transform=text.transAxes)
    fig.suptitle(
        f"Figs. 9a-c re-measured ({teacher} teacher): BIC = k ln n - 2 ln L, k = 0/1/2, "
        "sigma = 0.03 rad²",
        fontsize=12,
    )
    fig.savefig(path)
    return path
