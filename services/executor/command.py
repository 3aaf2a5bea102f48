"""The body of ``cprim execute`` (imported lazily by :mod:`services.executor.cli`).

Order of work: validate every flag and setting (one line on bad input, exit 2); pull the
version (or read ``--record``) and validate it; only then connect and move. Each run's
result is kept as it comes, so that if a later start fails (a refused reset, the robot
gone), the runs that happened are still printed and reported before the error line.
SIGINT ends the current run (``interrupted``: HOLD on a robot), skips the rest, reports,
and exits 130; a second SIGINT aborts at once.

A version-2 record with a rotational part runs on a robot over Zenoh with the 6-D law
(:mod:`services.executor.zenoh6d`); its table adds the angle to the goal and the peak
torque, its JSON rows ``angle_to_goal_deg`` and ``peak_torque_nm``. ``--backend sim``
(the 3-D cell) refuses it in one line.

Output: a rich table, one row per run, and a summary line (``k/N runs successful``, the
version and whether it was pulled or cached, what became of the reports); with ``--json``
one JSON object per run on stdout and the summary on stderr.
"""

from __future__ import annotations

import json
import math
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

import numpy as np
from pydantic import ValidationError
from rich.console import Console
from rich.table import Table

from cprim.schemas.arrays import FloatArray
from cprim.services.cli_errors import one_line_errors, parse_point
from cprim.services.errors import InvalidArgumentError, ServiceError, UnknownSceneError
from cprim.services.executor.backend import CellBackend
from cprim.services.executor.control import ControllerOptions
from cprim.services.executor.pull import PulledPrimitive, load_local, pull
from cprim.services.executor.refs import parse_ref
from cprim.services.executor.reports import Delivery, post_reports
from cprim.services.executor.run import RunResult, StopSignal, reports_of, run_local, run_zenoh
from cprim.services.executor.settings import ExecutorSettings, load_executor_settings
from cprim.services.executor.zenoh6d import DEFAULT_INERTIA_KG_M2
from cprim.services.robotbus.keys import check_robot
from cprim.services.robotbus.security import BusSecurity, load_security
from cprim.services.robotbus.session import Mode, check_endpoints

#: Opens the simulated cell of a scene for ``--backend sim`` (:func:`execute_command`).
OpenCell = Callable[[str], CellBackend]
_FLAGS = {
    "max_force_n": "--max-force-n",
    "workspace_min_m": "--workspace-min",
    "workspace_max_m": "--workspace-max",
    "stale_s": "--stale-ms",
}
#: Exit status after SIGINT.
INTERRUPTED_STATUS = 130


@dataclass(frozen=True)
class ExecuteRequest:
    """The parsed flags of ``cprim execute`` (see :mod:`services.executor.cli`)."""

    ref: str | None
    api: str | None
    token: str | None
    cache_dir: Path | None
    api_timeout_s: float | None
    record: Path | None
    backend: str
    robot: str
    connect: list[str]
    listen: list[str]
    mode: str
    scene: str | None
    starts: int | None
    seed: int
    start: list[str]
    mass_kg: float
    max_force_n: float | None
    workspace_min: str
    workspace_max: str
    stale_ms: float
    state_timeout_s: float
    as_json: bool
    #: ``--inertia-kg-m2``: the tool's rotational inertia about the reference point (6-D).
    inertia_kg_m2: float = DEFAULT_INERTIA_KG_M2
    #: ``--zenoh-*`` flags (:func:`services.robotbus.security.load_security` keywords).
    credentials: dict[str, Any] = field(default_factory=dict)


def controller_options(request: ExecuteRequest) -> ControllerOptions:
    """The executor's safety options from the flags (one line naming the flag if bad)."""
    lo = parse_point(request.workspace_min, "--workspace-min")
    hi = parse_point(request.workspace_max, "--workspace-max")
    try:
        return ControllerOptions(
            max_force_n=request.max_force_n,
            workspace_min_m=(float(lo[0]), float(lo[1]), float(lo[2])),
            workspace_max_m=(float(hi[0]), float(hi[1]), float(hi[2])),
            stale_s=request.stale_ms / 1000.0,
        )
    except ValidationError as exc:
        error = exc.errors()[0]
        name = str(error["loc"][0]) if error["loc"] else ""
        flag = _FLAGS.get(name, "--workspace-min/--workspace-max")
        message = str(error["msg"]).removeprefix("Value error, ")
        raise InvalidArgumentError(f"{flag}: {message}") from None


def _check(
    request: ExecuteRequest, settings: ExecutorSettings, open_cell: OpenCell
) -> CellBackend | None:
    """Validate the flags; with ``--backend sim``, open the cell (its scene is a flag)."""
    if request.backend not in ("zenoh", "sim"):
        raise InvalidArgumentError(f"--backend {request.backend!r}: expected zenoh or sim")
    if (request.ref is None) == (request.record is None):
        both = ", not both" if request.ref is not None else ""
        raise InvalidArgumentError(
            f"give a primitive reference (NAME, NAME@ALIAS or NAME/VERSION) or --record FILE{both}"
        )
    if request.ref is not None and settings.api_url is None:
        raise InvalidArgumentError(
            f"no API to pull {request.ref} from: give --api URL or CPRIM_API_URL"
        )
    if request.backend == "sim" and request.scene is None:
        raise InvalidArgumentError("--backend sim needs --scene NAME (see cprim sim scenes)")
    cell = None
    if request.scene is not None and request.backend == "sim":
        try:
            cell = open_cell(request.scene)
        except UnknownSceneError as exc:
            raise InvalidArgumentError(f"--scene {request.scene!r}: {exc}") from None
    if request.start and request.starts is not None:
        raise InvalidArgumentError("give --starts N or --start X,Y,Z (repeatable), not both")
    if request.mode not in ("peer", "client"):
        raise InvalidArgumentError(f"--mode {request.mode!r}: expected peer or client")
    if not 0.0 < request.mass_kg <= 1000.0:
        raise InvalidArgumentError(f"--mass-kg {request.mass_kg:g}: must be in (0, 1000] kg")
    if not 0.0 < request.inertia_kg_m2 <= 100.0:
        raise InvalidArgumentError(
            f"--inertia-kg-m2 {request.inertia_kg_m2:g}: must be in (0, 100] kg m^2"
        )
    if not 0.0 < request.state_timeout_s <= 600.0:
        raise InvalidArgumentError(
            f"--state-timeout-s {request.state_timeout_s:g}: must be in (0, 600] s"
        )
    check_robot(request.robot)
    check_endpoints(request.connect, "connect")
    check_endpoints(request.listen, "listen")
    if request.ref is not None:
        parse_ref(request.ref)
    return cell


def _pull(request: ExecuteRequest, settings: ExecutorSettings) -> PulledPrimitive:
    accept_6d = request.backend == "zenoh"  # the 6-D law runs on a robot over Zenoh
    if request.record is not None:
        return load_local(request.record, accept_6d=accept_6d)
    assert request.ref is not None
    assert settings.api_url is not None
    return pull(
        request.ref,
        settings.api_url,
        token=settings.token_value,
        cache_dir=settings.cache_dir,
        timeout_s=settings.api_timeout_s,
        accept_6d=accept_6d,
    )


def _run(
    request: ExecuteRequest,
    pulled: PulledPrimitive,
    *,
    options: ControllerOptions,
    starts_m: FloatArray | None,
    stop: StopSignal,
    results: list[RunResult],
    security: BusSecurity,
    cell: CellBackend | None,
) -> None:
    if cell is not None:
        run_local(
            pulled.record,
            cell,
            starts_m=starts_m,
            count=request.starts or 1,
            seed=request.seed,
            options=options,
            stop=stop,
            on_result=results.append,
        )
        return
    from cprim.services.executor.zenoh_backend import ZenohRobot  # noqa: PLC0415

    mode: Mode = "client" if request.mode == "client" else "peer"
    with ZenohRobot.connect(
        request.robot,
        connect=request.connect,
        listen=request.listen,
        mode=mode,
        security=security,
    ) as robot:
        run_zenoh(
            pulled.runnable,
            robot,
            starts_m=starts_m,
            count=request.starts,
            seed=request.seed,
            scene=request.scene,
            options=options,
            mass_kg=request.mass_kg,
            inertia_kg_m2=request.inertia_kg_m2,
            start_timeout_s=request.state_timeout_s,
            stop=stop,
            on_result=results.append,
        )


def _mm(vector: FloatArray) -> str:
    return ",".join(f"{1e3 * v:.1f}" for v in vector)


def print_runs(results: list[RunResult], console: Console) -> None:
    """The runs as a rich table."""
    six_d = any(r.angle_to_goal_deg is not None for r in results)
    table = Table(title="runs", title_justify="left")
    names = ["run", "start mm", "success", "stop", "final mm", "to goal mm"]
    names += ["to goal deg", "peak N", "peak N m", "s"] if six_d else ["peak N", "s"]
    for name in names:
        table.add_column(name, justify="left" if name in ("stop", "success") else "right")
    for r in results:
        distance = "-" if math.isnan(r.distance_to_goal_m) else f"{1e3 * r.distance_to_goal_m:.2f}"
        row = [
            str(r.index),
            _mm(r.start_m),
            "yes" if r.success else "no",
            str(r.stop_reason),
            _mm(r.final_m),
            distance,
        ]
        if six_d:
            angle = math.nan if r.angle_to_goal_deg is None else r.angle_to_goal_deg
            torque = math.nan if r.peak_torque_nm is None else r.peak_torque_nm
            row += ["-" if math.isnan(angle) else f"{angle:.2f}", f"{r.peak_force_n:.1f}"]
            row.append("-" if math.isnan(torque) else f"{torque:.3f}")
        else:
            row.append(f"{r.peak_force_n:.1f}")
        table.add_row(*row, f"{r.duration_s:.2f}")
    console.print(table)


def summary_line(
    results: list[RunResult],
    pulled: PulledPrimitive,
    where: str,
    delivery: Delivery | None,
    interrupted: bool,
) -> str:
    """E.g. ``3/4 runs successful: funnel version 3 (funnel@latest, pulled) on robot sim``."""
    line = f"{sum(r.success for r in results)}/{len(results)} runs successful: "
    line += f"{pulled.describe()} on {where}"
    if delivery is not None:
        line += f"; {delivery.describe()}"
    elif pulled.version is None:
        line += "; not reported (a local record)"
    if interrupted:
        line += "; interrupted"
    return line


def _json_row(result: RunResult, pulled: PulledPrimitive, robot: str) -> dict[str, Any]:
    return {
        "primitive": pulled.name,
        "version": pulled.version,
        "source": pulled.source,
        "robot": robot,
        **result.as_dict(),
    }


def execute_command(request: ExecuteRequest, open_cell: OpenCell) -> int:
    """Run ``cprim execute``; the exit status (0 done, 130 interrupted; 2 raised as Exit).

    ``open_cell(scene)`` opens the simulated cell for ``--backend sim`` (the root command
    passes :func:`services.sim.backend.open_backend`: the executor never imports the sim).
    """
    stop = StopSignal()
    results: list[RunResult] = []

    def on_sigint(_signum: int, _frame: FrameType | None) -> None:
        stop.trigger()
        signal.signal(signal.SIGINT, signal.default_int_handler)  # a second one aborts

    with one_line_errors():
        settings = load_executor_settings(
            api_url=request.api,
            token=request.token,
            cache_dir=request.cache_dir,
            api_timeout_s=request.api_timeout_s,
        )
        cell = _check(request, settings, open_cell)
        security = load_security(**request.credentials)
        options = controller_options(request)
        points = [parse_point(text, "--start") for text in request.start]
        starts_m = np.array(points).reshape(-1, 3) if points else None
        pulled = _pull(request, settings)
        robot = request.robot if request.backend == "zenoh" else f"cell/{request.scene}"
        where = (
            f"robot {request.robot}"
            if request.backend == "zenoh"
            else f"the cell ({request.scene})"
        )
        previous = signal.signal(signal.SIGINT, on_sigint)
        failure: ServiceError | None = None
        try:
            _run(
                request,
                pulled,
                options=options,
                starts_m=starts_m,
                stop=stop,
                results=results,
                security=security,
                cell=cell,
            )
        except ServiceError as exc:
            failure = exc
        finally:
            signal.signal(signal.SIGINT, previous)
        delivery = None
        if results and pulled.version is not None and settings.api_url is not None:
            assert pulled.name is not None
            delivery = post_reports(
                settings.api_url,
                pulled.name,
                pulled.version,
                reports_of(results, robot),
                token=settings.token_value,
                cache_dir=settings.cache_dir,
                timeout_s=settings.api_timeout_s,
            )
        stream = sys.stderr if request.as_json else sys.stdout
        console = Console(stderr=request.as_json, width=None if stream.isatty() else 120)
        if request.as_json:
            for result in results:
                print(json.dumps(_json_row(result, pulled, robot)), flush=True)
        elif results:
            print_runs(results, console)
        if results or failure is None:
            line = summary_line(results, pulled, where, delivery, stop.triggered)
            console.print(line, markup=False, highlight=False, soft_wrap=True)
        if failure is not None:
            raise failure
    return INTERRUPTED_STATUS if stop.triggered else 0


__all__ = [
    "INTERRUPTED_STATUS",
    "ExecuteRequest",
    "OpenCell",
    "controller_options",
    "execute_command",
    "print_runs",
    "summary_line",
]
