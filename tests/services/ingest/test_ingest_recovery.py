"""Recovery of files cut short at any byte: every complete chunk comes back, atomically,
with bounded decoding, and the teach events it cannot decode counted."""

from __future__ import annotations

import logging
import resource
import shutil
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from cprim.pipeline.logs import DecodeLimits, ros2
from cprim.services.ingest.errors import RecoveryError
from cprim.services.ingest.recorder import Recorder
from cprim.services.ingest.recovery import is_complete, recover_file, recover_unfinished
from cprim.services.ingest.service import Ingest
from cprim.services.ingest.settings import load_settings
from cprim.services.registry import Catalog, TeachEvent

KEY = "0/robot_4/ft_sensor/wrench/geometry_msgs::msg::dds_::WrenchStamped_/RIHS01_x"
TEACH = "0/robot_4/teach/events/cprim_msgs::msg::dds_::TeachEvent_/RIHS01_x"


def teach_payload(event: str, t_ns: int) -> bytes:
    store = ros2.typestore()
    types = store.types
    sec, nanosec = divmod(t_ns, 10**9)
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=""
    )
    message = types[ros2.TEACH_EVENT](header=header, event=event, label="groove")
    return bytes(store.serialize_cdr(message, ros2.TEACH_EVENT))


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A complete file of 1001 messages in 10 chunks."""
    data_dir = tmp_path_factory.mktemp("recovery") / "data"
    data_dir.mkdir()
    settings = load_settings(data_dir=data_dir, listen=[])
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog)
        recorder.record(TEACH, teach_payload("start", 5_000), None, 1)
        for k in range(1000):
            payload = ros2.serialize_wrench_stamped(10_000 + k, "base", [k, 0, 0], [0, 0, 0])
            recorder.record(KEY, payload, None, 10 + k)
            if k % 100 == 99:
                recorder.flush_pass()
        recorder.close()
    (path,) = data_dir.glob("robot_4/*.mcap")
    return path


def complete_before(path, cut):
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        counts = [
            index
            for index in summary.chunk_indexes
            if index.chunk_start_offset + index.chunk_length <= cut
        ]
    with path.open("rb") as stream:
        total = 0
        reader = make_reader(stream)
        for index in counts:
            total += sum(
                1
                for _ in reader.iter_messages(
                    starting_at=index.message_start_time, ending_at=index.message_end_time
                )
            )
    return total


@pytest.mark.parametrize("fraction", [0.05, 0.3, 0.52, 0.77, 0.95])
def test_a_file_cut_anywhere_gives_back_every_complete_chunk(finished, tmp_path, fraction, tools):
    path = finished
    size = path.stat().st_size
    cut = int(size * fraction)
    crashed = tmp_path / "robot_4" / path.name
    crashed.parent.mkdir()
    crashed.write_bytes(path.read_bytes()[:cut])
    assert not is_complete(crashed)
    result = recover_file(crashed)
    expected = complete_before(path, cut)
    assert result.messages == expected
    assert result.original_bytes == cut
    assert result.robot == "robot_4"
    assert is_complete(crashed)
    assert tools.doctor(crashed).returncode == 0
    with crashed.open("rb") as stream:
        reader = make_reader(stream)
        recovered = [m for _s, _c, m in reader.iter_messages(log_time_order=False)]
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    with path.open("rb") as stream:
        original = [m for _s, _c, m in make_reader(stream).iter_messages(log_time_order=False)]
    assert [(m.log_time, m.data, m.sequence) for m in recovered] == [
        (m.log_time, m.data, m.sequence) for m in original[: len(recovered)]
    ]
    assert meta["cprim"]["robot"] == "robot_4"
    assert meta["cprim_recovery"]["original_bytes"] == str(cut)
    if expected:
        assert result.teach_events == (TeachEvent(5_000, "start", "groove"),)


def test_not_mcap_is_a_recovery_error_and_the_file_is_kept(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    with pytest.raises(RecoveryError, match="not an MCAP file"):
        recover_file(junk)
    assert junk.read_bytes() == b"not an mcap file at all"
    assert not list(tmp_path.glob("*.recovering"))


def test_start_up_brings_the_catalog_up_to_date(finished, tmp_path):
    path = finished
    data_dir = tmp_path / "data"
    (data_dir / "robot_4").mkdir(parents=True)
    cut_file = data_dir / "robot_4" / "cut.mcap"
    cut_file.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    stale = data_dir / "robot_4" / "complete.mcap"
    shutil.copy(path, stale)
    unknown = data_dir / "robot_4" / "unknown.mcap"
    shutil.copy(path, unknown)
    (data_dir / "robot_4" / "left.mcap.recovering").write_bytes(b"half")
    with Catalog(f"sqlite:///{data_dir / 'catalog.sqlite'}") as catalog:
        cut_row = catalog.register(robot="robot_4", path=cut_file)
        stale_row = catalog.register(robot="robot_4", path=stale)
        gone_row = catalog.register(robot="robot_4", path=data_dir / "robot_4" / "gone.mcap")
        (result,) = recover_unfinished(data_dir, catalog)
        assert result.path == cut_file
        assert catalog.get(cut_row.id).status == "recovered"
        assert catalog.get(cut_row.id).message_counts == result.message_counts
        assert [e.event for e in catalog.teach_events(cut_row.id)] == ["start"]
        closed = catalog.get(stale_row.id)
        assert closed.status == "closed"
        assert closed.message_counts == {
            "/robot_4/ft_sensor/wrench": 1000,
            "/robot_4/teach/events": 1,
        }
        assert catalog.get(gone_row.id).status == "failed"
        assert catalog.find_by_path(unknown).status == "closed"
        assert not (data_dir / "robot_4" / "left.mcap.recovering").exists()
        assert recover_unfinished(data_dir, catalog) == []  # idempotent


def _crashed_with_a_bad_teach_event(data_dir):
    """An unfinished file of the recorder: a good and an undecodable teach event, wrenches."""
    data_dir.mkdir()
    settings = load_settings(data_dir=data_dir, listen=[])
    with Catalog(settings.catalog_url) as catalog:
        recorder = Recorder(settings, catalog)
        recorder.record(TEACH, teach_payload("start", 5_000), None, 1)
        recorder.record(TEACH, teach_payload("celebrate", 6_000), None, 2)  # names no event
        for k in range(300):
            payload = ros2.serialize_wrench_stamped(10_000 + k, "base", [k, 0, 0], [0, 0, 0])
            recorder.record(KEY, payload, None, 10 + k)
        recorder.flush_pass()
        (path,) = data_dir.glob("robot_4/*.mcap")
        cut = path.read_bytes()  # what a crash leaves: the flushed chunk, no summary
    recorder.close()
    path.write_bytes(cut)
    assert not is_complete(path)
    return path


def test_recovery_counts_the_teach_events_it_cannot_decode(tmp_path, caplog, endpoint):
    data_dir = tmp_path / "data"
    path = _crashed_with_a_bad_teach_event(data_dir)
    with (
        caplog.at_level(logging.WARNING, logger="cprim.ingest"),
        Ingest(load_settings(data_dir=data_dir, listen=[endpoint])) as ingest,
    ):
        (result,) = ingest.recovered
        stats = ingest.stats()
    assert result.bad_teach_events == 1
    assert result.teach_events == (TeachEvent(5_000, "start", "groove"),)
    assert result.message_counts["/robot_4/teach/events"] == 2  # both kept in the file
    assert stats.problems["bad_teach_event"] == 1  # the recorder's own problem kind
    (line,) = [r.getMessage() for r in caplog.records if r.getMessage().startswith("recovered")]
    assert "1 teach events do not decode" in line
    with path.open("rb") as stream:
        meta = {m.name: m.metadata for m in make_reader(stream).iter_metadata()}
    assert meta["cprim_recovery"]["bad_teach_events"] == "1"


def test_a_file_past_a_decode_limit_is_kept_and_failed_with_the_limit_named(tmp_path, caplog):
    data_dir = tmp_path / "data"
    path = _crashed_with_a_bad_teach_event(data_dir)
    before = path.read_bytes()
    tight = DecodeLimits(max_total_bytes=4096)
    with pytest.raises(RecoveryError, match="the limit is CPRIM_MAX_DECOMPRESSED_BYTES"):
        recover_file(path, limits=tight)
    assert path.read_bytes() == before  # not cut at the limit: nothing is lost
    with Catalog(f"sqlite:///{data_dir / 'catalog.sqlite'}") as catalog:
        row = catalog.find_by_path(path)
        with caplog.at_level(logging.ERROR, logger="cprim.ingest"):
            assert recover_unfinished(data_dir, catalog, limits=tight) == []
        assert catalog.get(row.id).status == "failed"
    assert any("bytes per file (max_total_bytes)" in r.getMessage() for r in caplog.records)
    assert not list(data_dir.rglob("*.recovering"))


def test_a_bomb_left_in_the_data_directory_is_refused_before_it_expands(tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "pipeline" / "logs"))
    from mcap_bombs import write_bomb  # noqa: PLC0415 - the tests' bomb maker

    (tmp_path / "robot_4").mkdir()
    bomb = write_bomb(tmp_path / "robot_4" / "bomb.mcap", actual_bytes=256 << 20)
    bomb.write_bytes(bomb.read_bytes()[:-8])  # no closing magic: an unfinished file
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    with pytest.raises(RecoveryError, match="268435456 bytes uncompressed"):
        recover_file(bomb)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 - before < 64 << 20
