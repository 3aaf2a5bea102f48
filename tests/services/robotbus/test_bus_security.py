"""Credentials of a bus session: validation at the boundary, precedence, no secret shown."""

from __future__ import annotations

import json
import shutil

import pytest
import zenoh

from cprim.services.errors import ConfigError
from cprim.services.ingest.settings import load_settings
from cprim.services.robotbus.acl import ROUTER_TEMPLATE
from cprim.services.robotbus.provision import PER_ROLE_WARNING, ROLES, main
from cprim.services.robotbus.security import BusSecurity, load_security
from cprim.services.robotbus.session import open_session, zenoh_config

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
    args = [str(out), "--days", "2", "--router-host", "router.example", "--robot", "robot_a1"]
    assert main([*args, "--robot", "robot_b1"]) == 0
    written = capsys.readouterr()
    assert written.err == ""  # the per-robot form: no deprecation
    assert len(written.out.splitlines()) == 10  # users, router, 4 passwords, 4 TLS files
    users = (out / "users.txt").read_text().splitlines()
    assert [line.split(":", 1)[0] for line in users] == [
        "robot_a1",
        "robot_b1",
        "executor",
        "ingest",
    ]
    for line in users:
        user, password = line.split(":", 1)
        assert (out / f"{user}.password").read_text() == f"{password}\n"
        assert len(password) >= 32
    for path in [*out.iterdir(), *(out / "tls").iterdir()]:
        assert path.stat().st_mode & 0o077 == 0, path
    assert {p.name for p in (out / "tls").iterdir()} == {
        "ca.pem",
        "ca.key",
        "router.pem",
        "router.key",
    }
    router = zenoh.Config.from_file(str(out / "router.json5"))
    assert {s["id"] for s in json.loads(router.get_json("access_control/subjects"))} == {
        "robot_a1",
        "robot_b1",
        "executor",
        "ingest",
    }
    assert main([str(out), "--robot", "robot_a1"]) == 2
    assert "exists: refusing to overwrite" in capsys.readouterr().err
    assert (out / "users.txt").read_text().splitlines() == users


@pytest.mark.skipif(shutil.which("openssl") is None, reason="no openssl command")
def test_provision_without_robots_is_the_deprecated_per_role_form(tmp_path, capsys):
    out = tmp_path / "fleet"
    assert main([str(out), "--days", "2"]) == 0
    assert capsys.readouterr().err.strip() == PER_ROLE_WARNING
    users = (out / "users.txt").read_text().splitlines()
    assert [line.split(":", 1)[0] for line in users] == list(ROLES)
    assert (out / "router.json5").read_text() == ROUTER_TEMPLATE.read_text()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--robot", "robot 7"], "--robot: invalid robot name 'robot 7'"),
        (["--robot", "fleet/r1"], "--robot: invalid robot name 'fleet/r1'"),
        (["--robot", "r1", "--robot", "r1"], "the user name 'r1' is given twice"),
        (["--robot", "ingest"], "the user name 'ingest' is given twice"),
        (["--robot", "r1", "--executor", "r1=r1"], "the user name 'r1' is given twice"),
        (["--robot", "r1", "--executor", "cell=r2"], "--executor cell: r2 is not a --robot"),
        (["--robot", "r1", "--executor", "cell="], "--executor cell: name its robots"),
        (["--executor", "cell=r1"], "--executor needs the robots"),
        (["--robot", "r1", "--executor", "a=r1", "--executor", "a=r1"], "given twice"),
    ],
)
def test_provision_refuses_bad_identities_in_one_line_writing_nothing(
    tmp_path, capsys, args, message
):
    out = tmp_path / "fleet"
    assert main([str(out), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert message in err
    assert not out.exists()
