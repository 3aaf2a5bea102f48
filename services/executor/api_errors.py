"""The executor's failures talking to the API (through :mod:`services.client`), in its words.

- No answer (connection refused, a timeout, a broken connection), or a 5xx:
  :class:`~services.executor.errors.ApiUnreachableError` saying why (``cannot reach the API at
  http://...: connection refused``); callers fall back to the cache or the outbox.
- 401/403: :class:`~services.executor.errors.ApiRefusedError` about the token (never showing it).
- Any other 4xx (404 an unknown primitive, version or alias): ``ApiRefusedError`` with the
  API's own message, which names what is unknown.
"""

from __future__ import annotations

from cprim.services.client.errors import ApiError, ServerError, UnreachableError
from cprim.services.executor.errors import ApiRefusedError, ApiUnreachableError

#: Default timeout of one request, seconds (a robot does not wait long for the registry).
DEFAULT_TIMEOUT_S = 5.0


def unreachable(exc: UnreachableError | ServerError, url: str) -> ApiUnreachableError:
    """The error for no answer, or a 5xx, from the API at ``url``."""
    if isinstance(exc, ServerError):
        return ApiUnreachableError(
            f"the API at {url} cannot answer now (HTTP {exc.status}: {exc.message})"
        )
    return ApiUnreachableError(str(exc))


def refused(exc: ApiError, what: str, *, url: str, has_token: bool) -> ApiRefusedError:
    """The error for a 4xx answer to a request to ``what`` (module docstring)."""
    status, message = exc.status, exc.message
    if status == 401 and not has_token:
        text = (
            f"the API at {url} needs a token to {what} (HTTP 401: {message}): "
            "give one with --token or CPRIM_TOKEN"
        )
    elif status == 401:
        text = (
            f"the API at {url} refused the token to {what} (HTTP 401: {message}): "
            "check --token or CPRIM_TOKEN"
        )
    elif status == 403:
        text = (
            f"the token may not {what} (HTTP 403: {message}): robots need a token with "
            "the scope primitives:read"
        )
    else:
        text = f"cannot {what}: {message} (HTTP {status})"
    return ApiRefusedError(text, status)


__all__ = ["DEFAULT_TIMEOUT_S", "refused", "unreachable"]
