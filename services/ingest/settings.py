"""Settings of the ingest: command-line flags over ``CPRIM_*`` variables over a config file.

A config file is TOML (``.toml``) or JSON (``.json``) with the field names below, at the top
level or in an ``[ingest]`` table. Environment variables are the field names upper-cased
with the ``CPRIM_`` prefix (``CPRIM_FLUSH_INTERVAL_S=0.5``); lists and maps are JSON
(``CPRIM_KEYS='["*/**/tcp_pose/**"]'``). :func:`load_settings` applies the precedence and
turns every validation failure into one :class:`~services.errors.ConfigError` line.
The ``zenoh_*`` fields are the session's credentials (``CPRIM_ZENOH_USER``,
``CPRIM_ZENOH_PASSWORD`` or ``CPRIM_ZENOH_PASSWORD_FILE``, ``CPRIM_ZENOH_TLS_ROOT_CA``, ...:
:mod:`services.robotbus.security`).
"""

from __future__ import annotations

import contextvars
import json
import re
import tomllib
from pathlib import Path
from typing import Any, Literal

import zenoh
from pydantic import Field, SecretStr, ValidationError, field_validator
from pydantic_settings import (
    BaseSettings,
    InitSettingsSource,
    PydanticBaseSettingsSource,
    SettingsConfigDict,
)

from cprim.services.errors import ConfigError
from cprim.services.ingest.executing import DEFAULT_COMMAND_KEYS
from cprim.services.ingest.keys import DEFAULT_KEYS, DEFAULT_TOPIC_TYPES
from cprim.services.limits import DecodeSettings
from cprim.services.robotbus.security import BusSecurity, security_error

_MIB = 1024 * 1024
_ENDPOINT = re.compile(r"[a-z][a-z0-9-]*/\S+\Z")
_ROS_TYPE = re.compile(r"[A-Za-z_]\w*/msg/[A-Za-z_]\w*\Z")
#: Values read from the config file while :func:`load_settings` runs (lowest precedence).
_FILE_VALUES: contextvars.ContextVar[dict[str, Any] | None] = contextvars.ContextVar(
    "cprim_ingest_file_values", default=None
)


class IngestSettings(DecodeSettings, BaseSettings):
    """Everything ``cprim ingest`` can be told (docs/contracts.md#configuration).

    The decode limits (``max_chunk_bytes``, ``max_decompressed_bytes``,
    ``max_compression_ratio``: :mod:`services.limits`) bound the crash recovery's reading.
    """

    model_config = SettingsConfigDict(env_prefix="CPRIM_", extra="forbid", frozen=True)

    data_dir: Path = Field(description="Directory of the MCAP files and the default catalog.")
    mode: Literal["peer", "client"] = Field("peer", description="Zenoh session mode.")
    listen: list[str] = Field(
        default_factory=lambda: ["tcp/127.0.0.1:7447"],
        description="Zenoh endpoints to listen on (loopback unless told otherwise).",
    )
    connect: list[str] = Field(
        default_factory=list, description="Zenoh endpoints to connect to (a zenohd router)."
    )
    keys: list[str] = Field(
        default_factory=lambda: list(DEFAULT_KEYS), description="Key expressions to record."
    )
    topic_types: dict[str, str] = Field(
        default_factory=lambda: dict(DEFAULT_TOPIC_TYPES),
        description="Topic (relative to the namespace) -> ROS type; merged over the defaults.",
    )
    namespace_depth: int = Field(1, ge=1, le=8, description="Namespace chunks of other topics.")
    flush_interval_s: float = Field(
        1.0, gt=0, le=60, description="Loss bound on a crash: data older than this is on disk."
    )
    rotate_s: float = Field(3600.0, gt=0, description="Start a new file after this long.")
    rotate_bytes: int = Field(512 * _MIB, ge=4096, description="... or after this many bytes.")
    rotate_on_teach_stop: bool = Field(
        False,
        description="... or after each teach 'stop' event: every demonstration is then in a "
        "closed file, ready to learn from, half a flush interval after it ends.",
    )
    rotate_idle_s: float = Field(
        300.0,
        gt=0,
        description="... or, while no demonstration is open, after this long without a teach "
        "event (an idle stream: each part closed and catalogued as it goes).",
    )
    record_executing: bool = Field(
        False,
        description="Record a robot's state while it executes (follows impedance commands).",
    )
    command_keys: list[str] = Field(
        default_factory=lambda: list(DEFAULT_COMMAND_KEYS),
        description="Key expressions of the executors' commands, by which a robot is known "
        "to be executing.",
    )
    execution_hold_s: float = Field(
        1.0, gt=0, le=60, description="A robot executes until HOLD, or this long after a command."
    )
    compression: Literal["zstd", "lz4", "none"] = "zstd"
    chunk_bytes: int = Field(_MIB, ge=1024, description="Target uncompressed chunk size.")
    database_url: str | None = Field(
        None, description="Catalog URL; default sqlite:///<data_dir>/catalog.sqlite."
    )
    handoff: Literal["lock", "queue"] = Field(
        "lock",
        description="lock: Zenoh's threads write under a lock; queue: a writer thread does.",
    )
    queue_size: int = Field(65536, ge=16, description="Samples the queue handoff holds.")
    max_pending_bytes: int = Field(
        256 * _MIB, ge=_MIB, description="Bytes held per file while the disk refuses writes."
    )
    backpressure_timeout_s: float = Field(
        30.0, gt=0, description="How long a full queue or buffer blocks before a drop."
    )
    flood_msgs_per_s: int = Field(
        20000, ge=1, description="Rate per key above which a 'flood' is reported."
    )
    status_interval_s: float = Field(5.0, gt=0, description="Status log period (no TTY).")
    zenoh_user: str | None = Field(None, description="Zenoh user (a secured router).")
    zenoh_password: SecretStr | None = Field(None, description="Its password (never logged).")
    zenoh_password_file: Path | None = Field(None, description="... or a file holding it.")
    zenoh_tls_root_ca: Path | None = Field(None, description="CA of the router's certificate.")
    zenoh_tls_cert: Path | None = Field(None, description="Own certificate (mutual TLS).")
    zenoh_tls_key: Path | None = Field(None, description="Its private key (mutual TLS).")

    @field_validator("data_dir")
    @classmethod
    def _absolute(cls, value: Path) -> Path:
        # The catalog stores paths: they must not depend on the working directory.
        return value.expanduser().absolute()

    @field_validator("listen", "connect")
    @classmethod
    def _endpoints(cls, value: list[str]) -> list[str]:
        for endpoint in value:
            if not _ENDPOINT.match(endpoint):
                raise ValueError(f"not a Zenoh endpoint: {endpoint!r} (e.g. tcp/127.0.0.1:7447)")
        return value

    @field_validator("keys", "command_keys")
    @classmethod
    def _keys(cls, value: list[str]) -> list[str]:
        if not value:
            raise ValueError("at least one key expression is needed")
        for key in value:
            try:
                zenoh.KeyExpr(key)
            except zenoh.ZError as exc:
                raise ValueError(f"not a key expression: {key!r} ({exc})") from None
        return value

    @field_validator("topic_types")
    @classmethod
    def _topic_types(cls, value: dict[str, str]) -> dict[str, str]:
        merged = dict(DEFAULT_TOPIC_TYPES)
        for topic, msgtype in value.items():
            name = topic.strip("/")
            if not name or not _ROS_TYPE.match(msgtype):
                raise ValueError(f"{topic!r}: {msgtype!r} is not a ROS 2 message type")
            merged[name] = msgtype
        return merged

    @property
    def security(self) -> BusSecurity:
        """The credentials the session presents (:mod:`services.robotbus.security`).

        Raises
        ------
        ConfigError
            Naming the flag, if they are inconsistent or a file is missing.
        """
        values = {
            name: getattr(self, f"zenoh_{name}")
            for name in ("user", "password", "password_file", "tls_root_ca", "tls_cert", "tls_key")
        }
        try:
            return BusSecurity(**values)
        except ValidationError as exc:
            raise security_error(exc) from None

    @property
    def catalog_url(self) -> str:
        """The catalog's database URL (SQLite under ``data_dir`` unless configured)."""
        if self.database_url:
            return self.database_url
        return f"sqlite:///{self.data_dir / 'catalog.sqlite'}"

    @classmethod
    def settings_customise_sources(
        cls,
        settings_cls: type[BaseSettings],
        init_settings: PydanticBaseSettingsSource,
        env_settings: PydanticBaseSettingsSource,
        dotenv_settings: PydanticBaseSettingsSource,  # noqa: ARG003 (no .env files)
        file_secret_settings: PydanticBaseSettingsSource,  # noqa: ARG003 (no secrets dir)
    ) -> tuple[PydanticBaseSettingsSource, ...]:
        file_settings = InitSettingsSource(settings_cls, init_kwargs=_FILE_VALUES.get() or {})
        return (init_settings, env_settings, file_settings)


def read_config_file(path: Path) -> dict[str, Any]:
    """Read a TOML or JSON config file into a dict of setting values.

    Raises
    ------
    ConfigError
        If the file cannot be read, is not TOML/JSON, or is not a table of settings.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"--config {path}: cannot read ({exc.strerror or exc})") from None
    try:
        if path.suffix.lower() == ".json":
            values = json.loads(text)
        elif path.suffix.lower() == ".toml":
            values = tomllib.loads(text)
        else:
            raise ConfigError(f"--config {path}: expected a .toml or .json file")
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"--config {path}: {exc}") from None
    if isinstance(values, dict) and isinstance(values.get("ingest"), dict):
        values = values["ingest"]
    if not isinstance(values, dict):
        raise ConfigError(f"--config {path}: expected a table of settings")
    return values


def load_settings(config_file: Path | None = None, **overrides: Any) -> IngestSettings:
    """Build the settings: ``overrides`` (flags) > ``CPRIM_*`` > ``config_file`` > defaults.

    ``overrides`` whose value is ``None`` are ignored (an option not given).

    Raises
    ------
    ConfigError
        One line naming the first invalid setting and why.
    """
    file_values = read_config_file(config_file) if config_file is not None else {}
    given = {name: value for name, value in overrides.items() if value is not None}
    token = _FILE_VALUES.set(file_values)
    try:
        settings = IngestSettings(**given)
    except ValidationError as exc:
        error = exc.errors()[0]
        name = ".".join(str(part) for part in error["loc"]) or "settings"
        message = error["msg"].removeprefix("Value error, ")
        raise ConfigError(f"ingest setting {name}: {message}") from None
    finally:
        _FILE_VALUES.reset(token)
    _ = settings.security  # checked at the boundary: one line before anything starts
    return settings
