"""``/primitives``: submit learning, list primitives, pull versions (by number or alias).

``POST /primitives`` checks everything it can before queuing (the name, every log and
segment exists, logs are finished, a span overlaps its log's range) and answers 202 with
the job; with ``?wait=SECONDS`` it waits for the job and answers 201 with the version if
learning finishes in time (422 with the reason if it fails, 202 with the job if it is still
running). The wait is asynchronous: a waiting request holds no thread of the pool, only
its short look at the job every poll.

``GET /primitives/{name}`` is the primitive with its versions' metadata;
``GET /primitives/{name}@{alias}`` (``latest`` always exists once there is a version) and
``GET /primitives/{name}/versions/{n}`` are the version's body (:mod:`services.api.views`).

The worker learns version 2 (:class:`~schemas.primitive_v2.PrimitiveRecordV2`) when every
demonstration carries orientation and torque (:mod:`pipeline.learn_any`), about the
request's ``reference_point_m`` with its ``rotation_params``; version 1 otherwise, or with
``translation_only``. A version's body is served as stored, of its own version.
"""

from __future__ import annotations

import asyncio
import re
import time
from typing import Annotated, Any

from fastapi import APIRouter, Body, Depends, Path, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from cprim.schemas import api_examples as examples
from cprim.schemas.api import (
    MAX_VERSION,
    NAME_PATTERN,
    JobView,
    PrimitiveList,
    PrimitiveOrRecord,
    PrimitiveRequest,
    PrimitiveSummaryView,
)
from cprim.schemas.params import STABILITY_WINDOWS_S, LearningParams
from cprim.schemas.primitive_v2 import RecordBody
from cprim.services.api.auth import Principal, authorize, require
from cprim.services.api.errors import RouteError
from cprim.services.api.etag import conditional
from cprim.services.api.responses import ETAG, LOCATION, NOT_MODIFIED, VERSION_HEADERS, errors
from cprim.services.api.state import AppState, app_state, on_database
from cprim.services.api.views import (
    IMMUTABLE,
    REVALIDATE,
    job_view,
    json_response,
    primitive_view,
    version_response,
    version_url,
)
from cprim.services.registry.catalog import LogRecord
from cprim.services.registry.errors import (
    LogNotFoundError,
    RegistryConflictError,
    RegistryNotFoundError,
)
from cprim.services.registry.jobs import JobInfo, get_job, submit_job
from cprim.services.registry.segments import get_segment
from cprim.services.registry.versions import figure_png, get_primitive, list_primitives
from cprim.services.registry.versions import version_key as find_version

router = APIRouter(tags=["primitives"])
_NAME = re.compile(NAME_PATTERN)
_READ = Depends(require("primitives:read"))
_WRITE = Depends(require("primitives:write"))
#: Poll interval of ``?wait=``: the first, and the longest (it doubles up to it), seconds.
_WAIT_POLL_S = 0.05
_WAIT_POLL_MAX_S = 0.5
#: Log states a job may learn from.
_LEARNABLE = ("closed", "recovered")
_GET_ERRORS = errors(404, 422)
NameParam = Annotated[str, Path(pattern=NAME_PATTERN, description="The primitive's name.")]
NumberParam = Annotated[int, Path(ge=1, le=MAX_VERSION, description="Version number.")]
#: The three ways to name demonstrations, as ``/docs`` offers them.
_LEARN_EXAMPLES: dict[str, Any] = {
    "logs": {"summary": "Whole logs", "value": examples.LEARN_FROM_LOGS},
    "segment": {
        "summary": "A stored segment (GET /logs/{id}/segments)",
        "value": examples.LEARN_FROM_SEGMENT,
    },
    "span": {
        "summary": "A span of a log (its epoch stamps, ns)",
        "value": examples.LEARN_FROM_SPAN,
    },
    "6d": {
        "summary": "Version 2: logs with orientation and torque, about a peg's tip",
        "value": examples.LEARN_6D,
    },
}


def _resolve_demonstrations(state: AppState, body: PrimitiveRequest) -> list[dict[str, Any]]:
    resolved = []
    for index, item in enumerate(body.demonstrations):
        where = f"demonstrations[{index}]"
        if item.segment_id is not None:
            try:
                segment = get_segment(state.database, item.segment_id)
            except RegistryNotFoundError as exc:
                raise RegistryNotFoundError(str(exc), field=f"{where}.segment_id") from None
            log_id = segment.log_id
            start_ns: int | None = segment.start_ns
            end_ns: int | None = segment.end_ns
        else:
            log_id, start_ns, end_ns = str(item.log_id), item.start_ns, item.end_ns
        try:
            log = state.catalog.get(log_id)
        except LogNotFoundError:
            raise RegistryNotFoundError(f"no log {log_id!r}", field=f"{where}.log_id") from None
        if log.status not in _LEARNABLE:
            raise RegistryConflictError(
                f"log {log_id!r} is {log.status}: only closed or recovered logs can be learned",
                field=f"{where}.log_id",
            )
        if item.segment_id is None:
            _check_span(log, start_ns, end_ns, where)
        resolved.append(
            {
                "log_id": log_id,
                "segment_id": item.segment_id,
                "start_ns": start_ns,
                "end_ns": end_ns,
            }
        )
    return resolved


def _check_span(log: LogRecord, start_ns: int | None, end_ns: int | None, where: str) -> None:
    """A span must overlap the log's range (its first and last message times, ns)."""
    if log.start_ns is None or log.end_ns is None:
        return
    inside = f"log {log.id!r} holds [{log.start_ns}, {log.end_ns}] ns"
    if start_ns is not None and start_ns > log.end_ns:
        raise RouteError(
            422,
            "span_out_of_range",
            f"{where}.start_ns: {start_ns} is after the end of the log ({inside})",
            f"{where}.start_ns",
        )
    if end_ns is not None and end_ns < log.start_ns:
        raise RouteError(
            422,
            "span_out_of_range",
            f"{where}.end_ns: {end_ns} is before the start of the log ({inside})",
            f"{where}.end_ns",
        )


def _job_params(given: LearningParams | None) -> dict[str, Any]:
    # A person reads this record, as from ``cprim learn``: the window lengths are checked
    # (the record's evidence says how stable it is) unless the request names them.
    params = given if given is not None else LearningParams()
    if "stability_windows_s" not in params.model_fields_set:
        params = params.model_copy(update={"stability_windows_s": STABILITY_WINDOWS_S})
    return params.model_dump(mode="json")


def _submit(state: AppState, body: PrimitiveRequest) -> JobInfo:
    job_request: dict[str, Any] = {
        "demonstrations": _resolve_demonstrations(state, body),
        "params": _job_params(body.params),
        "tool": body.tool.model_dump(mode="json") if body.tool else None,
    }
    # The version-2 choices, only when given: a version-1 request is stored as before.
    if body.reference_point_m is not None:
        job_request["reference_point_m"] = list(body.reference_point_m)
    if body.rotation_params is not None:
        job_request["rotation_params"] = body.rotation_params.model_dump(
            mode="json", exclude_unset=True
        )
    if body.translation_only:
        job_request["translation_only"] = True
    return submit_job(state.database, body.name, job_request)


@router.post(
    "/primitives",
    status_code=202,
    response_model=JobView,
    responses={
        201: {
            "model": RecordBody,
            "description": "With ?wait=: learning finished in time; the version's body",
            "headers": {**VERSION_HEADERS, **LOCATION},
        },
        202: {
            "description": "Queued (or still learning after ?wait=): the job",
            "headers": LOCATION,
        },
        **errors(404, 409, 413, 422, 507),
    },
    summary="Learn a new version of a primitive from demonstrations",
)
async def create_primitive(
    request: Request,
    body: Annotated[PrimitiveRequest, Body(openapi_examples=_LEARN_EXAMPLES)],
    wait: Annotated[
        float | None,
        Query(ge=0.0, le=3600.0, allow_inf_nan=False, description="Wait this long, seconds."),
    ] = None,
    _principal: Principal = _WRITE,
) -> Response:
    state = app_state(request)
    job = await run_in_threadpool(_submit, state, body)
    state.wake_worker()
    deadline_s = time.monotonic() + min(wait or 0.0, state.settings.max_wait_s)
    poll_s = _WAIT_POLL_S
    while job.state in ("queued", "running") and time.monotonic() < deadline_s:
        await asyncio.sleep(min(poll_s, max(deadline_s - time.monotonic(), 0.0)))
        poll_s = min(2.0 * poll_s, _WAIT_POLL_MAX_S)
        job = await on_database(state, get_job, state.database, job.id)
    if job.state == "done" and job.version is not None:
        key = await run_in_threadpool(find_version, state.database, job.name, job.version)
        return await run_in_threadpool(
            version_response, request, state, key, cache_control=IMMUTABLE, status=201
        )
    if job.state == "failed":
        raise RouteError(
            422,
            job.error_code or "learning_failed",
            f"learning failed (job {job.id}): {job.error_message}",
            headers={"Location": f"/jobs/{job.id}"},
        )
    view = job_view(job).model_dump_json().encode()
    return Response(
        view,
        status_code=202,
        media_type="application/json",
        headers={"Location": f"/jobs/{job.id}"},
    )


@router.get(
    "/primitives",
    response_model=PrimitiveList,
    responses={200: {"headers": ETAG}, **NOT_MODIFIED, **errors(422)},
    summary="List primitives",
)
def list_all(
    request: Request,
    limit: Annotated[int, Query(ge=1, le=1000)] = 1000,
    _principal: Principal = _READ,
) -> Response:
    state = app_state(request)
    summaries = [
        PrimitiveSummaryView(
            name=s.name,
            created_at=s.created_at,
            updated_at=s.updated_at,
            latest=s.latest,
            n_versions=s.n_versions,
            links={"self": f"/primitives/{s.name}", "latest": f"/primitives/{s.name}@latest"},
        )
        for s in list_primitives(state.database, limit)
    ]
    return json_response(request, PrimitiveList(primitives=summaries).model_dump_json().encode())


@router.get(
    "/primitives/{ref}",
    response_model=PrimitiveOrRecord,
    responses={
        200: {
            "description": "`name`: the primitive (PrimitiveView); `name@alias`: the version's "
            "primitive record (PrimitiveRecord or PrimitiveRecordV2 by its `schema_version`, "
            "with the version's headers); a record is the one with `frame_id`",
            "headers": VERSION_HEADERS,
            "content": {
                "application/json": {
                    "examples": {
                        "name": {"summary": "GET /primitives/funnel", "value": examples.PRIMITIVE},
                        "name@alias": {
                            "summary": "GET /primitives/funnel@latest",
                            "value": examples.RECORD,
                        },
                        "name@alias, version 2": {
                            "summary": "GET /primitives/peg@latest",
                            "value": examples.RECORD_V2,
                        },
                    }
                }
            },
        },
        **NOT_MODIFIED,
        **_GET_ERRORS,
    },
    summary="A primitive (name) or the version an alias names (name@alias)",
)
async def get_by_ref(
    request: Request,
    ref: Annotated[str, Path(max_length=129, description="`name` or `name@alias`")],
) -> Response:
    # The robots' hot path: authorised inline rather than through a dependency (cheaper).
    await authorize(request, "primitives:read")
    state = app_state(request)
    name, at, alias = ref.partition("@")
    if not _NAME.match(name):
        raise RouteError(422, "invalid_request", f"name {name!r} must match {NAME_PATTERN}", "name")
    if not at:
        info = await run_in_threadpool(get_primitive, state.database, name)
        return json_response(request, primitive_view(info).model_dump_json().encode())
    if not _NAME.match(alias):
        raise RouteError(
            422, "invalid_request", f"alias {alias!r} must match {NAME_PATTERN}", "alias"
        )
    return await on_database(state, _by_alias, request, state, name, alias)


def _by_alias(request: Request, state: AppState, name: str, alias: str) -> Response:
    key = state.hot.by_alias(name, alias)
    return version_response(request, state, key, cache_control=REVALIDATE)


def _by_number(request: Request, state: AppState, name: str, number: int) -> Response:
    key = state.hot.by_number(name, number)
    return version_response(request, state, key, cache_control=IMMUTABLE)


@router.get(
    "/primitives/{name}/versions/{number}",
    response_model=RecordBody,
    responses={
        200: {
            "description": "The version's primitive record, of its own version "
            "(`schema_version` 1: PrimitiveRecord, 2: PrimitiveRecordV2)",
            "headers": VERSION_HEADERS,
        },
        **NOT_MODIFIED,
        **_GET_ERRORS,
    },
    summary="A version's primitive record",
)
async def get_version(request: Request, name: NameParam, number: NumberParam) -> Response:
    await authorize(request, "primitives:read")
    state = app_state(request)
    return await on_database(state, _by_number, request, state, name, number)


@router.get(
    "/primitives/{name}/versions/{number}/figure.png",
    response_class=Response,
    responses={
        200: {
            "content": {"image/png": {"schema": {"type": "string", "format": "binary"}}},
            "description": "The learning figures",
            "headers": ETAG,
        },
        **NOT_MODIFIED,
        **_GET_ERRORS,
    },
    summary="The learning figures of a version (PNG)",
)
def get_figure(
    request: Request, name: NameParam, number: NumberParam, _principal: Principal = _READ
) -> Response:
    state = app_state(request)
    key, png = figure_png(state.database, name, number)
    etag = key.etag[:-1] + '-png"'
    headers = {"Cache-Control": IMMUTABLE, "Content-Location": version_url(name, number)}
    return conditional(request, png, "image/png", etag=etag, headers=headers)


__all__ = ["router"]
