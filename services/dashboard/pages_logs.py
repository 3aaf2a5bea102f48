"""Dashboard pages of the recorded logs: the home page, a robot's logs, a log.

- ``/ui/``: the robots that have logs (how many, the newest) and the primitives (with
  ``primitives:read``);
- ``/ui/robots/{robot}``: the robot's newest logs (:data:`MAX_LOGS`), each with its status,
  length, messages, teach events and the segments stored for it;
- ``/ui/logs/{id}``: a log's topics and counts, its teach events, and its segments: a
  fragment (``/ui/logs/{id}/segments``) that htmx loads after the page, since the first
  look cuts the log (as ``GET /logs/{id}/segments`` does) and may take a moment.

Everything is read through the registry (:mod:`services.registry`), as the API's routes
read it; nothing is asked over HTTP.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass
from datetime import datetime

from fastapi import APIRouter, Request, Response

from cprim.schemas.api import ID_PATTERN
from cprim.schemas.robot import ROBOT_NAME_PATTERN
from cprim.services.api.state import app_state
from cprim.services.dashboard.render import PageRoute, dashboard
from cprim.services.dashboard.session import viewer
from cprim.services.registry.catalog import LogRecord
from cprim.services.registry.errors import LogNotFoundError, RegistryNotFoundError
from cprim.services.registry.segments import ensure_segments, stored_segments
from cprim.services.registry.versions import list_primitives

#: A robot page lists at most this many logs, newest first.
MAX_LOGS = 200
#: The home page lists at most this many primitives.
MAX_PRIMITIVES = 1000
_ID = re.compile(ID_PATTERN)
_ROBOT = re.compile(ROBOT_NAME_PATTERN)

router = APIRouter(route_class=PageRoute, include_in_schema=False)


@dataclass(frozen=True)
class RobotRow:
    """A robot on the home page: its logs' count, statuses and newest log."""

    name: str
    n_logs: int
    statuses: dict[str, int]
    newest: datetime


def robot_rows(logs: list[LogRecord]) -> list[RobotRow]:
    """One :class:`RobotRow` per robot of ``logs``, in name order."""
    by_robot: dict[str, list[LogRecord]] = {}
    for log in logs:
        by_robot.setdefault(log.robot, []).append(log)
    return [
        RobotRow(
            name=name,
            n_logs=len(group),
            statuses=dict(sorted(Counter(log.status for log in group).items())),
            newest=max(log.created_at for log in group),
        )
        for name, group in sorted(by_robot.items())
    ]


def _log(request: Request, log_id: str) -> LogRecord:
    if not _ID.match(log_id):
        raise RegistryNotFoundError(f"no log {log_id!r}", field="log_id")
    try:
        return app_state(request).catalog.get(log_id)
    except LogNotFoundError:
        raise RegistryNotFoundError(f"no log {log_id!r}", field="log_id") from None


@router.get("/ui")
@router.get("/ui/")
def home(request: Request) -> Response:
    principal = viewer(request, "primitives:read", "logs:read")
    state = app_state(request)
    robots = robot_rows(state.catalog.list()) if "logs:read" in principal.granted else None
    primitives = None
    if "primitives:read" in principal.granted:
        primitives = list_primitives(state.database, MAX_PRIMITIVES)
    return dashboard(request).page(request, "home.html", robots=robots, primitives=primitives)


@router.get("/ui/robots/{robot:path}")
def robot_page(request: Request, robot: str) -> Response:
    viewer(request, "logs:read")
    if len(robot) > 255 or not _ROBOT.match(robot):
        raise RegistryNotFoundError(f"no robot {robot!r}", field="robot")
    state = app_state(request)
    logs = state.catalog.list(robot=robot)
    if not logs:
        raise RegistryNotFoundError(f"no logs of robot {robot!r}", field="robot")
    newest = sorted(logs, key=lambda log: log.created_at, reverse=True)[:MAX_LOGS]
    rows = [
        {
            "log": log,
            "events": Counter(e.event for e in state.catalog.teach_events(log.id)),
            "n_segments": len(stored_segments(state.database, log.id)),
            "n_messages": sum(log.message_counts.values()),
        }
        for log in newest
    ]
    return dashboard(request).page(
        request, "robot.html", robot=robot, rows=rows, n_logs=len(logs), max_logs=MAX_LOGS
    )


@router.get("/ui/logs/{log_id}")
def log_page(request: Request, log_id: str) -> Response:
    viewer(request, "logs:read")
    log = _log(request, log_id)
    events = app_state(request).catalog.teach_events(log.id)
    return dashboard(request).page(request, "log.html", log=log, events=events)


@router.get("/ui/logs/{log_id}/segments")
def segments_fragment(request: Request, log_id: str) -> Response:
    from cprim.pipeline.errors import PipelineError  # noqa: PLC0415 - the learning stack, lazily

    viewer(request, "logs:read")
    log = _log(request, log_id)
    state = app_state(request)
    problem = None
    segments = []
    try:
        segments = ensure_segments(state.database, log.id, log.path, state.decode_limits)
    except PipelineError as exc:
        problem = " ".join(str(exc).replace(log.path, f"log {log.id}").split())
    return dashboard(request).page(
        request, "segments.html", log=log, segments=segments, problem=problem
    )


__all__ = ["MAX_LOGS", "RobotRow", "robot_rows", "router"]
