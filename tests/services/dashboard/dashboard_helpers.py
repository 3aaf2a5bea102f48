"""Helpers of the dashboard tests (imported by name: the conftest puts this folder on sys.path)."""

import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import httpx
from harness.launch import ServerProcess

ADMIN_TOKEN = "dashboard-admin-" + uuid.uuid4().hex
ADMIN = {"Authorization": f"Bearer {ADMIN_TOKEN}"}


@dataclass(frozen=True)
class Taught:
    """A robot's two teaching sessions, uploaded: log ids and their segment ids."""

    robot: str
    log_ids: list[str]
    segment_ids: list[str]


@dataclass(frozen=True)
class Learned:
    """A primitive learned from :class:`Taught`'s segments, and the run reported on it."""

    name: str
    record: dict
    report: dict


def unique(prefix: str) -> str:
    return f"{prefix}-{uuid.uuid4().hex[:8]}"


def learn(api: httpx.Client, name: str, segment_ids: list[str]) -> dict:
    """``POST /primitives?wait`` from segments; the version's record."""
    answer = api.post(
        "/primitives",
        params={"wait": 120},
        json={"name": name, "demonstrations": [{"segment_id": s} for s in segment_ids]},
    )
    assert answer.status_code == 201, answer.text
    return answer.json()


def make_token(api: httpx.Client, *scopes: str) -> tuple[str, str]:
    """A new token with ``scopes``: (its id, the token)."""
    answer = api.post("/tokens", json={"scopes": list(scopes), "label": "dashboard test"})
    assert answer.status_code == 201, answer.text
    return answer.json()["id"], answer.json()["token"]


@contextmanager
def sign_in(server: ServerProcess, token: str) -> Iterator[httpx.Client]:
    """A client that signed in through the login form (it holds the cookie)."""
    with httpx.Client(base_url=server.url, timeout=60.0) as client:
        answer = client.post("/ui/login", data={"token": token, "next": "/ui/"})
        assert answer.status_code == 303, answer.text
        yield client
