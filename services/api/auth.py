"""Bearer-token authentication and scope checks.

``Authorization: Bearer <token>``; the token is hashed (SHA-256) and looked up in the
``tokens`` table (:mod:`services.registry.tokens`). A verified token is trusted for
``token_cache_s`` (5 s by default) without asking the database again, keyed by its hash;
revoking a token takes effect within that time. Missing, malformed, unknown or revoked
tokens get 401 (with ``WWW-Authenticate: Bearer``); a token without the route's scope gets
403 naming the scope it lacks and the scopes it has.

Nothing here logs a token or a header: log lines name a token by its public ``id`` only.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from typing import Any

from fastapi import Request
from starlette.concurrency import run_in_threadpool

from cprim.services.api.errors import RouteError
from cprim.services.registry.database import Database
from cprim.services.registry.tokens import granted, lookup_token, token_hash

#: Name of the OpenAPI security scheme (the ``Authorize`` button of ``/docs``).
SECURITY_SCHEME = "bearerAuth"
_MAX_TOKEN_LENGTH = 512
_CHALLENGE = {"WWW-Authenticate": "Bearer"}
#: At most this many verified tokens are cached.
_MAX_CACHED = 10_000


@dataclass(frozen=True)
class Principal:
    """Who is calling: the token's public id, its own scopes and every scope they grant."""

    token_id: str
    scopes: tuple[str, ...]
    granted: frozenset[str]
    robot: str | None = None


class Authenticator:
    """Verifies tokens against the database, with a short-lived cache of verified ones."""

    def __init__(self, database: Database, cache_s: float) -> None:
        self._database = database
        self._cache_s = cache_s
        self._cache: dict[str, tuple[Principal, float]] = {}
        self._lock = threading.Lock()

    def cached(self, digest: str) -> Principal | None:
        """The principal of a token hash verified less than ``cache_s`` ago."""
        entry = self._cache.get(digest)
        if entry is None or entry[1] < time.monotonic():
            return None
        return entry[0]

    def verify(self, token: str) -> Principal:
        """The principal of ``token``. Raises a 401 :class:`RouteError` if it is not valid."""
        digest = token_hash(token)
        found = self.cached(digest)
        if found is not None:
            return found
        info = lookup_token(self._database, token)
        if info is None:
            raise RouteError(401, "unauthorized", "unknown or revoked token", headers=_CHALLENGE)
        principal = Principal(info.id, info.scopes, granted(info.scopes), info.robot)
        if self._cache_s > 0:
            with self._lock:
                if len(self._cache) >= _MAX_CACHED:
                    self._cache.clear()
                self._cache[digest] = (principal, time.monotonic() + self._cache_s)
        return principal

    def forget(self) -> None:
        """Drop every cached verification (after a token is revoked here)."""
        with self._lock:
            self._cache.clear()


def bearer_token(header: str | None) -> str:
    """The token of an ``Authorization: Bearer`` header; a 401 :class:`RouteError` if none."""
    if not header:
        raise RouteError(
            401,
            "unauthorized",
            "missing bearer token: send 'Authorization: Bearer <token>'",
            headers=_CHALLENGE,
        )
    scheme, _, token = header.partition(" ")
    token = token.strip()
    if scheme.lower() != "bearer" or not token or len(token) > _MAX_TOKEN_LENGTH:
        raise RouteError(
            401,
            "unauthorized",
            "malformed Authorization header: expected 'Bearer <token>'",
            headers=_CHALLENGE,
        )
    return token


async def authorize(request: Request, scope: str) -> Principal:
    """The caller of ``request`` if its bearer token grants ``scope``; else 401 or 403.

    A token verified within the cache time costs a hash and a dict lookup; otherwise the
    database is asked in the thread pool.
    """
    authenticator: Authenticator = request.app.state.cprim.authenticator
    token = bearer_token(request.headers.get("authorization"))
    principal = authenticator.cached(token_hash(token))
    if principal is None:
        principal = await run_in_threadpool(authenticator.verify, token)
    if scope not in principal.granted:
        has = ", ".join(principal.scopes) or "none"
        raise RouteError(403, "forbidden", f"this token lacks the scope {scope!r} (it has: {has})")
    request.state.token_id = principal.token_id
    return principal


def require(scope: str) -> Callable[[Request], Awaitable[Principal]]:
    """A dependency that admits tokens granting ``scope`` and returns their principal."""

    async def dependency(request: Request) -> Principal:
        return await authorize(request, scope)

    dependency.__name__ = f"require_{scope.replace(':', '_')}"
    return dependency


def add_security_scheme(schema: dict[str, Any], public_paths: tuple[str, ...]) -> None:
    """Declare bearer authentication in an OpenAPI ``schema`` for every non-public path."""
    components = schema.setdefault("components", {})
    components.setdefault("securitySchemes", {})[SECURITY_SCHEME] = {
        "type": "http",
        "scheme": "bearer",
        "description": "A token from `cprim token create` (or CPRIM_ADMIN_TOKEN).",
    }
    for path, operations in schema.get("paths", {}).items():
        if path in public_paths:
            continue
        for operation in operations.values():
            operation["security"] = [{SECURITY_SCHEME: []}]


__all__ = [
    "Authenticator",
    "Principal",
    "add_security_scheme",
    "authorize",
    "bearer_token",
    "require",
]
