"""Helpers of the API tests (imported by name: the conftest puts this folder on sys.path)."""

import uuid
from pathlib import Path

import httpx
from harness.launch import ServerProcess
from helpers import STARTUP_TIMEOUT_S

ADMIN_TOKEN = "test-admin-token-" + uuid.uuid4().hex
ADMIN = {"Authorization": f"Bearer {ADMIN_TOKEN}"}


def start_server(data_dir, *, flags=(), env=None, ready=True) -> ServerProcess:
    """A started ``cprim serve`` on ``data_dir`` with the admin token."""
    server = ServerProcess(
        data_dir, flags=list(flags), env={"CPRIM_ADMIN_TOKEN": ADMIN_TOKEN, **(env or {})}
    )
    return server.start(timeout_s=STARTUP_TIMEOUT_S, ready=ready)


_UPLOADED: dict[tuple[str, str], str] = {}


def upload(client: httpx.Client, path) -> str:
    """Upload ``path`` once per server (multipart); its log id."""
    key = (str(client.base_url), str(path))
    if key not in _UPLOADED:
        answer = client.post("/logs", files={"file": (path.name, path.read_bytes())})
        assert answer.status_code == 201, answer.text
        _UPLOADED[key] = answer.json()["id"]
    return _UPLOADED[key]


def unique(prefix: str) -> str:
    """A primitive name no other test uses."""
    return f"{prefix}-{uuid.uuid4().hex[:8]}"


def assert_error(
    answer: httpx.Response, status: int, code: str | None = None, field: str | None = None
) -> dict:
    """The answer is ``status`` with the JSON error body (and its code/field if given)."""
    assert answer.status_code == status, answer.text
    assert answer.headers["content-type"].startswith("application/json")
    error = answer.json()["error"]
    assert set(error) <= {"code", "message", "field"}
    assert error["message"]
    if code is not None:
        assert error["code"] == code, error
    if field is not None:
        assert error.get("field") == field, error
    return error


def peak_rss_bytes(pid: int) -> int:
    """The kernel's high-water mark of a process's resident memory (``VmHWM``), bytes."""
    with Path(f"/proc/{pid}/status").open(encoding="ascii") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(f"no VmHWM for process {pid}")


def reset_peak_rss(pid: int) -> None:
    """Start a new high-water mark at the current RSS (Linux >= 4.0: ``clear_refs`` 5)."""
    with Path(f"/proc/{pid}/clear_refs").open("w", encoding="ascii") as refs:
        refs.write("5")
