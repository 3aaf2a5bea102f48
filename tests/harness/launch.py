"""``cprim serve`` and ``cprim worker`` as child processes of a test or a benchmark.

>>> with ServerProcess(data_dir, env={"CPRIM_ADMIN_TOKEN": token}) as server:
...     httpx.get(server.url + "/readyz")

The server listens on a free loopback port; :meth:`ServerProcess.start` returns once
``/healthz`` answers (and, by default, ``/readyz`` says ready). Its output goes to
``<data_dir>/<name>.log``, so that a test can read what it logged. Built on the demo's
launcher (:mod:`services.demo.processes`: ``free_port``, ``ChildProcess``, ``CPRIM``,
re-exported here), the one place ports are reserved.
"""

from __future__ import annotations

import time
from pathlib import Path
from types import TracebackType

import httpx

from cprim.services.demo.processes import CPRIM, ChildProcess, free_port

#: A ``cprim`` child imports for seconds of CPU before it answers; on a loaded machine (a
#: CPU hog on the same core, other test runs) that is minutes. A child that fails exits,
#: and the waits notice that at once: only a hung child waits this long.
STARTUP_TIMEOUT_S = 300.0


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

    def start(self, timeout_s: float = STARTUP_TIMEOUT_S, ready: bool = True) -> ServerProcess:
        """Spawn the server and wait until it answers (``ready``: and its database is up).

        The timeout is a deadline on observable state, not a pace: a loaded machine may take
        minutes to import and start a server (:data:`STARTUP_TIMEOUT_S`).
        """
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
