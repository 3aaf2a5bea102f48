"""Run ``cprim serve`` (or ``cprim worker``) as a child process: for tests, benchmarks, demos.

>>> with ServerProcess(data_dir, env={"CPRIM_ADMIN_TOKEN": token}) as server:
...     httpx.get(server.url + "/readyz")

The server listens on a free loopback port; :meth:`ServerProcess.start` returns once
``/healthz`` answers (and, by default, ``/readyz`` says ready). Its output goes to
``<data_dir>/<name>.log``, so that a test can read what it logged.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from types import TracebackType

import httpx

#: The ``cprim`` entry point of the running interpreter's environment.
CPRIM = [sys.executable, "-c", "from services.cli import main; main()"]


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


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
