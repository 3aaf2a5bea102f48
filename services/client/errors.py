"""What the client raises: :class:`ClientError` and below it one class per kind of failure.

- :class:`UnreachableError`: no answer (connection refused, a timeout, a broken
  connection); the message says why: ``cannot reach the API at http://...: connection
  refused``.
- :class:`ApiError`: the API answered with an error. It carries the HTTP ``status`` and
  the API's error body (``code``, ``message``, ``field``: the input to blame, or ``None``)
  and says all of them in one line, e.g. ``GET /logs/x: HTTP 404 not_found (field log_id):
  no log 'x'``. One subclass per status the API uses: :class:`BadRequestError` 400,
  :class:`UnauthorizedError` 401, :class:`ForbiddenError` 403, :class:`NotFoundError` 404,
  :class:`ConflictError` 409, :class:`PayloadTooLargeError` 413,
  :class:`InvalidRequestError` 422 (:class:`LearningFailedError` when it is a learning job
  that failed), :class:`ServerError` 5xx (503 database unavailable, 507 disk full).
- :class:`InvalidResponseError`: an answer this client cannot read (not the documented
  body, a header missing): the server is not cprim, or not this version of it;
  :class:`UnsupportedRecordError` when it is a primitive record of a major version this
  client does not know (update cprim).
- :class:`JobTimeoutError`: a job was still queued or running when a wait ended.

Every one is a :class:`~services.errors.ServiceError` (the tree of every service is drawn
in ``services/errors.py``), so ``cprim`` prints it as ``cprim: error: ...`` and exits 2.
These names are public (``cprim.ApiError``, ``cprim.ClientError``); the API's internal
classes have names of their own (``RouteError``, ``RegistryNotFoundError``)::

    ServiceError
    '-- ClientError
        |-- UnreachableError
        |-- InvalidResponseError
        |   '-- UnsupportedRecordError
        |-- JobTimeoutError
        '-- ApiError
            |-- BadRequestError, UnauthorizedError, ForbiddenError, NotFoundError
            |-- ConflictError, PayloadTooLargeError, ServerError
            '-- InvalidRequestError
                '-- LearningFailedError
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from cprim.services.errors import ServiceError

if TYPE_CHECKING:
    import httpx
    from pydantic import ValidationError

    from cprim.schemas.api import JobView


class ClientError(ServiceError):
    """Base of everything the client raises."""


class UnreachableError(ClientError):
    """The API cannot be reached: ``reason`` says why (``connection refused``, ...)."""

    def __init__(self, url: str, reason: str) -> None:
        super().__init__(f"cannot reach the API at {url}: {reason}")
        self.url = url
        self.reason = reason


class InvalidResponseError(ClientError):
    """An answer that is not what the API documents (``detail`` says how)."""

    def __init__(self, method: str, path: str, detail: str) -> None:
        super().__init__(f"the API's answer to {method} {path} {detail}")
        self.detail = detail


class UnsupportedRecordError(InvalidResponseError):
    """A primitive record of a major version this client does not know (``detail`` names it)."""


class ApiError(ClientError):
    """The API answered ``status`` with its error body.

    Attributes
    ----------
    status
        The HTTP status.
    code
        The API's stable error code (``not_found``, ``invalid_request``, ...).
    message
        The API's message for people.
    field
        The input the API blames (``log_id``, ``demonstrations[0].segment_id``), or ``None``.
    method, path
        The request.
    """

    def __init__(  # noqa: PLR0917 - one constructor, the error body's fields in order
        self, status: int, code: str, message: str, field: str | None, method: str, path: str
    ) -> None:
        where = f" (field {field})" if field else ""
        super().__init__(f"{method} {path}: HTTP {status} {code}{where}: {message}")
        self.status = status
        self.code = code
        self.message = message
        self.field = field
        self.method = method
        self.path = path


class BadRequestError(ApiError):
    """400: the body is not what the route takes (an upload that is not an MCAP log)."""


class UnauthorizedError(ApiError):
    """401: no token, or one the API does not know (revoked, mistyped)."""


class ForbiddenError(ApiError):
    """403: the token lacks the scope, or is bound to another robot."""


class NotFoundError(ApiError):
    """404: an unknown log, segment, primitive, version, alias, job or token."""


class ConflictError(ApiError):
    """409: the request contradicts the registry (a log still recording, ``latest``)."""


class PayloadTooLargeError(ApiError):
    """413: the body, or what an MCAP file decompresses to, is past the API's limit."""


class InvalidRequestError(ApiError):
    """422: the request is invalid; ``field`` names the input."""


class LearningFailedError(InvalidRequestError):
    """A learning job failed; ``code`` is the pipeline's reason, ``job_id`` the job."""

    def __init__(self, code: str, message: str, job_id: str | None, method: str, path: str) -> None:
        super().__init__(422, code, message, None, method, path)
        self.job_id = job_id


class ServerError(ApiError):
    """5xx: the API cannot answer now (503 database unavailable, 507 disk full)."""


class JobTimeoutError(ClientError):
    """A job was not finished when the wait ended; ``job`` is its last state."""

    def __init__(self, job: JobView, timeout_s: float) -> None:
        super().__init__(
            f"job {job.id} ({job.name}) is still {job.state} after {timeout_s:g} s: "
            f"see it with `cprim jobs show {job.id}`"
        )
        self.job = job
        self.timeout_s = timeout_s


_BY_STATUS: dict[int, type[ApiError]] = {
    400: BadRequestError,
    401: UnauthorizedError,
    403: ForbiddenError,
    404: NotFoundError,
    409: ConflictError,
    413: PayloadTooLargeError,
    422: InvalidRequestError,
}


def error_for(response: httpx.Response, method: str, path: str) -> ApiError:
    """The error for an answer of status 400 or more, from its error body.

    An answer without the API's error body (a proxy's page) keeps its status, with the code
    ``http_<status>`` and the status line as message.
    """
    status = response.status_code
    try:
        detail = response.json()["error"]
        code, message = str(detail["code"]), " ".join(str(detail["message"]).split())
        field = detail.get("field")
    except (ValueError, KeyError, TypeError):
        code, message, field = f"http_{status}", response.reason_phrase or "error", None
    location = response.headers.get("location", "")
    if status == 422 and location.startswith("/jobs/"):
        return LearningFailedError(code, message, location.removeprefix("/jobs/"), method, path)
    kind = ServerError if status >= 500 else _BY_STATUS.get(status, ApiError)
    return kind(status, code, message, None if field is None else str(field), method, path)


def validation_problem(exc: ValidationError) -> str:
    """``field: message`` of the first error of a pydantic ``ValidationError``."""
    error = exc.errors()[0]
    where = ".".join(str(part) for part in error["loc"]) or "value"
    return f"{where}: {str(error['msg']).removeprefix('Value error, ')}"


__all__ = [
    "ApiError",
    "BadRequestError",
    "ClientError",
    "ConflictError",
    "ForbiddenError",
    "InvalidRequestError",
    "InvalidResponseError",
    "JobTimeoutError",
    "LearningFailedError",
    "NotFoundError",
    "PayloadTooLargeError",
    "ServerError",
    "UnauthorizedError",
    "UnreachableError",
    "UnsupportedRecordError",
    "error_for",
    "validation_problem",
]
