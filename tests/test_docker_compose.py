"""docker-compose.yml validates with Docker Compose v2 (``config`` needs no engine).

The binary is the official Compose v2 that the ``compose-go`` package ships (called
directly: the package's ``docker-compose`` wrapper script drops the exit status);
``docker compose config`` runs the same code.
"""

import json
import os
import subprocess
from pathlib import Path

import compose

ROOT = Path(__file__).resolve().parents[1]
COMPOSE = str(Path(compose.__file__).parent / "docker-compose")
SECRETS = {
    "POSTGRES_PASSWORD": "pw",
    "CPRIM_ADMIN_TOKEN": "admin-token",
    "CPRIM_FLEET_SECRETS": "/srv/fleet",
}
#: The Zenoh role of each client of the router (deploy/zenohd/router.json5's users).
ROLES = {"ingest-a": "ingest", "ingest-b": "ingest", "robot-a1": "robot", "robot-b1": "robot"}


def compose_config(env: dict[str, str], *flags: str) -> subprocess.CompletedProcess[str]:
    clean = {k: v for k, v in os.environ.items() if k not in SECRETS}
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


def test_the_router_is_secured_and_every_client_has_its_roles_credentials():
    config = json.loads(compose_config(SECRETS, "--profile", "sim").stdout)
    router = config["services"]["zenohd"]
    assert router["command"] == ["-c", "/etc/zenoh/router.json5"]
    (mount,) = router["volumes"]
    assert mount["source"] == str(ROOT / "deploy" / "zenohd" / "router.json5")
    assert (mount["target"], mount["read_only"]) == ("/etc/zenoh/router.json5", True)
    assert "--rest-http-port" not in router["command"]
    router_secrets = {s["source"] for s in router["secrets"]}
    assert router_secrets == {"zenoh_users", "zenoh_ca", "zenoh_router_cert", "zenoh_router_key"}
    assert config["secrets"]["zenoh_users"]["file"] == "/srv/fleet/users.txt"
    for name, role in ROLES.items():
        service = config["services"][name]
        environment = service["environment"]
        assert environment["CPRIM_ZENOH_USER"] == role
        assert environment["CPRIM_ZENOH_TLS_ROOT_CA"] == "/run/secrets/zenoh_ca"
        password = f"zenoh_{role}_password"
        assert environment["CPRIM_ZENOH_PASSWORD_FILE"] == f"/run/secrets/{password}"
        assert {s["source"] for s in service["secrets"]} == {password, "zenoh_ca"}
        assert config["secrets"][password]["file"] == f"/srv/fleet/{role}.password"
        connect = [arg for arg in service["command"] if arg.startswith("--connect=")]
        assert connect == ["--connect=tls/zenohd:7447"], name


def test_a_missing_secret_is_refused():
    for missing in SECRETS:
        env = {k: v for k, v in SECRETS.items() if k != missing}
        result = compose_config(env)
        assert result.returncode != 0
        assert f"required variable {missing} is missing" in result.stderr
