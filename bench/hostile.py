"""Issue 11's attacks, re-measured against a real ``cprim serve`` (SQLite, default limits).

Run as ``.venv/bin/python -m bench.hostile [--flood 5000] [--bag-bomb-mib 256]``.

One server is started in a temporary data directory (embedded worker, the admin token from
``CPRIM_ADMIN_TOKEN``, every ``CPRIM_MAX_*`` at its default) and warmed up: a good funnel
log is uploaded and the JSON routes used once, so that the first use of the learning stack
is not what is measured. Then each attack runs in turn; the bombs are made on the fly by the
tests' own makers (``tests/pipeline/logs/mcap_bombs.py``, ``bag_bombs.py``), never stored.
For each it prints the HTTP status and the error code, the server's peak RSS delta (its
``VmHWM``, reset through ``/proc/PID/clear_refs`` ``5`` before the attack), and whether the
server still answers (``/healthz`` and an authorised ``GET /logs``). The rosbag2 bomb is
not an upload (the API takes MCAP only): ``cprim import`` reads it, and its row shows that
process's peak RSS against an import of the same bag without the bomb.

Big bodies are sent over a raw socket: the headers announce 100 MB and 4 kB follow, so an
answer proves the server decided before reading the body. Exit status 1 if an attack got
an answer other than the expected one, or the server stopped answering.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import httpx
from rich.console import Console
from rich.table import Table

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set
from tests.harness.launch import CPRIM, ServerProcess

ROOT = Path(__file__).resolve().parents[1]
_MIB = 1 << 20
_TOKEN = "bench-hostile-admin-token-0123456789abcdef"  # noqa: S105 - a throwaway server
ADMIN = {"Authorization": f"Bearer {_TOKEN}"}
RAW = {**ADMIN, "content-type": "application/octet-stream"}
ANNOUNCED = 100 * 1000 * 1000


def _maker(name: str) -> ModuleType:
    """One of the tests' bomb makers, by path (``tests/`` is not a package)."""
    path = ROOT / "tests" / "pipeline" / "logs" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"bench_{name}", path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def peak_rss_bytes(pid: int) -> int:
    """The kernel's high-water mark of the process's resident memory, bytes."""
    for line in Path(f"/proc/{pid}/status").read_text(encoding="ascii").splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"no VmHWM for process {pid}")


def reset_peak_rss(pid: int) -> None:
    """Start a new high-water mark at the current RSS (``clear_refs`` 5, Linux >= 4.0)."""
    Path(f"/proc/{pid}/clear_refs").write_text("5", encoding="ascii")


@dataclass
class Outcome:
    """What one attack got: the status, what the body said, and the expected status."""

    status: int
    detail: str
    expected: int | frozenset[int]

    @property
    def ok(self) -> bool:
        """Whether the status is the expected one."""
        if isinstance(self.expected, int):
            return self.status == self.expected
        return self.status in self.expected


def _error(answer: httpx.Response) -> str:
    try:
        error = answer.json()["error"]
    except (ValueError, KeyError, TypeError):
        return answer.text[:60]
    field = f" ({error['field']})" if error.get("field") else ""
    return f"{error['code']}{field}"


def raw_request(url: str, method: str, path: str, headers: dict[str, str]) -> tuple[int, str]:
    """Announce a 100 MB body, send 4 kB of it; the status and the error code answered."""
    host, port = url.removeprefix("http://").split(":")
    lines = [f"{method} {path} HTTP/1.1", f"Host: {host}:{port}", "Connection: close"]
    lines += [f"{name}: {value}" for name, value in headers.items()]
    lines += [f"Content-Length: {ANNOUNCED}", "Content-Type: application/json"]
    answer = b""
    with socket.create_connection((host, int(port)), timeout=60) as connection:
        connection.sendall(("\r\n".join(lines) + "\r\n\r\n").encode() + b"[" * 4096)
        while block := connection.recv(65536):
            answer += block
    head, _, body = answer.partition(b"\r\n\r\n")
    status = int(head.split()[1])
    try:
        return status, json.loads(body)["error"]["code"]
    except (ValueError, KeyError):
        return status, body[:60].decode(errors="replace")


class Attacks:
    """The attacks of issue 11 against one warmed-up server (module docstring)."""

    def __init__(self, server: ServerProcess, folder: Path, flood: int, bag_mib: int) -> None:
        self.server = server
        self.folder = folder
        self.flood = flood
        self.bag_mib = bag_mib
        self.client = httpx.Client(base_url=server.url, timeout=120)
        self.good = write_demonstration_mcap(folder / "funnel.mcap", funnel_set([0.0])[0])
        self.log = self.upload(self.good.read_bytes()).json()
        self.mcap_bombs = _maker("mcap_bombs")
        self.bag_bombs = _maker("bag_bombs")

    def upload(self, data: bytes, **params: str) -> httpx.Response:
        return self.client.post("/logs", content=data, params=params, headers=RAW)

    def bomb(self, name: str, **shape: int) -> Outcome:
        path = self.mcap_bombs.write_bomb(self.folder / f"{name}.mcap", **shape)
        answer = self.upload(path.read_bytes())
        size = path.stat().st_size
        return Outcome(answer.status_code, f"{_error(answer)}; file {size / 1000:.1f} kB", 413)

    def chunk_256(self) -> Outcome:
        return self.bomb("b256", actual_bytes=256 * _MIB)

    def chunk_2_40(self) -> Outcome:
        return self.bomb("b2_40", actual_bytes=_MIB, declared_bytes=2**40)

    def chunks_40x32(self) -> Outcome:
        return self.bomb("b40x32", actual_bytes=32 * _MIB, chunks=40)

    def body_no_token(self) -> Outcome:
        status, code = raw_request(self.server.url, "POST", "/primitives", {})
        return Outcome(status, code, 401)

    def body_admin(self) -> Outcome:
        status, code = raw_request(self.server.url, "POST", "/primitives", ADMIN)
        return Outcome(status, code, 413)

    def grid(self) -> Outcome:
        body = {
            "name": "tiny-grid",
            "demonstrations": [{"log_id": self.log["id"]}],
            "params": {"grid_deg": 0.02},
        }
        answer = self.client.post("/primitives", json=body, headers=ADMIN)
        return Outcome(answer.status_code, _error(answer), 422)

    def methods(self) -> Outcome:
        statuses: set[int] = set()
        for index in range(self.flood // 2):
            statuses.add(self.client.request(f"X{index}", "/primitives").status_code)
            statuses.add(self.client.request(f"Y{index}", f"/no/such/path/{index}").status_code)
        start = time.perf_counter()
        size = len(self.client.get("/metrics").content)
        took_ms = 1000 * (time.perf_counter() - start)
        seen = "/".join(map(str, sorted(statuses)))
        detail = f"{self.flood} requests ({seen}); /metrics {size / 1000:.1f} kB, {took_ms:.0f} ms"
        worst = max(statuses)
        return Outcome(worst, detail, frozenset({400, 404, 405}))

    def robot_name(self) -> Outcome:
        answer = self.upload(self.good.read_bytes(), robot="r" * 240)
        return Outcome(answer.status_code, _error(answer), 422)

    def late_span(self) -> Outcome:
        end = self.log["end_ns"]
        span = {"log_id": self.log["id"], "start_ns": end + 1, "end_ns": end + 10**9}
        body = {"name": "late-span", "demonstrations": [span]}
        answer = self.client.post("/primitives", json=body, headers=ADMIN)
        return Outcome(answer.status_code, _error(answer), 422)

    def bag(self) -> tuple[Outcome, int]:
        """The rosbag2 SQLite bomb through ``cprim import``; the outcome and its peak delta."""
        clean = self.bag_bombs.write_bag(self.folder / "clean", storage="sqlite3", mode="message")
        bomb = self.bag_bombs.write_bag(self.folder / "bomb", storage="sqlite3", mode="message")
        self.bag_bombs.plant_message_bomb(bomb, self.bag_mib * _MIB)
        size = sum(path.stat().st_size for path in bomb.iterdir())
        code, _, clean_peak = _import(clean, self.folder / "import-clean")
        if code != 0:
            raise RuntimeError(f"cprim import of the clean bag exited {code}")
        code, line, bomb_peak = _import(bomb, self.folder / "import-bomb")
        said = line.replace(str(bomb), "BAG")
        detail = f"exit {code}: {said[:170]}; bag {size / 1000:.0f} kB"
        return Outcome(code, detail, 2), bomb_peak - clean_peak

    def answers(self) -> str:
        """Whether the server still answers: health and an authorised list, with the time."""
        start = time.perf_counter()
        health = self.client.get("/healthz").status_code
        listed = self.client.get("/logs", headers=ADMIN).status_code
        took_ms = 1000 * (time.perf_counter() - start)
        ok = health == listed == 200
        return f"yes ({took_ms:.0f} ms)" if ok else f"NO (healthz {health}, logs {listed})"


def _import(bag: Path, data_dir: Path) -> tuple[int, str, int]:
    """``cprim import BAG``: exit status, last line of stderr, peak RSS (bytes)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("CPRIM_")}
    process = subprocess.Popen(  # noqa: S603 - our own command, fixed arguments
        [*CPRIM, "import", str(bag), "--data-dir", str(data_dir), "--robot", "robot_7"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
    )
    assert process.stderr is not None
    err = process.stderr.read().decode(errors="replace")
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    lines = err.strip().splitlines() or [""]
    return process.returncode, lines[-1], usage.ru_maxrss * 1024


#: (attack, figures before the fix as issue 11 reports them, method name)
ATTACKS: list[tuple[str, str, str]] = [
    ("zstd bomb: 1 chunk -> 256 MiB", "~1 GB for 36 s, then 400", "chunk_256"),
    ("chunk declaring 2**40 bytes", "500 MemoryError", "chunk_2_40"),
    ("40 chunks x 32 MiB (ratio limit)", "-", "chunks_40x32"),
    ("100 MB body, no token", "401 after 14-18 s, ~590 MB", "body_no_token"),
    ("100 MB body, admin token", "-", "body_admin"),
    ("params.grid_deg = 0.02", "2.9 GB, retried 3x", "grid"),
    ("made-up methods and paths", "/metrics 8.7 MB, 1.7 s", "methods"),
    ("240-character robot name", "500", "robot_name"),
    ("span after the end of its log", "202, fails later", "late_span"),
]


def run(args: argparse.Namespace, console: Console) -> bool:
    """Run every attack, print the table; whether every one got its expected answer."""
    table = Table(title="Issue 11's attacks on cprim serve (SQLite, default limits)")
    for column in ("attack", "before (issue 11)", "status", "answer", "peak RSS delta"):
        table.add_column(column, justify="right" if column == "peak RSS delta" else "left")
    table.add_column("still answers")
    good = True
    with tempfile.TemporaryDirectory(prefix="cprim-hostile-") as scratch:
        folder = Path(scratch)
        env = {"CPRIM_ADMIN_TOKEN": _TOKEN}
        with ServerProcess(folder / "data", env=env, flags=["--no-access-log"]) as server:
            attacks = Attacks(server, folder, args.flood, args.bag_bomb_mib)
            for path in ("/primitives", "/tokens"):  # the routes' first use is not measured
                attacks.client.post(path, json={}, headers=ADMIN)
            for name, before, method in ATTACKS:
                attack: Callable[[], Outcome] = getattr(attacks, method)
                reset_peak_rss(server.pid)
                start = peak_rss_bytes(server.pid)
                outcome = attack()
                delta = peak_rss_bytes(server.pid) - start
                answers = attacks.answers()
                good &= outcome.ok and answers.startswith("yes")
                table.add_row(name, before, _status(outcome), outcome.detail, _mb(delta), answers)
                console.print(f"{name}: {outcome.status}", style="dim")
            outcome, delta = attacks.bag()
            answers = attacks.answers()
            good &= outcome.ok and answers.startswith("yes")
            before = "639 MB peak (rosbags)"
            bag_name = f"rosbag2 SQLite row -> {args.bag_bomb_mib} MiB"
            row = (bag_name, before, _status(outcome), outcome.detail)
            table.add_row(*row, _mb(delta) + " (import)", answers)
            attacks.client.close()
    console.print(table)
    console.print(
        "peak RSS delta: the server's VmHWM after the attack minus its RSS before (reset per "
        "attack); for the rosbag2 row, cprim import's peak minus that of the same bag "
        "without the bomb."
    )
    return good


def _status(outcome: Outcome) -> str:
    mark = "" if outcome.ok else f" (expected {outcome.expected})"
    return f"{outcome.status}{mark}"


def _mb(delta: int) -> str:
    return f"{delta / 1e6:+.1f} MB"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flood", type=int, default=5000, help="made-up-method requests")
    parser.add_argument("--bag-bomb-mib", type=int, default=256, help="the bag bomb's size")
    args = parser.parse_args()
    console = Console() if sys.stdout.isatty() else Console(width=200)
    sys.exit(0 if run(args, console) else 1)


if __name__ == "__main__":
    main()
