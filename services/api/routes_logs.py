"""``/logs``: the catalogued logs, their segments, and uploading a log recorded on a robot.

Reading takes ``logs:read`` (granted by ``logs:write``, ``primitives:write`` and ``admin``);
uploading takes ``logs:write``. ``GET /logs/{id}/segments`` cuts the log into
demonstrations the first time it is asked (by the teach events, else automatically) and
stores them; their ids go into ``POST /primitives`` as ``{"segment_id": ...}``.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path as Path_
from typing import Annotated

from fastapi import APIRouter, Depends, Path, Query, Request, Response
from starlette.concurrency import run_in_threadpool

from cprim.schemas.api import ID_PATTERN, LogList, LogView, SegmentList
from cprim.schemas.robot import MAX_ROBOT_NAME_LENGTH, ROBOT_NAME_PATTERN
from cprim.services.api.auth import Principal, require
from cprim.services.api.errors import RouteError
from cprim.services.api.responses import ETAG, LOCATION, NOT_MODIFIED, errors
from cprim.services.api.state import app_state
from cprim.services.api.upload import (
    RAW_TYPES,
    decoded_too_large,
    read_events,
    receive,
    store,
    summarise,
    upload_robot,
)
from cprim.services.api.views import json_response, log_view, segment_view
from cprim.services.registry.catalog import LogRecord
from cprim.services.registry.errors import LogNotFoundError, RegistryNotFoundError
from cprim.services.registry.models import LOG_STATUSES
from cprim.services.registry.segments import ensure_segments

router = APIRouter(tags=["logs"])
_READ = Depends(require("logs:read"))
_WRITE = Depends(require("logs:write"))
_LIST = {200: {"headers": ETAG}, **NOT_MODIFIED, **errors(422)}
_ONE = {200: {"headers": ETAG}, **NOT_MODIFIED, **errors(404, 422)}
_ID = re.compile(ID_PATTERN)
LogIdParam = Annotated[str, Path(max_length=64, description="The log's id.")]
_UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "required": ["file"],
                    "properties": {"file": {"type": "string", "format": "binary"}},
                }
            },
            **{media: {"schema": {"type": "string", "format": "binary"}} for media in RAW_TYPES},
        },
    }
}


def _log(request: Request, log_id: str) -> LogRecord:
    if not _ID.match(log_id):
        raise RegistryNotFoundError(f"no log {log_id!r}", field="log_id")
    try:
        return app_state(request).catalog.get(log_id)
    except LogNotFoundError:
        raise RegistryNotFoundError(f"no log {log_id!r}", field="log_id") from None


@router.get("/logs", response_model=LogList, responses=_LIST, summary="Catalogued logs")
def list_logs(
    request: Request,
    robot: Annotated[
        str | None, Query(pattern=ROBOT_NAME_PATTERN, max_length=MAX_ROBOT_NAME_LENGTH)
    ] = None,
    status: Annotated[str | None, Query(pattern="^(" + "|".join(LOG_STATUSES) + ")$")] = None,
    limit: Annotated[int, Query(ge=1, le=10_000)] = 1000,
    _principal: Principal = _READ,
) -> Response:
    logs = app_state(request).catalog.list(robot=robot, status=status, limit=limit)
    body = LogList(logs=[log_view(log) for log in logs]).model_dump_json().encode()
    return json_response(request, body)


@router.get("/logs/{log_id}", response_model=LogView, responses=_ONE, summary="A log")
def get_log(request: Request, log_id: LogIdParam, _principal: Principal = _READ) -> Response:
    return json_response(request, log_view(_log(request, log_id)).model_dump_json().encode())


@router.get(
    "/logs/{log_id}/segments",
    response_model=SegmentList,
    responses={**_ONE, **errors(404, 413, 422, 507)},
    summary="The demonstrations found in a log",
)
def get_segments(request: Request, log_id: LogIdParam, _principal: Principal = _READ) -> Response:
    from cprim.pipeline.errors import LogTooLargeError, PipelineError  # noqa: PLC0415

    log = _log(request, log_id)
    state = app_state(request)
    try:
        segments = ensure_segments(state.database, log.id, log.path, state.decode_limits)
    except LogTooLargeError as exc:
        raise decoded_too_large(exc, f"log {log.id}", Path_(log.path)) from None
    except PipelineError as exc:
        message = " ".join(str(exc).replace(log.path, f"log {log.id}").split())
        raise RouteError(
            422, "cannot_segment", f"log {log.id!r} cannot be segmented: {message}", "log_id"
        ) from None
    body = SegmentList(log_id=log.id, segments=[segment_view(s) for s in segments])
    return json_response(request, body.model_dump_json().encode())


@router.post(
    "/logs",
    status_code=201,
    response_model=LogView,
    responses={
        201: {"description": "Stored and catalogued", "headers": LOCATION},
        **errors(400, 409, 413, 415, 422, 507),
    },
    openapi_extra=_UPLOAD_BODY,
    summary="Upload an MCAP log recorded on a robot",
)
async def upload_log(
    request: Request,
    robot: Annotated[
        str | None,
        Query(
            pattern=ROBOT_NAME_PATTERN,
            max_length=MAX_ROBOT_NAME_LENGTH,
            description="Default: the file's metadata (schemas.robot: ROS name tokens).",
        ),
    ] = None,
    _principal: Principal = _WRITE,
) -> Response:
    state = app_state(request)
    incoming = state.settings.data_dir / "uploads" / ".incoming"
    path, sha256, name = await receive(request, incoming, state.settings.max_upload_bytes)
    limits = state.decode_limits
    try:
        summary = await run_in_threadpool(summarise, path, name, limits)
        owner = upload_robot(robot, summary)
        events = await run_in_threadpool(read_events, path, name, limits)
        record = await run_in_threadpool(
            store,
            state.catalog,
            state.settings.data_dir / "uploads",
            path,
            sha256=sha256,
            robot=owner,
            summary=summary,
            events=events,
        )
    finally:
        shutil.rmtree(path.parent, ignore_errors=True)
    body = log_view(record).model_dump_json().encode()
    return Response(
        body,
        status_code=201,
        media_type="application/json",
        headers={"Location": f"/logs/{record.id}"},
    )


__all__ = ["router"]
