"""One HTTP connection pool to the API: the bearer token, timeouts, errors as classes.

:class:`Transport` sends every request of a :class:`~services.client.Client`. What can go
wrong becomes an error of :mod:`services.client.errors`: no answer is an
:class:`~services.client.errors.UnreachableError` saying why, an answer of 400 or more the
:class:`~services.client.errors.ApiError` of its status, a body that is not the model the
route documents an :class:`~services.client.errors.InvalidResponseError`.
"""

from __future__ import annotations

import re
from typing import Any, TypeVar

import httpx
from pydantic import BaseModel, ValidationError

from cprim.services.client.errors import (
    InvalidResponseError,
    UnreachableError,
    error_for,
    validation_problem,
)

M = TypeVar("M", bound=BaseModel)
_ERRNO = re.compile(r"^\[Errno -?\d+\]\s*")


def _reason(exc: httpx.TransportError, timeout_s: float) -> str:
    if isinstance(exc, httpx.TimeoutException):
        return f"no answer within {timeout_s:g} s"
    text = _ERRNO.sub("", str(exc)).strip() or type(exc).__name__
    return " ".join(text.split()).rstrip(".").lower()


class Transport:
    """Requests to the API at ``url`` with ``token`` (module docstring).

    Parameters
    ----------
    url
        The API's base URL.
    token
        The bearer token (``None``: no ``Authorization`` header; most routes answer 401).
    timeout_s
        Timeout of each request (connect, read, write), seconds.
    """

    def __init__(self, url: str, token: str | None, timeout_s: float) -> None:
        self.url = url.rstrip("/")
        self.timeout_s = timeout_s
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        self._http = httpx.Client(base_url=self.url, headers=headers, timeout=timeout_s)

    def close(self) -> None:
        """Close the connections."""
        self._http.close()

    def request(
        self, method: str, path: str, *, timeout_s: float | None = None, **kwargs: Any
    ) -> httpx.Response:
        """Send one request and return an answer below 400 (304 included).

        ``timeout_s`` replaces the transport's timeout for this request (a long wait);
        ``kwargs`` go to :meth:`httpx.Client.request`.

        Raises
        ------
        UnreachableError
            Without an answer.
        ApiError
            The subclass of the answer's status, for 400 and more.
        """
        timeout = self.timeout_s if timeout_s is None else timeout_s
        try:
            response = self._http.request(method, path, timeout=timeout, **kwargs)
        except httpx.TransportError as exc:
            raise UnreachableError(self.url, _reason(exc, timeout)) from None
        if response.status_code >= 400:
            raise error_for(response, method, path)
        return response

    def model(self, response: httpx.Response, kind: type[M]) -> M:
        """The answer's JSON body as ``kind``.

        Raises
        ------
        InvalidResponseError
            If it is not one.
        """
        try:
            return kind.model_validate_json(response.content)
        except ValidationError as exc:
            method, path = response.request.method, response.request.url.path
            detail = f"is not a {kind.__name__}: {validation_problem(exc)}"
            raise InvalidResponseError(method, path, detail) from None

    def get(self, path: str, kind: type[M], **kwargs: Any) -> M:
        """``GET path`` and its body as ``kind`` (the errors of :meth:`request`)."""
        return self.model(self.request("GET", path, **kwargs), kind)

    def send(self, method: str, path: str, kind: type[M], **kwargs: Any) -> M:
        """``method path`` (with a body in ``kwargs``) and the answer's body as ``kind``."""
        return self.model(self.request(method, path, **kwargs), kind)


__all__ = ["Transport"]
