"""``HEAD`` wherever ``GET`` is: the GET's status and headers, without the body.

FastAPI's routes answer only the methods they declare, so ``HEAD`` on a primitive was 405.
:class:`HeadMiddleware` (pure ASGI) runs a ``HEAD`` request as the ``GET`` it mirrors and
drops the body: the status, ``ETag``, ``Content-Length``, ``Content-Type`` and every other
header are the GET's, conditional requests (``If-None-Match``) give the same 304, and the
scopes are the GET's. The server (uvicorn) still sees the request as ``HEAD``.

:func:`add_head_operations` declares the same in an OpenAPI document: a ``head``
operation beside every ``get``, with its parameters, security and response headers and
no response content.
"""

from __future__ import annotations

import copy
from collections.abc import Awaitable, Callable, MutableMapping
from typing import Any

Scope = MutableMapping[str, Any]
Message = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[Message]]
Send = Callable[[Message], Awaitable[None]]
App = Callable[[Scope, Receive, Send], Awaitable[None]]
#: What routing writes into the scope, copied back for the middlewares outside (metrics).
_ROUTING_KEYS = ("route", "endpoint", "path_params")


class HeadMiddleware:
    """The middleware of the module docstring."""

    def __init__(self, app: App) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope.get("method") != "HEAD":
            await self.app(scope, receive, send)
            return
        # A copy: the server keeps its own scope, whose method says HEAD (so it expects
        # no body whatever Content-Length says).
        as_get = dict(scope)
        as_get["method"] = "GET"

        async def send_headers_only(message: Message) -> None:
            if message["type"] == "http.response.body":
                if message.get("more_body", False):
                    return
                message = {"type": "http.response.body", "body": b"", "more_body": False}
            await send(message)

        try:
            await self.app(as_get, receive, send_headers_only)
        finally:
            for key in _ROUTING_KEYS:
                if key in as_get:
                    scope[key] = as_get[key]


def add_head_operations(schema: dict[str, Any]) -> None:
    """Add to ``schema`` (OpenAPI) a ``head`` operation mirroring each ``get`` operation."""
    for operations in schema.get("paths", {}).values():
        get = operations.get("get")
        if get is None or "head" in operations:
            continue
        head = copy.deepcopy(get)
        head["operationId"] = f"{get.get('operationId', 'operation')}_head"
        head["summary"] = f"{get.get('summary', 'GET')}: headers only"
        head["description"] = (
            "The status and headers (ETag, Content-Length, ...) of the GET, without a body."
        )
        for response in head.get("responses", {}).values():
            response.pop("content", None)
        operations["head"] = head


__all__ = ["HeadMiddleware", "add_head_operations"]
