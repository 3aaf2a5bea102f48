"""Authentication before the body, and a size limit on every body (pure ASGI middleware).

FastAPI reads and parses a route's body before its dependencies run, so a token checked in
a dependency is checked too late: anyone could make the server read 100 MB. This middleware
runs first. For a request that carries a body (a ``Content-Length`` above 0, or a chunked
``Transfer-Encoding``):

1. outside the public paths, the bearer token must be valid (401 otherwise) before a byte of
   the body is read; the route still checks the scope (403);
2. ``Content-Length`` over the limit is refused with 413 before reading: ``POST /logs`` has
   ``max_upload_bytes`` (and :mod:`services.api.upload` streams it under that limit); every
   other route ``max_body_bytes``;
3. a body without a length (chunked) on a JSON route is read here up to ``max_body_bytes``
   and refused with 413 as soon as it grows past it; the route then gets it from memory.

Every refusal is the JSON error body, naming the limit and its ``CPRIM_*`` setting.
"""

from __future__ import annotations

from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any

from sqlalchemy.exc import OperationalError
from starlette.concurrency import run_in_threadpool

from cprim.services.api.auth import Authenticator, bearer_token
from cprim.services.api.errors import RouteError, error_response
from cprim.services.registry.errors import DatabaseUnavailableError
from cprim.services.registry.tokens import token_hash

Scope = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[MutableMapping[str, Any]]]
Send = Callable[[MutableMapping[str, Any]], Awaitable[None]]
App = Callable[[Scope, Receive, Send], Awaitable[None]]
#: Paths whose bodies are uploads (streamed by the route under ``max_upload_bytes``).
UPLOAD_PATHS = ("/logs",)


def _header(scope: Scope, name: bytes) -> str | None:
    for key, value in scope.get("headers", []):
        if key.lower() == name:
            return str(value.decode("latin-1"))
    return None


def _too_large(limit: int, setting: str) -> RouteError:
    return RouteError(
        413,
        "payload_too_large",
        f"the request body is larger than the limit of {limit} bytes ({setting})",
        "body",
    )


class BodyGuard:
    """The middleware of the module docstring."""

    def __init__(
        self,
        app: App,
        *,
        authenticator: Authenticator,
        public_paths: tuple[str, ...],
        max_body_bytes: int,
        max_upload_bytes: int,
        retry_after_s: int,
    ) -> None:
        self.app = app
        self.authenticator = authenticator
        self.public_paths = public_paths
        self.max_body_bytes = max_body_bytes
        self.max_upload_bytes = max_upload_bytes
        self.retry_after_s = retry_after_s

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        length_text = _header(scope, b"content-length")
        chunked = "chunked" in (_header(scope, b"transfer-encoding") or "").lower()
        try:
            length = int(length_text) if length_text is not None else None
        except ValueError:
            length = None
        if not chunked and (length is None or length <= 0):
            await self.app(scope, receive, send)
            return
        path = str(scope.get("path", ""))
        upload = path in UPLOAD_PATHS and scope.get("method") == "POST"
        limit = self.max_upload_bytes if upload else self.max_body_bytes
        setting = "CPRIM_MAX_UPLOAD_BYTES" if upload else "CPRIM_MAX_BODY_BYTES"
        try:
            if path not in self.public_paths:
                await self._authenticate(scope)
            if length is not None and length > limit:
                raise _too_large(limit, setting)
            if not upload and length is None:
                receive = await self._buffered(receive, limit, setting)
        except RouteError as exc:
            response = error_response(exc.status, exc.code, exc.message, exc.field, exc.headers)
            await response(scope, receive, send)
            return
        except (DatabaseUnavailableError, OperationalError):
            response = error_response(
                503,
                "database_unavailable",
                "the database is unavailable; try again later",
                headers={"Retry-After": str(self.retry_after_s)},
            )
            await response(scope, receive, send)
            return
        await self.app(scope, receive, send)

    async def _authenticate(self, scope: Scope) -> None:
        token = bearer_token(_header(scope, b"authorization"))
        if self.authenticator.cached(token_hash(token)) is None:
            await run_in_threadpool(self.authenticator.verify, token)

    async def _buffered(self, receive: Receive, limit: int, setting: str) -> Receive:
        """Read a body of unknown length up to ``limit``; a ``receive`` that replays it."""
        parts: list[bytes] = []
        received = 0
        while True:
            message = await receive()
            if message["type"] != "http.request":
                break
            received += len(message.get("body", b""))
            if received > limit:
                raise _too_large(limit, setting)
            parts.append(message.get("body", b""))
            if not message.get("more_body", False):
                break
        replay = [{"type": "http.request", "body": b"".join(parts), "more_body": False}]

        async def replayed() -> MutableMapping[str, Any]:
            if replay:
                return replay.pop()
            return await receive()

        return replayed


__all__ = ["UPLOAD_PATHS", "BodyGuard"]
