"""Bounded decompression of MCAP chunks: bombs are refused before they expand, by the limit."""

import resource
import sys
from pathlib import Path

import numpy as np
import pytest

from cprim.pipeline.errors import CorruptLogError, LogTooLargeError
from cprim.pipeline.logs import (
    DecodeLimits,
    read_demonstration,
    read_recording,
    write_demonstration_mcap,
)
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas import Demonstration

sys.path.insert(0, str(Path(__file__).resolve().parent))

from mcap_bombs import write_bomb

_MIB = 1 << 20


def _peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: kB


def test_a_chunk_declaring_256_mib_is_refused_before_it_expands(tmp_path: Path) -> None:
    bomb = write_bomb(tmp_path / "bomb.mcap", actual_bytes=256 * _MIB)
    assert bomb.stat().st_size < 64 * 1024
    before = _peak_rss_bytes()
    with pytest.raises(LogTooLargeError) as caught:
        read_demonstration(bomb)
    assert caught.value.limit == "max_chunk_bytes"
    assert caught.value.limit_bytes == DecodeLimits().max_chunk_bytes
    assert "268435456 bytes uncompressed" in str(caught.value)
    assert str(bomb) in str(caught.value)
    # Nothing was decompressed: the peak grew by less than one chunk limit.
    assert _peak_rss_bytes() - before < DecodeLimits().max_chunk_bytes


def test_a_chunk_declaring_2_to_the_40_is_refused_not_a_memory_error(tmp_path: Path) -> None:
    bomb = write_bomb(tmp_path / "huge.mcap", actual_bytes=_MIB, declared_bytes=2**40)
    with pytest.raises(LogTooLargeError, match="1099511627776 bytes uncompressed"):
        read_recording(bomb)


def test_a_chunk_that_lies_about_its_size_stops_at_what_it_declared(tmp_path: Path) -> None:
    liar = write_bomb(tmp_path / "liar.mcap", actual_bytes=64 * _MIB, declared_bytes=_MIB)
    before = _peak_rss_bytes()
    with pytest.raises(CorruptLogError, match=r"liar\.mcap: corrupt MCAP chunk"):
        read_demonstration(liar)
    assert _peak_rss_bytes() - before < 16 * _MIB


def test_many_small_chunks_stop_at_the_file_limit(tmp_path: Path) -> None:
    bomb = write_bomb(tmp_path / "many.mcap", actual_bytes=2 * _MIB, chunks=20)
    limits = DecodeLimits(max_chunk_bytes=4 * _MIB, max_total_bytes=16 * _MIB)
    with pytest.raises(LogTooLargeError) as caught:
        read_demonstration(bomb, limits=limits)
    assert caught.value.limit == "max_total_bytes"
    assert f"limit of {16 * _MIB} bytes per file" in str(caught.value)


def test_a_real_log_reads_the_same_under_tight_limits(tmp_path: Path) -> None:
    path = write_demonstration_mcap(tmp_path / "demo.mcap", funnel_set([0.0])[0])
    size = path.stat().st_size
    plain = read_demonstration(path).demonstration
    tight = read_demonstration(
        path, limits=DecodeLimits(max_chunk_bytes=2 * _MIB, max_total_bytes=64 * size)
    ).demonstration
    assert tight.wrench_t_ns.tolist() == plain.wrench_t_ns.tolist()
    with pytest.raises(LogTooLargeError):
        read_demonstration(path, limits=DecodeLimits(max_chunk_bytes=1024))


def test_limits_must_be_positive() -> None:
    with pytest.raises(ValueError, match="positive"):
        DecodeLimits(max_chunk_bytes=0)


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_every_chunk_compression_reads_the_same(tmp_path: Path, compression: str) -> None:
    demo = funnel_set([0.0])[0]
    zstd = read_demonstration(write_demonstration_mcap(tmp_path / "z.mcap", demo)).demonstration
    other = write_demonstration_mcap(
        tmp_path / f"{compression}.mcap", demo, chunk_size=4096, compression=compression
    )
    read = read_demonstration(other, limits=DecodeLimits(max_chunk_bytes=64 * 1024))
    assert read.demonstration.force_n.tolist() == zstd.force_n.tolist()


def test_past_the_floor_a_bomb_stops_at_the_compression_ratio(tmp_path: Path) -> None:
    # 40 chunks of 4 MiB of zeros, a few hundred bytes each: under the chunk and file limits.
    bomb = write_bomb(tmp_path / "many.mcap", actual_bytes=4 * _MIB, chunks=40)
    with pytest.raises(LogTooLargeError) as caught:
        read_demonstration(bomb)
    assert caught.value.limit == "max_compression_ratio"
    assert "more than the limit of 1000 times its compressed size" in str(caught.value)
    # What it decoded before stopping: the floor, and one chunk more.
    assert f"decompresses to {68 * _MIB} bytes from" in str(caught.value)


def _at_rest(n: int) -> Demonstration:
    """A robot at rest at 1 kHz: the same pose and wrench, only the stamps change."""
    t_ns = 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 1_000_000
    return Demonstration(
        frame_id="base",
        pose_t_ns=t_ns,
        position_m=np.tile([0.4, 0.0, 0.3], (n, 1)),
        orientation_xyzw=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
        wrench_t_ns=t_ns,
        force_n=np.zeros((n, 3)),
        torque_nm=np.zeros((n, 3)),
    )


@pytest.mark.parametrize(("compression", "measured"), [("zstd", 15.7), ("lz4", 6.6)])
def test_the_most_compressible_log_is_far_below_the_ratio_limit(
    tmp_path: Path, compression: str, measured: float
) -> None:
    path = write_demonstration_mcap(
        tmp_path / "rest.mcap", _at_rest(20_000), compression=compression
    )
    floor = 64 * 1024  # 4.4 MB decompressed: far past it
    read_demonstration(path, limits=DecodeLimits(ratio_floor_bytes=floor))
    # The module's measured ratio (600,000 samples) within 10 %: refused just below it.
    below = DecodeLimits(ratio_floor_bytes=floor, max_compression_ratio=int(measured * 0.9))
    with pytest.raises(LogTooLargeError, match="max_compression_ratio"):
        read_demonstration(path, limits=below)
    read_demonstration(
        path,
        limits=DecodeLimits(ratio_floor_bytes=floor, max_compression_ratio=int(measured * 1.1) + 1),
    )
