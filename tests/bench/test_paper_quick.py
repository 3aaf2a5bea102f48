"""``python -m bench.paper --quick --check``: every file written, the exit status as claimed.

On the quick counts the goals themselves may be missed; what is asserted is that
``--check``'s exit status and its lines agree with the claims' met flags in ``claims.json``
and the report.
"""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FIGURES = (
    "e1_fig8_boxplot_human.png",
    "e1_pair_learning_human.png",
    "e2_fig9_bic_human.png",
    "e3_fig11_side_human.png",
    "e4_fig12_trajectories.png",
    "e4_final_distance.png",
)


def test_quick_check_run_exits_as_its_claims_say(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "bench.paper", "--quick", "--check", "--out", str(tmp_path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    claims = json.loads((tmp_path / "claims.json").read_text(encoding="utf-8"))
    missed = [c for c in claims if c["met"] is False]
    assert done.returncode == (1 if missed else 0), done.stderr[-3000:]
    named = [line for line in done.stdout.splitlines() if line.startswith("goal missed: ")]
    assert named == [
        f"goal missed: {c['experiment']} [{c['teacher'] or '-'}] {c['claim']}: "
        f"{c['measured']} (goal {c['goal']})"
        for c in missed
    ]

    report = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert report.startswith("# Section IV")
    teacher_at = report.index("| teacher | wander, deg | bias, deg |")
    summary_at = report.index("| teacher | claim (paper / docs) | re-measured here |")
    assert teacher_at < summary_at
    assert "\n| human | 8-12 | 5-10 |" in report
    for key in ("E1", "E2", "E3", "E4", "E5", "speed"):
        assert any(c["experiment"] == key for c in claims), key
    for scene in ("free", "wall", "groove", "funnel"):
        assert any(c["experiment"] == "E2" and f", {scene}, " in c["claim"] for c in claims)
    goals = [c for c in claims if c["met"] is not None]
    assert f"{len(goals) - len(missed)} of {len(goals)} goals met" in report
    for c in claims:
        verdict = {True: "MET", False: "NOT MET", None: "(baseline)"}[c["met"]]
        assert f"| {c['goal']} | {verdict} |" in report
        if c["experiment"] in ("E1", "E2", "E3"):
            assert c["teacher"] == "human"
            assert c["claim"].startswith("human teacher")
    for name in FIGURES:
        png = tmp_path / name
        assert png.stat().st_size > 10_000, name
        assert f"]({name})" in report
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
