"""The credential flags shared by ``cprim ingest``, ``cprim execute`` and ``cprim sim robot``.

Each has a ``CPRIM_ZENOH_*`` variable (:mod:`services.robotbus.security`); a flag wins. A
password on the command line is visible to every user of the machine (``ps``): prefer
``CPRIM_ZENOH_PASSWORD`` or ``--zenoh-password-file``. Only typer here: ``cprim --help``
stays fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

_PANEL = "Zenoh credentials (a secured router)"

ZenohUser = Annotated[
    str | None,
    typer.Option("--zenoh-user", help="Zenoh user (env CPRIM_ZENOH_USER).", rich_help_panel=_PANEL),
]
ZenohPassword = Annotated[
    str | None,
    typer.Option(
        "--zenoh-password",
        help="Its password (env CPRIM_ZENOH_PASSWORD; visible in ps: prefer the env or a file).",
        rich_help_panel=_PANEL,
    ),
]
ZenohPasswordFile = Annotated[
    Path | None,
    typer.Option(
        "--zenoh-password-file",
        help="File holding the password (env CPRIM_ZENOH_PASSWORD_FILE; a Docker secret).",
        rich_help_panel=_PANEL,
    ),
]
ZenohTlsRootCa = Annotated[
    Path | None,
    typer.Option(
        "--zenoh-tls-root-ca",
        help="CA certificate (PEM) of the router, tls/ endpoints (env CPRIM_ZENOH_TLS_ROOT_CA).",
        rich_help_panel=_PANEL,
    ),
]
ZenohTlsCert = Annotated[
    Path | None,
    typer.Option(
        "--zenoh-tls-cert",
        help="Own certificate (PEM), mutual TLS (env CPRIM_ZENOH_TLS_CERT).",
        rich_help_panel=_PANEL,
    ),
]
ZenohTlsKey = Annotated[
    Path | None,
    typer.Option(
        "--zenoh-tls-key",
        help="Its private key (PEM), mutual TLS (env CPRIM_ZENOH_TLS_KEY).",
        rich_help_panel=_PANEL,
    ),
]


def credential_flags(  # noqa: PLR0917 - the six flags in the order typer declares them
    user: str | None,
    password: str | None,
    password_file: Path | None,
    tls_root_ca: Path | None,
    tls_cert: Path | None,
    tls_key: Path | None,
) -> dict[str, object]:
    """The six flags as the keyword arguments of ``security.load_security``."""
    return {
        "user": user,
        "password": password,
        "password_file": password_file,
        "tls_root_ca": tls_root_ca,
        "tls_cert": tls_cert,
        "tls_key": tls_key,
    }


__all__ = [
    "ZenohPassword",
    "ZenohPasswordFile",
    "ZenohTlsCert",
    "ZenohTlsKey",
    "ZenohTlsRootCa",
    "ZenohUser",
    "credential_flags",
]
