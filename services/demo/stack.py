"""The processes of ``cprim demo``: API, worker, ingest and simulated robots, on loopback.

:class:`Stack` starts each service as its own ``cprim`` child process
(:class:`~services.demo.processes.ChildProcess`) on the embedded defaults (SQLite and MCAP
files under one data directory, Zenoh peers on loopback ports reserved free), with its
output in ``<out>/logs/<name>.log``, and stops them all with ``SIGTERM`` (a clean shutdown:
the ingest finishes and catalogues its files, the robots undeclare) when the ``with`` block
ends, in the reverse order of their start. :class:`DemoApi` is the few REST calls the demo
makes.

The children get the user's environment less every ``CPRIM_*`` variable
(:func:`demo_environment`): a shell set up for a fleet holds its Zenoh credentials
(``CPRIM_ZENOH_*``), its endpoints (``CPRIM_CONNECT``, ``CPRIM_LISTEN``, ``CPRIM_MODE``) and
its database (``CPRIM_DATABASE_URL``), and none of them belongs in the loopback demo.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Mapping
from contextlib import AbstractContextManager
from pathlib import Path
from types import TracebackType
from typing import Any

import httpx

from cprim.services.demo.errors import DemoError
from cprim.services.demo.processes import ChildProcess, free_port
from cprim.services.executor.api_client import ApiClient, api_message


def demo_environment(admin_token: str, environ: Mapping[str, str] = os.environ) -> dict[str, str]:
    """The environment of the demo's children: ``environ`` less ``CPRIM_*``, plus the token."""
    kept = {name: value for name, value in environ.items() if not name.startswith("CPRIM_")}
    return {**kept, "CPRIM_ADMIN_TOKEN": admin_token}


class Stack(AbstractContextManager["Stack"]):
    """The demo's services (see the module docstring).

    Parameters
    ----------
    out
        The demo's output directory: ``data/`` (database, logs) and ``logs/`` go there.
    admin_token
        The API's admin token (``CPRIM_ADMIN_TOKEN``).
    """

    def __init__(self, out: Path, admin_token: str) -> None:
        self.data_dir = out / "data"
        self.logs_dir = out / "logs"
        self.env = demo_environment(admin_token)
        self.ingest_endpoint = f"tcp/127.0.0.1:{free_port()}"
        self._children: list[tuple[str, ChildProcess]] = []

    # ------------------------------------------------------------------ start
    def start_api(self, timeout_s: float = 60.0) -> str:
        """Start ``cprim serve --no-worker`` and one ``cprim worker``; return the API's URL.

        Returns once ``/readyz`` answers (the database is up and migrated).
        """
        self.data_dir.mkdir(parents=True, exist_ok=True)
        port = free_port()
        url = f"http://127.0.0.1:{port}"
        data = ["--data-dir", str(self.data_dir)]
        api = self._spawn("api", ["serve", *data, "--port", str(port), "--no-worker"], "serve")
        self._wait_for(api, lambda: _answers(url + "/readyz"), timeout_s)
        self._spawn("worker", ["worker", *data, "--poll-s", "0.2"])
        return url

    def start_ingest(self, timeout_s: float = 60.0) -> None:
        """Start ``cprim ingest`` listening on :attr:`ingest_endpoint`; wait until it records."""
        args = [
            "ingest",
            "--data-dir",
            str(self.data_dir),
            "--listen",
            self.ingest_endpoint,
            "--rotate-on-teach-stop",
        ]
        ingest = self._spawn("ingest", args)
        self._wait_for(ingest, lambda: "recording" in ingest.output(), timeout_s)

    def start_robot(
        self,
        robot: str,
        scene: str,
        *,
        seed: int,
        teach: tuple[int, str] | None = None,
        teacher: str = "precise",
    ) -> str:
        """Start ``cprim sim robot`` connected to the ingest; return its own endpoint.

        ``teach = (count, label)`` makes it demonstrate ``count`` times and exit.
        """
        endpoint = f"tcp/127.0.0.1:{free_port()}"
        args = ["sim", "robot", "--scene", scene, "--robot", robot, "--seed", str(seed)]
        args += ["--listen", endpoint, "--connect", self.ingest_endpoint]
        if teach is not None:
            count, label = teach
            args += ["--teach", str(count), "--label", label, "--exit-after-teach"]
            args += ["--teacher", teacher]
        child = self._spawn(robot, args)
        self._wait_for(child, lambda: "listening" in child.output(), 60.0)
        return endpoint

    def _spawn(self, name: str, args: list[str], log: str | None = None) -> ChildProcess:
        # The environment is the whole of it: nothing else is inherited (module docstring).
        child = ChildProcess(args, self.logs_dir / f"{log or name}.log", base=self.env)
        child.spawn()
        self._children.append((name, child))
        return child

    def _wait_for(self, child: ChildProcess, ready: Callable[[], bool], timeout_s: float) -> None:
        deadline_s = time.monotonic() + timeout_s
        while not ready():
            process = child.process
            if process is not None and process.poll() is not None:
                raise DemoError(
                    f"{child.args[0]} exited with {process.returncode}: "
                    f"{_last_line(child.output())} (log {child.log_path})"
                )
            if time.monotonic() > deadline_s:
                raise DemoError(
                    f"{child.args[0]} did not start in {timeout_s:g} s ({child.log_path})"
                )
            time.sleep(0.05)

    # ------------------------------------------------------------------- wait
    def output(self, name: str) -> str:
        """Everything child ``name`` wrote so far."""
        return dict(self._children)[name].output()

    def exited(self, name: str) -> bool:
        """Whether child ``name`` has exited."""
        process = dict(self._children)[name].process
        return process is not None and process.poll() is not None

    def wait_exit(self, name: str, timeout_s: float) -> None:
        """Wait for child ``name`` to exit by itself with status 0."""
        child = dict(self._children)[name]
        assert child.process is not None
        try:
            code = child.process.wait(timeout_s)
        except Exception:  # noqa: BLE001 - subprocess.TimeoutExpired, one line below
            raise DemoError(
                f"{name} did not finish in {timeout_s:g} s ({child.log_path})"
            ) from None
        if code != 0:
            raise DemoError(f"{name} exited with {code}: {_last_line(child.output())}")

    # ------------------------------------------------------------------- stop
    def stop(self) -> dict[str, int | None]:
        """``SIGTERM`` every child still running, newest first; return the exit statuses."""
        codes: dict[str, int | None] = {}
        for name, child in reversed(self._children):
            codes[name] = child.stop(timeout_s=30.0)
        self._children = []
        return codes

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.stop()


def _answers(url: str) -> bool:
    try:
        return httpx.get(url, timeout=1.0).status_code == 200
    except httpx.HTTPError:
        return False


def _last_line(text: str) -> str:
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1] if lines else "(no output)"


class DemoApi:
    """The REST calls of the demo, on the executor's API client (one-line errors).

    Parameters
    ----------
    url
        The API's base URL.
    token
        A token with ``primitives:write`` and ``logs:read`` (the admin token).
    """

    def __init__(self, url: str, token: str) -> None:
        self._api = ApiClient(url, token, timeout_s=150.0)  # POST ?wait= holds the request

    def _answer(self, method: str, path: str, expected: int = 200, **kwargs: Any) -> httpx.Response:
        response = self._api.request(method, path, **kwargs)
        if response.status_code != expected:
            raise DemoError(
                f"{method} {path}: HTTP {response.status_code}: {api_message(response)}"
            )
        return response

    def closed_logs(self, robot: str) -> list[dict[str, Any]]:
        """The robot's closed logs, oldest first."""
        params = {"robot": robot, "status": "closed"}
        logs: list[dict[str, Any]] = self._answer("GET", "/logs", params=params).json()["logs"]
        return sorted(logs, key=lambda log: log["created_at"])

    def segments(self, log_id: str) -> list[dict[str, Any]]:
        """The segments of a log (cut by its teach events)."""
        segments: list[dict[str, Any]] = self._answer("GET", f"/logs/{log_id}/segments").json()[
            "segments"
        ]
        return segments

    def learn(self, name: str, segment_ids: list[str], wait_s: float = 120.0) -> dict[str, Any]:
        """``POST /primitives?wait=`` and return the version's record (HTTP 201)."""
        body = {"name": name, "demonstrations": [{"segment_id": s} for s in segment_ids]}
        response = self._answer("POST", "/primitives", 201, params={"wait": wait_s}, json=body)
        record: dict[str, Any] = response.json()
        record["_version"] = int(response.headers["Cprim-Version"])
        return record

    def figure(self, name: str, version: int) -> bytes:
        """The learning figures of a version (PNG)."""
        return self._answer("GET", f"/primitives/{name}/versions/{version}/figure.png").content

    def executions(self, name: str, version: int) -> list[dict[str, Any]]:
        """The execution reports of a version."""
        path = f"/primitives/{name}/versions/{version}/executions"
        reports: list[dict[str, Any]] = self._answer("GET", path).json()["executions"]
        return reports

    def close(self) -> None:
        """Close the connections."""
        self._api.close()


__all__ = ["DemoApi", "DemoError", "Stack", "demo_environment"]
