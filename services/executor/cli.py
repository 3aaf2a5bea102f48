"""``cprim execute``: pull a primitive version and run it on a robot (heavy imports inside).

``cprim execute REF --api URL [--token T] --backend zenoh|sim ...`` where ``REF`` is
``NAME``, ``NAME@ALIAS`` or ``NAME/VERSION`` (or ``--record FILE`` for a local record,
run without the API and not reported). A version-2 record with a rotational part runs
on a robot over Zenoh with the 6-D law (``ImpedanceCommandV2``: ``cprim sim robot --scene
peg-chamfer``). The body is :mod:`services.executor.command`.
Exit status: 0 when the runs completed (successful or not), 2 on bad input (one line
``cprim: error: ...``), 130 on SIGINT (the current run ends with HOLD and is reported).
"""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from cprim.services.robotbus.cli_options import (
    ZenohPassword,
    ZenohPasswordFile,
    ZenohTlsCert,
    ZenohTlsKey,
    ZenohTlsRootCa,
    ZenohUser,
    credential_flags,
)

if TYPE_CHECKING:
    from cprim.services.executor.command import OpenCell

ROBOT_ENDPOINT = "tcp/127.0.0.1:7448"


def register(app: typer.Typer, *, open_cell: "OpenCell") -> None:
    """Add ``cprim execute`` to ``app``; ``open_cell(scene)`` opens the cell (``--backend sim``).

    The root command passes the MuJoCo cell (:func:`services.sim.backend.open_backend`), so
    that the executor runs on it without importing the simulator.
    """

    @app.command("execute")
    def execute(
        ref: Annotated[
            str | None,
            typer.Argument(help="NAME, NAME@ALIAS (default alias latest) or NAME/VERSION."),
        ] = None,
        *,
        api: Annotated[
            str | None, typer.Option("--api", help="The REST API's URL (env CPRIM_API_URL).")
        ] = None,
        token: Annotated[
            str | None,
            typer.Option("--token", help="Bearer token, primitives:read (env CPRIM_TOKEN)."),
        ] = None,
        cache_dir: Annotated[
            Path | None,
            typer.Option(
                "--cache-dir",
                help="Pulled versions and the report outbox (env CPRIM_CACHE_DIR, "
                "default ~/.cache/cprim/primitives).",
            ),
        ] = None,
        api_timeout_s: Annotated[
            float | None, typer.Option("--api-timeout-s", help="One API request, s (5).")
        ] = None,
        record: Annotated[
            Path | None,
            typer.Option("--record", help="Run this local record file instead (no API)."),
        ] = None,
        backend: Annotated[
            str, typer.Option("--backend", help="zenoh (a robot) or sim (the MuJoCo cell).")
        ] = "zenoh",
        robot: Annotated[
            str, typer.Option("--robot", help="The robot's name (Zenoh namespace).")
        ] = "sim_robot",
        connect: Annotated[
            list[str] | None,
            typer.Option("--connect", help=f"Zenoh endpoint to connect to ({ROBOT_ENDPOINT})."),
        ] = None,
        listen: Annotated[
            list[str] | None, typer.Option("--listen", help="Zenoh endpoint to listen on.")
        ] = None,
        mode: Annotated[str, typer.Option("--mode", help="Zenoh mode: peer or client.")] = "peer",
        scene: Annotated[
            str | None,
            typer.Option("--scene", help="Scene (sim backend; a simulated robot: swap it)."),
        ] = None,
        starts: Annotated[
            int | None, typer.Option("--starts", min=1, help="Number of random starts.")
        ] = None,
        seed: Annotated[int, typer.Option("--seed", min=0, help="Seed of the starts.")] = 0,
        start: Annotated[
            list[str] | None,
            typer.Option("--start", help="A start X,Y,Z (tool centre, m; repeatable)."),
        ] = None,
        mass_kg: Annotated[
            float, typer.Option("--mass-kg", help="Tool mass for the damping, kg.")
        ] = 0.5,
        inertia_kg_m2: Annotated[
            float,
            typer.Option(
                "--inertia-kg-m2",
                help="Tool's rotational inertia about the reference point, kg m^2 (6-D).",
            ),
        ] = 2e-3,
        max_force_n: Annotated[
            float | None,
            typer.Option(
                "--max-force-n", help="Executor's force cap, N (min'd with the record's)."
            ),
        ] = None,
        workspace_min: Annotated[
            str, typer.Option("--workspace-min", help="Workspace corner X,Y,Z, m, base frame.")
        ] = "-1,-1,-1",
        workspace_max: Annotated[
            str, typer.Option("--workspace-max", help="Workspace corner X,Y,Z, m, base frame.")
        ] = "1,1,1",
        stale_ms: Annotated[
            float, typer.Option("--stale-ms", help="Stop when the robot's state is this old, ms.")
        ] = 100.0,
        state_timeout_s: Annotated[
            float, typer.Option("--state-timeout-s", help="Wait this long for the robot, s.")
        ] = 3.0,
        as_json: Annotated[
            bool, typer.Option("--json", help="Print one JSON object per run.")
        ] = False,
        zenoh_user: ZenohUser = None,
        zenoh_password: ZenohPassword = None,
        zenoh_password_file: ZenohPasswordFile = None,
        zenoh_tls_root_ca: ZenohTlsRootCa = None,
        zenoh_tls_cert: ZenohTlsCert = None,
        zenoh_tls_key: ZenohTlsKey = None,
    ) -> None:
        """Run a primitive version on a robot (Zenoh) or the cell (sim).

        The version is pulled from the API (ETag, disk cache), or read from --record.
        """
        from cprim.services.executor.command import ExecuteRequest, execute_command  # noqa: PLC0415

        status = execute_command(
            ExecuteRequest(
                ref=ref,
                api=api,
                token=token,
                cache_dir=cache_dir,
                api_timeout_s=api_timeout_s,
                record=record,
                backend=backend,
                robot=robot,
                connect=connect or [ROBOT_ENDPOINT],
                listen=listen or [],
                mode=mode,
                scene=scene,
                starts=starts,
                seed=seed,
                start=start or [],
                mass_kg=mass_kg,
                inertia_kg_m2=inertia_kg_m2,
                max_force_n=max_force_n,
                workspace_min=workspace_min,
                workspace_max=workspace_max,
                stale_ms=stale_ms,
                state_timeout_s=state_timeout_s,
                as_json=as_json,
                credentials=credential_flags(
                    zenoh_user,
                    zenoh_password,
                    zenoh_password_file,
                    zenoh_tls_root_ca,
                    zenoh_tls_cert,
                    zenoh_tls_key,
                ),
            ),
            open_cell,
        )
        if status:
            raise typer.Exit(status)


__all__ = ["ROBOT_ENDPOINT", "register"]
