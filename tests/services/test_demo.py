"""``cprim demo`` end to end, with few starts: real MuJoCo, real files, a real process."""

import json
import subprocess
import sys
from pathlib import Path

CPRIM = str(Path(sys.executable).parent / "cprim")


def test_demo_teaches_learns_and_executes(tmp_path):
    out = tmp_path / "demo"
    result = subprocess.run(
        [CPRIM, "demo", "--out", str(out), "--starts", "2"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    for lesson, axes in (("funnel", 2), ("groove", 1), ("free", 0)):
        record = json.loads((out / "records" / f"{lesson}.json").read_text())
        assert len(record["compliant_axes"]) == axes
        assert (out / "figures" / f"{lesson}.png").read_bytes()[:4] == b"\x89PNG"
        assert len(list((out / "demonstrations" / lesson).glob("*.mcap"))) == 2
    report = (out / "report.md").read_text()
    # Every execution row of the report: 2 of 2 starts succeeded.
    rows = [line for line in report.splitlines() if line.startswith("| ") and "/" in line]
    assert len(rows) == 4
    assert all("| 2/2 |" in row for row in rows), report
    assert "funnel-shifted" in result.stdout
