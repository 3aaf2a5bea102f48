"""``cprim import`` on what people have: folders of bags, ROS 1 bags, TF, re-imports, bad paths."""

import json
import sqlite3
import subprocess
import sys
from contextlib import closing
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error
from mcap.reader import make_reader

from cprim.pipeline.logs import read_recording, write_demonstration_csv, write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.services.registry.catalog import Catalog

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "pipeline" / "logs"))
from bag_bombs import write_bag
from ros1_bags import write_ros1_bag

CPRIM = str(Path(sys.executable).parent / "cprim")


def cprim(*args, cwd=None):
    return subprocess.run(
        [CPRIM, *map(str, args)], capture_output=True, text=True, timeout=120, check=False, cwd=cwd
    )


def header_frames(path: Path) -> dict[str, set[str]]:
    """The header frame ids of each topic of an MCAP file (read with mcap's own reader)."""
    from cprim.pipeline.logs import ros2  # noqa: PLC0415

    frames: dict[str, set[str]] = {}
    with path.open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            decoded = ros2.typestore().deserialize_cdr(message.data, schema.name)
            frames.setdefault(channel.topic, set()).add(decoded.header.frame_id)
    return frames


def test_a_folder_of_bags_is_walked_tabled_and_not_stored_twice(tmp_path):
    root = tmp_path / "recordings"
    for folder in ("ros2", "ros1/deeper", "x"):
        (root / folder).mkdir(parents=True)
    write_bag(root / "ros2" / "bag_a", storage="sqlite3")
    write_ros1_bag(root / "ros1" / "run.bag", compression="lz4")
    write_ros1_bag(root / "ros1" / "deeper" / "two.bag", wrench_topics=("/ft_a", "/ft_b"))
    write_demonstration_mcap(root / "x" / "demo.mcap", funnel_set([0])[0])
    (root / "notes.txt").write_text("not a log")
    data = tmp_path / "data"

    first = cprim("import", root, "--data-dir", data, "--robot", "r1")
    assert first.returncode == 1, first.stderr  # one input refused, the others imported
    ids = first.stdout.split()
    assert len(ids) == 3
    table = first.stderr
    assert "3 imported, 0 duplicate, 1 refused of 4" in table
    assert "two.bag" in table
    assert "refused" in table
    assert "pass --wrench-topic to choose one" in " ".join(table.split())
    with Catalog.for_data_dir(data) as catalog:
        records = [catalog.get(log_id) for log_id in ids]
        assert len(catalog.list()) == 3
    assert all(Path(r.path).is_absolute() and Path(r.path).is_file() for r in records)
    # The ROS 1 bag's wrench stays in its sensor frame in the imported file.
    kept = [header_frames(Path(r.path))["/r1/ft_sensor/wrench"] for r in records]
    assert {"link_ft"} in kept

    again = cprim("import", root, "--data-dir", data, "--robot", "r1", "--json")
    assert again.returncode == 1, again.stderr
    rows = {Path(row["source"]).name: row for row in json.loads(again.stdout)}
    assert set(rows) == {"bag_a", "run.bag", "two.bag", "demo.mcap"}
    assert rows["two.bag"]["status"] == "refused"
    assert "/ft_a: geometry_msgs/msg/WrenchStamped" in rows["two.bag"]["reason"]
    duplicates = {name: row for name, row in rows.items() if row["status"] == "duplicate"}
    assert {row["log_id"] for row in duplicates.values()} == set(ids)  # the existing logs' ids
    with Catalog.for_data_dir(data) as catalog:
        assert len(catalog.list()) == 3  # nothing stored twice
    assert len(list(data.rglob("*.mcap"))) == 3

    chosen = cprim(
        "import",
        root / "ros1" / "deeper" / "two.bag",
        "--data-dir",
        data,
        "--robot",
        "r1",
        "--wrench-topic",
        "/ft_b",
    )
    assert chosen.returncode == 0, chosen.stderr
    assert len(chosen.stdout.split()) == 1


def test_the_sensor_frame_is_kept_until_a_tool_rotates_it(tmp_path):
    bag = write_ros1_bag(tmp_path / "raw.bag", with_tf=True, force_n=(1.0, 0.0, -2.0))
    data = tmp_path / "data"
    raw = cprim("import", bag, "--data-dir", data, "--robot", "r1")
    assert raw.returncode == 0, raw.stderr
    assert "wrench frame 'link_ft' differs from pose frame 'base'" in raw.stderr
    tool = tmp_path / "tool.json"
    tool.write_text(json.dumps({"mass_kg": 0.0}))
    rotated = cprim("import", bag, "--data-dir", data, "--robot", "r2", "--tool", tool)
    assert rotated.returncode == 0, rotated.stderr
    tf = cprim(
        "import", bag, "--data-dir", data, "--robot", "r3", "--pose-from-tf", "base_link:tool0"
    )
    assert tf.returncode == 0, tf.stderr
    with Catalog.for_data_dir(data) as catalog:
        raw_path, rotated_path, tf_path = (
            Path(catalog.get(out.stdout.strip()).path) for out in (raw, rotated, tf)
        )
    assert header_frames(raw_path) == {
        "/r1/tcp_pose": {"base"},
        "/r1/ft_sensor/wrench": {"link_ft"},
    }
    assert header_frames(rotated_path) == {
        "/r2/tcp_pose": {"base"},
        "/r2/ft_sensor/wrench": {"base"},
    }
    assert header_frames(tf_path)["/r3/tcp_pose"] == {"base_link"}
    # Unrotated, the force is the sensor's; the tool turns it by the pose (90 degrees about z).
    kept = read_recording(raw_path)
    np.testing.assert_allclose(kept.demonstration.force_n[:, :2], [[1.0, 0.0]] * 200)
    assert kept.wrench_frame_id == "link_ft"
    turned = read_recording(rotated_path).demonstration
    np.testing.assert_allclose(turned.force_n[:, :2], [[0.0, 1.0]] * 200, atol=1e-12)
    np.testing.assert_allclose(turned.force_n[:, 2], kept.demonstration.force_n[:, 2])


def test_a_relative_data_dir_is_catalogued_absolute(tmp_path):
    (tmp_path / "work").mkdir()
    write_demonstration_csv(tmp_path / "work" / "demo.csv", funnel_set([0])[0])
    result = cprim("import", "demo.csv", "--data-dir", "data", cwd=tmp_path / "work")
    assert result.returncode == 0, result.stderr
    with Catalog.for_data_dir(tmp_path / "work" / "data") as catalog:
        record = catalog.get(result.stdout.strip())
    assert record.path == str(
        tmp_path / "work" / "data" / "imports" / "imported" / f"{record.id}.mcap"
    )
    assert read_recording(record.path).demonstration.pose_t_ns.size > 0  # from another directory


def test_a_failure_half_way_keeps_and_prints_what_was_done(tmp_path):
    folder = tmp_path / "csvs"
    folder.mkdir()
    for k in range(3):
        write_demonstration_csv(folder / f"demo{k}.csv", funnel_set([k])[0])
    data = tmp_path / "data"
    data.mkdir()
    Catalog.for_data_dir(data).close()
    with closing(sqlite3.connect(data / "catalog.sqlite")) as database:  # the database refuses
        database.execute(
            "CREATE TRIGGER full BEFORE INSERT ON logs WHEN (SELECT count(*) FROM logs) >= 1 "
            "BEGIN SELECT RAISE(ABORT, 'quota exceeded'); END"
        )
        database.commit()
    result = cprim("import", folder, "--data-dir", data)
    assert result.returncode == 2
    (done,) = result.stdout.split()
    last = result.stderr.strip().splitlines()[-1]
    assert last.startswith("cprim: error: catalog: quota exceeded")
    assert f"(stopped at {folder / 'demo1.csv'}, input 2 of 3; the 1 imported before stand" in last
    assert "demo0.csv" in result.stderr
    assert done in result.stderr
    with Catalog.for_data_dir(data) as catalog:
        assert [log.id for log in catalog.list()] == [done]
    assert [p.name for p in data.rglob("*.mcap*")] == [f"{done}.mcap"]  # no half-written file


@pytest.mark.parametrize(
    ("case", "needles"),
    [
        ("data-dir-is-a-file", ["--data-dir", "is a file, not a directory"]),
        ("data-dir-under-a-file", ["--data-dir", "cannot create (Not a directory)"]),
        ("missing", ["gone.mcap: no such file or folder"]),
        ("empty-folder", ["empty: no logs in this folder or below", "*.bag"]),
        ("bad-tf", ["--pose-from-tf: 'base' is not BASE:TOOL"]),
        ("tf-and-topic", ["--pose-from-tf and --pose-topic"]),
    ],
)
def test_every_bad_path_is_one_line(tmp_path, case, needles):
    source = write_demonstration_csv(tmp_path / "demo.csv", funnel_set([0])[0])
    occupied = tmp_path / "occupied"
    occupied.write_text("a file")
    (tmp_path / "empty" / "sub").mkdir(parents=True)
    args = {
        "data-dir-is-a-file": [source, "--data-dir", occupied],
        "data-dir-under-a-file": [source, "--data-dir", occupied / "data"],
        "missing": [tmp_path / "gone.mcap", "--data-dir", tmp_path / "data"],
        "empty-folder": [tmp_path / "empty", "--data-dir", tmp_path / "data"],
        "bad-tf": [source, "--data-dir", tmp_path / "data", "--pose-from-tf", "base"],
        "tf-and-topic": [
            source,
            "--data-dir",
            tmp_path / "data",
            "--pose-from-tf",
            "a:b",
            "--pose-topic",
            "/p",
        ],
    }[case]
    assert_one_line_error(cprim("import", *args), *needles)
    assert not list(tmp_path.rglob("*.mcap*"))
