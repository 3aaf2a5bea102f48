"""``cprim learn`` under the decode limits: a bomb is one line and exit 2, by the variable."""

import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "pipeline" / "logs"))

from mcap_bombs import write_bomb

CPRIM = str(Path(sys.executable).parent / "cprim")


def _learn(path: Path, **env: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [CPRIM, "learn", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env={**os.environ, **env},
    )


def test_cprim_learn_refuses_a_bomb_in_one_line(tmp_path):
    bomb = write_bomb(tmp_path / "bomb.mcap", actual_bytes=128 << 20)
    result = _learn(bomb)
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr.count("\n") == 1
    assert "134217728 bytes uncompressed" in result.stderr
    assert f"limit of {64 << 20} bytes per chunk" in result.stderr  # the default
    smaller = _learn(
        write_bomb(tmp_path / "small.mcap", actual_bytes=2 << 20, chunks=3),
        CPRIM_MAX_DECOMPRESSED_BYTES=str(4 << 20),
    )
    assert smaller.returncode == 2
    assert f"limit of {4 << 20} bytes per file" in smaller.stderr


def test_a_bad_limit_variable_is_one_line(tmp_path):
    result = _learn(tmp_path / "any.mcap", CPRIM_MAX_CHUNK_BYTES="lots")
    assert result.returncode == 2
    assert result.stderr.startswith("cprim: error: CPRIM_MAX_CHUNK_BYTES: ")
    assert result.stderr.count("\n") == 1
