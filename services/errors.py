"""The services' error hierarchy: every failure on bad input is a ``ServiceError``.

Messages say what is wrong and name the offending value, in one line; ``cprim`` prints them
as ``cprim: error: ...`` and exits with status 2.
"""

from __future__ import annotations


class ServiceError(Exception):
    """Base of every error a service raises on bad input."""


class InvalidParameterError(ServiceError):
    """A service parameter is non-physical or out of range (negative mass, zero time step)."""


class UnknownSceneError(ServiceError):
    """A scene name that the robot cell does not know."""


class InvalidStartError(ServiceError):
    """A start point that a motion cannot begin from."""


class StartOffSurfaceError(InvalidStartError):
    """A start point that is not on the scene's surfaces."""


class InvalidRecordError(ServiceError):
    """A primitive record that cannot be read, fails validation or cannot run on this cell."""


class SimulationError(ServiceError):
    """The physics diverged (MuJoCo reported a bad acceleration or a non-finite state)."""


class ConfigError(ServiceError):
    """A service setting (flag, ``CPRIM_*`` variable, config file) is invalid."""


class IngestError(ServiceError):
    """The recorder cannot do its work (a file, the Zenoh session)."""


class BadKeyError(IngestError):
    """A Zenoh key expression that does not name a robot's topic and type.

    ``kind`` says which way it is bad (``bad_key``, ``bad_type_name``, ``bad_namespace``,
    ``untyped_topic``); the recorder counts samples by it.
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class RecoveryError(IngestError):
    """A file left unfinished by a crash cannot be recovered."""


class BadMessageError(ServiceError):
    """A message on the robot bus that does not decode or carries a non-finite value."""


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


class CatalogError(ServiceError):
    """The catalog database cannot be opened or refused an operation."""


class LogNotFoundError(CatalogError):
    """No log with that id (or path) in the catalog."""


class RegistryError(ServiceError):
    """The primitive registry refused an operation (bad reference, conflicting state)."""


class DatabaseUnavailableError(RegistryError):
    """The database cannot be reached, or stays locked: try again later (HTTP 503)."""


class NotFoundError(RegistryError):
    """Something named in a request does not exist; ``field`` says which input named it."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class ConflictError(RegistryError):
    """The request contradicts the registry's state (a reserved alias, a log still recording)."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class LeaseLostError(RegistryError):
    """A worker's claim on a job expired and another worker took the job over."""


class LearningLimitError(ServiceError):
    """Learning hit a resource limit (memory) or its process died; ``code`` says which.

    Deterministic for a given job and limit: the job fails once, it is not retried.
    """

    def __init__(self, message: str, code: str) -> None:
        super().__init__(message)
        self.code = code


class StorageFullError(ServiceError):
    """The disk (or the database's disk) is full: nothing was stored (HTTP 507)."""


class UploadError(ServiceError):
    """An uploaded log is not acceptable (not MCAP, not a demonstration, too large)."""

    def __init__(self, message: str, code: str = "invalid_log") -> None:
        super().__init__(message)
        self.code = code


class UploadTooLargeError(UploadError):
    """An upload is larger than the configured limit (HTTP 413)."""

    def __init__(self, message: str) -> None:
        super().__init__(message, code="payload_too_large")


__all__ = [
    "ApiClientError",
    "ApiRefusedError",
    "ApiUnreachableError",
    "BadKeyError",
    "BadMessageError",
    "CatalogError",
    "ConfigError",
    "ConflictError",
    "DatabaseUnavailableError",
    "IngestError",
    "InvalidParameterError",
    "InvalidRecordError",
    "InvalidStartError",
    "LearningLimitError",
    "LeaseLostError",
    "LogNotFoundError",
    "NotFoundError",
    "RecoveryError",
    "RegistryError",
    "RobotLinkError",
    "ServiceError",
    "SimulationError",
    "StartOffSurfaceError",
    "StorageFullError",
    "UnknownSceneError",
    "UploadError",
    "UploadTooLargeError",
]
