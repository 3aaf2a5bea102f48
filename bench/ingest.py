"""How fast does one ingest process record, with zero loss? (``python -m bench.ingest``).

Run as ``.venv/bin/python -m bench.ingest [--duration-s 60] [--handoff lock|queue]
[--compression zstd|lz4|none]``. Three processes on loopback, multicast scouting off:

1. a publisher (one robot, rmw_zenoh key, BLOCK congestion control, rmw_zenoh attachment)
   sends ``WrenchStamped`` of 124 bytes of CDR (the nearest a WrenchStamped gets to 120:
   its size is 4 + 8k) as fast as the receiver lets it, for ``--duration-s``;
2. against a subscriber that only counts, then
3. against ``cprim ingest`` (the real command, default settings but the handoff and
   compression given), whose RSS is sampled at the start, middle and end of the load.

Rates are messages received / publishing time. Zero loss is checked, not assumed: the
recorded sequence numbers must be exactly 0..N-1 for the N messages published. The files
are rotated every 8 MiB; the first and the last part must pass ``pymcap-cli doctor``
(every part with ``--doctor-all``: doctor checks only about 6k messages/s), and all of them
must be read by rosbags' ``AnyReader`` (every message read, every 1000th decoded).
Goal: ingest rate >= 0.4 x the counting subscriber's, with all of the above true.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import psutil
import zenoh
from mcap.reader import make_reader
from rich.console import Console
from rich.table import Table
from rosbags.highlevel import AnyReader

from cprim.pipeline.logs import ros2
from cprim.services.demo.processes import free_port

KEY = (
    "0/robot_1/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/RIHS01_"
    + "0123456789abcdef" * 4
)
GOAL_RATIO = 0.4
POOL = 1000
#: A frame id of 52 characters makes a 124-byte WrenchStamped.
FRAME_ID = "f" * 52
BIN = Path(sys.executable).parent
#: Parts of 8 MiB: ``pymcap-cli doctor`` checks about 6k messages/s, so by default it runs
#: on the first and the last part only (``--doctor-all`` for every part).
ROTATE_BYTES = 8 * 2**20


def zenoh_config(listen: list[str], connect: list[str]) -> zenoh.Config:
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("listen/endpoints", json.dumps(listen))
    config.insert_json5("connect/endpoints", json.dumps(connect))
    config.insert_json5("scouting/multicast/enabled", "false")
    return config


# ------------------------------------------------------------------------ roles
def run_publisher(endpoint: str, duration_s: float) -> None:
    """Publish as fast as BLOCK allows; print ``{"published": n, "elapsed_s": t}``."""
    rng = np.random.default_rng(0)
    pool = [
        ros2.serialize_wrench_stamped(
            1_700_000_000_000_000_000 + k, FRAME_ID, rng.normal(size=3), rng.normal(size=3)
        )
        for k in range(POOL)
    ]
    assert all(len(payload) == 124 for payload in pool)
    session = zenoh.open(zenoh_config([], [endpoint]))
    publisher = session.declare_publisher(KEY, congestion_control=zenoh.CongestionControl.BLOCK)
    while not publisher.matching_status.matching:
        time.sleep(0.01)
    time.sleep(0.5)
    pack, gid, now, put = (
        struct.Struct("<qqB16s").pack,
        bytes(range(16)),
        time.time_ns,
        publisher.put,
    )
    n, start = 0, time.monotonic()
    end = start + duration_s
    while time.monotonic() < end:
        for _ in range(1000):
            put(pool[n % POOL], attachment=pack(n, now(), 16, gid))
            n += 1
    elapsed_s = time.monotonic() - start
    time.sleep(0.5)
    session.close()
    print(json.dumps({"published": n, "elapsed_s": elapsed_s}), flush=True)


def run_counter(endpoint: str) -> None:
    """Count samples until SIGTERM; print the count."""
    count = [0]

    def on_sample(_sample: zenoh.Sample) -> None:
        count[0] += 1

    session = zenoh.open(zenoh_config([endpoint], []))
    subscriber = session.declare_subscriber("*/**/ft_sensor/wrench/**", on_sample)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    print("ready", flush=True)
    stop.wait()
    subscriber.undeclare()
    session.close()
    print(json.dumps({"received": count[0]}), flush=True)


# ------------------------------------------------------------------------ phases
def publish(endpoint: str, duration_s: float) -> dict[str, float]:
    cmd = [sys.executable, "-m", "bench.ingest", "--role", "publisher", "--endpoint", endpoint]
    out = subprocess.run(  # noqa: S603 - our own interpreter and module
        [*cmd, "--duration-s", str(duration_s)],
        capture_output=True,
        text=True,
        check=True,
        timeout=duration_s + 120,
    )
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


def counting_phase(duration_s: float) -> float:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    counter = subprocess.Popen(  # noqa: S603
        [sys.executable, "-m", "bench.ingest", "--role", "counter", "--endpoint", endpoint],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert counter.stdout is not None
    counter.stdout.readline()
    sent = publish(endpoint, duration_s)
    counter.send_signal(signal.SIGTERM)
    received = json.loads(counter.communicate(timeout=30)[0].strip().splitlines()[-1])["received"]
    if received != sent["published"]:
        print(f"counting subscriber lost {sent['published'] - received} messages")
    return float(received / sent["elapsed_s"])


def ingest_phase(
    duration_s: float, handoff: str, compression: str, data_dir: Path
) -> tuple[dict[str, float], list[float]]:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    env = {
        **os.environ,
        "CPRIM_HANDOFF": handoff,
        "CPRIM_COMPRESSION": compression,
        "CPRIM_ROTATE_BYTES": str(ROTATE_BYTES),
    }
    ingest = subprocess.Popen(  # noqa: S603
        [BIN / "cprim", "ingest", "--data-dir", data_dir, "--listen", endpoint],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert ingest.stderr is not None
    while "recording" not in ingest.stderr.readline():
        pass
    drain = threading.Thread(target=ingest.stderr.read, daemon=True)
    drain.start()
    process, rss_mb = psutil.Process(ingest.pid), []

    def sample_rss() -> None:
        for fraction in (0.1, 0.5, 0.95):
            time.sleep(max(0.0, fraction * duration_s - (time.monotonic() - begun)))
            rss_mb.append(process.memory_info().rss / 2**20)

    begun = time.monotonic()
    sampler = threading.Thread(target=sample_rss, daemon=True)
    sampler.start()
    sent = publish(endpoint, duration_s)
    sampler.join()
    time.sleep(1.0)
    ingest.send_signal(signal.SIGTERM)
    ingest.wait(timeout=120)
    return sent, rss_mb


def check_files(data_dir: Path, published: int, doctor_all: bool) -> dict[str, object]:
    files = sorted(data_dir.glob("*/*.mcap"))
    sequences = []
    for path in files:
        with path.open("rb") as stream:
            for _schema, _channel, message in make_reader(stream).iter_messages():
                sequences.append(message.sequence)
    recorded = np.sort(np.asarray(sequences, dtype=np.int64))
    lossless = recorded.size == published and bool(np.all(recorded == np.arange(published)))
    doctor = all(
        subprocess.run(  # noqa: S603
            [BIN / "pymcap-cli", "doctor", path], capture_output=True, check=False
        ).returncode
        == 0
        for path in (files if doctor_all else sorted({files[0], files[-1]}))
    )
    read = 0
    with AnyReader(files, default_typestore=ros2.typestore()) as reader:
        for index, (connection, _t, raw) in enumerate(reader.messages()):
            if index % 1000 == 0:
                reader.deserialize(raw, connection.msgtype)
            read += 1
    return {
        "files": len(files),
        "doctored": len(files) if doctor_all else min(len(files), 2),
        "recorded": int(recorded.size),
        "lossless": lossless,
        "doctor": doctor,
        "rosbags": read == recorded.size,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration-s", type=float, default=60.0)
    parser.add_argument("--handoff", choices=["lock", "queue"], default="lock")
    parser.add_argument("--compression", choices=["zstd", "lz4", "none"], default="zstd")
    parser.add_argument("--doctor-all", action="store_true", help="doctor every part")
    parser.add_argument("--role", choices=["main", "publisher", "counter"], default="main")
    parser.add_argument("--endpoint", default="")
    args = parser.parse_args(argv)
    if args.role == "publisher":
        run_publisher(args.endpoint, args.duration_s)
        return 0
    if args.role == "counter":
        run_counter(args.endpoint)
        return 0
    console = Console()
    console.print(f"counting subscriber, {args.duration_s:.0f} s ...")
    count_rate = counting_phase(args.duration_s)
    data_dir = Path(tempfile.mkdtemp(prefix="cprim-bench-ingest-"))
    try:
        console.print(f"cprim ingest (handoff {args.handoff}, {args.compression}) ...")
        sent, rss_mb = ingest_phase(args.duration_s, args.handoff, args.compression, data_dir)
        console.print("checking the files ...")
        files = check_files(data_dir, int(sent["published"]), args.doctor_all)
    finally:
        shutil.rmtree(data_dir, ignore_errors=True)
    ingest_rate = files["recorded"] / sent["elapsed_s"]  # type: ignore[operator]
    ratio = ingest_rate / count_rate
    valid = bool(files["lossless"] and files["doctor"] and files["rosbags"])
    met = ratio >= GOAL_RATIO and valid
    table = Table(title=f"ingest throughput, {args.duration_s:.0f} s, 124-byte WrenchStamped")
    for column in ("measure", "value"):
        table.add_column(column)
    rows = [
        ("counting subscriber", f"{count_rate:,.0f} msgs/s"),
        (f"cprim ingest ({args.handoff}, {args.compression})", f"{ingest_rate:,.0f} msgs/s"),
        ("ratio (goal >= 0.4)", f"{ratio:.2f}"),
        ("published / recorded", f"{int(sent['published']):,} / {files['recorded']:,}"),
        ("zero loss (sequences 0..N-1)", str(files["lossless"])),
        (
            f"pymcap-cli doctor ({files['doctored']} of {files['files']} files)",
            "pass" if files["doctor"] else "FAIL",
        ),
        ("rosbags AnyReader reads all", str(files["rosbags"])),
        ("RSS start / middle / end", " / ".join(f"{mb:.0f} MB" for mb in rss_mb)),
        ("RSS growth start -> end", f"{rss_mb[-1] - rss_mb[0]:+.1f} MB"),
        ("goal", "met" if met else "NOT met"),
    ]
    for row in rows:
        table.add_row(*row)
    console.print(table)
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
