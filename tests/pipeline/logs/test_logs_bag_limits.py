"""rosbag2 bags under the decode limits: refused before rosbags expands them, read as before
when they keep to them, in both storages and every compression mode rosbags writes."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cprim.pipeline.errors import LogTooLargeError
from cprim.pipeline.logs import DecodeLimits, read_demonstration, read_recording

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bag_bombs import plant_message_bomb, write_bag
from mcap_bombs import write_bomb

_MIB = 1 << 20
STORAGES = ["mcap", "sqlite3"]
MODES = ["none", "message", "file"]  # and "storage" for MCAP (zstd chunks)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("storage", STORAGES)
def test_a_bag_within_the_limits_reads_as_before(tmp_path, storage, mode):
    plain = read_recording(write_bag(tmp_path / "plain", storage="mcap")).demonstration
    bag = write_bag(tmp_path / "bag", storage=storage, mode=mode)
    tight = DecodeLimits(max_chunk_bytes=64 * 1024, max_total_bytes=_MIB)
    back = read_recording(bag, limits=tight).demonstration
    np.testing.assert_array_equal(back.pose_t_ns, plain.pose_t_ns)
    np.testing.assert_array_equal(back.force_n, plain.force_n)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("storage", STORAGES)
def test_a_message_over_the_chunk_limit_is_refused(tmp_path, storage, mode):
    bag = write_bag(tmp_path / "bag", storage=storage, mode=mode, big_bytes=2 * _MIB)
    with pytest.raises(LogTooLargeError) as caught:
        read_recording(bag, limits=DecodeLimits(max_chunk_bytes=_MIB))
    assert caught.value.limit == "max_chunk_bytes"
    assert f"more than the limit of {_MIB} bytes per chunk (max_chunk_bytes)" in str(caught.value)
    assert str(bag) in str(caught.value)
    read_demonstration(bag)  # the default limits take it


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("storage", STORAGES)
def test_a_bag_over_the_total_limit_is_refused(tmp_path, storage, mode):
    bag = write_bag(tmp_path / "bag", storage=storage, mode=mode, n=2000)
    with pytest.raises(LogTooLargeError) as caught:
        read_recording(bag, limits=DecodeLimits(max_total_bytes=100_000))
    assert caught.value.limit == "max_total_bytes"
    assert "more than the limit of 100000 bytes per" in str(caught.value)


def test_a_bag_of_an_mcap_bomb_is_refused_before_rosbags_opens_it(tmp_path):
    bag = write_bag(tmp_path / "bag", storage="mcap")
    (storage_file,) = bag.glob("*.mcap")
    write_bomb(storage_file, actual_bytes=256 * _MIB)  # the bag's own file name
    with pytest.raises(LogTooLargeError, match="268435456 bytes uncompressed") as caught:
        read_recording(bag)
    assert caught.value.limit == "max_chunk_bytes"


def test_the_ratio_limit_holds_for_bags_too(tmp_path):
    # zstd chunks of a real bag compress a few times: past a small floor they pass the
    # default ratio, not one of 2.
    bag = write_bag(tmp_path / "bag", storage="mcap", mode="storage", n=3000)
    read_recording(bag, limits=DecodeLimits(ratio_floor_bytes=64 * 1024))
    tight = DecodeLimits(ratio_floor_bytes=64 * 1024, max_compression_ratio=2)
    with pytest.raises(LogTooLargeError) as caught:
        read_recording(bag, limits=tight)
    assert caught.value.limit == "max_compression_ratio"
    assert "more than the limit of 2 times its compressed size" in str(caught.value)


_PEAK = """
import json, resource, sys
from cprim.pipeline.errors import LogReadError
from cprim.pipeline.logs import read_recording
try:
    read_recording(sys.argv[1])
    outcome = "read"
except LogReadError as exc:
    outcome = type(exc).__name__ + ":" + getattr(exc, "limit", "")
print(json.dumps([outcome, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024]))
"""


def _read_in_a_process(path: Path) -> tuple[str, int]:
    result = subprocess.run(
        [sys.executable, "-c", _PEAK, str(path)],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
    )
    outcome, peak = json.loads(result.stdout)
    return outcome, peak


def test_a_compressed_message_bomb_is_refused_with_bounded_memory(tmp_path):
    good = write_bag(tmp_path / "good", storage="sqlite3", mode="message")
    bomb = write_bag(tmp_path / "bomb", storage="sqlite3", mode="message")
    plant_message_bomb(bomb, 256 * _MIB)
    assert sum(p.stat().st_size for p in bomb.iterdir()) < _MIB
    outcome, peak = _read_in_a_process(bomb)
    assert outcome == "LogTooLargeError:max_chunk_bytes"
    _, baseline = _read_in_a_process(good)
    # rosbags would have expanded 256 MiB (and the reader copied it); the check reads 1 MiB
    # blocks and stops past the 64 MiB limit.
    assert peak - baseline < 32 * _MIB
    shutil.rmtree(bomb)
