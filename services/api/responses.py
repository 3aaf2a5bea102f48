"""What the routes declare in OpenAPI besides their 2xx body: errors, 304, headers.

Every error a route can answer is declared with the one error body,
:class:`~schemas.api.ErrorBody` (``{"error": {"code", "message", "field"?}}``,
:mod:`services.api.errors`), from one table, so that every route describes a status the
same way. :func:`errors` picks the statuses a route can answer; :data:`AUTHENTICATED` are
those of every route that takes a token.
"""

from __future__ import annotations

from typing import Any

from cprim.schemas.api import ErrorBody

_STRING = {"type": "string"}
_RETRY_AFTER = {"Retry-After": {"description": "Seconds to wait", "schema": {"type": "integer"}}}
#: Each error status: what it means here, and the headers it carries.
_ERRORS: dict[int, tuple[str, dict[str, Any]]] = {
    400: ("Not an MCAP log, or not a demonstration (no wrench or pose channel)", {}),
    401: (
        "Missing, malformed, unknown or revoked bearer token",
        {"WWW-Authenticate": {"description": "`Bearer`", "schema": _STRING}},
    ),
    403: ("The token lacks the route's scope, or reports for another robot", {}),
    404: ("No such log, segment, primitive, version, alias, job or token (`field` names it)", {}),
    409: ("Conflict: a log still recording, an alias the registry keeps (`latest`)", {}),
    413: ("The body (or what the MCAP file decompresses to) is over a limit it names", {}),
    415: ("Unsupported media type: send multipart `file` or application/octet-stream", {}),
    422: ("Invalid request: `field` names the input and `message` says why", {}),
    503: ("The database is unavailable (or, `/readyz`: not ready yet)", _RETRY_AFTER),
    507: ("The server's storage is full: nothing was stored", _RETRY_AFTER),
}
#: Statuses of every route that takes a token.
AUTHENTICATED = (401, 403, 503)


def errors(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """OpenAPI ``responses`` for ``statuses`` and :data:`AUTHENTICATED`, all :class:`ErrorBody`."""
    return {status: error(status) for status in sorted({*AUTHENTICATED, *statuses})}


def error(status: int) -> dict[str, Any]:
    """The OpenAPI response of one error ``status`` (any route, public ones included)."""
    description, headers = _ERRORS[status]
    response: dict[str, Any] = {"model": ErrorBody, "description": description}
    if headers:
        response["headers"] = headers
    return response


#: The ETag of a JSON or PNG body (weak comparison with ``If-None-Match``).
ETAG = {"ETag": {"description": "Hash of the body; send it as If-None-Match", "schema": _STRING}}
#: A conditional GET that matched.
NOT_MODIFIED: dict[int | str, dict[str, Any]] = {
    304: {"description": "Not modified: If-None-Match matched the ETag", "headers": ETAG}
}
#: The headers of a version's body (:mod:`services.api.views`).
VERSION_HEADERS: dict[str, Any] = {
    **ETAG,
    "Cprim-Primitive": {"description": "The primitive's name", "schema": _STRING},
    "Cprim-Version": {"description": "The version number", "schema": {"type": "integer"}},
    "Cprim-Created-At": {"description": "When it was made (ISO 8601)", "schema": _STRING},
    "Cprim-Job": {"description": "The job that made it (empty: none)", "schema": _STRING},
    "Content-Location": {"description": "The numbered URL of the version", "schema": _STRING},
    "Cache-Control": {
        "description": "Numbered: `immutable`; by alias: `no-cache` (revalidate)",
        "schema": _STRING,
    },
}
#: ``Location`` of a made resource, or of a job.
LOCATION = {"Location": {"description": "URL of the resource", "schema": _STRING}}


__all__ = [
    "AUTHENTICATED",
    "ETAG",
    "LOCATION",
    "NOT_MODIFIED",
    "VERSION_HEADERS",
    "error",
    "errors",
]
