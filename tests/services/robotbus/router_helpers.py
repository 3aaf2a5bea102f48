"""The fleet's router on loopback, configured by deploy/zenohd/router.json5 (see conftest).

Run as a script (``python router_helpers.py SECRETS_DIR``) it is the router in a process of
its own, over TLS, for the tests that measure its memory: it prints the endpoint clients
connect to and runs until its stdin closes.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import zenoh

from cprim.services.robotbus.security import BusSecurity

ROOT = Path(__file__).resolve().parents[3]
ROUTER_CONFIG = ROOT / "deploy" / "zenohd" / "router.json5"


@dataclass
class FleetSecrets:
    """What ``provision`` wrote: passwords and, with openssl, the TLS files."""

    folder: Path
    passwords: dict[str, str]

    @property
    def tls(self) -> Path:
        return self.folder / "tls"

    def security(self, role: str, *, tls: bool, mtls: bool = False) -> BusSecurity:
        """The credentials of ``role`` (a user of the dictionary), as a service takes them."""
        values: dict = {"user": role, "password_file": self.folder / f"{role}.password"}
        if tls:
            values["tls_root_ca"] = self.tls / "ca.pem"
        if mtls:
            values.update(tls_cert=self.tls / f"{role}.pem", tls_key=self.tls / f"{role}.key")
        return BusSecurity(**values)


@dataclass
class Router:
    """The running router: its session (local: no access control applies to it), the
    endpoint clients connect to, and a witness of what it routed."""

    session: zenoh.Session
    endpoint: str
    mtls: bool = False
    seen: list[bytes] = field(default_factory=list)

    def witness(self, key_expr: str) -> None:
        """Keep the payloads the router routes on ``key_expr``, after its ingress checks.

        A put that passed the router's ingress is routed (queued on every egress link)
        before the router reads the next message of the same link, and this subscriber
        runs as it is routed: once a session's marker is seen here, whatever that session
        put earlier is either dropped or queued ahead of anything sent from now on.
        """
        self.session.declare_subscriber(
            key_expr, lambda sample: self.seen.append(sample.payload.to_bytes())
        )


def _listening_endpoint(session: zenoh.Session) -> str:
    replies = list(session.get(f"@/{session.info.zid()}/router", timeout=5.0))
    assert replies, "no admin-space reply from the router"
    assert replies[0].ok is not None, replies[0].err
    return str(json.loads(replies[0].ok.payload.to_bytes())["locators"][0])


def start_router(
    secrets: FleetSecrets, *, tls: bool, mtls: bool = False, config_file: Path = ROUTER_CONFIG
) -> Router:
    """The fleet's router on loopback (module docstring), from ``config_file``: the per-role
    deploy/zenohd/router.json5, or a per-robot file that ``provision --robot`` wrote."""
    config = zenoh.Config.from_file(str(config_file))
    listen = "tls/127.0.0.1:0" if tls else "tcp/127.0.0.1:0"
    config.insert_json5("listen/endpoints", json.dumps([listen]))
    config.insert_json5("adminspace/enabled", "true")
    config.insert_json5(
        "transport/auth/usrpwd/dictionary_file", json.dumps(str(secrets.folder / "users.txt"))
    )
    if tls:
        tls_files = {
            "root_ca_certificate": str(secrets.tls / "ca.pem"),
            "listen_certificate": str(secrets.tls / "router.pem"),
            "listen_private_key": str(secrets.tls / "router.key"),
            "enable_mtls": mtls,
        }
        config.insert_json5("transport/link/tls", json.dumps(tls_files))
    else:
        config.insert_json5("transport/link/protocols", '["tcp"]')
    session = zenoh.open(config)
    locator = _listening_endpoint(session)
    port = locator.rsplit(":", 1)[1]
    # Over TLS, by the name in the router's certificate: the session checks it.
    endpoint = f"tls/localhost:{port}" if tls else locator
    return Router(session, endpoint)


if __name__ == "__main__":
    zenoh.init_log_from_env_or("error")
    router = start_router(FleetSecrets(Path(sys.argv[1]), {}), tls=True)
    print(router.endpoint, flush=True)
    sys.stdin.read()
    router.session.close()
