"""Every error the API sends is JSON ``{"error": {"code", "message", "field"?}}``.

:func:`install_error_handlers` maps each failure to its status: request validation -> 422
naming the field; an unknown log, segment, primitive, version or alias -> 404 naming it; a
conflicting request -> 409; a body that is not an MCAP log -> 400; too large (the body, or
what an MCAP file decompresses to) -> 413 naming the limit; a full disk (the data
directory's, or the database's) -> 507 ``insufficient_storage``, whatever filled; the
database unreachable -> 503 with ``Retry-After``; anything else -> 500, still JSON, logged
without the request's headers (so never with a token).

The API's own classes are :class:`~services.errors.ServiceError` (the tree of every service
is drawn in ``services/errors.py``)::

    ServiceError
    |-- RouteError                an answer a route gives: ``status``, ``code``, ``field``
    '-- UploadError               an uploaded log is not acceptable (400, 415: ``code``)
        '-- UploadTooLargeError     larger than the configured limit (413)

``RouteError`` was ``ApiError`` here: that name is the client's
(``services/client/errors.py``: what a caller of the API receives).
"""

from __future__ import annotations

import errno
import logging
import math
from collections.abc import Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DataError, OperationalError
from starlette.exceptions import HTTPException as StarletteHTTPException

from cprim.services.errors import ConfigError, ServiceError, moved
from cprim.services.registry.database import Database, is_disk_full
from cprim.services.registry.errors import (
    CatalogError,
    DatabaseUnavailableError,
    LogNotFoundError,
    RegistryConflictError,
    RegistryNotFoundError,
    StorageFullError,
)

logger = logging.getLogger("cprim.api")

_HTTP_CODES = {
    400: "bad_request",
    401: "unauthorized",
    403: "forbidden",
    404: "not_found",
    405: "method_not_allowed",
    406: "not_acceptable",
    413: "payload_too_large",
    415: "unsupported_media_type",
    422: "invalid_request",
}


class RouteError(ServiceError):
    """An error a route answers with ``status`` and the JSON error body."""

    def __init__(
        self,
        status: int,
        code: str,
        message: str,
        field: str | None = None,
        headers: dict[str, str] | None = None,
    ) -> None:
        super().__init__(message)
        self.status = status
        self.code = code
        self.message = message
        self.field = field
        self.headers = headers or {}


class UploadError(ServiceError):
    """An uploaded log is not acceptable (not MCAP, not a demonstration, too large)."""

    def __init__(self, message: str, code: str = "invalid_log") -> None:
        super().__init__(message)
        self.code = code


class UploadTooLargeError(UploadError):
    """An upload is larger than the configured limit (HTTP 413)."""

    def __init__(self, message: str) -> None:
        super().__init__(message, code="payload_too_large")


#: Old name here -> (where it lives now, its name there): importing it warns.
MOVED = {"ApiError": ("cprim.services.api.errors", "RouteError")}


def __getattr__(name: str) -> type[Exception]:
    return moved(__name__, MOVED, name)


def error_response(
    status: int,
    code: str,
    message: str,
    field: str | None = None,
    headers: dict[str, str] | None = None,
) -> JSONResponse:
    """The JSON error response."""
    error: dict[str, Any] = {"code": code, "message": message}
    if field is not None:
        error["field"] = field
    return JSONResponse({"error": error}, status_code=status, headers=headers)


def field_path(location: Sequence[int | str]) -> str | None:
    """``("body", "demonstrations", 0, "log_id")`` -> ``"demonstrations[0].log_id"``."""
    parts = list(location)
    if parts and parts[0] in ("body", "query", "path", "header"):
        parts = parts[1:]
    text = ""
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or None


def _validation(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RequestValidationError)
    errors = exc.errors()
    first: dict[str, Any] = dict(errors[0]) if errors else {"loc": (), "msg": "invalid request"}
    if first.get("type") == "json_invalid":
        message = f"the request body is not valid JSON ({first.get('ctx', {}).get('error', '')})"
        return error_response(422, "invalid_json", message.replace(" ()", ""))
    field = field_path(first.get("loc", ()))
    message = str(first.get("msg", "invalid value")).removeprefix("Value error, ")
    given = first.get("input")
    if isinstance(given, float) and not math.isfinite(given):
        message = f"must be a finite number, got {given}"
    if field is not None:
        message = f"{field}: {message}"
    if len(errors) > 1:
        message += f" (and {len(errors) - 1} more problem{'s' if len(errors) > 2 else ''})"
    return error_response(422, "invalid_request", message, field)


def _http(request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, StarletteHTTPException)
    code = _HTTP_CODES.get(exc.status_code, "error")
    message = str(exc.detail)
    if exc.status_code == 404 and message == "Not Found":
        message = f"no such endpoint: {request.method} {request.url.path}"
    return error_response(exc.status_code, code, message, headers=dict(exc.headers or {}))


def _api(_request: Request, exc: Exception) -> JSONResponse:
    assert isinstance(exc, RouteError)
    return error_response(exc.status, exc.code, exc.message, exc.field, exc.headers)


def install_error_handlers(app: FastAPI, database: Database, retry_after_s: int) -> None:
    """Register the handlers of the module docstring on ``app``."""
    retry = {"Retry-After": str(retry_after_s)}

    def full(_request: Request, exc: Exception) -> JSONResponse:
        logger.error("api: disk full: %s", " ".join(str(exc).split())[:300])
        message = "the server's storage is full: nothing was stored; try again later"
        return error_response(507, "insufficient_storage", message, headers=retry)

    def unavailable(request: Request, exc: Exception) -> JSONResponse:
        if is_disk_full(exc):
            return full(request, exc)
        logger.warning("api: %s", " ".join(str(exc).split())[:300])
        message = "the database is unavailable; try again later"
        return error_response(503, "database_unavailable", message, headers=retry)

    def not_found(_request: Request, exc: Exception) -> JSONResponse:
        return error_response(404, "not_found", str(exc), getattr(exc, "field", None))

    def conflict(_request: Request, exc: Exception) -> JSONResponse:
        return error_response(409, "conflict", str(exc), getattr(exc, "field", None))

    def catalog(request: Request, exc: Exception) -> JSONResponse:
        if not database.ping():
            return unavailable(request, exc)
        return error_response(409, "catalog_refused", str(exc))

    def upload(_request: Request, exc: Exception) -> JSONResponse:
        assert isinstance(exc, UploadError)
        status = 413 if isinstance(exc, UploadTooLargeError) else 400
        if exc.code == "unsupported_media_type":
            status = 415
        return error_response(status, exc.code, str(exc))

    def config(_request: Request, exc: Exception) -> JSONResponse:
        return error_response(422, "invalid_request", str(exc))

    def data(_request: Request, _exc: Exception) -> JSONResponse:
        return error_response(422, "invalid_value", "a value in the request cannot be stored")

    def os_error(request: Request, exc: Exception) -> JSONResponse:
        assert isinstance(exc, OSError)
        if is_disk_full(exc):
            return full(request, exc)
        if exc.errno == errno.ENAMETOOLONG:
            return error_response(422, "name_too_long", "a name in the request is too long")
        return internal(request, exc)

    def internal(request: Request, exc: Exception) -> JSONResponse:
        logger.error(
            "api: %s %s: unexpected %s: %s",
            request.method,
            request.url.path,
            type(exc).__name__,
            " ".join(str(exc).split())[:300],
        )
        return error_response(500, "internal_error", "internal error; see the server log")

    app.add_exception_handler(RequestValidationError, _validation)
    app.add_exception_handler(StarletteHTTPException, _http)
    app.add_exception_handler(RouteError, _api)
    app.add_exception_handler(DatabaseUnavailableError, unavailable)
    app.add_exception_handler(OperationalError, unavailable)
    app.add_exception_handler(LogNotFoundError, not_found)
    app.add_exception_handler(RegistryNotFoundError, not_found)
    app.add_exception_handler(RegistryConflictError, conflict)
    app.add_exception_handler(CatalogError, catalog)
    app.add_exception_handler(UploadError, upload)
    app.add_exception_handler(ConfigError, config)
    app.add_exception_handler(DataError, data)
    app.add_exception_handler(StorageFullError, full)
    app.add_exception_handler(OSError, os_error)
    app.add_exception_handler(Exception, internal)


__all__ = [
    "MOVED",
    "RouteError",
    "UploadError",
    "UploadTooLargeError",
    "error_response",
    "field_path",
    "install_error_handlers",
]
