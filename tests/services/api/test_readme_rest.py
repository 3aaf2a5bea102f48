"""The READMEs' curl examples run as they are against a real ``cprim serve``.

Every fenced ``sh`` block right after a ``<!-- rest-example -->`` line of README.md and
services/api/README.md is run with bash (``set -eo pipefail``: any failing command, and
``curl -f`` on any HTTP error, fails the block), in the page's order, in a working folder
holding two recorded logs with epoch-nanosecond stamps (``first.mcap``, ``second.mcap``)
as an ingest or ``cprim import`` writes them. The variables a block sets are handed to the
next, as in one terminal. ``CPRIM_API_URL`` and ``CPRIM_TOKEN`` point at the server, as the
pages say to export them. Each block must exit 0 and print JSON (one or more values).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from harness.launch import ServerProcess
from helpers import ROOT

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set

TOKEN = "readme-rest-admin-token-0123456789"  # noqa: S105 - a test server's
MARKER = "<!-- rest-example -->"
_BLOCK = re.compile(re.escape(MARKER) + r"\s*\n```(?:sh|bash)\n(.*?)\n```", re.DOTALL)
_ASSIGNED = re.compile(r"^\s*([A-Z][A-Z0-9_]*)=", re.MULTILINE)
#: 2026-12-22 14:05:38.512 UTC: stamps of a log recorded now, not from 0.
EPOCH_NS = 1_766_412_338_512_000_000
PAGES = ("services/api/README.md", "README.md")

pytestmark = pytest.mark.skipif(
    not (shutil.which("curl") and shutil.which("jq")), reason="the examples need curl and jq"
)


def blocks(page: str) -> list[str]:
    """The marked shell blocks of ``page``, in order."""
    return _BLOCK.findall((ROOT / page).read_text(encoding="utf-8"))


def json_values(text: str) -> list[object]:
    """Every JSON value printed one after another in ``text``; fails on anything else."""
    decoder, values, at = json.JSONDecoder(), [], 0
    while True:
        while at < len(text) and text[at].isspace():
            at += 1
        if at == len(text):
            return values
        value, at = decoder.raw_decode(text, at)
        values.append(value)


def _recorded_logs(folder: Path) -> None:
    """Two funnel demonstrations as recorded files, stamped in nanoseconds since the epoch."""
    for name, demo, offset_s in zip(
        ("first", "second"), funnel_set([0.0, 90.0], seed=5), (0, 60), strict=True
    ):
        shift = EPOCH_NS + offset_s * 1_000_000_000
        stamped = demo.model_copy(
            update={"pose_t_ns": demo.pose_t_ns + shift, "wrench_t_ns": demo.wrench_t_ns + shift}
        )
        write_demonstration_mcap(folder / f"{name}.mcap", stamped)


def _run(block: str, folder: Path, env: dict[str, str], state: Path) -> str:
    names = sorted(set(_ASSIGNED.findall(block)))
    script = "\n".join(
        [
            "set -eo pipefail",
            f"[ -f {state} ] && source {state}",
            block,
            *([f"declare -p {' '.join(names)} >> {state}"] if names else []),
        ]
    )
    done = subprocess.run(
        ["bash", "-c", script],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
    )
    assert done.returncode == 0, f"{block}\nexit {done.returncode}:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def test_the_pages_have_marked_examples():
    assert len(blocks("services/api/README.md")) >= 5
    assert len(blocks("README.md")) >= 1
    for page in PAGES:
        for block in blocks(page):
            assert "curl" in block
            assert "$CPRIM_API_URL" in block  # no URL written into an example


def test_every_marked_curl_example_runs_against_a_real_server(tmp_path):
    folder = tmp_path / "work"
    folder.mkdir()
    _recorded_logs(folder)
    data = tmp_path / "data"
    data.mkdir()
    with ServerProcess(data, env={"CPRIM_ADMIN_TOKEN": TOKEN}) as server:
        env = {
            "PATH": "/usr/local/bin:/usr/bin:/bin",
            "HOME": str(tmp_path),
            "CPRIM_API_URL": server.url,
            "CPRIM_TOKEN": TOKEN,
        }
        ran = 0
        for page in PAGES:
            state = tmp_path / f"{Path(page).parent.name or 'root'}-state.sh"
            for block in blocks(page):
                output = _run(block, folder, env, state)
                assert json_values(output), f"{block}\nprinted no JSON:\n{output}"
                ran += 1
        assert ran == sum(len(blocks(page)) for page in PAGES)
    # What the examples did: a version learned from a segment and an epoch-stamped span.
    version = json.loads((folder / "version.json").read_text())
    assert version["direction"][2] < -0.9
    request = json.loads((folder / "learn.json").read_text())
    span = request["demonstrations"][1]
    assert span["start_ns"] > EPOCH_NS
    assert (folder / "funnel.png").read_bytes()[:4] == b"\x89PNG"
