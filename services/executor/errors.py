"""The executor's errors: a record it cannot run, a robot that does not answer, the API.

All are :class:`~services.errors.ServiceError` (the tree of every service is drawn in
``services/errors.py``); the executor also raises the shared ``InvalidArgumentError`` and
``ConfigError``, and passes on the cell's ``StartOffSurfaceError`` and ``SimulationError``
(its ``Backend`` protocol names them)::

    ServiceError
    |-- InvalidRecordError        a record that cannot be read, validated or run on this cell
    |-- RobotLinkError            the robot bus cannot do what was asked
    '-- ApiClientError            the executor's call to the REST API failed
        |-- ApiUnreachableError     no answer, or 5xx, and no cached copy helps
        '-- ApiRefusedError         the API answered 4xx (``status``)
"""

from __future__ import annotations

from cprim.services.errors import ServiceError


class InvalidRecordError(ServiceError):
    """A primitive record that cannot be read, fails validation or cannot run on this cell."""


class RobotLinkError(ServiceError):
    """The robot bus cannot do what was asked (no robot answers, a service is missing)."""


class ApiClientError(ServiceError):
    """A service's call to the REST API failed (the robot-side executor pulling, reporting)."""


class ApiUnreachableError(ApiClientError):
    """The API cannot be reached (connection refused, timeout, 5xx) and no cached copy helps."""


class ApiRefusedError(ApiClientError):
    """The API answered a request with an error (401/403 token, 404 unknown, other 4xx).

    ``status`` is the HTTP status; the message is the API's own, naming what it refused.
    """

    def __init__(self, message: str, status: int) -> None:
        super().__init__(message)
        self.status = status


__all__ = [
    "ApiClientError",
    "ApiRefusedError",
    "ApiUnreachableError",
    "InvalidRecordError",
    "RobotLinkError",
]
