"""A secured router on loopback, configured by the fleet's own router files.

The router is a Zenoh session in router mode (the runtime zenohd runs) loaded from the very
file docker-compose.yml mounts: deploy/zenohd/router.json5 (per role), or the per-robot
``router.json5`` that ``services.robotbus.provision --robot`` generates from it
(``robot_router``). The test changes only what a test must: the listen endpoint
(127.0.0.1, port 0: no race for a port; the port it got is read from its admin space), and
the paths of the dictionary and TLS files, which ``services.robotbus.provision`` writes
into the test's tmp path. ``tls=False`` also switches the link to plain TCP (the file's
TLS-only ``protocols``), for the tests of authentication and access control alone.
"""

import shutil
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # router_helpers, for the test modules

from router_helpers import FleetSecrets, Router, start_router  # noqa: E402

from cprim.services.robotbus.acl import ROUTER_TEMPLATE, access_control, router_config  # noqa: E402
from cprim.services.robotbus.provision import ROLES, issue, make_ca, write_users  # noqa: E402

#: The per-robot fleet: two robots, the default executor (both) and a cell's (robot_7 only).
ROBOTS = ("robot_7", "robot_8")
EXECUTORS = {"executor": list(ROBOTS), "cell_7": ["robot_7"]}


@pytest.fixture(scope="module")
def fleet_secrets(tmp_path_factory) -> FleetSecrets:
    folder = tmp_path_factory.mktemp("fleet")
    passwords = write_users(folder)
    if shutil.which("openssl") is not None:
        (folder / "tls").mkdir()
        make_ca(folder / "tls", days=2)
        issue(folder / "tls", "router", "zenohd", ["localhost", "127.0.0.1"], days=2)
        for role in ROLES:
            issue(folder / "tls", role, role, [], days=2)
    return FleetSecrets(folder, passwords)


@pytest.fixture
def router(fleet_secrets) -> Iterator[Router]:
    """The fleet's router over plain TCP: authentication and access control."""
    running = start_router(fleet_secrets, tls=False)
    yield running
    running.session.close()


@pytest.fixture
def deployed_router(fleet_secrets) -> Iterator[Router]:
    """The fleet's router as deployed: TLS only, server certificate, users, ACL."""
    if shutil.which("openssl") is None:
        pytest.skip("no openssl command to make the test certificates")
    running = start_router(fleet_secrets, tls=True)
    yield running
    running.session.close()


@pytest.fixture(params=[False, True], ids=["tls", "mtls"])
def tls_router(request, fleet_secrets) -> Iterator[Router]:
    """The fleet's router as deployed (TLS only), and with mutual TLS required."""
    if shutil.which("openssl") is None:
        pytest.skip("no openssl command to make the test certificates")
    running = start_router(fleet_secrets, tls=True, mtls=request.param)
    running.mtls = request.param
    yield running
    running.session.close()


@pytest.fixture(scope="module")
def robot_secrets(tmp_path_factory) -> FleetSecrets:
    """What ``provision --robot robot_7 --robot robot_8 --executor ...`` writes (no TLS)."""
    folder = tmp_path_factory.mktemp("fleet-per-robot")
    passwords = write_users(folder, [*ROBOTS, *EXECUTORS, "ingest"])
    acl = access_control(ROBOTS, EXECUTORS)
    (folder / "router.json5").write_text(router_config(ROUTER_TEMPLATE.read_text(), acl, "test"))
    return FleetSecrets(folder, passwords)


@pytest.fixture
def robot_router(robot_secrets) -> Iterator[Router]:
    """The per-robot router over plain TCP: authentication and per-robot access control."""
    config_file = robot_secrets.folder / "router.json5"
    running = start_router(robot_secrets, tls=False, config_file=config_file)
    yield running
    running.session.close()
