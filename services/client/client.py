"""The :class:`Client`: one connection pool to the API, its routes grouped by resource.

Where it finds the API: arguments, or for what :meth:`Client.from_env` is not given the
``CPRIM_*`` environment variables (:class:`ClientSettings`, read when called, not at
import): ``CPRIM_API_URL`` (default ``http://127.0.0.1:8000``, where ``cprim serve``
listens), ``CPRIM_TOKEN`` (a bearer token; never printed), ``CPRIM_API_TIMEOUT_S`` (one
request, default 30 s).
"""

from __future__ import annotations

from types import TracebackType
from typing import Any

from pydantic import Field, SecretStr, ValidationError, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from cprim.services.client.logs import Logs
from cprim.services.client.primitives import Primitives
from cprim.services.client.runs import Executions, Jobs
from cprim.services.client.tokens import Tokens
from cprim.services.client.transport import Transport
from cprim.services.errors import ConfigError

#: Timeout of one request when none is given, seconds.
DEFAULT_TIMEOUT_S = 30.0
#: Where ``cprim serve`` listens by default.
DEFAULT_URL = "http://127.0.0.1:8000"


class ClientSettings(BaseSettings):
    """The API's URL, the token and the timeout (the module docstring)."""

    model_config = SettingsConfigDict(env_prefix="CPRIM_", extra="ignore", frozen=True)

    api_url: str = Field(DEFAULT_URL, description="The REST API's base URL.")
    token: SecretStr | None = Field(None, description="Bearer token.")
    api_timeout_s: float = Field(
        DEFAULT_TIMEOUT_S, gt=0.0, le=3600.0, description="One request, seconds."
    )

    @field_validator("api_url")
    @classmethod
    def _http(cls, value: str) -> str:
        if not value.startswith(("http://", "https://")):
            raise ValueError(f"{value!r} is not an http:// or https:// URL")
        return value.rstrip("/")

    @property
    def token_value(self) -> str | None:
        """The token itself (``None`` if not given)."""
        return self.token.get_secret_value() if self.token is not None else None

    @classmethod
    def load(cls, **overrides: Any) -> ClientSettings:
        """The environment's settings with the non-``None`` ``overrides`` on top.

        Raises
        ------
        ConfigError
            Naming the first invalid setting and its variable (never the token's value).
        """
        try:
            return cls(**{k: v for k, v in overrides.items() if v is not None})
        except ValidationError as exc:
            error = exc.errors()[0]
            where = ".".join(str(part) for part in error["loc"]) or "settings"
            message = str(error["msg"]).removeprefix("Value error, ")
            raise ConfigError(f"setting {where} (CPRIM_{where.upper()}): {message}") from None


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
        (:class:`ClientSettings`).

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


__all__ = ["DEFAULT_TIMEOUT_S", "DEFAULT_URL", "Client", "ClientSettings"]
