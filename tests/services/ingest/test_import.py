"""``cprim import`` as a user runs it: real files in, MCAP files and catalog rows out."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import assert_one_line_error, shared_data

from cprim.pipeline.logs import read_demonstration, write_demonstration_csv
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.services.registry.catalog import Catalog

CPRIM = str(Path(sys.executable).parent / "cprim")


def cprim(*args):
    return subprocess.run(
        [CPRIM, *map(str, args)], capture_output=True, text=True, timeout=120, check=False
    )


def test_import_csv_gives_a_catalogued_mcap(tmp_path):
    source = write_demonstration_csv(tmp_path / "demo.csv", funnel_set([0])[0])
    result = cprim("import", source, "--data-dir", tmp_path / "data", "--robot", "r1")
    assert result.returncode == 0, result.stderr
    (log_id,) = result.stdout.split()
    with Catalog.for_data_dir(tmp_path / "data") as catalog:
        record = catalog.get(log_id)
    assert record.status == "closed"
    assert record.robot == "r1"
    demo = read_demonstration(record.path).demonstration
    assert len(demo.pose_t_ns) == record.message_counts["/r1/tcp_pose"]


def test_import_the_real_contour_recordings(tmp_path):
    real = shared_data("invariants_mat", "contour")
    result = cprim("import", real, "--data-dir", tmp_path / "data")
    assert result.returncode == 0, result.stderr
    ids = result.stdout.split()
    assert len(ids) == 12
    with Catalog.for_data_dir(tmp_path / "data") as catalog:
        assert {catalog.get(i).status for i in ids} == {"closed"}


def test_a_corrupt_file_leaves_nothing_behind(tmp_path):
    bad = tmp_path / "b.csv"
    bad.write_text("t,px,py,pz,fx,fy,fz\n0,0,0,0,0,0,x\n")
    result = cprim("import", bad, "--data-dir", tmp_path / "data")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "b.csv" in lines[0]
    assert "Traceback" not in result.stderr
    with Catalog.for_data_dir(tmp_path / "data") as catalog:
        assert catalog.list() == []
    assert not list((tmp_path / "data").rglob("*.mcap*"))


@pytest.mark.parametrize(
    ("robot", "reason"),
    [
        ("../../escape", "invalid robot name '../../escape'"),
        ("", "invalid robot name ''"),
        ("robot 7", "invalid robot name 'robot 7'"),
        ("r" * 240, "is 240 characters long; at most 64"),
    ],
)
def test_a_bad_robot_name_is_one_line_and_writes_nothing(tmp_path, robot, reason):
    source = write_demonstration_csv(tmp_path / "demo.csv", funnel_set([0])[0])
    data_dir = tmp_path / "deep" / "data"
    result = cprim("import", source, "--data-dir", data_dir, "--robot", robot)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("cprim: error: --robot: ")
    assert reason in lines[0]
    assert not list(tmp_path.rglob("*.mcap*"))  # nothing inside the data directory or out


def test_a_nested_namespace_is_one_folder_and_ros_topics(tmp_path):
    source = write_demonstration_csv(tmp_path / "demo.csv", funnel_set([0])[0])
    result = cprim("import", source, "--data-dir", tmp_path / "data", "--robot", "fleet/robot_7")
    assert result.returncode == 0, result.stderr
    (log_id,) = result.stdout.split()
    with Catalog.for_data_dir(tmp_path / "data") as catalog:
        record = catalog.get(log_id)
    assert Path(record.path).parent == tmp_path / "data" / "imports" / "fleet__robot_7"
    assert set(record.topics) == {"/fleet/robot_7/ft_sensor/wrench", "/fleet/robot_7/tcp_pose"}


def test_a_bomb_is_refused_by_the_configured_limit(tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "pipeline" / "logs"))
    from mcap_bombs import write_bomb  # noqa: PLC0415 - the tests' bomb maker

    bomb = write_bomb(tmp_path / "bomb.mcap", actual_bytes=16 << 20)
    result = subprocess.run(
        [CPRIM, "import", str(bomb), "--data-dir", str(tmp_path / "data")],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env={**os.environ, "CPRIM_MAX_CHUNK_BYTES": str(4 << 20)},
    )
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1
    assert f"limit of {4 << 20} bytes per chunk (max_chunk_bytes)" in result.stderr


#: A bag in each storage over the bag limit, or with one 2 MiB message (the pipeline's tests
#: read the same bags within the default limits).
BAG_LIMITS = {
    "sqlite3-total": ("sqlite3", "none", "CPRIM_MAX_DECOMPRESSED_BYTES", 10_000, "bytes per bag"),
    "sqlite3-message": ("sqlite3", "message", "CPRIM_MAX_CHUNK_BYTES", 1 << 20, "bytes per chunk"),
    "mcap-chunk": ("mcap", "storage", "CPRIM_MAX_CHUNK_BYTES", 1 << 20, "bytes per chunk"),
}


@pytest.mark.parametrize("case", BAG_LIMITS.values(), ids=BAG_LIMITS)
def test_a_bag_over_a_limit_is_one_line_and_leaves_nothing(tmp_path, case):
    storage, mode, variable, value, expected = case
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "pipeline" / "logs"))
    from bag_bombs import write_bag  # noqa: PLC0415 - the tests' bag maker

    big = (2 << 20) if variable == "CPRIM_MAX_CHUNK_BYTES" else 0  # one 2 MiB message
    bag = write_bag(tmp_path / "bag", storage=storage, mode=mode, big_bytes=big)
    data_dir = tmp_path / "data"
    result = subprocess.run(
        [CPRIM, "import", str(bag), "--data-dir", str(data_dir), "--robot", "r1"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env={**os.environ, variable: str(value)},
    )
    line = assert_one_line_error(result, str(bag), f"limit of {value} {expected}")
    assert line.endswith(f"the limit is {variable}")
    with Catalog.for_data_dir(data_dir) as catalog:
        assert catalog.list() == []
    assert not list(data_dir.rglob("*.mcap*"))
