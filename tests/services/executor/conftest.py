"""Live pieces for the executor tests: a `cprim serve` with a learned primitive, a simulated
robot on Zenoh (loopback, free ports), and `cprim execute` as a real subprocess.

Everything writes under pytest's tmp paths: the cache directory is always given (and HOME
points into the tmp path for the subprocesses), so nothing lands in the tree or in ~.
"""

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # executor_helpers, for the test modules
sys.path.insert(0, str(HERE.parent / "api"))  # api_helpers

from api_helpers import ADMIN_TOKEN, start_server, unique  # noqa: E402
from executor_helpers import Api, free_endpoint, sim_learn, sim_robot  # noqa: E402

from cprim.services.client import Client  # noqa: E402
from cprim.services.sim.session import record_demonstrations  # noqa: E402


@pytest.fixture(scope="session")
def demo_files(tmp_path_factory):
    """Two demonstrations of the funnel by the simulated teacher, as MCAP files."""
    folder = tmp_path_factory.mktemp("demos")
    return [item.path for item in record_demonstrations("funnel", folder, count=2, seed=0)]


def _api(server, demo_files) -> Api:
    client = Client(server.url, ADMIN_TOKEN, timeout_s=60.0)
    robot = client.tokens.create(["primitives:read"], label="robot")
    assert robot.token
    log_ids = [client.logs.upload(path).id for path in demo_files]
    return Api(server, client, robot.token, log_ids)


@pytest.fixture(scope="session")
def api(tmp_path_factory, demo_files):
    """A live `cprim serve` (SQLite) with the demonstrations uploaded and a robot token."""
    server = start_server(tmp_path_factory.mktemp("serve"), env={"CPRIM_FIGURES": "false"})
    live = _api(server, demo_files)
    yield live
    live.client.close()
    server.stop()


@pytest.fixture
def own_api(tmp_path, demo_files):
    """A server of this test alone (it may be stopped and started again)."""
    server = start_server(tmp_path / "serve", env={"CPRIM_FIGURES": "false"})
    live = _api(server, demo_files)
    yield live
    live.client.close()
    server.stop()


@pytest.fixture
def funnel(api):
    """A freshly learned funnel primitive on the shared server: its name (version 1)."""
    return api.learn(unique("funnel"))


@pytest.fixture
def cache_dir(tmp_path):
    return tmp_path / "cache"


@pytest.fixture
def robot():
    """A simulated robot `sim_robot` in the funnel, twice real time, listening on its own
    endpoint (``robot.endpoint``)."""
    with sim_robot(free_endpoint()) as sim:
        yield sim


@pytest.fixture(scope="session")
def funnel_record():
    """The funnel primitive learned in the cell from its two default demonstrations."""
    record = sim_learn("funnel")
    assert record.n_compliant_axes == 2
    return record
