"""docs/recipes.md: the loopback multi-robot recipe, started as written.

The block marked ``recipe: loopback-robots`` is read from the page; each ``cprim`` command
in it runs as a child process (real ``cprim serve``, a real ingest and two real simulated
robots on loopback Zenoh), with free ports in place of the recipe's 7447-7449 and 8000 and
a scratch data directory for ``data``, and ``--teacher precise`` added to the teaching
robots (the recipe is about the wiring; the default person-like teacher is slower, 1-5 cm/s
with pauses, approach and lift-off). Both robots' demonstrations must reach the one
catalog the API serves: two closed logs per robot, with its teach events' label.
"""

from __future__ import annotations

import re
import secrets
import shlex

import httpx
from harness.launch import STARTUP_TIMEOUT_S
from helpers import ROOT, wait_until

from cprim.services.demo.processes import ChildProcess, free_port

MARKER = "<!-- recipe: loopback-robots -->"
_BLOCK = re.compile(re.escape(MARKER) + r"\s*\n```sh\n(.*?)\n```", re.DOTALL)
RECIPE_PORTS = (7447, 7448, 7449, 8000)


def recipe_commands() -> list[list[str]]:
    """The recipe's ``cprim`` commands, as argument lists (without ``cprim`` and ``&``)."""
    (block,) = _BLOCK.findall((ROOT / "docs" / "recipes.md").read_text(encoding="utf-8"))
    commands = []
    for line in block.splitlines():
        words = shlex.split(line.removesuffix("&"))
        if words and words[0] == "cprim":
            commands.append(words[1:])
    return commands


def test_the_recipe_names_its_endpoints_on_loopback():
    commands = recipe_commands()
    assert [c[:2] for c in commands] == [
        ["serve", "--data-dir"],
        ["ingest", "--data-dir"],
        ["sim", "robot"],
        ["sim", "robot"],
    ]
    endpoints = [w for c in commands for w in c if w.startswith("tcp/")]
    assert endpoints
    assert all(w.startswith("tcp/127.0.0.1:") for w in endpoints)
    listening = [c[c.index("--listen") + 1] for c in commands if "--listen" in c]
    assert len(set(listening)) == len(listening) == 3  # the ingest and each robot: its own


def _localised(words: list[str], ports: dict[int, int], data: str) -> list[str]:
    text = shlex.join(words)
    for old, new in ports.items():
        text = re.sub(rf"(?<=[:\s]){old}\b", str(new), text)
    localised = [data if w == "data" else w for w in shlex.split(text)]
    if localised[:2] == ["sim", "robot"] and "--teach" in localised:
        localised += ["--teacher", "precise"]  # the fixed, fast teacher (module docstring)
    return localised


def _up(child: ChildProcess, url: str) -> bool:
    """The API answers ``/readyz``; an ingest says it is recording."""
    if child.args[0] == "ingest":
        return "recording" in child.output()
    try:
        return httpx.get(f"{url}/readyz", timeout=2.0).status_code == 200
    except httpx.HTTPError:
        return False


def _closed_logs(url: str, token: str, robot: str) -> list[dict]:
    try:
        answer = httpx.get(
            f"{url}/logs",
            params={"robot": robot, "status": "closed"},
            headers={"Authorization": f"Bearer {token}"},
            timeout=10.0,
        )
    except httpx.HTTPError:
        return []
    return answer.json()["logs"] if answer.status_code == 200 else []


def test_two_robots_one_ingest_and_the_api_on_loopback(tmp_path):
    ports = {port: free_port() for port in RECIPE_PORTS}
    data = tmp_path / "data"
    token = secrets.token_hex(24)
    env = {"CPRIM_ADMIN_TOKEN": token}
    children = []
    url = f"http://127.0.0.1:{ports[8000]}"
    try:
        for index, words in enumerate(recipe_commands()):
            args = _localised(words, ports, str(data))
            child = ChildProcess(args, tmp_path / "logs" / f"{index}-{args[0]}.log", env)
            child.spawn()
            children.append(child)
            # As in a terminal: the next command once this one is up (the robots connect
            # to a running ingest; their teach events wait for its subscription).
            if args[0] in {"serve", "ingest"}:
                wait_until(
                    lambda c=child: _up(c, url) or c.process.poll() is not None,
                    STARTUP_TIMEOUT_S,
                    f"{args[0]} started",
                )
                assert child.process.poll() is None, child.output()
        for robot, label in (("robot_7", "funnel"), ("robot_8", "groove")):
            logs = wait_until(
                lambda r=robot: (
                    len(_closed_logs(url, token, r)) >= 2 and _closed_logs(url, token, r)
                ),
                STARTUP_TIMEOUT_S,
                f"two closed logs of {robot}",
            )
            assert {log["robot"] for log in logs} == {robot}
            answer = httpx.get(
                f"{url}/logs/{logs[0]['id']}/segments",
                headers={"Authorization": f"Bearer {token}"},
                timeout=30.0,
            )
            assert answer.status_code == 200, answer.text
            assert label in {segment["label"] for segment in answer.json()["segments"]}
        for robot_child in children[2:]:  # the teaching robots exit after their lessons
            assert robot_child.process.wait(STARTUP_TIMEOUT_S) == 0, robot_child.output()
    finally:
        for child in reversed(children):
            child.stop()
