"""A learning job on a force that breaks passivity fails with the pipeline's one line.

A real ``cprim serve`` (SQLite, with its worker) takes the uploads and the job; the worker
runs the pipeline and records the ``ImplausibleForceError`` as the job's error.
"""

import numpy as np
import pytest
from harness.launch import ServerProcess
from helpers import STARTUP_TIMEOUT_S

from cprim.pipeline.logs import write_demonstration_mcap
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas.api import DemonstrationRef
from cprim.services.client import Client, LearningFailedError, NotFoundError

TOKEN = "worker-sanity-admin-token-0123456789"  # noqa: S105 - a test server's


def test_a_negated_force_fails_the_job_with_the_message(tmp_path):
    server = ServerProcess(tmp_path, env={"CPRIM_ADMIN_TOKEN": TOKEN})
    server.start(timeout_s=STARTUP_TIMEOUT_S)
    try:
        with Client(server.url, TOKEN, timeout_s=60.0) as client:
            ids = []
            for index, demo in enumerate(funnel_set([0.0, 90.0])):
                negated = demo.model_copy(update={"force_n": -np.asarray(demo.force_n)})
                path = write_demonstration_mcap(tmp_path / f"pushed-{index}.mcap", negated)
                ids.append(client.logs.upload(path).id)
            demonstrations = [DemonstrationRef(log_id=i) for i in ids]
            with pytest.raises(LearningFailedError) as failed:
                client.primitives.learn("funnel", demonstrations, wait_s=60.0)
            assert failed.value.status == 422
            assert failed.value.job_id is not None
            job = client.jobs.get(failed.value.job_id)
            assert job.state == "failed"
            assert job.error is not None
            assert job.error.code == "implausible_force"
            message = job.error.message
            assert message.startswith(f"log:{ids[0]}: the force does positive work on the tool")
            assert "in 100 % of contact windows" in message
            assert "it looks negated or in the wrong frame" in message
            assert "the force of the environment on the tool" in message
            assert failed.value.code == "implausible_force"
            assert message in failed.value.message
            with pytest.raises(NotFoundError):
                client.primitives.get("funnel")
    finally:
        server.stop()
