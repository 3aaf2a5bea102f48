"""Runs: learning jobs (``/jobs``) and executors' reports on running versions (executions).

``GET /jobs/{id}`` is a job's state (``queued``, ``running``, ``done`` with its version,
``failed`` with the pipeline's reason). ``POST /primitives/{name}/versions/{n}/executions``
is what a robot reports after running a version (success, final pose, peak force,
duration); robots hold ``primitives:read``, and that scope is what reporting takes. A token
bound to a robot (``POST /tokens`` with ``robot``) reports for that robot only: the
report's ``robot`` is filled in with it, and another robot's name is 403. Unbound tokens
still report for any robot name (deprecated: each such answer carries ``Deprecation:
true``; give each robot a bound token).
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Path, Query, Request, Response

from cprim.schemas.api import (
    ID_PATTERN,
    MAX_VERSION,
    NAME_PATTERN,
    ExecutionList,
    ExecutionReport,
    ExecutionView,
    JobList,
    JobView,
)
from cprim.services.api.auth import Principal, require
from cprim.services.api.errors import RouteError
from cprim.services.api.responses import ETAG, NOT_MODIFIED, errors
from cprim.services.api.state import app_state
from cprim.services.api.views import job_view, json_response
from cprim.services.registry.jobs import get_job, list_jobs
from cprim.services.registry.versions import list_executions, record_execution

router = APIRouter()
_READ = Depends(require("primitives:read"))
_WRITE = Depends(require("primitives:write"))
_LIST = {200: {"headers": ETAG}, **NOT_MODIFIED, **errors(422)}
_ONE = {200: {"headers": ETAG}, **NOT_MODIFIED, **errors(404, 422)}
NameParam = Annotated[str, Path(pattern=NAME_PATTERN, description="The primitive's name.")]
NumberParam = Annotated[int, Path(ge=1, le=MAX_VERSION, description="Version number.")]


@router.get(
    "/jobs/{job_id}",
    response_model=JobView,
    responses=_ONE,
    tags=["jobs"],
    summary="A learning job",
)
def get_one_job(
    request: Request,
    job_id: Annotated[str, Path(pattern=ID_PATTERN)],
    _principal: Principal = _WRITE,
) -> Response:
    job = get_job(app_state(request).database, job_id)
    return json_response(request, job_view(job).model_dump_json().encode())


@router.get(
    "/jobs",
    response_model=JobList,
    responses=_LIST,
    tags=["jobs"],
    summary="Learning jobs, newest first",
)
def get_jobs(
    request: Request,
    name: Annotated[str | None, Query(pattern=NAME_PATTERN)] = None,
    state: Annotated[str | None, Query(pattern="^(queued|running|done|failed)$")] = None,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
    _principal: Principal = _WRITE,
) -> Response:
    jobs = list_jobs(app_state(request).database, name=name, state=state, limit=limit)
    body = JobList(jobs=[job_view(job) for job in jobs]).model_dump_json().encode()
    return json_response(request, body)


@router.post(
    "/primitives/{name}/versions/{number}/executions",
    status_code=201,
    response_model=ExecutionView,
    responses={
        201: {
            "headers": {
                "Deprecation": {
                    "description": "`true`: the token is bound to no robot",
                    "schema": {"type": "string"},
                }
            }
        },
        **errors(404, 413, 422, 507),
    },
    tags=["executions"],
    summary="Report a run of a version (by the robot-side executor)",
)
def post_execution(
    request: Request,
    response: Response,
    name: NameParam,
    number: NumberParam,
    body: ExecutionReport,
    *,
    principal: Principal = _READ,
) -> ExecutionView:
    report = body.model_dump(mode="json")
    if principal.robot is None:
        response.headers["Deprecation"] = "true"  # unbound tokens: see the module docstring
    elif body.robot in ("", principal.robot):
        report["robot"] = principal.robot
    else:
        raise RouteError(
            403,
            "forbidden",
            f"robot: this token reports for robot {principal.robot!r} only, not {body.robot!r}",
            "robot",
        )
    stored = record_execution(app_state(request).database, name, number, report)
    return ExecutionView.model_validate(stored)


@router.get(
    "/primitives/{name}/versions/{number}/executions",
    response_model=ExecutionList,
    responses=_ONE,
    tags=["executions"],
    summary="Runs reported for a version, newest first",
)
def get_executions(
    request: Request,
    name: NameParam,
    number: NumberParam,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
    _principal: Principal = _READ,
) -> Response:
    rows = list_executions(app_state(request).database, name, number, limit)
    views = [ExecutionView.model_validate(row) for row in rows]
    return json_response(request, ExecutionList(executions=views).model_dump_json().encode())


__all__ = ["router"]
