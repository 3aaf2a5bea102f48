"""The :class:`Client`: one connection pool to the API, its routes grouped by resource."""

from __future__ import annotations

from types import TracebackType

from services.client.logs import Logs
from services.client.primitives import Primitives
from services.client.runs import Executions, Jobs
from services.client.settings import ClientSettings
from services.client.tokens import Tokens
from services.client.transport import Transport

#: Timeout of one request when none is given, seconds.
DEFAULT_TIMEOUT_S = 30.0


class Client:
    """A typed client of the REST API; use it as a context manager, or call :meth:`close`.

    Parameters
    ----------
    url
        The API's base URL, e.g. ``http://127.0.0.1:8000``.
    token
        The bearer token (``None``: no ``Authorization`` header).
    timeout_s
        Timeout of each request, seconds (waits and uploads take longer where needed).

    Attributes
    ----------
    logs : Logs
        ``/logs``: list, show, upload, segments, the segments teach events mark.
    primitives : Primitives
        ``/primitives``: learn, list, show, versions, records (ETag-aware), aliases,
        figures.
    jobs : Jobs
        ``/jobs``: show, list, wait for one.
    executions : Executions
        A version's execution reports: post one, list them.
    tokens : Tokens
        ``/tokens``: create, list, revoke.

    Examples
    --------
    >>> with Client.from_env() as client:  # doctest: +SKIP
    ...     segments = client.logs.taught_segments("robot_7", label="funnel")
    ...     version = client.primitives.learn("funnel", segments)
    ...     version.number, version.record.direction
    """

    def __init__(
        self, url: str, token: str | None = None, *, timeout_s: float = DEFAULT_TIMEOUT_S
    ) -> None:
        self._transport = Transport(url, token, timeout_s)
        self.url = self._transport.url
        self.has_token = bool(token)
        self.logs = Logs(self._transport)
        self.jobs = Jobs(self._transport)
        self.primitives = Primitives(self._transport, self.jobs)
        self.executions = Executions(self._transport)
        self.tokens = Tokens(self._transport)

    @classmethod
    def from_env(
        cls, url: str | None = None, token: str | None = None, *, timeout_s: float | None = None
    ) -> Client:
        """A client; what is not given comes from the environment.

        ``CPRIM_API_URL``, ``CPRIM_TOKEN``, ``CPRIM_API_TIMEOUT_S``
        (:class:`~services.client.settings.ClientSettings`).

        Raises
        ------
        ConfigError
            Naming an invalid setting (a URL that is not http:// or https://).
        """
        settings = ClientSettings.load(api_url=url, token=token, api_timeout_s=timeout_s)
        return cls(settings.api_url, settings.token_value, timeout_s=settings.api_timeout_s)

    def close(self) -> None:
        """Close the connections."""
        self._transport.close()

    def __enter__(self) -> Client:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


__all__ = ["DEFAULT_TIMEOUT_S", "Client"]
