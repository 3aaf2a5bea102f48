"""A typed Python client of the REST API (sync, on httpx), and the ``cprim`` commands on it.

::

    from cprim.schemas.api import DemonstrationRef
    from cprim.services.client import Client

    with Client("http://127.0.0.1:8000", token) as client:  # or Client.from_env()
        log = client.logs.upload("demo-00.mcap")
        segments = client.logs.segments(log.id).segments
        version = client.primitives.learn("funnel", segments)       # waits, 300 s at most
        client.primitives.set_alias("funnel", "production", version.number)
        png = client.primitives.figure("funnel", version.number)

Answers are the models of :mod:`schemas.api` (and a pulled version is a
:class:`~services.client.primitives.VersionRecord` around its
:class:`~schemas.primitive.PrimitiveRecord`); failures are the
:class:`~services.client.errors.ClientError` hierarchy, each in one line. The names below
load on first use, so that ``cprim --help`` does not import httpx.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cprim.services.client.client import Client, ClientSettings
    from cprim.services.client.errors import (
        ApiError,
        ClientError,
        ConflictError,
        ForbiddenError,
        InvalidRequestError,
        InvalidResponseError,
        JobTimeoutError,
        LearningFailedError,
        NotFoundError,
        UnauthorizedError,
        UnreachableError,
        UnsupportedRecordError,
    )
    from cprim.services.client.primitives import NotModified, VersionRecord

_WHERE = {
    "Client": "cprim.services.client.client",
    "ClientSettings": "cprim.services.client.client",
    "NotModified": "cprim.services.client.primitives",
    "VersionRecord": "cprim.services.client.primitives",
    **dict.fromkeys(
        (
            "ApiError",
            "ClientError",
            "ConflictError",
            "ForbiddenError",
            "InvalidRequestError",
            "InvalidResponseError",
            "JobTimeoutError",
            "LearningFailedError",
            "NotFoundError",
            "UnauthorizedError",
            "UnreachableError",
            "UnsupportedRecordError",
        ),
        "cprim.services.client.errors",
    ),
}


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(import_module(_WHERE[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [  # loaded by __getattr__
    "ApiError",
    "Client",
    "ClientError",
    "ClientSettings",
    "ConflictError",
    "ForbiddenError",
    "InvalidRequestError",
    "InvalidResponseError",
    "JobTimeoutError",
    "LearningFailedError",
    "NotFoundError",
    "NotModified",
    "UnauthorizedError",
    "UnreachableError",
    "UnsupportedRecordError",
    "VersionRecord",
]
