"""Credentials for a secured fleet: the router's users and config, passwords, TLS files.

``python -m cprim.services.robotbus.provision DIR --robot NAME ... [--executor NAME=ROBOT,...]
[--router-host NAME ...] [--days N] [--mtls]`` writes, every file readable by its owner
only (the directories too, when it makes them):

- ``DIR/users.txt``: zenohd's ``dictionary_file`` (``user:password`` lines): one user per
  robot (its name), per executor (``executor`` unless ``--executor`` names them), and
  ``ingest``;
- ``DIR/<user>.password``: each user's password (``--zenoh-password-file``,
  ``CPRIM_ZENOH_PASSWORD_FILE``);
- ``DIR/router.json5``: the router's config, ``deploy/zenohd/router.json5`` with per-robot
  access control (:mod:`services.robotbus.acl`): robot ``R`` publishes only ``R``'s state and
  receives only ``R``'s commands; an executor commands only its robots (``--executor
  cell_1=robot_a1,robot_a2``; the default ``executor`` commands every ``--robot``);
- ``DIR/tls/ca.pem`` and ``ca.key``: the fleet's CA (keep ``ca.key`` off the fleet);
- ``DIR/tls/router.pem`` and ``router.key``: the router's certificate, valid for the host
  names and addresses sessions use to reach it (``--router-host``, default ``zenohd``,
  ``localhost`` and ``127.0.0.1``);
- with ``--mtls``, ``DIR/tls/<user>.pem`` and ``<user>.key``: a client certificate per user
  (common name = the user), for routers that require mutual TLS.

Without ``--robot`` it writes the per-role form, deprecated (a warning says so): users
``executor``, ``robot`` and ``ingest`` for ``deploy/zenohd/router.json5`` as it is (written
as ``DIR/router.json5``), where any robot's credential may publish any robot's state.
Routers already configured that way keep working.

Keys are ECDSA P-256, made by the ``openssl`` command (no Python crypto dependency). It never
overwrites: a file that exists is an error, one line, exit status 2. Passwords are 32
random URL-safe characters (``secrets``).
"""

from __future__ import annotations

import argparse
import ipaddress
import os
import secrets
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from cprim.services.errors import ConfigError
from cprim.services.robotbus.acl import (
    DEFAULT_EXECUTOR,
    INGEST,
    ROUTER_TEMPLATE,
    access_control,
    router_config,
)

#: The roles of the per-role router file (their user names and certificate CNs).
ROLES = ("executor", "robot", "ingest")
PER_ROLE_WARNING = (
    "warning: provision without --robot writes per-role identities, deprecated: any robot's "
    "credential may publish any robot's state; give --robot NAME for each robot"
)
DEFAULT_ROUTER_HOSTS = ("zenohd", "localhost", "127.0.0.1")
_KEY_ARGS = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]


def _openssl(args: list[str]) -> None:
    binary = shutil.which("openssl")
    if binary is None:
        raise ConfigError("provision: the openssl command is not installed (needed for TLS)")
    result = subprocess.run(  # noqa: S603 - fixed arguments, no shell
        [binary, *args], capture_output=True, text=True, check=False
    )
    if result.returncode != 0:
        last = (result.stderr.strip().splitlines() or ["no message"])[-1]
        raise ConfigError(f"provision: openssl {args[0]} failed: {last}")


def _write_secret(path: Path, text: str) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as stream:
        stream.write(text)


def _subject_alt_names(hosts: Sequence[str]) -> str:
    names = []
    for host in hosts:
        try:
            names.append(f"IP:{ipaddress.ip_address(host)}")
        except ValueError:
            names.append(f"DNS:{host}")
    return ",".join(names)


def make_ca(tls_dir: Path, days: int) -> None:
    """Write ``ca.pem`` and ``ca.key`` (a self-signed CA, ``days`` valid) into ``tls_dir``."""
    _openssl(
        [
            "req",
            "-x509",
            *_KEY_ARGS,
            "-keyout",
            str(tls_dir / "ca.key"),
            "-out",
            str(tls_dir / "ca.pem"),
            "-days",
            str(days),
            "-subj",
            "/CN=cprim-fleet-ca",
            "-addext",
            "basicConstraints=critical,CA:TRUE",
            "-addext",
            "keyUsage=critical,keyCertSign,cRLSign",
        ]
    )


def issue(tls_dir: Path, name: str, common_name: str, hosts: Sequence[str], days: int) -> None:
    """Write ``<name>.pem`` and ``<name>.key`` signed by ``tls_dir``'s CA.

    ``hosts``: the subject alternative names (DNS names or IP addresses) of a server; none
    for a client certificate.
    """
    usage = "serverAuth,clientAuth" if hosts else "clientAuth"
    extensions = f"basicConstraints=CA:FALSE\nkeyUsage=digitalSignature\nextendedKeyUsage={usage}\n"
    if hosts:
        extensions += f"subjectAltName={_subject_alt_names(hosts)}\n"
    with tempfile.TemporaryDirectory() as scratch:
        request = Path(scratch) / "request.csr"
        extfile = Path(scratch) / "extensions.cnf"
        extfile.write_text(extensions, encoding="utf-8")
        key = tls_dir / f"{name}.key"
        _openssl(
            [
                "req",
                *_KEY_ARGS,
                "-keyout",
                str(key),
                "-out",
                str(request),
                "-subj",
                f"/CN={common_name}",
            ]
        )
        signing = ["-CA", str(tls_dir / "ca.pem"), "-CAkey", str(tls_dir / "ca.key")]
        output = [
            "-out",
            str(tls_dir / f"{name}.pem"),
            "-days",
            str(days),
            "-extfile",
            str(extfile),
        ]
        _openssl(["x509", "-req", "-in", str(request), *signing, "-CAcreateserial", *output])
    (tls_dir / "ca.srl").unlink(missing_ok=True)


def write_users(out: Path, users: Sequence[str] = ROLES) -> dict[str, str]:
    """Write ``users.txt`` and one ``<user>.password`` per user; return the passwords."""
    passwords = {user: secrets.token_urlsafe(24) for user in users}
    _write_secret(out / "users.txt", "".join(f"{u}:{p}\n" for u, p in passwords.items()))
    for user, password in passwords.items():
        _write_secret(out / f"{user}.password", f"{password}\n")
    return passwords


def _router_file(
    robots: Sequence[str], executors: dict[str, list[str]], template: Path, command: str
) -> tuple[list[str], str]:
    """The users and the router config of the identities (per role without robots)."""
    try:
        text = template.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(
            f"provision: --router-template {template}: cannot read ({exc.strerror or exc})"
        ) from None
    if not robots and not executors:
        return list(ROLES), text
    executors = executors or {DEFAULT_EXECUTOR: list(robots)}
    acl = access_control(robots, executors)
    return [*robots, *executors, INGEST], router_config(text, acl, command)


def provision(
    out: Path,
    router_hosts: Sequence[str],
    days: int,
    mtls: bool,
    *,
    robots: Sequence[str] = (),
    executors: dict[str, list[str]] | None = None,
    template: Path = ROUTER_TEMPLATE,
    command: str = "python -m cprim.services.robotbus.provision",
) -> list[Path]:
    """Write every file of the module docstring into ``out``; return their paths.

    ``robots`` and ``executors`` (user -> robots it commands) make the per-robot form;
    neither, the per-role one.

    Raises
    ------
    ConfigError
        If a file exists already, ``days`` is not positive, a name is not valid or given
        twice, or openssl fails or is missing.
    """
    if days < 1:
        raise ConfigError(f"provision: --days {days}: must be at least 1")
    if shutil.which("openssl") is None:
        raise ConfigError("provision: the openssl command is not installed (needed for TLS)")
    users, config = _router_file(robots, executors or {}, template, command)
    tls_dir = out / "tls"
    names = ["users.txt", "router.json5", *(f"{user}.password" for user in users)]
    certs = ["ca", "router", *(users if mtls else ())]
    paths = [out / n for n in names] + [tls_dir / f"{c}.{e}" for c in certs for e in ("pem", "key")]
    for path in paths:
        if path.exists():
            raise ConfigError(f"provision: {path} exists: refusing to overwrite it")
    previous = os.umask(0o077)  # every file, keys included, private from its creation
    try:
        tls_dir.mkdir(parents=True, exist_ok=True)
        write_users(out, users)
        _write_secret(out / "router.json5", config)
        make_ca(tls_dir, days)
        issue(tls_dir, "router", "zenohd", router_hosts, days)
        for user in users if mtls else ():
            issue(tls_dir, user, user, (), days)
    finally:
        os.umask(previous)
    return paths


def _executor(value: str) -> tuple[str, list[str]]:
    name, sep, robots = value.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{value!r}: expected NAME=ROBOT[,ROBOT...]")
    return name, [robot for robot in robots.split(",") if robot]


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (module docstring); the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m cprim.services.robotbus.provision",
        description="Write the secured fleet's Zenoh users, passwords and TLS files.",
    )
    parser.add_argument("out", type=Path, help="directory for the files (created)")
    parser.add_argument(
        "--router-host",
        action="append",
        help="a name or address sessions reach the router by (repeatable; default "
        + ", ".join(DEFAULT_ROUTER_HOSTS)
        + ")",
    )
    parser.add_argument("--days", type=int, default=365, help="certificate validity, days")
    parser.add_argument("--mtls", action="store_true", help="also a client certificate per user")
    parser.add_argument(
        "--robot", action="append", default=[], help="a robot's name (repeatable): its own user"
    )
    parser.add_argument(
        "--executor",
        action="append",
        type=_executor,
        default=[],
        metavar="NAME=ROBOT[,ROBOT...]",
        help=f"an executor and the robots it commands (repeatable; default {DEFAULT_EXECUTOR}: "
        "every --robot)",
    )
    parser.add_argument(
        "--router-template",
        type=Path,
        default=ROUTER_TEMPLATE,
        help="the router file whose settings router.json5 keeps (deploy/zenohd/router.json5)",
    )
    args = parser.parse_args(argv)
    executors = dict(args.executor)
    if len(executors) < len(args.executor):
        print("error: provision: an --executor is given twice", file=sys.stderr)
        return 2
    if not args.robot and not executors:
        print(PER_ROLE_WARNING, file=sys.stderr)
    command = " ".join(
        ["python -m cprim.services.robotbus.provision", *map(str, argv or sys.argv[1:])]
    )
    try:
        paths = provision(
            args.out,
            args.router_host or DEFAULT_ROUTER_HOSTS,
            args.days,
            args.mtls,
            robots=args.robot,
            executors=executors,
            template=args.router_template,
            command=command,
        )
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: provision: {exc.filename}: {exc.strerror}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
