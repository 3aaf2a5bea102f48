"""``cprim learn`` as a user runs it: a real process on real files."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error
from mcap.writer import Writer

from cprim.pipeline.logs import write_demonstration_csv, write_demonstration_mcap
from cprim.pipeline.synthetic.sets import free_space_set, funnel_set, groove_set
from cprim.schemas import Demonstration
from cprim.services.cli import cut_seconds, parse_span, split_file_span
from cprim.services.cli_errors import CliError

CPRIM = str(Path(sys.executable).parent / "cprim")


def cprim(*args):
    return subprocess.run(
        [CPRIM, *map(str, args)], capture_output=True, text=True, timeout=120, check=False
    )


@pytest.fixture(scope="module")
def funnel_files(tmp_path_factory):
    directory = tmp_path_factory.mktemp("funnel")
    a, b = funnel_set([0, 90])
    return [
        write_demonstration_mcap(directory / "a.mcap", a),
        write_demonstration_csv(directory / "b.csv", b),
    ]


def test_learn_prints_a_summary(funnel_files):
    result = cprim("learn", *funnel_files)
    assert result.returncode == 0, result.stderr
    for needle in ("direction", "compliant axes", "margin", "BIC", "2 axes"):
        assert needle in result.stdout


def test_learn_json_is_exactly_one_record(funnel_files, tmp_path):
    plot = tmp_path / "fig.png"
    result = cprim("learn", *funnel_files, "--json", "--plot", plot, "--param", "alpha_deg=15")
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    assert len(record["direction"]) == 3
    assert np.degrees(np.arccos(-record["direction"][2])) < 5.0
    assert len(record["compliant_axes"]) == 2
    assert all(len(axis) == 3 for axis in record["compliant_axes"])
    assert record["provenance"]["params"]["alpha_deg"] == 15.0
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_groove_learns_one_axis(tmp_path):
    paths = [
        write_demonstration_mcap(tmp_path / f"{i}.mcap", d) for i, d in enumerate(groove_set())
    ]
    record = json.loads(cprim("learn", *paths, "--json").stdout)
    assert len(record["compliant_axes"]) == 1


def test_truncated_mcap_is_learned_with_a_warning(tmp_path):
    demos = groove_set()
    paths = [
        write_demonstration_mcap(tmp_path / f"{i}.mcap", d, chunk_size=4096)
        for i, d in enumerate(demos)
    ]
    data = paths[0].read_bytes()
    paths[0].write_bytes(data[: int(len(data) * 0.8)])
    result = cprim("learn", *paths, "--json")
    assert result.returncode == 0, result.stderr
    warnings = json.loads(result.stdout)["evidence"]["warnings"]
    assert any("truncated" in w["message"] and "0.mcap" in w["message"] for w in warnings)


@pytest.mark.parametrize(
    ("item", "needle"),
    [
        ("alpha_deg=abc", "alpha_deg"),
        ("alpha_deg=nan", "alpha_deg"),
        ("nosuch=1", "nosuch"),
        ("sigma_rad2=-1", "sigma_rad2"),
        ("alpha_deg", "NAME=VALUE"),
    ],
)
def test_bad_params(funnel_files, item, needle):
    assert_one_line_error(cprim("learn", *funnel_files, "--param", item), "--param", needle)


def write_csv(path, t_s, position, force):
    header = "t,px,py,pz,fx,fy,fz"
    rows = np.column_stack([t_s, position, force])
    path.write_text(
        header + "\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in rows)
    )
    return path


def steady(n=300, speed=0.03):
    t = np.arange(n) * 0.01
    return t, np.outer(t * speed, [0, 0, -1.0]), np.zeros((n, 3))


def test_missing_file(tmp_path):
    assert_one_line_error(cprim("learn", tmp_path / "nope.mcap"), "nope.mcap", "no such file")


def test_unknown_suffix(tmp_path):
    path = tmp_path / "x.bag"
    path.write_text("x")
    assert_one_line_error(cprim("learn", path), "x.bag")


def test_empty_csv(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text("t,px,py,pz,fx,fy,fz\n")
    assert_one_line_error(cprim("learn", path), "empty.csv")


def test_one_sample_csv(tmp_path):
    t, p, f = steady(1)
    assert_one_line_error(
        cprim("learn", write_csv(tmp_path / "one.csv", t, p, f)), "one.csv", "2 samples"
    )


def test_csv_missing_columns(tmp_path):
    path = tmp_path / "cols.csv"
    path.write_text("t,px,py,pz,fx\n0,0,0,0,0\n")
    assert_one_line_error(cprim("learn", path), "cols.csv", "fy", "fz")


def test_nan_in_csv(tmp_path):
    t, p, f = steady()
    f[17, 1] = np.nan
    assert_one_line_error(
        cprim("learn", write_csv(tmp_path / "nan.csv", t, p, f)), "nan.csv", "sample 17"
    )


def test_inf_in_csv(tmp_path):
    t, p, f = steady()
    p[5, 0] = np.inf
    assert_one_line_error(
        cprim("learn", write_csv(tmp_path / "inf.csv", t, p, f)), "inf.csv", "sample 5"
    )


def test_timestamps_must_increase(tmp_path):
    t, p, f = steady()
    t[40] = t[39]
    assert_one_line_error(
        cprim("learn", write_csv(tmp_path / "t.csv", t, p, f)), "t.csv", "sample 40"
    )


def test_never_moves(tmp_path):
    t, p, f = steady(speed=0.0)
    assert_one_line_error(
        cprim("learn", write_csv(tmp_path / "still.csv", t, p, f)), "still.csv", "never moves"
    )


def test_all_windows_rejected(tmp_path):
    # 0.5 mm/s: 1.5 mm in all, but never the 1 mm minimum within the longest window (1 s).
    t, p, f = steady(speed=0.0005)
    assert_one_line_error(
        cprim("learn", write_csv(tmp_path / "slow.csv", t, p, f)),
        "slow.csv",
        "windows",
        "max_window_s",
    )


def test_slow_steady_motion_is_learned(tmp_path):
    # 3 mm/s: 0.6 mm per 0.2 s window, below the 1 mm minimum; merged windows keep it.
    t, p, f = steady(speed=0.003)
    result = cprim("learn", write_csv(tmp_path / "slow.csv", t, p, f), "--json")
    assert result.returncode == 0, result.stderr
    evidence = json.loads(result.stdout)["evidence"]
    assert evidence["n_windows"] >= 6
    assert evidence["demonstrations"][0]["n_dropped"] <= 2


@pytest.fixture(scope="module")
def at_files(tmp_path_factory):
    """The funnel pair, one of them in a file whose name holds an ``@``."""
    directory = tmp_path_factory.mktemp("spans")
    a, b = funnel_set([0, 90])
    return (
        write_demonstration_mcap(directory / "a.mcap", a),
        write_demonstration_mcap(directory / "b@robot:7.mcap", b),
        a,
    )


def test_file_spans_and_span_cut_the_recordings(at_files):
    a_path, b_path, a = at_files
    result = cprim("learn", f"{a_path}@1:3.5", b_path, "--span", "0.5:", "--json")
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    a_source, b_source = record["provenance"]["sources"]
    first_ns = int(min(a.pose_t_ns[0], a.wrench_t_ns[0]))
    # A file's own span wins over --span; the kept samples lie inside it.
    assert a_source["source"] == f"{a_path}@1:3.5"
    assert first_ns + 10**9 <= a_source["start_ns"] < first_ns + 10**9 + 2 * 10**7
    assert first_ns + 3_5 * 10**8 - 2 * 10**7 < a_source["end_ns"] <= first_ns + 3_5 * 10**8
    assert b_source["source"] == f"{b_path}@0.5:"
    names = [d["source"] for d in record["evidence"]["demonstrations"]]
    assert names == [f"{a_path}@1:3.5", f"{b_path}@0.5:"]


def test_json_and_summary_carry_the_window_stability(at_files):
    a_path, b_path, _ = at_files
    result = cprim("learn", a_path, b_path, "--json")
    assert result.returncode == 0, result.stderr
    stability = json.loads(result.stdout)["evidence"]["window_stability"]
    assert [run["window_s"] for run in stability["runs"]] == [0.1, 0.2, 0.5, 1.0]
    assert stability["stable"] is True
    summary = cprim("learn", a_path, b_path, "--param", "stability_windows_s=0.1,1")
    assert summary.returncode == 0, summary.stderr
    assert "window length: stable" in summary.stdout
    assert "0.1 s" in summary.stdout
    off = cprim("learn", a_path, b_path, "--json", "--param", "stability_windows_s=")
    assert json.loads(off.stdout)["evidence"]["window_stability"] is None


@pytest.mark.parametrize(
    ("span", "needles"),
    [
        ("@3:1", ["a.mcap", "'3:1'", "not after start"]),
        ("@2:99", ["a.mcap", "outside the file", "covers 0-"]),
        ("@x:2", ["a.mcap", "'x'", "not a number"]),
    ],
)
def test_bad_file_spans(at_files, span, needles):
    a_path, b_path, _ = at_files
    assert_one_line_error(cprim("learn", f"{a_path}{span}", b_path), *needles)


def test_bad_span_option(at_files):
    a_path, b_path, _ = at_files
    assert_one_line_error(cprim("learn", a_path, b_path, "--span", "5"), "--span", "START:END")


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("4:2", "not after start"),
        ("1:inf", "not a number"),
        ("nan:", "not a number"),
        (":", None),
        ("2.5:", None),
        (":1e1", None),
    ],
)
def test_span_syntax(text, needle):
    if needle is None:
        parse_span(text, "--span")
    else:
        with pytest.raises(CliError, match=needle):
            parse_span(text, "--span")


@pytest.mark.parametrize(
    ("span", "needle"), [("99:", "outside the file"), ("-1:2", "outside the file")]
)
def test_spans_outside_the_recording(at_files, span, needle):
    with pytest.raises(CliError, match=needle):
        cut_seconds(at_files[2], span, "a.mcap")


def test_file_names_with_an_at_sign(at_files, tmp_path):
    a_path, b_path, _ = at_files
    assert split_file_span(b_path) == (b_path, None)
    assert split_file_span(Path(f"{b_path}@0:2")) == (b_path, "0:2")
    assert split_file_span(Path(f"{a_path}@:")) == (a_path, ":")
    assert split_file_span(tmp_path / "rec@home.mcap") == (tmp_path / "rec@home.mcap", None)
    # A tail that is not numbers on a path that does not exist stays part of the name.
    missing = tmp_path / "x@a:b"
    assert split_file_span(missing) == (missing, None)


def test_a_missing_file_with_a_span_names_the_file(tmp_path):
    assert_one_line_error(cprim("learn", f"{tmp_path / 'nope.mcap'}@1:2"), "nope.mcap")


def test_streams_that_do_not_overlap(tmp_path):
    demo = free_space_set(1)[0]
    late = demo.model_copy(update={"wrench_t_ns": demo.wrench_t_ns + 10**11})
    late = Demonstration.model_validate(late.model_dump())
    path = write_demonstration_mcap(tmp_path / "apart.mcap", late)
    assert_one_line_error(cprim("learn", path), "apart.mcap", "do not overlap")


def test_empty_intersection(tmp_path):
    down, side = free_space_set(1)[0], free_space_set(1, direction=np.array([1.0, 0, 0]))[0]
    paths = [
        write_demonstration_csv(tmp_path / "down.csv", down),
        write_demonstration_csv(tmp_path / "side.csv", side),
    ]
    assert_one_line_error(cprim("learn", *paths), "do not intersect")


def test_mcap_without_the_channels(tmp_path):

    path = tmp_path / "other.mcap"
    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2")
        schema = writer.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        channel = writer.register_channel("/chatter", "cdr", schema)
        writer.add_message(channel, 1, b"\x00\x01\x00\x00\x02\x00\x00\x00a\x00", 1)
        writer.finish()
    assert_one_line_error(cprim("learn", path), "other.mcap", "WrenchStamped")


def test_corrupted_mcap(tmp_path):
    path = write_demonstration_mcap(tmp_path / "bad.mcap", free_space_set(1)[0])
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 64] = bytes(64)
    path.write_bytes(bytes(data))
    assert_one_line_error(cprim("learn", path), "bad.mcap")


def test_not_an_mcap(tmp_path):
    path = tmp_path / "text.mcap"
    path.write_text("hello, this is not a log\n" * 10)
    assert_one_line_error(cprim("learn", path), "text.mcap")


def test_a_negated_force_is_one_line_naming_the_file(tmp_path):
    demo = funnel_set([0])[0]
    negated = demo.model_copy(update={"force_n": -np.asarray(demo.force_n)})
    path = write_demonstration_mcap(tmp_path / "pushed.mcap", negated)
    assert_one_line_error(
        cprim("learn", path, "--json"),
        f"{path}: the force does positive work on the tool in 100 % of contact windows",
        "it looks negated or in the wrong frame",
        "the force of the environment on the tool, gravity-compensated, in the frame of the pose",
    )
