"""``cprim demo`` end to end, reduced (one primitive, 3 starts per scene), every part real.

The real ``cprim`` runs the API, a worker, the ingest and simulated robots as processes on
loopback Zenoh and SQLite; the test then reads what they left behind: the MCAP logs the
ingest wrote (one per demonstration, with its teach events), the record the API served,
the figures, the report and the execution reports in the database.
"""

import json
import signal
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import psutil
import pytest
from helpers import STARTUP_TIMEOUT_S, wait_until
from mcap.reader import make_reader

CPRIM = str(Path(sys.executable).parent / "cprim")


def test_demo_teaches_over_zenoh_learns_through_the_api_and_executes(tmp_path):
    out = tmp_path / "demo"
    result = subprocess.run(
        # The precise teacher: this test is about the chain (Zenoh, ingest, API, executor);
        # the human one is the default, measured in bench/paper and the README.
        [
            *(CPRIM, "demo", "--out", str(out), "--starts", "3", "--primitive", "funnel"),
            *("--teacher", "precise"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "services stopped cleanly" in result.stdout

    # The ingest wrote one closed file per demonstration, each with its start/stop events.
    files = sorted((out / "data" / "teacher_funnel").glob("*.mcap"))
    assert len(files) == 2
    for path in files:
        with path.open("rb") as stream:
            reader = make_reader(stream)
            summary = reader.get_summary()
            assert summary is not None  # finished cleanly, not recovered
            topics = {channel.topic for channel in summary.channels.values()}
            assert topics == {
                "/teacher_funnel/ft_sensor/wrench",
                "/teacher_funnel/tcp_pose",
                "/teacher_funnel/teach/events",
            }
            counts = summary.statistics.channel_message_counts
            by_topic = {summary.channels[cid].topic: n for cid, n in counts.items()}
            assert by_topic["/teacher_funnel/teach/events"] == 2
            assert by_topic["/teacher_funnel/ft_sensor/wrench"] > 100  # seconds at 100 Hz

    # The API learned a funnel primitive: straight down, two compliant axes.
    record = json.loads((out / "records" / "funnel.json").read_text())
    assert len(record["compliant_axes"]) == 2
    angle = np.degrees(np.arccos(-np.asarray(record["direction"])[2]))
    assert angle < 5.0, record["direction"]
    for figure in ("funnel.png", "executions.png"):
        assert (out / "figures" / figure).read_bytes()[:4] == b"\x89PNG"

    # Every run was executed over Zenoh and reported to the API; the geometry did the rest.
    # A run may end by the stale-state safety stop when the shared machine starves the
    # robot's process for 100 ms (seen under a loaded parallel test run); any other ending
    # that is not a success is a failure of the product.
    report = (out / "report.md").read_text()
    rows = [line for line in report.splitlines() if line.startswith("| funnel |")]
    assert [row.split(" | ")[4] for row in rows] == ["funnel-shifted", "funnel-tilted"]
    assert [row.split(" | ")[8].strip(" |") for row in rows] == ["3", "3"]  # reports per robot
    with sqlite3.connect(out / "data" / "catalog.sqlite") as db:
        reports = db.execute("select robot, success, stop_reason from executions").fetchall()
    assert len(reports) == 6
    assert (
        sorted(robot for robot, _ok, _why in reports)
        == ["robot_funnel_shifted"] * 3 + ["robot_funnel_tilted"] * 3
    )
    assert all(ok or why == "stale_state" for _robot, ok, why in reports), reports
    # How many runs a starved machine stops as stale is the machine's, not the product's
    # (a fresh clone at load 8 on 2 cores stopped 2 of 6): every robot must still succeed.
    for robot in ("robot_funnel_shifted", "robot_funnel_tilted"):
        assert any(ok for name, ok, _why in reports if name == robot), reports
    successes = [int(row.split(" | ")[5].split("/")[0]) for row in rows]
    assert sum(successes) == sum(ok for _robot, ok, _why in reports)  # the table tells the truth

    # Every service stopped with status 0 (the demo fails otherwise) and said so in its log.
    assert "ingest: stopped" in (out / "logs" / "ingest.log").read_text()
    for robot in ("robot_funnel_shifted", "robot_funnel_tilted"):
        assert f"{robot} stopped" in (out / "logs" / f"{robot}.log").read_text()


def test_the_peg_lesson_is_taught_learned_in_6d_and_run_with_the_6d_law(tmp_path):
    # Taught by the peg robot over Zenoh, learned by the API as version 2 about the tip,
    # run in-process with the 6-D law (the Zenoh 6-D path has its own tests).
    out = tmp_path / "demo"
    result = subprocess.run(
        [
            *(CPRIM, "demo", "--out", str(out), "--starts", "2", "--primitive", "peg"),
            *("--backend", "sim", "--teacher", "precise"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    files = sorted((out / "data" / "teacher_peg").glob("*.mcap"))
    assert len(files) == 2
    record = json.loads((out / "records" / "peg.json").read_text())
    assert record["schema_version"] == "2"
    rotation = record["rotation"]
    assert rotation is not None
    assert rotation["reference_point_m"] == pytest.approx([0.0, 0.0, -0.06])
    angle = np.degrees(np.arccos(-np.asarray(record["direction"])[2]))
    assert angle < 20.0, record["direction"]  # down, within a person's alpha
    (row,) = [line for line in (out / "report.md").read_text().splitlines() if "| peg |" in line]
    cells = row.split(" | ")
    assert cells[4] == "peg-chamfer"
    assert " rot" in cells[3]
    assert " deg" in cells[6]
    with sqlite3.connect(out / "data" / "catalog.sqlite") as db:
        reports = db.execute("select success from executions").fetchall()
    assert len(reports) == 2
    assert int(cells[5].split("/")[0]) == sum(ok for (ok,) in reports)


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            ["--primitive", "drill"],
            "cprim: error: --primitive 'drill': expected one of funnel, groove, peg",
        ),
        (["--teacher", "robot"], "cprim: error: --teacher 'robot': expected precise or human"),
    ],
)
def test_demo_refuses_an_unknown_lesson_or_teacher(tmp_path, args, line):
    result = subprocess.run(
        [CPRIM, "demo", "--out", str(tmp_path), *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [line]
    assert not any(tmp_path.iterdir())  # refused before anything started


def test_sigterm_stops_the_demo_and_every_service_it_started(tmp_path):
    out = tmp_path / "demo"
    demo = psutil.Popen(
        [CPRIM, "demo", "--out", str(out), "--primitive", "groove"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    teacher_log = out / "logs" / "teacher_groove.log"

    def teaching() -> bool:
        assert demo.poll() is None, demo.stderr.read()
        return teacher_log.exists() and "teaching" in teacher_log.read_text()

    wait_until(teaching, STARTUP_TIMEOUT_S, "the teaching robot to start teaching")
    children = demo.children(recursive=True)
    assert len(children) >= 4  # API, worker, ingest, teaching robot
    demo.send_signal(signal.SIGTERM)
    assert demo.wait(STARTUP_TIMEOUT_S) == 128 + signal.SIGTERM  # it stops each service first
    _gone, alive = psutil.wait_procs(children, timeout=10)
    assert alive == []
    assert "ingest: stopped" in (out / "logs" / "ingest.log").read_text()
