"""Settings of ``cprim worker``: command-line flags over ``CPRIM_*`` environment variables.

The variables are the field names upper-cased with the ``CPRIM_`` prefix
(``CPRIM_DATA_DIR``, ``CPRIM_DATABASE_URL``, ``CPRIM_LEASE_S``, ``CPRIM_POLL_S``, ...), and
the decoding limits of :class:`~services.limits.DecodeSettings`. Apart from
:mod:`services.worker.cli`, so that ``cprim --help`` does not import pydantic.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from cprim.services.limits import DecodeSettings


class WorkerSettings(DecodeSettings, BaseSettings):
    """What ``cprim worker`` can be told (flags override ``CPRIM_*`` variables)."""

    model_config = SettingsConfigDict(env_prefix="CPRIM_", extra="ignore", frozen=True)

    data_dir: Path | None = Field(None, description="Data directory (logs, SQLite database).")
    database_url: str | None = Field(None, description="Database URL (default: SQLite).")
    lease_s: float = Field(30.0, gt=0.0, le=3600.0, description="Claim lease, seconds.")
    poll_s: float = Field(0.5, gt=0.0, le=60.0, description="Idle poll interval, seconds.")
    max_attempts: int = Field(3, ge=1, le=100, description="Claims before a job fails.")
    figures: bool = Field(True, description="Draw each version's learning figures.")
    learn_memory_bytes: int = Field(
        4096 * 1024 * 1024, ge=256 * 1024 * 1024, description="Learning child's address space."
    )


__all__ = ["WorkerSettings"]
