"""PostgreSQL for the service tests: the server on 127.0.0.1:5432, scratch databases on it.

If it cannot be reached the PostgreSQL tests are skipped, except under ``CI=true``, where
they fail: CI must run both databases. Also the peg cell's recordings (orientation and
torque) that the version-2 tests learn from, recorded once per session.
"""

import os
from dataclasses import dataclass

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


@pytest.fixture(scope="session")
def peg_recordings(tmp_path_factory):
    """Three demonstrations of the chamfered peg cell (orientation and torque), as MCAP files.

    With the centre of compliance (the peg's tip, tool frame) and the rotational thresholds
    of its peg (``services.sim.peg_session.rotation_params_for``): what a version-2 request
    names.
    """
    # MuJoCo loads only in the sessions that record (noqa: not at every services test).
    from cprim.services.sim.peg_scenes import build_peg_scene  # noqa: PLC0415
    from cprim.services.sim.peg_session import (  # noqa: PLC0415
        record_peg_demonstrations,
        rotation_params_for,
    )

    folder = tmp_path_factory.mktemp("peg")
    written = record_peg_demonstrations("peg-chamfer", folder, count=3, seed=1)
    return PegRecordings(
        paths=[path for path, _ in written],
        reference_point_m=tuple(float(v) for v in written[0][1].reference_point_m),
        rotation_params=rotation_params_for(build_peg_scene("peg-chamfer")),
    )


@dataclass(frozen=True)
class PegRecordings:
    paths: list
    reference_point_m: tuple
    rotation_params: object
