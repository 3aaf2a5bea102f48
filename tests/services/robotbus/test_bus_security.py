"""Credentials of a bus session: validation at the boundary, precedence, no secret shown."""

from __future__ import annotations

import json
import shutil

import pytest

from services.errors import ConfigError
from services.ingest.settings import load_settings
from services.robotbus.provision import ROLES, main
from services.robotbus.security import BusSecurity, load_security
from services.robotbus.session import open_session, zenoh_config

SECRET = "correct-horse-battery"  # noqa: S105 - a test value


@pytest.fixture
def no_zenoh_env(monkeypatch):
    for name in ("USER", "PASSWORD", "PASSWORD_FILE", "TLS_ROOT_CA", "TLS_CERT", "TLS_KEY"):
        monkeypatch.delenv(f"CPRIM_ZENOH_{name}", raising=False)
    return monkeypatch


def test_no_credentials_is_the_open_loopback_default(no_zenoh_env):
    security = load_security()
    assert not security.enabled
    config = json.loads(str(zenoh_config("peer", ["tcp/127.0.0.1:7447"], [], security)))
    assert config["transport"]["auth"]["usrpwd"]["user"] is None
    assert config["transport"]["link"]["tls"]["root_ca_certificate"] is None


def test_credentials_go_into_the_session_config_and_never_into_text(tmp_path, no_zenoh_env):
    (tmp_path / "ca.pem").write_text("-----BEGIN CERTIFICATE-----\n")
    security = load_security(user="executor", password=SECRET, tls_root_ca=tmp_path / "ca.pem")
    config = zenoh_config("client", [], ["tls/localhost:7447"], security)
    inserted = json.loads(str(config))
    assert inserted["transport"]["auth"]["usrpwd"]["user"] == "executor"
    assert inserted["transport"]["link"]["tls"]["root_ca_certificate"] == str(tmp_path / "ca.pem")
    assert not inserted["transport"]["link"]["tls"]["enable_mtls"]
    for text in (repr(security), str(security), security.describe()):
        assert SECRET not in text
    assert security.describe() == "user executor, TLS"


def test_flags_win_over_the_environment_and_a_password_file_works(tmp_path, no_zenoh_env):
    (tmp_path / "robot.password").write_text(f"{SECRET}\n")
    no_zenoh_env.setenv("CPRIM_ZENOH_USER", "robot")
    no_zenoh_env.setenv("CPRIM_ZENOH_PASSWORD_FILE", str(tmp_path / "robot.password"))
    from_env = load_security()
    assert from_env.user == "robot"
    assert from_env.password is not None
    assert from_env.password.get_secret_value() == SECRET  # the file's line, no newline
    flagged = load_security(user="executor", password="other")  # noqa: S106
    assert flagged.user == "executor"
    assert flagged.password is not None
    assert flagged.password.get_secret_value() == "other"
    # The ingest reads the same variables (its settings have the zenoh_ prefix).
    ingest = load_settings(data_dir=tmp_path / "data").security
    assert (ingest.user, ingest.describe()) == ("robot", "user robot")


@pytest.mark.parametrize(
    ("values", "needle"),
    [
        ({"user": "robot"}, "--zenoh-user needs a password"),
        ({"password": SECRET}, "--zenoh-user needs a password"),
        ({"user": "a:b", "password": SECRET}, "--zenoh-user: a user name has no ':'"),
        (
            {"user": "robot", "password": ""},
            "password (--zenoh-password, --zenoh-password-file) is empty",
        ),
        ({"user": "robot", "password_file": "missing.password"}, "--zenoh-password-file"),
        ({"tls_root_ca": "missing.pem"}, "--zenoh-tls-root-ca missing.pem: no such file"),
        ({"tls_cert": "c.pem", "tls_key": "k.pem"}, "needs the CA certificate"),
        ({"tls_root_ca": "ca.pem", "tls_cert": "c.pem"}, "--zenoh-tls-cert and --zenoh-tls-key"),
    ],
)
def test_inconsistent_credentials_are_one_line_naming_the_flag(
    values, needle, tmp_path, no_zenoh_env
):
    no_zenoh_env.chdir(tmp_path)
    for name in ("ca.pem", "c.pem", "k.pem"):
        (tmp_path / name).write_text("x")
    with pytest.raises(ConfigError) as error:
        load_security(**values)
    message = str(error.value)
    assert needle in message
    assert "\n" not in message
    if values.get("password"):
        assert SECRET not in message
    with pytest.raises(ConfigError, match="--zenoh"):
        load_settings(data_dir=tmp_path / "data", **{f"zenoh_{k}": v for k, v in values.items()})


def test_a_session_refused_by_zenoh_names_what_it_presented(no_zenoh_env):
    security = BusSecurity(user="robot", password=SECRET)
    # Nothing listens there: a client cannot connect, and the line says so.
    with pytest.raises(ConfigError) as error:
        open_session("client", [], ["tcp/127.0.0.1:9"], security)
    assert "tcp/127.0.0.1:9" in str(error.value)
    assert "presenting user robot" in str(error.value)
    assert SECRET not in str(error.value)


@pytest.mark.skipif(shutil.which("openssl") is None, reason="no openssl command")
def test_provision_writes_private_files_and_never_overwrites(tmp_path, capsys):
    out = tmp_path / "fleet"
    assert main([str(out), "--days", "2", "--router-host", "router.example"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 8
    users = (out / "users.txt").read_text().splitlines()
    assert [line.split(":", 1)[0] for line in users] == list(ROLES)
    for line in users:
        role, password = line.split(":", 1)
        assert (out / f"{role}.password").read_text() == f"{password}\n"
        assert len(password) >= 32
    for path in [*out.iterdir(), *(out / "tls").iterdir()]:
        assert path.stat().st_mode & 0o077 == 0, path
    assert {p.name for p in (out / "tls").iterdir()} == {
        "ca.pem",
        "ca.key",
        "router.pem",
        "router.key",
    }
    assert main([str(out)]) == 2
    assert "exists: refusing to overwrite" in capsys.readouterr().err
    assert (out / "users.txt").read_text().splitlines() == users
