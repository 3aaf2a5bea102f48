"""Credentials of a robot-bus session: Zenoh user/password and TLS (server or mutual).

A fleet's router (the ``router.json5`` that :mod:`services.robotbus.provision` writes)
authenticates every session by user and password (``transport/auth/usrpwd``) and grants by
user name: a robot's own user publishes its state and receives its commands, an executor
commands the robots it is provisioned for, ``ingest`` records the state
(:mod:`services.robotbus.acl`; the deprecated per-role ``deploy/zenohd/router.json5``:
``executor``, ``robot``, ``ingest``). Over TLS the session checks
the router's certificate against ``tls_root_ca`` (its name must match the endpoint's host);
with ``tls_cert`` and ``tls_key`` it also presents its own certificate (mutual TLS).

Every field comes from a flag, a ``CPRIM_ZENOH_*`` variable or a config file:
``CPRIM_ZENOH_USER``, ``CPRIM_ZENOH_PASSWORD`` (or ``CPRIM_ZENOH_PASSWORD_FILE``, e.g. a
Docker secret), ``CPRIM_ZENOH_TLS_ROOT_CA``, ``CPRIM_ZENOH_TLS_CERT``,
``CPRIM_ZENOH_TLS_KEY``. With none of them a session is as before: plain, unauthenticated,
for loopback (``make demo``). The password is a :class:`~pydantic.SecretStr`: never printed,
never in an error message.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import zenoh
from pydantic import BaseModel, ConfigDict, Field, SecretStr, ValidationError, model_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

from cprim.services.errors import ConfigError

#: The flag of each field, for messages.
FLAGS = {
    "user": "--zenoh-user",
    "password": "--zenoh-password",
    "password_file": "--zenoh-password-file",
    "tls_root_ca": "--zenoh-tls-root-ca",
    "tls_cert": "--zenoh-tls-cert",
    "tls_key": "--zenoh-tls-key",
}
_MAX_SECRET_BYTES = 4096


def _read_password(path: Path) -> str:
    where = f"--zenoh-password-file {path}"
    try:
        data = path.read_bytes()[: _MAX_SECRET_BYTES + 1]
    except OSError as exc:
        raise ValueError(f"{where}: cannot read ({exc.strerror or exc})") from None
    if len(data) > _MAX_SECRET_BYTES:
        raise ValueError(f"{where}: longer than {_MAX_SECRET_BYTES} bytes")
    try:
        return data.decode("utf-8").rstrip("\r\n")
    except UnicodeDecodeError:
        raise ValueError(f"{where}: not UTF-8 text") from None


class BusSecurity(BaseModel):
    """How a session authenticates to the bus (module docstring); all ``None``: it does not.

    Attributes
    ----------
    user, password
        Zenoh user/password authentication; both or neither.
    password_file
        A file holding the password (one line), read at validation into ``password``.
    tls_root_ca
        CA certificate (PEM) that the router's certificate must chain to: ``tls/`` endpoints.
    tls_cert, tls_key
        This session's certificate and private key (PEM) for mutual TLS; need ``tls_root_ca``.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    user: str | None = Field(None, min_length=1, max_length=256, pattern=r"^[^:\s]+$")
    password: SecretStr | None = None
    password_file: Path | None = None
    tls_root_ca: Path | None = None
    tls_cert: Path | None = None
    tls_key: Path | None = None

    @model_validator(mode="before")
    @classmethod
    def _password_from_file(cls, data: Any) -> Any:
        if not isinstance(data, dict) or data.get("password_file") is None:
            return data
        if data.get("password") is not None:
            raise ValueError("give the password or a password file, not both")
        path = Path(data["password_file"])
        return {**data, "password": _read_password(path), "password_file": None}

    @model_validator(mode="after")
    def _consistent(self) -> BusSecurity:
        if self.password is not None and not self.password.get_secret_value():
            raise ValueError("the password (--zenoh-password, --zenoh-password-file) is empty")
        if (self.user is None) != (self.password is None):
            raise ValueError(
                "--zenoh-user needs a password (--zenoh-password, --zenoh-password-file) and a "
                "password needs a user"
            )
        if (self.tls_cert is None) != (self.tls_key is None):
            raise ValueError("mutual TLS needs --zenoh-tls-cert and --zenoh-tls-key together")
        if self.tls_cert is not None and self.tls_root_ca is None:
            raise ValueError("mutual TLS needs the CA certificate (--zenoh-tls-root-ca) too")
        for name in ("tls_root_ca", "tls_cert", "tls_key"):
            path = getattr(self, name)
            if path is not None and not path.is_file():
                raise ValueError(f"{FLAGS[name]} {path}: no such file")
        return self

    @property
    def enabled(self) -> bool:
        """Whether the session authenticates at all."""
        return self.user is not None or self.tls_root_ca is not None

    def apply(self, config: zenoh.Config) -> None:
        """Insert the credentials into a session's configuration (JSON5 strings)."""
        if self.user is not None and self.password is not None:
            usrpwd = {"user": self.user, "password": self.password.get_secret_value()}
            config.insert_json5("transport/auth/usrpwd", json.dumps(usrpwd))
        if self.tls_root_ca is not None:
            tls: dict[str, Any] = {"root_ca_certificate": str(self.tls_root_ca)}
            if self.tls_cert is not None and self.tls_key is not None:
                tls.update(
                    connect_certificate=str(self.tls_cert),
                    connect_private_key=str(self.tls_key),
                    listen_certificate=str(self.tls_cert),
                    listen_private_key=str(self.tls_key),
                    enable_mtls=True,
                )
            config.insert_json5("transport/link/tls", json.dumps(tls))

    def describe(self) -> str:
        """What the session presents, without secrets (``user executor, TLS``)."""
        parts = [f"user {self.user}"] if self.user else []
        if self.tls_root_ca is not None:
            parts.append("mutual TLS" if self.tls_cert is not None else "TLS")
        return ", ".join(parts) or "no credentials"


class BusSecuritySettings(BaseSettings):
    """The ``CPRIM_ZENOH_*`` variables (for the commands whose other settings are flags)."""

    model_config = SettingsConfigDict(env_prefix="CPRIM_ZENOH_", extra="ignore", frozen=True)

    user: str | None = None
    password: SecretStr | None = None
    password_file: Path | None = None
    tls_root_ca: Path | None = None
    tls_cert: Path | None = None
    tls_key: Path | None = None


def security_error(exc: ValidationError) -> ConfigError:
    """One line naming the flag of the first error (never a value)."""
    error = exc.errors()[0]
    name = str(error["loc"][0]) if error["loc"] else ""
    message = str(error["msg"]).removeprefix("Value error, ")
    if error["type"] == "string_pattern_mismatch":
        message = "a user name has no ':' and no white space"
    if name in FLAGS:
        return ConfigError(f"{FLAGS[name]}: {message}")
    return ConfigError(f"Zenoh credentials: {message}")


def load_security(**flags: Any) -> BusSecurity:
    """Credentials from the flags (non-``None``) over the ``CPRIM_ZENOH_*`` variables.

    A flag's password (or password file) replaces both of the environment's.

    Raises
    ------
    ConfigError
        One line naming the flag or variable (never a password).
    """
    given = {name: value for name, value in flags.items() if value is not None}
    try:
        values = BusSecuritySettings().model_dump(exclude_none=True)
        if {"password", "password_file"} & set(given):
            values.pop("password", None)
            values.pop("password_file", None)
        return BusSecurity(**{**values, **given})
    except ValidationError as exc:
        raise security_error(exc) from None


__all__ = ["FLAGS", "BusSecurity", "BusSecuritySettings", "load_security", "security_error"]
