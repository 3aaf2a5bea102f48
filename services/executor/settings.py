"""Settings of ``cprim execute``: command-line flags over ``CPRIM_*`` environment variables.

``CPRIM_API_URL`` (the REST API, e.g. ``http://127.0.0.1:8000``), ``CPRIM_TOKEN`` (a bearer
token with the scope ``primitives:read``; never printed), ``CPRIM_CACHE_DIR`` (the pulled
versions and the report outbox, default ``~/.cache/cprim/primitives``),
``CPRIM_API_TIMEOUT_S`` (one request, default 5 s).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, SecretStr, ValidationError, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from cprim.services.errors import ConfigError
from cprim.services.executor.cache import default_cache_dir


class ExecutorSettings(BaseSettings):
    """What ``cprim execute`` can be told through the environment (and its flags)."""

    model_config = SettingsConfigDict(env_prefix="CPRIM_", extra="ignore", frozen=True)

    api_url: str | None = Field(None, description="The REST API's base URL.")
    token: SecretStr | None = Field(None, description="Bearer token (primitives:read).")
    cache_dir: Path = Field(default_factory=default_cache_dir, description="Cache and outbox.")
    api_timeout_s: float = Field(5.0, gt=0.0, le=300.0, description="One request, seconds.")

    @field_validator("api_url")
    @classmethod
    def _http(cls, value: str | None) -> str | None:
        if value is not None and not value.startswith(("http://", "https://")):
            raise ValueError(f"{value!r} is not an http:// or https:// URL")
        return value.rstrip("/") if value else value

    @property
    def token_value(self) -> str | None:
        """The token itself (``None`` if not given)."""
        return self.token.get_secret_value() if self.token is not None else None


def load_executor_settings(**overrides: Any) -> ExecutorSettings:
    """Settings from the environment with the non-``None`` ``overrides`` (flags) on top.

    Raises
    ------
    ConfigError
        Naming the first invalid setting (never its value if it is the token).
    """
    try:
        return ExecutorSettings(**{k: v for k, v in overrides.items() if v is not None})
    except ValidationError as exc:
        error = exc.errors()[0]
        where = ".".join(str(part) for part in error["loc"]) or "settings"
        message = str(error["msg"]).removeprefix("Value error, ")
        raise ConfigError(f"setting {where}: {message}") from None


__all__ = ["ExecutorSettings", "load_executor_settings"]
