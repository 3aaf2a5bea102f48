"""A live ``cprim serve`` for the dashboard tests, with a robot's taught logs and a primitive
learned from them through the API (``POST /primitives``), as a person would make one.

One server per test session (and xdist worker): SQLite, figures drawn, the admin token set.
"""

import sys
from pathlib import Path

import httpx
import pytest
from harness.launch import ServerProcess
from helpers import STARTUP_TIMEOUT_S

from cprim.pipeline.synthetic.sets import funnel_set

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # dashboard_helpers, for the test modules
sys.path.insert(0, str(HERE.parent / "api"))  # client_helpers: logs marked by a teacher

from client_helpers import HOUR_NS, T0_NS, write_taught_mcap  # noqa: E402
from dashboard_helpers import (  # noqa: E402
    ADMIN,
    ADMIN_TOKEN,
    Learned,
    Taught,
    learn,
    sign_in,
    unique,
)


@pytest.fixture(scope="session")
def dash_server(tmp_path_factory):
    server = ServerProcess(
        tmp_path_factory.mktemp("serve-dashboard"), env={"CPRIM_ADMIN_TOKEN": ADMIN_TOKEN}
    )
    server.start(timeout_s=STARTUP_TIMEOUT_S)
    yield server
    server.stop()


@pytest.fixture(scope="session")
def api(dash_server):
    with httpx.Client(base_url=dash_server.url, headers=ADMIN, timeout=180.0) as client:
        yield client


@pytest.fixture(scope="session")
def taught(api, tmp_path_factory):
    folder = tmp_path_factory.mktemp("taught-dashboard")
    robot = unique("teacher").replace("-", "_")
    demos = (funnel_set([0.0])[0], funnel_set([90.0], seed=1)[0])
    log_ids, segment_ids = [], []
    for i, (demo, t0) in enumerate(zip(demos, (T0_NS, T0_NS + HOUR_NS), strict=True)):
        path = write_taught_mcap(folder / f"f{i}.mcap", demo, robot=robot, label="funnel", t0_ns=t0)
        answer = api.post("/logs", files={"file": (path.name, path.read_bytes())})
        assert answer.status_code == 201, answer.text
        log_ids.append(answer.json()["id"])
        segments = api.get(f"/logs/{log_ids[-1]}/segments").json()["segments"]
        segment_ids += [s["id"] for s in segments]
    assert len(segment_ids) == 2  # one per session: the discarded try makes none
    return Taught(robot, log_ids, segment_ids)


@pytest.fixture(scope="session")
def learned(api, taught):
    name = unique("funnel")
    record = learn(api, name, taught.segment_ids)
    report = {
        "success": True,
        "final_position_m": [0.01, -0.02, 0.05],
        "peak_force_n": 12.5,
        "duration_s": 3.25,
        "stop_reason": "goal_reached",
        "robot": taught.robot,
    }
    answer = api.post(f"/primitives/{name}/versions/1/executions", json=report)
    assert answer.status_code == 201, answer.text
    return Learned(name, record, report)


@pytest.fixture(scope="session")
def admin_ui(dash_server):
    with sign_in(dash_server, ADMIN_TOKEN) as client:
        yield client


@pytest.fixture(scope="session")
def learned_peg(api, peg_recordings):
    """A version-2 primitive learned through the API from the peg cell's recordings."""
    demonstrations = []
    for path in peg_recordings.paths:
        answer = api.post("/logs", files={"file": (path.name, path.read_bytes())})
        assert answer.status_code == 201, answer.text
        demonstrations.append({"log_id": answer.json()["id"]})
    name = unique("peg")
    answer = api.post(
        "/primitives",
        params={"wait": 120},
        json={
            "name": name,
            "demonstrations": demonstrations,
            "reference_point_m": list(peg_recordings.reference_point_m),
            "rotation_params": peg_recordings.rotation_params.model_dump(mode="json"),
        },
    )
    assert answer.status_code == 201, answer.text
    assert answer.json()["schema_version"] == "2"
    return Learned(name, answer.json(), {})
