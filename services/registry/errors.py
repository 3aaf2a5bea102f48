"""The registry's errors: the catalog of logs, the primitive versions, jobs, the database.

All are :class:`~services.errors.ServiceError` (the tree of every service is drawn in
``services/errors.py``); the API maps each to its status (``services/api/errors.py``).
The registry also raises the shared ``ConfigError`` (a database URL, a token file)::

    ServiceError
    |-- RegistryError             the registry refused an operation
    |   |-- DatabaseUnavailableError  the database is unreachable or stays locked (503)
    |   |-- RegistryNotFoundError     something a request names does not exist (404)
    |   |-- RegistryConflictError     the request contradicts the registry's state (409)
    |   '-- LeaseLostError            a worker's claim on a job expired
    |-- CatalogError              the catalog cannot be opened or refused an operation
    |   '-- LogNotFoundError        no log with that id (404)
    '-- StorageFullError          the disk is full: nothing was stored (507)

``RegistryNotFoundError`` and ``RegistryConflictError`` were ``NotFoundError`` and
``ConflictError`` of ``services.errors``: those names are the client's
(``services/client/errors.py``: what a caller of the API receives).
"""

from __future__ import annotations

from cprim.services.errors import ServiceError


class RegistryError(ServiceError):
    """The primitive registry refused an operation (bad reference, conflicting state)."""


class DatabaseUnavailableError(RegistryError):
    """The database cannot be reached, or stays locked: try again later (HTTP 503)."""


class RegistryNotFoundError(RegistryError):
    """Something named in a request does not exist; ``field`` says which input named it."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class RegistryConflictError(RegistryError):
    """The request contradicts the registry's state (a reserved alias, a log still recording)."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


class LeaseLostError(RegistryError):
    """A worker's claim on a job expired and another worker took the job over."""


class CatalogError(ServiceError):
    """The catalog database cannot be opened or refused an operation."""


class LogNotFoundError(CatalogError):
    """No log with that id (or path) in the catalog."""


class StorageFullError(ServiceError):
    """The disk (or the database's disk) is full: nothing was stored (HTTP 507)."""


__all__ = [
    "CatalogError",
    "DatabaseUnavailableError",
    "LeaseLostError",
    "LogNotFoundError",
    "RegistryConflictError",
    "RegistryError",
    "RegistryNotFoundError",
    "StorageFullError",
]
