"""``cprim sim demonstrate`` and ``cprim sim reproduce`` as a user runs them: real processes.

``cprim sim reproduce`` is the deprecated alias of ``cprim execute --record FILE --backend
sim``: its own output, a deprecation line on stderr after it, the same runs.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error
from mcap.reader import make_reader

from cprim.pipeline import learn
from cprim.pipeline.logs import read_demonstration
from cprim.services.cell_run import DEPRECATION
from cprim.services.sim.session import record_demonstrations

CPRIM = str(Path(sys.executable).parent / "cprim")


def cprim(*args):
    env = {**os.environ, "COLUMNS": "200"}  # a wide terminal: table headers on one line
    return subprocess.run(
        [CPRIM, *map(str, args)], capture_output=True, text=True, timeout=120, check=False, env=env
    )


@pytest.fixture(scope="module")
def funnel_record(tmp_path_factory):
    """A record learned from two perpendicular funnel demonstrations (made in-process)."""
    directory = tmp_path_factory.mktemp("funnel")
    written = record_demonstrations("funnel", directory, count=2, seed=3)
    demos = [read_demonstration(item.path).demonstration for item in written]
    path = directory / "record.json"
    path.write_text(learn(demos).model_dump_json())
    return path


def test_demonstrate_writes_ros2_mcap_that_learns_two_axes_down(tmp_path):
    result = cprim(
        "sim", "demonstrate", "--scene", "funnel", "--out", tmp_path, "--seed", 3,
        "--teacher", "precise",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    files = sorted(tmp_path.glob("*.mcap"))
    assert [f.name for f in files] == ["funnel-00.mcap", "funnel-01.mcap"]
    for name in ("funnel-00.mcap", "funnel-01.mcap", "duration s", "travel mm", "mean force"):
        assert name in result.stdout
    with files[0].open("rb") as stream:
        summary = make_reader(stream).get_summary()
    topics = {channel.topic for channel in summary.channels.values()}
    assert topics == {"/sim/ft_sensor/wrench", "/sim/tcp_pose"}
    learned = cprim("learn", *files, "--json")
    assert learned.returncode == 0, learned.stderr
    record = json.loads(learned.stdout)
    assert len(record["compliant_axes"]) == 2
    assert np.degrees(np.arccos(-record["direction"][2])) < 3.0


def test_groove_demonstrations_with_options_learn_one_axis(tmp_path):
    result = cprim(
        "sim", "demonstrate", "--scene", "groove", "--out", tmp_path, "--robot", "r7",
        "--mu", "0.3", "--push-n", "8", "--deviation-deg", "2", "--count", "3",
        "--teacher", "precise",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    files = sorted(tmp_path.glob("*.mcap"))
    assert len(files) == 3
    loaded = [read_demonstration(path, wrench_topic="/r7/ft_sensor/wrench") for path in files]
    record = learn([item.demonstration for item in loaded])
    assert record.n_compliant_axes == 1


def test_reproduce_prints_a_table_and_a_summary(funnel_record):
    result = cprim("sim", "reproduce", funnel_record, "--scene", "funnel-shifted", "--starts", 3)
    assert result.returncode == 0, result.stderr
    assert "success 3/3" in result.stdout
    for needle in ("distance mm", "peak force N", "stall", "median distance"):
        assert needle in result.stdout
    assert result.stderr.strip().splitlines() == [DEPRECATION]


def test_reproduce_json_is_one_object(funnel_record):
    result = cprim(
        "sim", "reproduce", funnel_record, "--scene", "funnel-shifted", "--starts", 3,
        "--seed", 4, "--axes", 0, "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert result.stderr.strip().splitlines() == [DEPRECATION]
    assert report["n_axes"] == 0
    assert report["summary"]["n_starts"] == 3
    assert report["summary"]["n_success"] == 0
    assert all(r["distance_to_goal_m"] > 0.01 for r in report["results"])


def test_reproduce_from_a_chosen_start(funnel_record):
    result = cprim(
        "sim", "reproduce", funnel_record, "--scene", "funnel", "--start", "0.04,0,0.04", "--json"
    )
    assert result.returncode == 0, result.stderr
    (run,) = json.loads(result.stdout)["results"]
    assert run["success"]


def test_reproduce_runs_what_execute_on_the_cell_runs(funnel_record):
    args = ["--scene", "funnel-tilted", "--starts", 2, "--seed", 5, "--json"]
    alias = cprim("sim", "reproduce", funnel_record, *args)
    assert alias.returncode == 0, alias.stderr
    execute = cprim("execute", "--record", funnel_record, "--backend", "sim", *args)
    assert execute.returncode == 0, execute.stderr
    rows = [json.loads(line) for line in execute.stdout.splitlines()]
    fields = ("start_m", "final_m", "success", "stop_reason", "distance_to_goal_m")
    assert [{k: row[k] for k in fields} for row in rows] == [
        {k: run[k] for k in fields} for run in json.loads(alias.stdout)["results"]
    ]


def test_an_unknown_scene_ends_with_one_line(tmp_path):
    result = cprim("sim", "demonstrate", "--scene", "bowl", "--out", tmp_path)
    assert_one_line_error(result, "unknown scene 'bowl'", "funnel-shifted", "groove-inclined")


def test_a_record_that_is_not_json_ends_with_one_line(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text("{not json")
    result = cprim("sim", "reproduce", path, "--scene", "funnel")
    assert_one_line_error(result, "bad.json: not JSON")
