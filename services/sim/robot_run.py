"""The body of ``cprim sim robot`` (imported lazily by :mod:`services.sim.cli`).

A peg scene (:data:`~services.sim.peg_scenes.PEG_SCENES`) runs the peg robot
(:class:`~services.sim.robot_peg.PegRobot`: 6-D state, commands of either version, its
teaching a replay of ``cprim sim demonstrate``'s demonstrations), any other the 3-D
:class:`~services.sim.robot.SimRobot`. Validates the options into the
robot's models (a bad value is a one-line :class:`~services.errors.ServiceError`, exit
status 2), opens the robot on the bus, prints
one line when it is ready and one per demonstration taught (stdout, flushed: the end reason,
the duration from the start to the stop event, the distance from the goal, for a peg the tilt
at the start and at the end of the stroke), and runs the
loop on the main thread until SIGINT or SIGTERM (or the end of teaching with
``--exit-after-teach``), then undeclares everything and closes the session.
"""

from __future__ import annotations

import logging
import math
import signal
import sys
from types import FrameType
from typing import Any, cast

from cprim.services.robotbus.security import load_security
from cprim.services.robotbus.session import Mode
from cprim.services.sim.params import (
    CellParams,
    RobotParams,
    SensorParams,
    choose_teacher,
    make_params,
)
from cprim.services.sim.peg_scenes import PEG_SCENES
from cprim.services.sim.robot import SimRobot
from cprim.services.sim.robot_peg import PegRobot
from cprim.services.sim.robot_peg_teach import PegTaughtDemonstration
from cprim.services.sim.robot_teach import TaughtDemonstration


def _say(line: str) -> None:
    print(line, flush=True)


def _taught_line(taught: TaughtDemonstration) -> str:
    line = (
        f"demonstration {taught.index + 1}/{taught.count} ({taught.label}): {taught.end} "
        f"after {taught.duration_s:.2f} s"
    )
    if not math.isnan(taught.distance_to_goal_m):
        line += f", {1e3 * taught.distance_to_goal_m:.1f} mm from the goal"
    if isinstance(taught, PegTaughtDemonstration):
        line += f", tilt {taught.start_tilt_deg:.1f} -> {taught.end_tilt_deg:.1f} deg"
    return line


def run_robot(
    *,
    robot: str,
    scene: str,
    teacher_name: str,
    mode: str,
    listen: list[str],
    connect: list[str],
    robot_values: dict[str, Any],
    cell_values: dict[str, Any],
    sensor_values: dict[str, Any],
    credentials: dict[str, Any] | None = None,
) -> None:
    """``cprim sim robot``: run the simulated robot until a signal (or the end of teaching).

    Raises
    ------
    ServiceError
        On bad input: a robot name, endpoint, scene or parameter, credentials (``credentials``:
    the ``--zenoh-*`` flags, over ``CPRIM_ZENOH_*``), an endpoint in use, credentials
    refused.
    """
    logging.basicConfig(
        level=logging.INFO, stream=sys.stderr, format="%(asctime)s %(levelname)s %(message)s"
    )
    params = make_params(RobotParams, robot_values, "robot parameter")
    cell = make_params(CellParams, cell_values, "cell parameter")
    teacher, drawn_sensor = choose_teacher(teacher_name, {}, sensor_values)
    sensor = drawn_sensor or make_params(SensorParams, sensor_values, "sensor parameter")
    security = load_security(**(credentials or {}))
    bus_mode = cast("Mode", mode)  # checked by SimRobot
    sim: SimRobot | PegRobot
    if scene in PEG_SCENES:
        sim = PegRobot(
            robot,
            scene,
            params=params,
            cell_params=cell,
            sensor=sensor,
            mode=bus_mode,
            listen=listen,
            connect=connect,
            security=security,
            teacher=teacher,
            on_taught=lambda taught: _say(_taught_line(taught)),
        )
    else:
        sim = SimRobot(
            robot,
            scene,
            params=params,
            cell_params=cell,
            sensor=sensor,
            teacher=teacher,
            mode=bus_mode,
            listen=listen,
            connect=connect,
            security=security,
            on_taught=lambda taught: _say(_taught_line(taught)),
        )

    def stop(_signum: int, _frame: FrameType | None) -> None:
        sim.request_stop()

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        sim.open()
        where = f"listening on {', '.join(listen) or 'nothing'}" if bus_mode == "peer" else ""
        if connect:
            where += f"{', ' if where else ''}connecting to {', '.join(connect)}"
        if security.enabled:
            where += f" ({security.describe()})"
        _say(f"cprim sim robot: {sim.robot} on scene {scene}, {where}")
        if params.teach:
            _say(
                f"teaching {params.teach} demonstration(s), label "
                f"{params.label or scene}, at {params.real_time_factor:g}x real time"
            )
        sim.run()
    finally:
        sim.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    _say(f"cprim sim robot: {sim.robot} stopped")


__all__ = ["run_robot"]
