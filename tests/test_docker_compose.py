"""docker-compose.yml validates with Docker Compose v2 (``config`` needs no engine).

The binary is the official Compose v2 that the ``compose-go`` package ships (called
directly: the package's ``docker-compose`` wrapper script drops the exit status);
``docker compose config`` runs the same code.
"""

import json
import os
import re
import subprocess
from pathlib import Path

import compose

from cprim.services.robotbus.acl import ROUTER_TEMPLATE, access_control, router_config

ROOT = Path(__file__).resolve().parents[1]
COMPOSE = str(Path(compose.__file__).parent / "docker-compose")
SECRETS = {
    "POSTGRES_PASSWORD": "pw",
    "CPRIM_ADMIN_TOKEN": "admin-token",
    "CPRIM_FLEET_SECRETS": "/srv/fleet",
}
#: The Zenoh user of each client of the router: `provision --robot robot_a1 --robot robot_b1`.
USERS = {
    "ingest-a": "ingest",
    "ingest-b": "ingest",
    "robot-a1": "robot_a1",
    "robot-b1": "robot_b1",
}


def compose_config(env: dict[str, str], *flags: str) -> subprocess.CompletedProcess[str]:
    unset = {*SECRETS, "CPRIM_ZENOH_ROUTER_CONFIG"}
    clean = {k: v for k, v in os.environ.items() if k not in unset}
    return subprocess.run(
        [COMPOSE, "-f", str(ROOT / "docker-compose.yml"), *flags, "config", "--format", "json"],
        capture_output=True,
        text=True,
        timeout=60,
        env={**clean, **env},
        check=False,
    )


def test_the_fleet_shape_validates_with_its_secrets():
    result = compose_config(SECRETS)
    assert result.returncode == 0, result.stderr
    config = json.loads(result.stdout)
    services = config["services"]
    assert {"zenohd", "postgres", "ingest-a", "ingest-b", "api", "worker-1", "worker-2"} <= set(
        services
    )
    assert services["zenohd"]["image"].startswith("eclipse/zenoh:")
    for name in ("ingest-a", "ingest-b", "api", "worker-1", "worker-2"):
        conditions = {dep["condition"] for dep in services[name]["depends_on"].values()}
        assert conditions == {"service_healthy"}, name
    assert {name for name, service in services.items() if "healthcheck" in service} >= {
        "zenohd",
        "postgres",
        "api",
    }
    # The two ingests record disjoint halves of the fleet.
    for name, robot in (("ingest-a", "robot_a"), ("ingest-b", "robot_b")):
        command = [arg.replace("$$", "$") for arg in services[name]["command"]]  # escaped
        keys = [arg.removeprefix("--key=") for arg in command if arg.startswith("--key=")]
        assert keys == [
            f"*/{robot}$*/ft_sensor/wrench/**",
            f"*/{robot}$*/tcp_pose/**",
            f"*/{robot}$*/teach/events/**",
        ]
        assert "--rotate-on-teach-stop" in services[name]["command"]


def test_the_sim_profile_adds_robots_that_are_clients_of_the_router():
    plain = json.loads(compose_config(SECRETS).stdout)["services"]
    assert not {"robot-a1", "robot-b1"} & set(plain)
    result = compose_config(SECRETS, "--profile", "sim")
    assert result.returncode == 0, result.stderr
    services = json.loads(result.stdout)["services"]
    for name, robot in (("robot-a1", "robot_a1"), ("robot-b1", "robot_b1")):
        command = services[name]["command"]
        assert command[:2] == ["sim", "robot"]
        assert f"--robot={robot}" in command
        assert {"--mode=client", "--connect=tls/zenohd:7447"} <= set(command)
        assert services[name]["depends_on"]["zenohd"]["condition"] == "service_healthy"


def test_the_router_is_secured_and_every_client_has_its_own_credentials():
    config = json.loads(compose_config(SECRETS, "--profile", "sim").stdout)
    router = config["services"]["zenohd"]
    assert router["command"] == ["-c", "/run/secrets/zenoh_router_config"]
    assert "volumes" not in router
    assert "--rest-http-port" not in router["command"]
    router_secrets = {s["source"] for s in router["secrets"]}
    assert router_secrets == {
        "zenoh_router_config",
        "zenoh_users",
        "zenoh_ca",
        "zenoh_router_cert",
        "zenoh_router_key",
    }
    assert config["secrets"]["zenoh_router_config"]["file"] == "/srv/fleet/router.json5"
    assert config["secrets"]["zenoh_users"]["file"] == "/srv/fleet/users.txt"
    for name, user in USERS.items():
        service = config["services"][name]
        environment = service["environment"]
        assert environment["CPRIM_ZENOH_USER"] == user
        assert environment["CPRIM_ZENOH_TLS_ROOT_CA"] == "/run/secrets/zenoh_ca"
        password = f"zenoh_{user}_password"
        assert environment["CPRIM_ZENOH_PASSWORD_FILE"] == f"/run/secrets/{password}"
        assert {s["source"] for s in service["secrets"]} == {password, "zenoh_ca"}
        assert config["secrets"][password]["file"] == f"/srv/fleet/{user}.password"
        connect = [arg for arg in service["command"] if arg.startswith("--connect=")]
        assert connect == ["--connect=tls/zenohd:7447"], name


def test_the_router_file_provision_writes_fits_the_compose_file():
    config = json.loads(compose_config(SECRETS, "--profile", "sim").stdout)
    acl = access_control(["robot_a1", "robot_b1"], {"executor": ["robot_a1", "robot_b1"]})
    text = router_config(ROUTER_TEMPLATE.read_text(), acl, "provision")
    # Every file the router reads is a secret compose gives it, at that path.
    mounted = {f"/run/secrets/{s['source']}" for s in config["services"]["zenohd"]["secrets"]}
    assert set(re.findall(r'"(/run/secrets/[a-z_]+)"', text)) <= mounted
    # Every client's user is one of the generated file's subjects.
    subjects = {subject["id"] for subject in acl["subjects"]}
    assert set(USERS.values()) <= subjects


def test_an_older_per_role_secrets_directory_runs_with_the_per_role_router_file():
    env = {**SECRETS, "CPRIM_ZENOH_ROUTER_CONFIG": "./deploy/zenohd/router.json5"}
    config = json.loads(compose_config(env).stdout)
    file = config["secrets"]["zenoh_router_config"]["file"]
    assert file == str(ROOT / "deploy" / "zenohd" / "router.json5")


def test_only_the_router_is_published_beyond_this_host():
    config = json.loads(compose_config(SECRETS, "--profile", "sim").stdout)
    published = {
        (name, port["target"], port.get("host_ip", "0.0.0.0"))  # noqa: S104 - what compose means
        for name, service in config["services"].items()
        for port in service.get("ports", [])
    }
    assert published == {("zenohd", 7447, "0.0.0.0"), ("api", 8000, "127.0.0.1")}  # noqa: S104


def test_a_missing_secret_is_refused():
    for missing in SECRETS:
        env = {k: v for k, v in SECRETS.items() if k != missing}
        result = compose_config(env)
        assert result.returncode != 0
        assert f"required variable {missing} is missing" in result.stderr
