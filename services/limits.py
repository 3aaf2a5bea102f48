"""The decode limits of logs in the services, from ``CPRIM_*`` variables.

``CPRIM_MAX_CHUNK_BYTES`` (default 64 MiB) and ``CPRIM_MAX_DECOMPRESSED_BYTES`` (default
1 GiB) bound what one MCAP chunk (or one message of a rosbag2 bag) and one log may
decompress to; ``CPRIM_MAX_COMPRESSION_RATIO`` (default 1000) bounds the ratio past the
first 64 MiB (all sized in :mod:`pipeline.logs.mcap_stream`). ``cprim serve`` (uploads,
segments), ``cprim worker`` and the embedded worker, ``cprim import`` and ``cprim learn``
read them the same way, for MCAP files and rosbag2 bags alike.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from pydantic import Field, ValidationError
from pydantic_settings import BaseSettings, SettingsConfigDict

from cprim.services.errors import ConfigError

if TYPE_CHECKING:
    from cprim.pipeline.errors import LogTooLargeError
    from cprim.pipeline.logs.mcap_stream import DecodeLimits

_MIB = 1024 * 1024


class DecodeSettings(BaseSettings):
    """How much an MCAP file may decompress to (flags and ``CPRIM_*`` variables)."""

    model_config = SettingsConfigDict(env_prefix="CPRIM_", extra="ignore", frozen=True)

    max_chunk_bytes: int = Field(
        64 * _MIB, ge=1024, description="Largest decompressed MCAP chunk, bytes."
    )
    max_decompressed_bytes: int = Field(
        1024 * _MIB, ge=1024, description="Largest decompressed MCAP file or bag, bytes."
    )
    max_compression_ratio: int = Field(
        1000, ge=2, description="Largest decompressed-to-compressed ratio past 64 MiB."
    )

    def decode_limits(self) -> DecodeLimits:
        """The pipeline's :class:`~pipeline.logs.mcap_stream.DecodeLimits` of these settings."""
        from cprim.pipeline.logs.mcap_stream import DecodeLimits  # noqa: PLC0415 - numpy on demand

        return DecodeLimits(
            max_chunk_bytes=self.max_chunk_bytes,
            max_total_bytes=self.max_decompressed_bytes,
            max_compression_ratio=self.max_compression_ratio,
        )


def decode_limits_from_env() -> DecodeLimits:
    """The decode limits of the ``CPRIM_*`` variables (``cprim import``, ``cprim learn``).

    Raises
    ------
    ConfigError
        Naming the invalid variable.
    """
    try:
        return DecodeSettings().decode_limits()
    except ValidationError as exc:
        error = exc.errors()[0]
        name = "CPRIM_" + ".".join(str(part) for part in error["loc"]).upper()
        raise ConfigError(f"{name}: {error['msg']}") from None


#: The environment variable of each pipeline limit name (for messages).
LIMIT_VARIABLES = {
    "max_chunk_bytes": "CPRIM_MAX_CHUNK_BYTES",
    "max_total_bytes": "CPRIM_MAX_DECOMPRESSED_BYTES",
    "max_compression_ratio": "CPRIM_MAX_COMPRESSION_RATIO",
}


def limit_message(exc: LogTooLargeError) -> str:
    """The one line of a log over a limit, naming the variable that sets it (commands)."""
    message = " ".join(str(exc).split())
    return f"{message}; the limit is {LIMIT_VARIABLES.get(exc.limit, exc.limit)}"


__all__ = ["LIMIT_VARIABLES", "DecodeSettings", "decode_limits_from_env", "limit_message"]
