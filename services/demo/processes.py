"""``cprim`` commands as child processes of the demo, on loopback ports reserved for them.

``cprim demo`` starts the API, a worker, the ingest and simulated robots as children
(:mod:`services.demo.stack`); this is the product-side launcher it needs, and no more:

- :func:`free_port`: a loopback TCP port that no other caller gets while this process lives
  (the demo runs beside other ``cprim`` processes and, in ``make test``, beside parallel
  tests that reserve ports the same way);
- :class:`ChildProcess`: a ``cprim`` command with its output in a log file, stopped with
  ``SIGTERM`` (a clean shutdown) or killed.

The tests' harness (``tests/harness/launch.py``: a server that waits until ready, a worker)
builds on these.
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
from collections.abc import Mapping
from pathlib import Path

#: The ``cprim`` entry point of the running interpreter's environment.
CPRIM = [sys.executable, "-c", "from cprim.services.cli import main; main()"]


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
        *,
        base: Mapping[str, str] | None = None,
    ) -> None:
        self.args = args
        self.log_path = log_path
        # ``env`` over ``base`` (default: this process's environment).
        self.env = {**(os.environ if base is None else base), **(env or {})}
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


__all__ = ["CPRIM", "ChildProcess", "free_port"]
