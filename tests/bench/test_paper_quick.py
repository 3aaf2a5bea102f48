"""Smoke test of ``python -m bench.paper --quick``: every file is written, every goal named."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIGURES = (
    "e1_fig8_boxplot.png",
    "e1_pair_learning.png",
    "e2_fig9_bic.png",
    "e3_fig11_side.png",
    "e4_fig12_trajectories.png",
    "e4_final_distance.png",
)


def test_quick_run_writes_the_report(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "bench.paper", "--quick", "--out", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert report.startswith("# Section IV")
    assert "| claim (paper / DESIGN) | re-measured here | goal | met? |" in report
    for key in ("| E1 |", "| E2 |", "| E3 |", "| E4 |", "| speed |"):
        assert key in report
    assert "goals met" in report
    for name in FIGURES:
        png = tmp_path / name
        assert png.stat().st_size > 10_000, name
        assert f"]({name})" in report
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
