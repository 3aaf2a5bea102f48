"""Run ``cprim serve`` (or ``cprim worker``) as a child process: for tests, benchmarks, demos.

>>> with ServerProcess(data_dir, env={"CPRIM_ADMIN_TOKEN": token}) as server:
...     httpx.get(server.url + "/readyz")

The server listens on a free loopback port; :meth:`ServerProcess.start` returns once
``/healthz`` answers (and, by default, ``/readyz`` says ready). Its output goes to
``<data_dir>/<name>.log``, so that a test can read what it logged.
"""

from __future__ import annotations

import fcntl
import functools
import os
import secrets
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import TracebackType

import httpx

#: The ``cprim`` entry point of the running interpreter's environment.
CPRIM = [sys.executable, "-c", "from services.cli import main; main()"]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that no other caller of this function gets while we live.

    Binding port 0 and closing the socket is racy: the kernel hands the same port to the next
    ``bind(0)`` or outgoing connection, in this process or another (``pytest -n 2``, or
    another checkout's tests), before our child binds it. So the port comes from below the
    kernel's ephemeral range, which neither ``bind(0)`` nor a client connection ever takes,
    and is reserved with a lock file in the temporary directory, held (an ``flock``) until
    this process exits. A port that is locked or that cannot be bound is skipped.

    Returns
    -------
    int
        The port, free when returned and reserved for this process.

    Raises
    ------
    RuntimeError
        When every port of the range is taken.
    """
    first, last = _reservable_ports()
    held = _held_ports()
    lock_dir = Path(tempfile.gettempdir()) / "cprim-ports"
    lock_dir.mkdir(exist_ok=True)
    count = last - first + 1
    offset = secrets.randbelow(count)
    for step in range(count):
        port = first + (offset + step) % count
        if port in held:
            continue
        fd = os.open(lock_dir / str(port), os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        if _bindable(port):
            held[port] = fd
            return port
        os.close(fd)
    raise RuntimeError(f"no free TCP port in {first}-{last} on 127.0.0.1")


def _reservable_ports() -> tuple[int, int]:
    """The ports from 20000 up to just below the kernel's ephemeral range (Linux's file)."""
    ranges = Path("/proc/sys/net/ipv4/ip_local_port_range")
    ephemeral_first = int(ranges.read_text().split()[0]) if ranges.exists() else 32768
    if ephemeral_first <= 21000:
        raise RuntimeError(f"the ephemeral port range starts at {ephemeral_first}, below 21000")
    return 20000, ephemeral_first - 1


@functools.cache
def _held_ports() -> dict[int, int]:
    """Port -> file descriptor of its lock, for every port this process reserved."""
    return {}


def _bindable(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        try:
            probe.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


class ChildProcess:
    """A ``cprim`` command run as a child process with its output in a log file."""

    def __init__(
        self,
        args: list[str],
        log_path: Path,
        env: dict[str, str] | None = None,
    ) -> None:
        self.args = args
        self.log_path = log_path
        self.env = {**os.environ, **(env or {})}
        self.process: subprocess.Popen[bytes] | None = None

    @property
    def pid(self) -> int:
        """The child's process id."""
        if self.process is None:
            raise RuntimeError("not started")
        return self.process.pid

    def spawn(self) -> None:
        """Start the child (output appended to ``log_path``)."""
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        with self.log_path.open("ab") as log:
            self.process = subprocess.Popen(  # noqa: S603 - our own interpreter and module
                [*CPRIM, *self.args], stdout=log, stderr=subprocess.STDOUT, env=self.env
            )

    def output(self) -> str:
        """Everything the child wrote so far."""
        return self.log_path.read_text(encoding="utf-8", errors="replace")

    def kill(self) -> None:
        """``SIGKILL`` the child (no clean-up: a crash) and reap it."""
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGKILL)
            self.process.wait(10)

    def stop(self, timeout_s: float = 30.0) -> int | None:
        """``SIGTERM`` the child and wait for it (``SIGKILL`` after ``timeout_s``)."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.kill()
        return self.process.returncode


class ServerProcess(ChildProcess):
    """``cprim serve --data-dir DIR --port <free>`` with extra flags."""

    def __init__(
        self,
        data_dir: Path,
        *,
        flags: list[str] | None = None,
        env: dict[str, str] | None = None,
        name: str = "serve",
    ) -> None:
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        args = ["serve", "--data-dir", str(data_dir), "--port", str(self.port), *(flags or [])]
        super().__init__(args, data_dir / f"{name}.log", env)

    def start(self, timeout_s: float = 30.0, ready: bool = True) -> ServerProcess:
        """Spawn the server and wait until it answers (``ready``: and its database is up)."""
        self.spawn()
        deadline_s = time.monotonic() + timeout_s
        path = "/readyz" if ready else "/healthz"
        while time.monotonic() < deadline_s:
            if self.process is not None and self.process.poll() is not None:
                raise RuntimeError(f"cprim serve exited early:\n{self.output()}")
            try:
                if httpx.get(self.url + path, timeout=1.0).status_code == 200:
                    return self
            except httpx.HTTPError:
                pass
            time.sleep(0.05)
        self.kill()
        raise RuntimeError(f"cprim serve did not answer {path} in {timeout_s} s:\n{self.output()}")

    def __enter__(self) -> ServerProcess:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.stop()


def worker_process(
    data_dir: Path,
    flags: list[str] | None = None,
    env: dict[str, str] | None = None,
    name: str = "worker",
) -> ChildProcess:
    """``cprim worker --data-dir DIR ...`` (not started: call ``spawn``)."""
    args = ["worker", "--data-dir", str(data_dir), *(flags or [])]
    return ChildProcess(args, data_dir / f"{name}.log", env)


__all__ = ["CPRIM", "ChildProcess", "ServerProcess", "free_port", "worker_process"]
