"""``free_port``: a port no other caller gets while its reserver lives (no bind-then-close race)."""

import fcntl
import os
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

from cprim.services.demo.processes import free_port

RESERVE_AND_WAIT = (
    "import sys; from cprim.services.demo.processes import free_port; "
    "print(free_port(), flush=True); sys.stdin.read()"
)


def lock_of(port: int) -> Path:
    return Path(tempfile.gettempdir()) / "cprim-ports" / str(port)


def locked_elsewhere(port: int) -> bool:
    fd = os.open(lock_of(port), os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)
    return False


def test_ports_are_distinct_bindable_and_outside_the_ephemeral_range():
    ports = [free_port() for _ in range(20)]
    assert len(set(ports)) == 20
    ephemeral_first = int(Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()[0])
    assert all(20000 <= port < ephemeral_first for port in ports)
    with socket.socket() as server:
        server.bind(("127.0.0.1", ports[0]))  # free for the server that it is for


def test_a_port_stays_reserved_until_its_reserver_exits():
    child = subprocess.Popen(
        [sys.executable, "-c", RESERVE_AND_WAIT],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        port = int(child.stdout.readline())
        assert locked_elsewhere(port)  # no other process can take it meanwhile
    finally:
        child.communicate("", timeout=30)
    assert child.returncode == 0
    assert not locked_elsewhere(port)  # released when the process ends


def test_a_killed_reserver_releases_its_port():
    child = subprocess.Popen(
        [sys.executable, "-c", RESERVE_AND_WAIT],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    port = int(child.stdout.readline())
    assert locked_elsewhere(port)
    child.kill()  # no clean-up runs: the kernel drops the lock with the process
    child.wait(timeout=30)
    child.stdin.close()
    child.stdout.close()
    assert not locked_elsewhere(port)
