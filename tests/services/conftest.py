"""PostgreSQL for the service tests: the server on 127.0.0.1:5432, scratch databases on it.

If it cannot be reached the PostgreSQL tests are skipped, except under ``CI=true``, where
they fail: CI must run both databases.
"""

import os

import pytest
from harness.scratch import DEFAULT_SERVER_URL, reachable, scratch_database


@pytest.fixture(scope="session")
def postgres_server():
    """The PostgreSQL server URL, once it is known to answer."""
    why = reachable()
    if why is not None:
        message = f"PostgreSQL at {DEFAULT_SERVER_URL} is unreachable: {why}"
        if os.environ.get("CI") == "true":
            pytest.fail(f"{message} (CI=true: the PostgreSQL tests must run)")
        pytest.skip(message)
    return DEFAULT_SERVER_URL


@pytest.fixture
def postgres_url(postgres_server):
    """A scratch database for one test, dropped afterwards."""
    with scratch_database(prefix="cprim_test") as url:
        yield url
