"""Dashboard pages of the primitives: the list, a primitive's versions, one version.

- ``/ui/primitives``: every primitive with its latest version and how many it has;
- ``/ui/primitives/{name}``: its aliases and versions, each with its compliant axes, its
  sources and its executions (runs, successes, the last run);
- ``/ui/primitives/{name}/versions/{n}``: the version's record as people read it: the
  direction and compliant axes in the record's frame, the margin of the feasible region,
  the warnings, the window stability, each demonstration's share, the execution
  parameters; for a version-2 record its rotational part (the angular direction or none,
  the rotational compliant axes, the reference point, the gains); the learning figures;
  and the reports of its executions, newest first, the
  last one in full;
- ``/ui/primitives/{name}/versions/{n}/figure.png``: the figures the worker drew when it
  learned the version (stored with it; the same bytes as the API's ``figure.png``), for the
  page's ``<img>``, with the cookie instead of a bearer token.

Everything takes ``primitives:read`` and is read through :mod:`services.registry.versions`.
"""

from __future__ import annotations

import re
from typing import Any

from fastapi import APIRouter, Request, Response
from pydantic import ValidationError

from cprim.schemas.api import MAX_VERSION, NAME_PATTERN, ExecutionView
from cprim.schemas.primitive_v2 import (
    AnyRecord,
    PrimitiveRecordV2,
    UnknownRecordVersionError,
    parse_record,
)
from cprim.services.api.etag import conditional
from cprim.services.api.state import app_state
from cprim.services.dashboard.render import PageRoute, dashboard
from cprim.services.dashboard.session import viewer
from cprim.services.registry.errors import RegistryNotFoundError
from cprim.services.registry.versions import (
    PrimitiveInfo,
    VersionMeta,
    figure_png,
    get_primitive,
    list_executions,
    list_primitives,
    version_body,
    version_key,
)

#: A version page lists at most this many executions, newest first.
MAX_EXECUTIONS = 50
_NAME = re.compile(NAME_PATTERN)
_NUMBER = re.compile(r"^[1-9][0-9]{0,8}$")
_READ = "primitives:read"

router = APIRouter(route_class=PageRoute, include_in_schema=False)


def _name(name: str) -> str:
    if len(name) > 64 or not _NAME.match(name):
        raise RegistryNotFoundError(f"no primitive named {name!r}", field="name")
    return name


def _number(name: str, number: str) -> int:
    if not _NUMBER.match(number) or int(number) > MAX_VERSION:
        raise RegistryNotFoundError(f"primitive {name!r} has no version {number!r}", field="number")
    return int(number)


def _meta(info: PrimitiveInfo, number: int) -> VersionMeta:
    for meta in info.versions:
        if meta.number == number:
            return meta
    raise RegistryNotFoundError(f"primitive {info.name!r} has no version {number}", field="number")


def source_logs(meta: VersionMeta) -> dict[str, str]:
    """Each demonstration's source name (as in the evidence) -> the id of its log."""
    return {str(s["source"]): str(s["log_id"]) for s in meta.sources if s.get("log_id")}


@router.get("/ui/primitives")
def primitives_page(request: Request) -> Response:
    viewer(request, _READ)
    primitives = list_primitives(app_state(request).database)
    return dashboard(request).page(request, "primitives.html", primitives=primitives)


@router.get("/ui/primitives/{name}")
def primitive_page(request: Request, name: str) -> Response:
    viewer(request, _READ)
    info = get_primitive(app_state(request).database, _name(name))
    versions = sorted(info.versions, key=lambda v: v.number, reverse=True)
    return dashboard(request).page(request, "primitive.html", info=info, versions=versions)


@router.get("/ui/primitives/{name}/versions/{number}")
def version_page(request: Request, name: str, number: str) -> Response:
    viewer(request, _READ)
    database = app_state(request).database
    n = _number(_name(name), number)
    key = version_key(database, name, n)
    meta = _meta(get_primitive(database, name), n)
    body = version_body(database, key.id)
    record: AnyRecord | None
    try:
        record = parse_record(body)
    except (UnknownRecordVersionError, ValidationError):
        record = None  # written by another release of the schema: shown as stored
    rows = list_executions(database, name, n, MAX_EXECUTIONS)
    executions = [ExecutionView.model_validate(row) for row in rows]
    context: dict[str, Any] = {
        "name": name,
        "meta": meta,
        "record": record,
        "rotation_v2": isinstance(record, PrimitiveRecordV2),
        "rotation": record.rotation if isinstance(record, PrimitiveRecordV2) else None,
        "body": body,
        "executions": executions,
        "source_logs": source_logs(meta),
        "max_executions": MAX_EXECUTIONS,
    }
    return dashboard(request).page(request, "version.html", **context)


@router.get("/ui/primitives/{name}/versions/{number}/figure.png")
def figure(request: Request, name: str, number: str) -> Response:
    viewer(request, _READ)
    key, png = figure_png(app_state(request).database, _name(name), _number(name, number))
    etag = key.etag[:-1] + '-png"'
    return conditional(
        request, png, "image/png", etag=etag, headers={"Cache-Control": "private, max-age=3600"}
    )


__all__ = ["MAX_EXECUTIONS", "router", "source_logs"]
