"""A learning job on a force that breaks passivity fails with the pipeline's one line.

A real ``cprim serve`` (SQLite, with its worker) takes the uploads and the job; the worker
runs the pipeline and records the ``ImplausibleForceError`` as the job's error.
"""

import httpx
import numpy as np
from harness.launch import ServerProcess
from helpers import STARTUP_TIMEOUT_S

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set

TOKEN = "worker-sanity-admin-token-0123456789"  # noqa: S105 - a test server's
HEADERS = {"Authorization": f"Bearer {TOKEN}"}


def test_a_negated_force_fails_the_job_with_the_message(tmp_path):
    server = ServerProcess(tmp_path, env={"CPRIM_ADMIN_TOKEN": TOKEN})
    server.start(timeout_s=STARTUP_TIMEOUT_S)
    try:
        with httpx.Client(base_url=server.url, headers=HEADERS, timeout=60.0) as client:
            ids = []
            for index, demo in enumerate(funnel_set([0.0, 90.0])):
                negated = demo.model_copy(update={"force_n": -np.asarray(demo.force_n)})
                path = write_demonstration_mcap(tmp_path / f"pushed-{index}.mcap", negated)
                answer = client.post("/logs", files={"file": (path.name, path.read_bytes())})
                assert answer.status_code == 201, answer.text
                ids.append(answer.json()["id"])
            answer = client.post(
                "/primitives",
                params={"wait": 60},
                json={"name": "funnel", "demonstrations": [{"log_id": i} for i in ids]},
            )
            assert answer.status_code == 422, answer.text
            job = client.get(answer.headers["location"]).json()
            assert job["state"] == "failed"
            assert job["error"]["code"] == "implausible_force"
            message = job["error"]["message"]
            assert message.startswith(f"log:{ids[0]}: the force does positive work on the tool")
            assert "in 100 % of contact windows" in message
            assert "it looks negated or in the wrong frame" in message
            assert "the force of the environment on the tool" in message
            assert answer.json()["error"]["code"] == "implausible_force"
            assert message in answer.json()["error"]["message"]
            assert client.get("/primitives/funnel").status_code == 404
    finally:
        server.stop()
