"""Live ``cprim serve`` processes on SQLite and PostgreSQL, and demonstration logs to upload.

Each server is a real uvicorn subprocess on a free loopback port (one per backend and xdist
worker, for the session). PostgreSQL gets a scratch database for the session; if it cannot
be reached its tests are skipped, except under ``CI=true``, where they fail.
"""

import sys
from pathlib import Path

import httpx
import pytest
from harness.scratch import scratch_database

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set, groove_set

sys.path.insert(0, str(Path(__file__).resolve().parent))  # api_helpers, for the test modules

from api_helpers import ADMIN, start_server, upload


@pytest.fixture(scope="session")
def mcap_files(tmp_path_factory):
    """Funnel (two sides) and groove (two walls) demonstrations as ROS 2 MCAP files."""
    folder = tmp_path_factory.mktemp("mcap")
    demos = {
        "funnel-0": funnel_set([0.0])[0],
        "funnel-90": funnel_set([90.0], seed=1)[0],
        **dict(zip(("groove-a", "groove-b"), groove_set(), strict=True)),
    }
    return {name: write_demonstration_mcap(folder / f"{name}.mcap", d) for name, d in demos.items()}


@pytest.fixture(scope="session")
def postgres_session_url(postgres_server):
    with scratch_database(prefix="cprim_test") as url:
        yield url


@pytest.fixture(scope="session")
def sqlite_server(tmp_path_factory):
    server = start_server(tmp_path_factory.mktemp("serve-sqlite"))
    yield server
    server.stop()


@pytest.fixture(scope="session")
def postgresql_server(tmp_path_factory, postgres_session_url):
    # Figures (about 1 s a version) are drawn and tested on the SQLite server only.
    server = start_server(
        tmp_path_factory.mktemp("serve-postgres"),
        flags=["--database-url", postgres_session_url],
        env={"CPRIM_FIGURES": "false"},
    )
    yield server
    server.stop()


@pytest.fixture(params=["sqlite", "postgresql"])
def server(request):
    return request.getfixturevalue(f"{request.param}_server")


@pytest.fixture
def client(server):
    with httpx.Client(base_url=server.url, headers=ADMIN, timeout=60.0) as session:
        yield session


@pytest.fixture
def logs(client, mcap_files):
    """Log ids of the four demonstrations on the server of ``client``."""
    return {name: upload(client, path) for name, path in mcap_files.items()}
