"""A raw HTTP client of the REST API, kept for ``cprim demo`` (``services/demo_stack.py``).

The executor pulls and reports through the typed client, :mod:`services.client`.
:class:`ApiClient` sends ``Authorization: Bearer <token>``; the API unreachable (connection
refused, a timeout, a broken connection) or answering 5xx is an
:class:`~services.executor.errors.ApiUnreachableError` whose message says why (``cannot reach the
API at http://...: connection refused``); other answers are returned as they are.
"""

from __future__ import annotations

import re
from types import TracebackType
from typing import Any

import httpx

from cprim.services.executor.api_errors import DEFAULT_TIMEOUT_S
from cprim.services.executor.errors import ApiUnreachableError

_ERRNO = re.compile(r"^\[Errno -?\d+\]\s*")


def _reason(exc: httpx.TransportError, timeout_s: float) -> str:
    if isinstance(exc, httpx.TimeoutException):
        return f"no answer within {timeout_s:g} s"
    text = _ERRNO.sub("", str(exc)).strip() or type(exc).__name__
    return " ".join(text.split()).rstrip(".").lower()


def api_message(response: httpx.Response) -> str:
    """The ``error.message`` of an API error body, or the status line if there is none."""
    try:
        message = response.json()["error"]["message"]
    except (ValueError, KeyError, TypeError):
        message = response.reason_phrase or "error"
    return " ".join(str(message).split())


class ApiClient:
    """A client of the API at ``url`` (use as a context manager, or call :meth:`close`).

    Parameters
    ----------
    url
        The API's base URL, e.g. ``http://127.0.0.1:8000``.
    token
        The bearer token (``None``: no ``Authorization`` header; the API answers 401).
    timeout_s
        Timeout of each request (connect and read), seconds.
    """

    def __init__(
        self, url: str, token: str | None = None, *, timeout_s: float = DEFAULT_TIMEOUT_S
    ) -> None:
        self.url = url.rstrip("/")
        self.timeout_s = timeout_s
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self._client = httpx.Client(base_url=self.url, headers=headers, timeout=timeout_s)

    def __enter__(self) -> ApiClient:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        """Close the connections."""
        self._client.close()

    def request(self, method: str, path: str, **kwargs: Any) -> httpx.Response:
        """Send one request; answers below 500 are returned as they are.

        Raises
        ------
        ApiUnreachableError
            If the API cannot be reached or answers 5xx.
        """
        try:
            response = self._client.request(method, path, **kwargs)
        except httpx.TransportError as exc:
            raise ApiUnreachableError(
                f"cannot reach the API at {self.url}: {_reason(exc, self.timeout_s)}"
            ) from None
        if response.status_code >= 500:
            raise ApiUnreachableError(
                f"the API at {self.url} cannot answer now (HTTP {response.status_code}: "
                f"{api_message(response)})"
            )
        return response


__all__ = ["DEFAULT_TIMEOUT_S", "ApiClient", "api_message"]
