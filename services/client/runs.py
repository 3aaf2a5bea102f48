"""``client.jobs`` (learning jobs, and waiting for one) and ``client.executions`` (reports)."""

from __future__ import annotations

import time
from collections.abc import Callable
from urllib.parse import quote

from cprim.schemas.api import ExecutionList, ExecutionReport, ExecutionView, JobList, JobView
from cprim.services.client.errors import JobTimeoutError
from cprim.services.client.transport import Transport

#: States after which a job does not change.
FINISHED = ("done", "failed")
#: Polls of :meth:`Jobs.wait`: the first interval, and the longest (it doubles up to it), s.
FIRST_POLL_S = 0.1
MAX_POLL_S = 2.0


class Jobs:
    """The ``/jobs`` routes (scope ``primitives:write``)."""

    def __init__(self, transport: Transport) -> None:
        self._transport = transport

    def get(self, job_id: str) -> JobView:
        """``GET /jobs/{id}``: a job's state (``queued``, ``running``, ``done``, ``failed``)."""
        return self._transport.get(f"/jobs/{quote(job_id, safe='')}", JobView)

    def list(
        self, *, name: str | None = None, state: str | None = None, limit: int | None = None
    ) -> JobList:
        """``GET /jobs``: learning jobs, newest first (of primitive ``name``, in ``state``)."""
        params = {"name": name, "state": state, "limit": limit}
        query = {key: value for key, value in params.items() if value is not None}
        return self._transport.get("/jobs", JobList, params=query)

    def wait(
        self,
        job_id: str,
        *,
        timeout_s: float = 300.0,
        on_change: Callable[[JobView], None] | None = None,
    ) -> JobView:
        """Poll a job until it is ``done`` or ``failed``, and return it then.

        The polls start every :data:`FIRST_POLL_S` and back off to every
        :data:`MAX_POLL_S`.

        Parameters
        ----------
        job_id
            The job.
        timeout_s
            Give up after this long, seconds.
        on_change
            Called with the job when first seen and each time its state changes.

        Raises
        ------
        JobTimeoutError
            If it is still queued or running after ``timeout_s`` (with its last state).
        """
        deadline_s = time.monotonic() + timeout_s
        poll_s = FIRST_POLL_S
        seen: str | None = None
        while True:
            job = self.get(job_id)
            if job.state != seen and on_change is not None:
                on_change(job)
            seen = job.state
            if job.state in FINISHED:
                return job
            left_s = deadline_s - time.monotonic()
            if left_s <= 0.0:
                raise JobTimeoutError(job, timeout_s)
            time.sleep(min(poll_s, left_s))
            poll_s = min(2.0 * poll_s, MAX_POLL_S)


class Executions:
    """Execution reports of a version (scope ``primitives:read``)."""

    def __init__(self, transport: Transport) -> None:
        self._transport = transport

    @staticmethod
    def _path(name: str, version: int) -> str:
        return f"/primitives/{quote(name, safe='')}/versions/{version}/executions"

    def report(self, name: str, version: int, report: ExecutionReport) -> ExecutionView:
        """``POST .../executions``: report a run of version ``version`` of ``name``.

        A token bound to a robot reports for that robot only: the stored ``robot`` is its.
        """
        body = report.model_dump(mode="json")
        return self._transport.send("POST", self._path(name, version), ExecutionView, json=body)

    def list(self, name: str, version: int, *, limit: int | None = None) -> ExecutionList:
        """``GET .../executions``: the reports of a version, newest first."""
        query = {} if limit is None else {"limit": limit}
        return self._transport.get(self._path(name, version), ExecutionList, params=query)


__all__ = ["FINISHED", "Executions", "Jobs"]
