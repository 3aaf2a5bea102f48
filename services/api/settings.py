"""Settings of ``cprim serve``: command-line flags over ``CPRIM_*`` environment variables.

Environment variables are the field names upper-cased with the ``CPRIM_`` prefix, e.g.
``CPRIM_DATABASE_URL=postgresql://db/cprim``, ``CPRIM_MAX_UPLOAD_BYTES=1048576``,
``CPRIM_ADMIN_TOKEN=...`` (stored hashed at start-up as an ``admin`` token; never logged).

Limits against hostile input: ``max_upload_bytes`` (a ``POST /logs`` body),
``max_body_bytes`` (every other body), ``max_chunk_bytes`` and ``max_decompressed_bytes``
(what an MCAP file may decompress to, :mod:`services.limits`), ``learn_memory_bytes`` (the
address space of the process that learns, :mod:`services.worker.isolate`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import Field, SecretStr, ValidationError, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from cprim.services.errors import ConfigError
from cprim.services.limits import DecodeSettings
from cprim.services.registry.tokens import token_weakness

_MIB = 1024 * 1024


class ApiSettings(DecodeSettings, BaseSettings):
    """Everything ``cprim serve`` can be told."""

    model_config = SettingsConfigDict(env_prefix="CPRIM_", extra="ignore", frozen=True)

    data_dir: Path = Field(description="Uploaded logs and the default SQLite database.")
    database_url: str | None = Field(None, description="Database URL (default: SQLite).")
    host: str = Field("127.0.0.1", description="Address to listen on (loopback by default).")
    port: int = Field(8000, ge=0, le=65535)
    worker: bool = Field(True, description="Run a learning worker thread in the server.")
    admin_token: SecretStr | None = Field(
        None, description="Stored as an admin token (at least 16 characters, 8 different)."
    )
    max_upload_bytes: int = Field(256 * _MIB, ge=1024, description="Largest POST /logs body.")
    max_body_bytes: int = Field(
        _MIB, ge=1024, le=256 * _MIB, description="Largest body of every other route."
    )
    learn_memory_bytes: int = Field(
        4096 * _MIB, ge=256 * _MIB, description="Address-space limit of the learning process."
    )
    max_wait_s: float = Field(300.0, ge=0.0, le=3600.0, description="Longest ?wait= honoured.")
    lease_s: float = Field(30.0, gt=0.0, le=3600.0, description="Embedded worker's lease.")
    poll_s: float = Field(0.5, gt=0.0, le=60.0, description="Embedded worker's idle poll.")
    figures: bool = Field(True, description="Draw each version's learning figures.")
    token_cache_s: float = Field(
        5.0, ge=0.0, le=300.0, description="Verified tokens are trusted this long (revocation lag)."
    )
    retry_after_s: int = Field(5, ge=1, le=3600, description="Retry-After of a 503.")
    access_log: bool = Field(True, description="uvicorn's access log (no headers, no tokens).")
    log_level: str = Field("info", pattern="^(critical|error|warning|info|debug)$")

    @field_validator("admin_token")
    @classmethod
    def _strong_admin_token(cls, value: SecretStr | None) -> SecretStr | None:
        # An empty or weak CPRIM_ADMIN_TOKEN refuses the start (the value is never shown).
        if value is not None:
            weakness = token_weakness(value.get_secret_value())
            if weakness is not None:
                raise ValueError(f"CPRIM_ADMIN_TOKEN {weakness}")
        return value


def load_settings(**overrides: Any) -> ApiSettings:
    """Settings from the environment with the non-``None`` ``overrides`` (flags) on top.

    Raises
    ------
    ConfigError
        Naming every invalid setting and its variable.
    """
    try:
        return ApiSettings(**{k: v for k, v in overrides.items() if v is not None})
    except ValidationError as exc:
        problems = []
        for error in exc.errors():  # every problem, each with the variable that sets it
            where = ".".join(str(part) for part in error["loc"]) or "settings"
            message = str(error["msg"]).removeprefix("Value error, ")
            problems.append(f"setting {where} (CPRIM_{where.upper()}): {message}")
        raise ConfigError("; ".join(problems)) from None


def uvicorn_options(settings: ApiSettings) -> dict[str, Any]:
    """The keyword arguments ``cprim serve`` gives ``uvicorn.run`` (one process, h11)."""
    return {
        "host": settings.host,
        "port": settings.port,
        "workers": 1,
        "log_level": settings.log_level,
        "access_log": settings.access_log,
        "timeout_graceful_shutdown": 30,
    }


__all__ = ["ApiSettings", "load_settings", "uvicorn_options"]
