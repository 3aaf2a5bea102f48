"""Registry results -> API bodies (:mod:`schemas.api`), and the version response itself.

A version is answered with its body exactly as stored (the primitive record, as
``cprim learn --json`` prints it: ``direction`` and ``compliant_axes`` at the top level) and
its identity in headers:

- ``ETag``: the hash of the body;
- ``Cprim-Primitive``, ``Cprim-Version``, ``Cprim-Created-At``, ``Cprim-Job``;
- ``Content-Location``: the numbered URL of the version (also when asked by alias);
- ``Cache-Control``: numbered versions never change (``immutable``); an alias may move, so
  its answer must be revalidated (``no-cache``: send ``If-None-Match``, get 304).
"""

from __future__ import annotations

from urllib.parse import quote

from fastapi import Request, Response

from cprim.schemas.api import (
    JobErrorView,
    JobView,
    LogView,
    PrimitiveView,
    SegmentView,
    TokenView,
    VersionView,
)
from cprim.services.api.etag import CachedBody, conditional, encode_headers, matches
from cprim.services.api.state import AppState
from cprim.services.registry.catalog import LogRecord
from cprim.services.registry.database import aware
from cprim.services.registry.jobs import JobInfo
from cprim.services.registry.segments import SegmentInfo
from cprim.services.registry.tokens import TokenInfo
from cprim.services.registry.versions import PrimitiveInfo, VersionKey, version_body

_JSON = "application/json"
#: Cache-Control of a numbered version and of an alias.
IMMUTABLE = "private, max-age=31536000, immutable"
REVALIDATE = "private, no-cache"


def version_url(name: str, number: int) -> str:
    """The URL path of version ``number`` of ``name``."""
    return f"/primitives/{quote(name)}/versions/{number}"


def version_response(
    request: Request,
    state: AppState,
    key: VersionKey,
    *,
    cache_control: str,
    status: int = 200,
) -> Response:
    """The version's body (from the cache), its headers, or 304 (module docstring)."""
    cached = state.cache.get(key.id, lambda: _cached_version(state, key))
    if status != 200:
        response = Response(cached.body, status_code=status, media_type=_JSON)
        location = version_url(key.name, key.number).encode("latin-1")
        response.raw_headers.append((b"location", location))
    elif matches(request.headers.get("if-none-match"), cached.etag):
        response = Response(status_code=304)
    else:
        response = Response(cached.body, media_type=_JSON)
    response.raw_headers.extend(cached.raw_headers[cache_control])
    return response


def _cached_version(state: AppState, key: VersionKey) -> CachedBody:
    headers = {
        "ETag": key.etag,
        "Cprim-Primitive": key.name,
        "Cprim-Version": str(key.number),
        "Cprim-Created-At": key.created_at.isoformat(),
        "Cprim-Job": key.job_id or "",
        "Content-Location": version_url(key.name, key.number),
    }
    raw = {
        control: encode_headers({**headers, "Cache-Control": control})
        for control in (IMMUTABLE, REVALIDATE)
    }
    return CachedBody(version_body(state.database, key.id).encode("utf-8"), key.etag, raw)


def job_view(job: JobInfo) -> JobView:
    """The API body of a job."""
    links = {"self": f"/jobs/{job.id}"}
    if job.version is not None:
        links["version"] = version_url(job.name, job.version)
    error = None
    if job.error_code is not None:
        error = JobErrorView(code=job.error_code, message=job.error_message or "")
    return JobView(
        id=job.id,
        name=job.name,
        state=job.state,
        attempts=job.attempts,
        created_at=job.created_at,
        started_at=job.started_at,
        finished_at=job.finished_at,
        error=error,
        version=job.version,
        demonstrations=list(job.request.get("demonstrations", [])),
        links=links,
    )


def primitive_view(info: PrimitiveInfo) -> PrimitiveView:
    """The API body of ``GET /primitives/{name}``."""
    versions = [
        VersionView(
            number=v.number,
            created_at=v.created_at,
            job_id=v.job_id,
            etag=v.etag,
            n_compliant_axes=v.n_compliant_axes,
            schema_version=v.schema_version,
            aliases=v.aliases,
            sources=v.sources,
            params=v.params,
            package_version=v.package_version,
            runs=v.runs,
            successes=v.successes,
            last_run_at=v.last_run_at,
            links={
                "self": version_url(info.name, v.number),
                "executions": version_url(info.name, v.number) + "/executions",
            }
            | (
                {"figure": version_url(info.name, v.number) + "/figure.png"} if v.has_figure else {}
            ),
        )
        for v in info.versions
    ]
    return PrimitiveView(
        name=info.name,
        created_at=info.created_at,
        latest=info.aliases.get("latest", versions[-1].number if versions else 0),
        aliases=info.aliases,
        versions=versions,
    )


def log_view(log: LogRecord) -> LogView:
    """The API body of a catalogued log (its server-side path is not shown)."""
    return LogView(
        id=log.id,
        robot=log.robot,
        status=log.status,
        created_at=aware(log.created_at) or log.created_at,
        start_ns=log.start_ns,
        end_ns=log.end_ns,
        topics=log.topics,
        message_counts=log.message_counts,
        sha256=log.sha256,
        size_bytes=log.size_bytes,
        links={"self": f"/logs/{log.id}", "segments": f"/logs/{log.id}/segments"},
    )


def segment_view(segment: SegmentInfo) -> SegmentView:
    """The API body of a segment."""
    return SegmentView(
        id=segment.id,
        log_id=segment.log_id,
        ordinal=segment.ordinal,
        start_ns=segment.start_ns,
        end_ns=segment.end_ns,
        duration_s=(segment.end_ns - segment.start_ns) * 1e-9,
        label=segment.label,
        reason=segment.reason,
    )


def token_view(info: TokenInfo, token: str | None = None) -> TokenView:
    """The API body of a token record (``token`` only when just made)."""
    return TokenView(
        id=info.id,
        scopes=list(info.scopes),
        label=info.label,
        created_at=info.created_at,
        revoked_at=info.revoked_at,
        robot=info.robot,
        token=token,
    )


def json_response(request: Request, body: bytes, status: int = 200) -> Response:
    """A JSON body with an ETag (304 when it matches), or with ``status`` if not 200."""
    if status != 200:
        return Response(body, status_code=status, media_type=_JSON)
    return conditional(request, body, _JSON)


__all__ = [
    "IMMUTABLE",
    "REVALIDATE",
    "job_view",
    "json_response",
    "log_view",
    "primitive_view",
    "segment_view",
    "token_view",
    "version_response",
    "version_url",
]
