"""The root of the services' errors, and the few that several service packages share.

Every failure a service raises on bad input is a :class:`ServiceError`; messages say what
is wrong and name the offending value, in one line; ``cprim`` prints them as ``cprim:
error: ...`` and exits with status 2 (``services/cli_errors.py``). Each service package
keeps its own classes in its ``errors.py`` (as rosbags does), all rooted here; the
pipeline's are rooted in :class:`~pipeline.errors.PipelineError` (``pipeline/errors.py``).
The whole tree of the services (``tests/test_errors.py`` keeps it true)::

    ServiceError                          services/errors.py (this module)
    |-- CliError                            a usage error found by a command itself
    |-- InvalidArgumentError                a value given to a service is out of range
    |-- ConfigError                         a flag, CPRIM_* variable or config file
    |-- UnknownSceneError                   a scene name the cell does not know
    |-- InvalidStartError                   a start a motion cannot begin from
    |   '-- StartOffSurfaceError              not on the scene's surfaces
    |-- SimulationError                     the physics diverged
    |-- BadMessageError                   services/robotbus/errors.py
    |-- IngestError                       services/ingest/errors.py
    |   |-- BadKeyError
    |   |-- RecoveryError
    |   '-- UnsupportedTypeError
    |-- RegistryError                     services/registry/errors.py
    |   |-- DatabaseUnavailableError
    |   |-- RegistryNotFoundError
    |   |-- RegistryConflictError
    |   '-- LeaseLostError
    |-- CatalogError                      services/registry/errors.py
    |   '-- LogNotFoundError
    |-- StorageFullError                  services/registry/errors.py
    |-- LearningLimitError                services/worker/errors.py
    |-- RouteError                        services/api/errors.py
    |-- UploadError                       services/api/errors.py
    |   '-- UploadTooLargeError
    |-- ClientError                       services/client/errors.py (public: cprim.*)
    |   |-- UnreachableError
    |   |-- InvalidResponseError
    |   |   '-- UnsupportedRecordError
    |   |-- JobTimeoutError
    |   '-- ApiError
    |       |-- BadRequestError, UnauthorizedError, ForbiddenError, NotFoundError
    |       |-- ConflictError, PayloadTooLargeError, ServerError
    |       '-- InvalidRequestError
    |           '-- LearningFailedError
    |-- ApiClientError                    services/executor/errors.py
    |   |-- ApiUnreachableError
    |   '-- ApiRefusedError
    |-- InvalidRecordError                services/executor/errors.py
    |-- RobotLinkError                    services/executor/errors.py
    |-- RequestError                      services/sim/errors.py
    '-- DemoError                         services/demo/errors.py

The classes here are the shared ones: the argument, configuration and usage errors every
package raises, and the cell's errors that the executor's ``Backend`` protocol names (the
cell implements it without importing the executor). Old names that lived here still
import, with a :class:`DeprecationWarning` naming the new place (:data:`MOVED`).
"""

from __future__ import annotations

import warnings
from importlib import import_module


class ServiceError(Exception):
    """Base of every error a service raises on bad input."""


class CliError(ServiceError):
    """A usage error found by a command itself (exit 2, one line)."""


class InvalidArgumentError(ServiceError):
    """A value given to a service is non-physical or out of range (a flag, a parameter).

    Not the pipeline's :class:`~pipeline.errors.InvalidParameterError` (a learning
    parameter); this one was called ``InvalidParameterError`` here before.
    """


class ConfigError(ServiceError):
    """A service setting (flag, ``CPRIM_*`` variable, config file) is invalid."""


class UnknownSceneError(ServiceError):
    """A scene name that the robot cell does not know."""


class InvalidStartError(ServiceError):
    """A start point that a motion cannot begin from."""


class StartOffSurfaceError(InvalidStartError):
    """A start point that is not on the scene's surfaces."""


class SimulationError(ServiceError):
    """The physics diverged (MuJoCo reported a bad acceleration or a non-finite state)."""


#: Old name here -> (the module it lives in now, its name there). Importing one warns.
MOVED: dict[str, tuple[str, str]] = {
    "InvalidParameterError": ("cprim.services.errors", "InvalidArgumentError"),
    **{
        name: ("cprim.services.executor.errors", name)
        for name in (
            "ApiClientError",
            "ApiRefusedError",
            "ApiUnreachableError",
            "InvalidRecordError",
            "RobotLinkError",
        )
    },
    **{
        name: ("cprim.services.ingest.errors", name)
        for name in ("BadKeyError", "IngestError", "RecoveryError")
    },
    "BadMessageError": ("cprim.services.robotbus.errors", "BadMessageError"),
    **{
        name: ("cprim.services.registry.errors", name)
        for name in (
            "CatalogError",
            "DatabaseUnavailableError",
            "LeaseLostError",
            "LogNotFoundError",
            "RegistryError",
            "StorageFullError",
        )
    },
    "NotFoundError": ("cprim.services.registry.errors", "RegistryNotFoundError"),
    "ConflictError": ("cprim.services.registry.errors", "RegistryConflictError"),
    "LearningLimitError": ("cprim.services.worker.errors", "LearningLimitError"),
    "UploadError": ("cprim.services.api.errors", "UploadError"),
    "UploadTooLargeError": ("cprim.services.api.errors", "UploadTooLargeError"),
}


def moved(module: str, table: dict[str, tuple[str, str]], name: str) -> type[Exception]:
    """The class an old name of ``module`` stands for now, with a ``DeprecationWarning``.

    A module's ``__getattr__`` calls this for its ``table`` of moved names. The new module
    is imported by name only when an old name is asked for, so that no product module
    depends on where the classes moved (``tests/test_layering.py`` reads imports).

    Raises
    ------
    AttributeError
        If ``name`` is not in ``table``.
    """
    if name not in table:
        raise AttributeError(f"module {module!r} has no attribute {name!r}")
    where, new_name = table[name]
    warnings.warn(
        f"{module}.{name} is deprecated: use {where}.{new_name}",
        DeprecationWarning,
        stacklevel=3,
    )
    found: type[Exception] = getattr(import_module(where), new_name)
    return found


def __getattr__(name: str) -> type[Exception]:
    return moved(__name__, MOVED, name)


__all__ = [
    "MOVED",
    "CliError",
    "ConfigError",
    "InvalidArgumentError",
    "InvalidStartError",
    "ServiceError",
    "SimulationError",
    "StartOffSurfaceError",
    "UnknownSceneError",
    "moved",
]
