"""Hostile requests against a live ``cprim serve``: big bodies, bad methods, many long-polls.

Big bodies are sent over a raw socket: the headers announce 100 MB and only a few kB
follow, so an answer proves the server decided before reading the body. Each test asserts
the status and body, a peak-RSS bound derived from the limit where memory is at stake, and
that the server still answers.
"""

import concurrent.futures
import json
import socket

import httpx
import pytest
from api_helpers import (
    ADMIN,
    ADMIN_TOKEN,
    assert_error,
    peak_rss_bytes,
    reset_peak_rss,
    start_server,
    unique,
    upload,
)
from helpers import wait_until

_MIB = 1 << 20
BODY_LIMIT = _MIB  # CPRIM_MAX_BODY_BYTES's default
ANNOUNCED = 100 * 1000 * 1000


def _raw_request(server, method: str, path: str, headers: dict[str, str], sent: bytes):
    """Send the headers and ``sent`` of a longer body; the status and JSON body of the answer."""
    host, port = "127.0.0.1", server.port
    lines = [f"{method} {path} HTTP/1.1", f"Host: {host}:{port}", "Connection: close"]
    lines += [f"{name}: {value}" for name, value in headers.items()]
    with socket.create_connection((host, port), timeout=30) as connection:
        connection.sendall(("\r\n".join(lines) + "\r\n\r\n").encode() + sent)
        answer = b""
        while b"\r\n\r\n" not in answer or not _complete(answer):
            block = connection.recv(65536)
            if not block:
                break
            answer += block
    head, _, body = answer.partition(b"\r\n\r\n")
    status = int(head.split()[1])
    return status, json.loads(body)


def _complete(answer: bytes) -> bool:
    head, _, body = answer.partition(b"\r\n\r\n")
    for line in head.split(b"\r\n"):
        if line.lower().startswith(b"content-length:"):
            return len(body) >= int(line.split(b":")[1])
    return False


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    server = start_server(tmp_path_factory.mktemp("serve-bodies"), env={"CPRIM_WORKER": "false"})
    yield server
    server.stop()


@pytest.fixture
def warm(server):
    # The routes' first use (validation models, the token cache) is not what is measured.
    for path in ("/primitives", "/tokens"):
        httpx.post(server.url + path, json={}, headers=ADMIN, timeout=30)
    reset_peak_rss(server.pid)
    return server


@pytest.mark.parametrize("path", ["/primitives", "/tokens", "/logs"])
def test_a_100_mb_body_without_a_token_is_401_before_it_is_read(warm, path):
    before = peak_rss_bytes(warm.pid)
    headers = {"Content-Type": "application/json", "Content-Length": str(ANNOUNCED)}
    status, body = _raw_request(warm, "POST", path, headers, b"[" * 4096)
    assert status == 401
    assert body["error"]["code"] == "unauthorized"
    assert "bearer token" in body["error"]["message"]
    assert peak_rss_bytes(warm.pid) - before < BODY_LIMIT
    assert httpx.get(warm.url + "/healthz", timeout=10).status_code == 200


@pytest.mark.parametrize(("path", "setting"), [("/primitives", "CPRIM_MAX_BODY_BYTES")])
def test_a_body_over_the_limit_is_413_before_it_is_read(warm, path, setting):
    headers = {
        "Content-Type": "application/json",
        "Content-Length": str(ANNOUNCED),
        "Authorization": f"Bearer {ADMIN_TOKEN}",
    }
    status, body = _raw_request(warm, "POST", path, headers, b"{" * 4096)
    assert status == 413
    assert body["error"] == {
        "code": "payload_too_large",
        "message": f"the request body is larger than the limit of {BODY_LIMIT} bytes ({setting})",
        "field": "body",
    }


def test_an_upload_announced_over_its_limit_is_413_before_it_is_read(warm):
    headers = {
        "Content-Type": "application/octet-stream",
        "Content-Length": str(300 * _MIB),
        "Authorization": f"Bearer {ADMIN_TOKEN}",
    }
    status, body = _raw_request(warm, "POST", "/logs", headers, b"\x89MCAP0\r\n")
    assert status == 413
    assert "CPRIM_MAX_UPLOAD_BYTES" in body["error"]["message"]


def test_a_chunked_body_stops_at_the_limit(warm):
    before = peak_rss_bytes(warm.pid)

    def blocks():
        for _ in range(64):  # 8 MiB in 128 kB blocks, no Content-Length
            yield b" " * (128 * 1024)

    answer = httpx.post(
        warm.url + "/primitives",
        content=blocks(),
        headers={**ADMIN, "Content-Type": "application/json"},
        timeout=30,
    )
    error = assert_error(answer, 413, "payload_too_large", "body")
    assert "CPRIM_MAX_BODY_BYTES" in error["message"]
    assert peak_rss_bytes(warm.pid) - before < 4 * BODY_LIMIT
    assert httpx.get(warm.url + "/healthz", timeout=10).status_code == 200


def test_health_answers_while_a_body_is_half_sent(warm):
    # A client that announces 100 MB and stalls holds no worker: the API keeps answering.
    with socket.create_connection(("127.0.0.1", warm.port), timeout=30) as stalled:
        head = (
            f"POST /primitives HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: {ANNOUNCED}\r\n"
            f"Authorization: Bearer {ADMIN_TOKEN}\r\nContent-Type: application/json\r\n\r\n"
        )
        stalled.sendall(head.encode() + b'{"name": ')
        assert httpx.get(warm.url + "/healthz", timeout=10).status_code == 200
        assert httpx.get(warm.url + "/readyz", timeout=10).status_code == 200


def test_made_up_methods_fold_into_one_label(server):
    def flood(count: int, offset: int) -> None:
        with httpx.Client(base_url=server.url, timeout=30) as client:
            for index in range(offset, offset + count):
                client.request(f"X{index}", "/primitives")
                client.request(f"Y{index}", f"/no/such/path/{index}")

    def size() -> int:
        return len(httpx.get(server.url + "/metrics", timeout=30).content)

    flood(100, 0)
    size()  # the first GET /metrics adds its own series
    after_100 = size()
    reset_peak_rss(server.pid)
    before = peak_rss_bytes(server.pid)
    flood(1900, 100)
    after_2000 = size()
    text = httpx.get(server.url + "/metrics", timeout=30).text
    assert 'method="other"' in text
    assert 'method="X' not in text
    assert "/no/such/path" not in text  # unmatched paths are one label too
    assert after_2000 - after_100 < 200  # only the counters' digits grew
    assert peak_rss_bytes(server.pid) - before < BODY_LIMIT


def test_long_polls_hold_no_worker_thread(tmp_path, mcap_files):
    # No worker: every job stays queued, so every ?wait= waits its full 300 s (the longest
    # honoured), far longer than queueing them takes even on a loaded machine.
    server = start_server(tmp_path / "data", flags=["--no-worker"])
    try:
        with httpx.Client(base_url=server.url, headers=ADMIN, timeout=400) as client:
            log_id = upload(client, mcap_files["funnel-0"])
            name = unique("waiting")
            body = {"name": name, "demonstrations": [{"log_id": log_id}]}
            with concurrent.futures.ThreadPoolExecutor(45) as pool:
                waits = [
                    pool.submit(client.post, "/primitives", params={"wait": 300}, json=body)
                    for _ in range(45)
                ]
                wait_until(
                    lambda: len(client.get("/jobs", params={"name": name}).json()["jobs"]) >= 45,
                    what="the 45 jobs to be queued",
                )
                # 45 requests wait (the thread pool has 40 threads); the API still answers.
                listed = client.get("/logs", timeout=30)
                assert listed.status_code == 200
                assert log_id in {entry["id"] for entry in listed.json()["logs"]}
                assert not any(wait.done() for wait in waits)
                server.kill()  # ends the waits
    finally:
        server.kill()
