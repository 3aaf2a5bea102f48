"""The install is locked: caps on the majors, one Zenoh version, one uv version.

``make lock-check`` (part of ``make test``) checks that uv.lock satisfies pyproject.toml;
these tests check that the files which name versions by hand agree with it.
"""

import importlib.metadata
import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[1]


def project_requirements() -> dict[str, Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    every = [*project["dependencies"], *project["optional-dependencies"]["dev"]]
    return {(req := Requirement(line)).name: req for line in every}


def locked_versions() -> dict[str, set[str]]:
    versions: dict[str, set[str]] = {}
    for package in tomllib.loads((ROOT / "uv.lock").read_text())["package"]:
        versions.setdefault(package["name"], set()).add(package["version"])
    return versions


def test_the_majors_that_break_apis_are_capped():
    requirements = project_requirements()
    for name in ("mujoco", "eclipse-zenoh", "numpy", "rosbags"):
        operators = {spec.operator for spec in requirements[name].specifier}
        assert operators & {"<", "=="}, f"{name} has no upper bound: {requirements[name]}"


def test_the_zenoh_router_and_the_python_binding_are_one_version():
    compose = (ROOT / "docker-compose.yml").read_text()
    router = re.findall(r"image:\s*eclipse/zenoh:(\S+)", compose)
    pinned = [spec.version for spec in project_requirements()["eclipse-zenoh"].specifier]
    assert router == pinned, (router, pinned)
    assert locked_versions()["eclipse-zenoh"] == set(pinned)
    assert importlib.metadata.version("eclipse-zenoh") == pinned[0]


def test_the_lock_pins_what_is_installed():
    locked = locked_versions()
    for name in ("mujoco", "numpy", "rosbags", "fastapi", "pydantic"):
        assert importlib.metadata.version(name) in locked[name], name


def test_make_and_docker_install_the_same_uv():
    make = re.findall(r"^UV_VERSION := (\S+)$", (ROOT / "Makefile").read_text(), re.M)
    docker = re.findall(r"^ARG UV_VERSION=(\S+)$", (ROOT / "Dockerfile").read_text(), re.M)
    assert make == docker, (make, docker)
    assert len(make) == 1
    assert importlib.metadata.version("uv") == make[0]
