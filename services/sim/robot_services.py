"""The simulated robot's own services: ``<robot>/sim/reset`` and ``<robot>/sim/status``.

Zenoh queryables (a real robot has none). Both answer one JSON object (UTF-8); an error is a
``reply_err`` carrying one line of JSON ``{"error": "<field>: <what is wrong>", "field":
"<field>"}`` (``field`` is absent when no single field is at fault, e.g. a refusal).

``reset`` — query payload, exactly one of::

    {"start_m": [x, y, z]}                                   a tool centre on the surfaces
    {"random": {"count": N, "seed": S, "index": i}}          start i of
                                                             scene.random_starts_m(N, rng(S))

optionally with ``"scene": "<name>"`` to swap the workpiece first (the start is then of the
new scene). The tool is put at rest there with no command (idle). Reply ``{"scene",
"position_m", "stamp_ns"}``: the scene now, the tool centre (m, base frame) and the robot-
clock stamp of the reset (the first state sample at the new place carries it). Refused while
the simulated teacher demonstrates.

``status`` — payload ignored. Reply: ``robot``, ``scene``, ``mode`` (idle, teaching,
impedance, hold), ``position_m`` and ``velocity_m_s`` (true, noise-free; m, m/s, base frame),
``force_command_n`` (the force the controller applied at the last step, N),
``distance_to_goal_m`` (``null`` without a goal), ``stamp_ns`` (robot clock), ``commands``
(accepted), ``rejected`` ({kind: count}), ``timeouts`` (command timeouts), ``faults``
(physics divergences recovered), ``taught`` (demonstrations finished), ``lag_s`` (how far
the loop is behind its real-time schedule, wall seconds) and ``command_age_ms``: ``{"count",
"p50", "p90", "p99", "max"}``, the age of the IMPEDANCE commands when the loop took them up
(robot clock at take-up minus the command's stamp, i.e. the stamp of the pose it answers: the
closed-loop delay pose -> executor -> command -> robot), milliseconds of robot time,
nearest-rank percentiles and the maximum over the last 10 000 since the last ``reset``
(``count``: all of them since then; the others ``null`` when there is none). A command is
taken up at the start of a sample period, so an age is a whole number of periods (0: it
came before the period after its pose began); superseded commands and HOLD are not counted.
``command_versions``: the command versions the robot follows (``[1]``; the peg robot,
:mod:`services.sim.robot_peg`, ``[1, 2]`` and its own reset and status keys).

Query handlers run on Zenoh's threads: parsing, building a new scene and compiling its cell
happen there, but the reset and the status are done by the physics loop between two sample
periods (:class:`LoopRequest`), so MuJoCo's data is only touched from one thread.
"""

from __future__ import annotations

import json
import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Annotated, Any, Protocol

import numpy as np
import zenoh
from pydantic import BaseModel, ConfigDict, Field, Strict, StrictInt, ValidationError

from cprim.schemas.arrays import FloatArray
from cprim.services.errors import ServiceError
from cprim.services.robotbus import keys
from cprim.services.sim.cell import Cell
from cprim.services.sim.errors import RequestError
from cprim.services.sim.params import CellParams
from cprim.services.sim.scene import Scene
from cprim.services.sim.scenes import build_scene

logger = logging.getLogger("cprim.sim.robot")

#: A query handler waits this long for the physics loop, seconds (wall clock).
REQUEST_TIMEOUT_S = 2.0
#: Largest ``random.count`` of a reset.
MAX_RANDOM_COUNT = 100_000

_Coordinate = Annotated[float, Strict(), Field(allow_inf_nan=False)]


class _RandomStart(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    count: StrictInt = Field(ge=1, le=MAX_RANDOM_COUNT)
    seed: StrictInt = Field(ge=0)
    index: StrictInt = Field(ge=0)


class _ResetBody(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    start_m: tuple[_Coordinate, _Coordinate, _Coordinate] | None = None
    random: _RandomStart | None = None
    scene: str | None = None


@dataclass(frozen=True)
class ResetTarget:
    """Where a reset puts the tool.

    Attributes
    ----------
    scene
        The scene after the reset.
    cell
        A new cell of ``scene`` if the scene changes, else ``None``.
    start_m
        Shape (3,): the tool centre, touching ``scene``, metres, base frame.
    """

    scene: Scene
    cell: Cell | None
    start_m: FloatArray


def _location(loc: tuple[int | str, ...]) -> tuple[str, str]:
    field = ".".join(str(part) for part in loc if isinstance(part, str)) or "payload"
    path = "".join(f"[{part}]" if isinstance(part, int) else f".{part}" for part in loc)
    return field, path.lstrip(".") or "payload"


def parse_reset(payload: bytes | None, scene: Scene, params: CellParams) -> ResetTarget:
    """Check a reset payload against the current scene (or the one it names).

    Parameters
    ----------
    payload
        The query payload (JSON).
    scene
        The robot's scene now.
    params
        The cell parameters (a new scene's cell is compiled with them).

    Raises
    ------
    RequestError
        Naming the field: not JSON, an unknown key, not exactly one of ``start_m`` and
        ``random``, a bad number, an index out of range, an unknown scene, a start that does
        not touch the surfaces.
    """
    if not payload:
        raise RequestError(
            'payload: empty; expected {"start_m": [x, y, z]} or '
            '{"random": {"count": N, "seed": S, "index": i}}',
            "payload",
        )
    try:
        body = _ResetBody.model_validate_json(payload)
    except ValidationError as exc:
        error = exc.errors()[0]
        field, path = _location(tuple(error["loc"]))
        raise RequestError(f"{path}: {error['msg']}", field) from None
    if (body.start_m is None) == (body.random is None):
        raise RequestError("start_m, random: give exactly one of them", "start_m")
    if body.random is not None and body.random.index >= body.random.count:
        raise RequestError(
            f"random.index: {body.random.index} is not below random.count {body.random.count}",
            "random.index",
        )
    new_scene = None
    if body.scene is not None and body.scene != scene.name:
        try:
            new_scene = build_scene(body.scene, params.tool_radius_m)
        except ServiceError as exc:
            raise RequestError(f"scene: {exc}", "scene") from None
    target_scene = new_scene or scene
    try:
        if body.random is not None:
            # The i-th random start depends only on the first i + 1 draws: the same point
            # as start i of random_starts_m(count, rng), without computing the rest.
            rng = np.random.default_rng(body.random.seed)
            start = target_scene.random_starts_m(body.random.index + 1, rng)[body.random.index]
        else:
            assert body.start_m is not None
            start = target_scene.check_tool_centre(body.start_m)
    except ServiceError as exc:
        field = "random" if body.random is not None else "start_m"
        raise RequestError(f"{field}: {exc}", field) from None
    cell = None if new_scene is None else Cell(new_scene, params)
    return ResetTarget(target_scene, cell, start)


class LoopRequest:
    """An action that the physics loop runs between two periods, for a query handler.

    Parameters
    ----------
    action
        Runs on the loop's thread; returns the reply body or raises
        :class:`RequestError`.
    """

    def __init__(self, action: Callable[[], dict[str, Any]]) -> None:
        self._action = action
        self._lock = threading.Lock()
        self._state = "pending"
        self._done = threading.Event()
        self.result: dict[str, Any] | None = None
        self.error: RequestError | None = None

    def execute(self) -> None:
        """Run the action (the loop's thread), unless the handler gave up waiting."""
        with self._lock:
            if self._state != "pending":
                return
            self._state = "running"
        try:
            self.result = self._action()
        except RequestError as exc:
            self.error = exc
        finally:
            self._done.set()

    def abandon(self, why: str) -> None:
        """Answer with an error without running (the loop is stopping)."""
        with self._lock:
            if self._state != "pending":
                return
            self._state = "abandoned"
        self.error = RequestError(why)
        self._done.set()

    def wait(self, timeout_s: float) -> dict[str, Any]:
        """The reply body once the loop ran the action (a query handler's thread).

        Raises
        ------
        RequestError
            The action's refusal, or a timeout if the loop did not take it up in time.
        """
        if not self._done.wait(timeout_s):
            with self._lock:
                if self._state == "pending":
                    self._state = "abandoned"
                    raise RequestError(
                        f"the robot's loop did not answer within {timeout_s:g} s"
                    ) from None
            self._done.wait()
        if self.error is not None:
            raise self.error
        assert self.result is not None
        return self.result


class ServedRobot(Protocol):
    """What the services need of a robot.

    :class:`services.sim.robot.SimRobot`, and the peg robot
    :class:`services.sim.robot_peg.PegRobot`, whose reset targets are its own.
    """

    robot: str

    def parse_reset(self, payload: bytes | None) -> Any:
        """Check a reset payload (a Zenoh thread); the target, or :class:`RequestError`."""

    def is_teaching(self) -> bool:
        """Whether the simulated teacher holds the tool."""

    def post(self, request: LoopRequest) -> None:
        """Hand a request to the physics loop."""

    def reset_in_loop(self, target: Any) -> dict[str, Any]:
        """Do a reset (loop thread); the reply body, or :class:`RequestError`."""

    def status_in_loop(self) -> dict[str, Any]:
        """The status body (loop thread)."""


def teaching_refusal() -> RequestError:
    """The refusal of a reset while the simulated teacher demonstrates."""
    return RequestError(
        "reset refused: the robot is teaching (the simulated teacher holds the tool)"
    )


class RobotServices:
    """The ``reset`` and ``status`` queryables of one robot.

    Parameters
    ----------
    session
        The open session.
    robot
        The robot the queries act on.
    """

    def __init__(self, session: zenoh.Session, robot: ServedRobot) -> None:
        self._robot = robot
        self.reset_key = keys.reset_key(robot.robot)
        self.status_key = keys.status_key(robot.robot)
        self._queryables = [
            session.declare_queryable(self.reset_key, self._on_reset),
            session.declare_queryable(self.status_key, self._on_status),
        ]

    def _in_loop(self, action: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        request = LoopRequest(action)
        self._robot.post(request)
        return request.wait(REQUEST_TIMEOUT_S)

    def _on_reset(self, query: zenoh.Query) -> None:
        robot = self._robot
        try:
            payload = None if query.payload is None else query.payload.to_bytes()
            if robot.is_teaching():
                raise teaching_refusal()
            target = robot.parse_reset(payload)
            body = self._in_loop(lambda: robot.reset_in_loop(target))
        except RequestError as exc:
            logger.info("sim robot: reset refused: %s", exc)
            query.reply_err(exc.payload())
            return
        except Exception as exc:  # a Zenoh thread: answer, never raise
            logger.exception("sim robot: reset failed")
            query.reply_err(RequestError(f"internal error: {type(exc).__name__}").payload())
            return
        query.reply(self.reset_key, json.dumps(body).encode())

    def _on_status(self, query: zenoh.Query) -> None:
        try:
            body = self._in_loop(self._robot.status_in_loop)
        except RequestError as exc:
            query.reply_err(exc.payload())
            return
        except Exception as exc:  # a Zenoh thread: answer, never raise
            logger.exception("sim robot: status failed")
            query.reply_err(RequestError(f"internal error: {type(exc).__name__}").payload())
            return
        query.reply(self.status_key, json.dumps(body).encode())

    def undeclare(self) -> None:
        """Stop answering."""
        for queryable in self._queryables:
            queryable.undeclare()  # type: ignore[no-untyped-call]
        self._queryables = []


__all__ = [
    "MAX_RANDOM_COUNT",
    "REQUEST_TIMEOUT_S",
    "LoopRequest",
    "RequestError",
    "ResetTarget",
    "RobotServices",
    "ServedRobot",
    "parse_reset",
    "teaching_refusal",
]
