"""Hostile uploads against a live ``cprim serve``: bombs, bad robot names, a full disk.

Each test asserts the status and body, the server's peak RSS (``VmHWM``, reset before the
attack) against a bound derived from the configured limit, and that the server still
answers and accepts a good upload afterwards.
"""

import concurrent.futures
import errno
import os
import subprocess
import sys
from pathlib import Path

import httpx
import pytest
from api_helpers import ADMIN, assert_error, peak_rss_bytes, reset_peak_rss, start_server

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "pipeline" / "logs"))

from mcap_bombs import write_bomb

_MIB = 1 << 20
#: Limits of the bomb server: small, so that the bounds below are tight.
CHUNK_LIMIT = 8 * _MIB
FILE_LIMIT = 32 * _MIB
#: One record of a chunk is at most a chunk long, and is held in at most four copies (the
#: decompressed block, its join, the record's buffer, the message's payload).
RECORD_COPIES = 4
RAW = {"content-type": "application/octet-stream"}


@pytest.fixture(scope="module")
def bomb_server(tmp_path_factory):
    server = start_server(
        tmp_path_factory.mktemp("serve-bombs"),
        env={
            "CPRIM_MAX_CHUNK_BYTES": str(CHUNK_LIMIT),
            "CPRIM_MAX_DECOMPRESSED_BYTES": str(FILE_LIMIT),
            "CPRIM_WORKER": "false",
        },
    )
    yield server
    server.stop()


@pytest.fixture(scope="module")
def good_log(tmp_path_factory):
    folder = tmp_path_factory.mktemp("good")
    return write_demonstration_mcap(folder / "funnel.mcap", funnel_set([0.0])[0]).read_bytes()


def _still_serves(server, good_log: bytes) -> None:
    assert httpx.get(server.url + "/healthz", timeout=10).status_code == 200
    answer = httpx.post(
        server.url + "/logs", content=good_log, headers={**ADMIN, **RAW}, timeout=60
    )
    assert answer.status_code == 201, answer.text


@pytest.fixture
def warm(bomb_server, good_log):
    """The server after one good upload (the learning stack loaded), its peak RSS reset."""
    _still_serves(bomb_server, good_log)
    reset_peak_rss(bomb_server.pid)
    return bomb_server


def _upload(server, data: bytes, **params) -> httpx.Response:
    return httpx.post(
        server.url + "/logs", content=data, params=params, headers={**ADMIN, **RAW}, timeout=60
    )


def test_a_256_mib_bomb_is_413_before_it_expands(warm, good_log, tmp_path):
    bomb = write_bomb(tmp_path / "bomb.mcap", actual_bytes=256 * _MIB).read_bytes()
    assert len(bomb) < 64 * 1024  # a few kB that declare 256 MiB
    before = peak_rss_bytes(warm.pid)
    error = assert_error(_upload(warm, bomb), 413, "payload_too_large")
    assert "268435456 bytes uncompressed" in error["message"]
    assert f"limit of {CHUNK_LIMIT} bytes per chunk" in error["message"]
    assert "CPRIM_MAX_CHUNK_BYTES" in error["message"]
    assert peak_rss_bytes(warm.pid) - before < CHUNK_LIMIT  # nothing was decompressed
    _still_serves(warm, good_log)


def test_a_chunk_declaring_2_to_the_40_is_413_not_500(warm, good_log, tmp_path):
    bomb = write_bomb(tmp_path / "huge.mcap", actual_bytes=_MIB, declared_bytes=2**40)
    error = assert_error(_upload(warm, bomb.read_bytes()), 413, "payload_too_large")
    assert "1099511627776 bytes uncompressed" in error["message"]
    _still_serves(warm, good_log)


def test_many_chunks_stop_at_the_file_limit_with_bounded_memory(warm, good_log, tmp_path):
    # 40 chunks of 4 MiB: each under the chunk limit, 160 MiB in all.
    bomb = write_bomb(tmp_path / "many.mcap", actual_bytes=4 * _MIB, chunks=40)
    before = peak_rss_bytes(warm.pid)
    error = assert_error(_upload(warm, bomb.read_bytes()), 413, "payload_too_large")
    assert f"limit of {FILE_LIMIT} bytes per file" in error["message"]
    assert "CPRIM_MAX_DECOMPRESSED_BYTES" in error["message"]
    assert peak_rss_bytes(warm.pid) - before < RECORD_COPIES * CHUNK_LIMIT
    _still_serves(warm, good_log)


def test_two_bombs_at_once_stay_bounded(warm, good_log, tmp_path):
    bomb = write_bomb(tmp_path / "many.mcap", actual_bytes=4 * _MIB, chunks=40).read_bytes()
    before = peak_rss_bytes(warm.pid)
    with (
        httpx.Client(base_url=warm.url, headers={**ADMIN, **RAW}, timeout=60) as client,
        concurrent.futures.ThreadPoolExecutor(2) as pool,
    ):
        answers = list(pool.map(lambda _i: client.post("/logs", content=bomb), range(2)))
    for answer in answers:
        assert_error(answer, 413, "payload_too_large")
    assert peak_rss_bytes(warm.pid) - before < 2 * RECORD_COPIES * CHUNK_LIMIT
    _still_serves(warm, good_log)


@pytest.mark.parametrize(
    ("robot", "message"),
    [
        ("r" * 240, "at most 64 characters"),
        ("../../escape", "string should match pattern"),
        ("robot 7", "string should match pattern"),
        ("7robot", "string should match pattern"),
    ],
)
def test_bad_robot_names_are_422(bomb_server, good_log, robot, message):
    error = assert_error(_upload(bomb_server, good_log, robot=robot), 422, field="robot")
    assert message in error["message"].lower()
    listed = httpx.get(bomb_server.url + "/logs", params={"robot": robot}, headers=ADMIN)
    assert_error(listed, 422, field="robot")


def test_a_bad_robot_in_the_file_metadata_is_400(bomb_server, good_log, tmp_path):
    demo = funnel_set([0.0])[0]
    path = write_demonstration_mcap(tmp_path / "escape.mcap", demo, robot="../../escape")
    error = assert_error(_upload(bomb_server, path.read_bytes()), 400, "invalid_robot")
    assert "'../../escape'" in error["message"]
    assert "?robot=" in error["message"]
    uploads = Path(bomb_server.args[2]) / "uploads"
    assert not (uploads.parent.parent / "escape").exists()
    good = _upload(bomb_server, path.read_bytes(), robot="fleet/robot_7")
    assert good.status_code == 201, good.text
    assert good.json()["robot"] == "fleet/robot_7"
    assert (uploads / "fleet__robot_7" / f"{good.json()['id']}.mcap").is_file()


def _mount_tmpfs(folder: Path, size: str) -> bool:
    folder.mkdir(parents=True, exist_ok=True)
    result = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
        capture_output=True,
        check=False,
    )
    return result.returncode == 0


def _fill(path: Path) -> Path:
    """Write zeros to ``path`` until its disk is full."""
    with path.open("wb", buffering=0) as out, pytest.raises(OSError, match="space") as caught:
        _write_forever(out)
    assert caught.value.errno == errno.ENOSPC
    return path


def _write_forever(out) -> None:
    while True:
        out.write(b"\0" * 65536)


def test_a_full_disk_is_507_whatever_fills(tmp_path, good_log):
    disk = tmp_path / "disk"
    if os.geteuid() != 0 or not _mount_tmpfs(disk, "6m"):
        pytest.skip("needs to mount a small tmpfs (root)")
    try:
        server = start_server(disk / "data", env={"CPRIM_WORKER": "false"})
        try:
            filler = _fill(disk / "filler")
            upload = _upload(server, good_log)
            assert_error(upload, 507, "insufficient_storage")
            database = httpx.post(
                server.url + "/tokens", json={"scopes": ["logs:read"]}, headers=ADMIN
            )
            assert_error(database, 507, "insufficient_storage")
            assert not list((disk / "data" / "uploads").glob("*/*.mcap"))
            filler.unlink()
            _still_serves(server, good_log)
        finally:
            server.stop()
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)
