"""Where the client finds the API: arguments over ``CPRIM_*`` environment variables.

``CPRIM_API_URL`` (default ``http://127.0.0.1:8000``, where ``cprim serve`` listens),
``CPRIM_TOKEN`` (a bearer token; never printed), ``CPRIM_API_TIMEOUT_S`` (one request,
default 30 s). They are read when :meth:`ClientSettings.load` is called, not at import.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, SecretStr, ValidationError, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from services.errors import ConfigError

#: Where ``cprim serve`` listens by default.
DEFAULT_URL = "http://127.0.0.1:8000"


class ClientSettings(BaseSettings):
    """The API's URL, the token and the timeout (module docstring)."""

    model_config = SettingsConfigDict(env_prefix="CPRIM_", extra="ignore", frozen=True)

    api_url: str = Field(DEFAULT_URL, description="The REST API's base URL.")
    token: SecretStr | None = Field(None, description="Bearer token.")
    api_timeout_s: float = Field(30.0, gt=0.0, le=3600.0, description="One request, seconds.")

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


__all__ = ["DEFAULT_URL", "ClientSettings"]
