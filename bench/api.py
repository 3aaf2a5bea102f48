"""How fast do robots pull primitives, and how long does learning take through the API?

Run as ``.venv/bin/python -m bench.api [--requests 4000] [--clients 4] [--rounds 3]``.

1. ``cprim serve`` (SQLite in a temporary data directory, embedded worker, no access log)
   gets two funnel demonstrations uploaded as MCAP (``POST /logs``), then
   ``POST /primitives?wait=60`` for them, ``--learn-reps`` times: the time from the POST to
   the 201 with the version is the time to a version (median, and the range).
2. A bounded load generator (``--clients`` threads, each with its own keep-alive
   ``httpx.Client``, ``--requests`` requests in all, split evenly) pulls
   ``GET /primitives/funnel@latest`` with a bearer token: without ``If-None-Match`` (200,
   the 2.9 kB record) and with the current ETag (304, no body).
3. The baseline (:mod:`bench.api_bare`): a bare FastAPI app under the same uvicorn options,
   one process too, serving the same body bytes; ``/bare/bytes`` (pre-serialised) is the goal's
   reference, ``/bare/dict`` (FastAPI serialising a dict) is shown for context.

Both servers stay up while the load alternates between them, ``--rounds`` times; each row is
the median round. Requests/s are wall-clock; p50/p99 are per-request latencies seen by the
clients; ``server CPU`` is the server process's CPU time per request (psutil). Client and
server share the machine's cores, so absolute numbers understate a dedicated server; the
ratio is what the goal is about: the primitive GET >= 0.7 of ``/bare/bytes``' throughput.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import httpx
import psutil
from rich.console import Console
from rich.table import Table

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.services.demo.processes import free_port
from tests.harness.launch import ServerProcess

GOAL_RATIO = 0.7
_TOKEN = "bench-admin-token-0123456789"  # noqa: S105 - a throw-away server's token


@dataclass(frozen=True)
class Load:
    """One load run: throughput, latency percentiles and server CPU per request."""

    requests_per_s: float
    p50_ms: float
    p99_ms: float
    cpu_us: float


def load(
    url: str, headers: dict[str, str], requests: int, clients: int, *, pid: int, status: int
) -> Load:
    """``requests`` GETs of ``url`` from ``clients`` threads; every answer must be ``status``."""
    latencies: list[float] = []
    lock = threading.Lock()
    errors: list[str] = []

    def client(count: int) -> None:
        mine = []
        with httpx.Client(headers=headers, timeout=10.0) as session:
            for _ in range(count):
                start = time.perf_counter()
                answer = session.get(url)
                mine.append(time.perf_counter() - start)
                if answer.status_code != status:
                    errors.append(f"{url}: {answer.status_code}")
        with lock:
            latencies.extend(mine)

    process = psutil.Process(pid)
    before = process.cpu_times()
    threads = [threading.Thread(target=client, args=(requests // clients,)) for _ in range(clients)]
    started = time.perf_counter()
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    elapsed = time.perf_counter() - started
    after = process.cpu_times()
    if errors:
        raise RuntimeError(f"{len(errors)} unexpected answers, e.g. {errors[0]}")
    latencies.sort()
    cpu_s = (after.user + after.system) - (before.user + before.system)
    return Load(
        requests_per_s=len(latencies) / elapsed,
        p50_ms=1e3 * latencies[len(latencies) // 2],
        p99_ms=1e3 * latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))],
        cpu_us=1e6 * cpu_s / len(latencies),
    )


def _median(runs: list[Load]) -> Load:
    return sorted(runs, key=lambda run: run.requests_per_s)[len(runs) // 2]


def prepare(server: ServerProcess, folder: Path, reps: int) -> tuple[list[float], bytes, str]:
    """Upload two demonstrations, learn ``reps`` versions; return the times and the body."""
    client = httpx.Client(
        base_url=server.url, headers={"Authorization": f"Bearer {_TOKEN}"}, timeout=120.0
    )
    log_ids = []
    for index, demo in enumerate(funnel_set([0.0, 90.0])):
        path = write_demonstration_mcap(folder / f"funnel-{index}.mcap", demo)
        answer = client.post("/logs", files={"file": (path.name, path.read_bytes())})
        answer.raise_for_status()
        log_ids.append(answer.json()["id"])
    body = {"name": "funnel", "demonstrations": [{"log_id": i} for i in log_ids]}
    times_s = []
    for _ in range(reps):
        start = time.perf_counter()
        answer = client.post("/primitives", params={"wait": 60}, json=body)
        times_s.append(time.perf_counter() - start)
        if answer.status_code != 201:
            raise RuntimeError(f"POST /primitives: {answer.status_code} {answer.text}")
    latest = client.get("/primitives/funnel@latest")
    latest.raise_for_status()
    return times_s, latest.content, latest.headers["etag"]


def run(args: argparse.Namespace, console: Console) -> bool:
    with tempfile.TemporaryDirectory(prefix="cprim-bench-api-") as tmp:
        folder = Path(tmp)
        flags = ["--no-access-log", "--log-level", "warning"]
        server = ServerProcess(folder / "data", flags=flags, env={"CPRIM_ADMIN_TOKEN": _TOKEN})
        server.start()
        bare_port = free_port()
        try:
            learn_s, body, etag = prepare(server, folder, args.learn_reps)
            (folder / "body.json").write_bytes(body)
            bare_url = f"http://127.0.0.1:{bare_port}"
            bare_process = _spawn_bare(folder, bare_port)
            try:
                rows = _measure(args, server, bare_url, bare_process.pid, etag)
            finally:
                bare_process.terminate()
                bare_process.wait(30)
        finally:
            server.stop()
    return _report(console, rows, learn_s, len(body), args)


def _spawn_bare(folder: Path, port: int) -> psutil.Popen:
    log = (folder / "bare.log").open("ab")
    process = psutil.Popen(
        [sys.executable, "-m", "bench.api_bare", str(folder / "body.json"), str(port)],
        stdout=log,
        stderr=log,
    )
    deadline_s = time.monotonic() + 30.0
    while time.monotonic() < deadline_s:
        try:
            if httpx.get(f"http://127.0.0.1:{port}/bare/bytes", timeout=1.0).status_code == 200:
                return process
        except httpx.HTTPError:
            time.sleep(0.05)
    process.kill()
    raise RuntimeError("the bare server did not start")


def _measure(
    args: argparse.Namespace, server: ServerProcess, bare_url: str, bare_pid: int, etag: str
) -> dict[str, Load]:
    auth = {"Authorization": f"Bearer {_TOKEN}"}
    cases = {
        "GET /primitives/funnel@latest (200)": (
            server.url + "/primitives/funnel@latest",
            auth,
            server.pid,
            200,
        ),
        "GET /primitives/funnel@latest (304)": (
            server.url + "/primitives/funnel@latest",
            {**auth, "If-None-Match": etag},
            server.pid,
            304,
        ),
        "bare /bare/bytes (200)": (bare_url + "/bare/bytes", {}, bare_pid, 200),
        "bare /bare/dict (200)": (bare_url + "/bare/dict", {}, bare_pid, 200),
    }
    runs: dict[str, list[Load]] = {name: [] for name in cases}
    for url, headers, pid, status in cases.values():  # warm-up
        load(url, headers, 200, args.clients, pid=pid, status=status)
    for _ in range(args.rounds):
        for name, (url, headers, pid, status) in cases.items():
            runs[name].append(
                load(url, headers, args.requests, args.clients, pid=pid, status=status)
            )
    return {name: _median(values) for name, values in runs.items()}


def _report(
    console: Console,
    rows: dict[str, Load],
    learn_s: list[float],
    body_bytes: int,
    args: argparse.Namespace,
) -> bool:
    reference = rows["bare /bare/bytes (200)"].requests_per_s
    table = Table(
        title=f"GET throughput ({args.requests} requests, {args.clients} clients, "
        f"median of {args.rounds} rounds; body {body_bytes} B)"
    )
    for column in (
        "endpoint",
        "req/s",
        "p50 ms",
        "p99 ms",
        "server CPU us/req",
        "vs bare bytes",
        "goal",
    ):
        table.add_column(column, justify="left" if column == "endpoint" else "right")
    met_all = True
    for name, row in rows.items():
        ratio = row.requests_per_s / reference
        goal = ""
        if name.startswith("GET /primitives"):
            met = ratio >= GOAL_RATIO
            met_all &= met
            goal = f">= {GOAL_RATIO}: " + ("met" if met else "NOT met")
        table.add_row(
            name,
            f"{row.requests_per_s:.0f}",
            f"{row.p50_ms:.2f}",
            f"{row.p99_ms:.2f}",
            f"{row.cpu_us:.0f}",
            f"{ratio:.2f}",
            goal,
        )
    console.print(table)
    learn = Table(title="POST /primitives?wait -> 201 with the version (2 demonstrations)")
    for column in ("runs", "median s", "min s", "max s"):
        learn.add_column(column, justify="right")
    learn.add_row(
        str(len(learn_s)),
        f"{statistics.median(learn_s):.2f}",
        f"{min(learn_s):.2f}",
        f"{max(learn_s):.2f}",
    )
    console.print(learn)
    console.print(f"goals: {'all met' if met_all else 'NOT all met'}")
    return met_all


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--requests", type=int, default=4000)
    parser.add_argument("--clients", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--learn-reps", type=int, default=5)
    run(parser.parse_args(), Console(width=120))


if __name__ == "__main__":
    main()
