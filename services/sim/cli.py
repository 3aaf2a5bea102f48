"""``cprim sim ...``: the robot cell's commands (heavy imports stay inside the commands).

``cprim sim scenes`` lists the scenes; ``cprim sim demonstrate`` lets the simulated teacher
demonstrate in a scene and writes ROS 2 MCAP files; ``cprim sim robot`` runs the cell as a
long-running robot on Zenoh (rmw_zenoh keys), teaching and following the executor's
impedance commands in real time. ``cprim sim reproduce`` (deprecated: ``cprim execute
--backend sim``) runs the executor on the cell, so the root command adds it to this group
(:mod:`services.cell_run`): the sim imports nothing of the executor.

``--teacher`` (``demonstrate`` and ``robot``) picks the simulated teacher: ``human`` (the
default, as in ``cprim demo`` and ``bench.paper``, issue 10) draws each demonstration's
teacher from :data:`pipeline.synthetic.person.HUMAN` (a person's error, varying push,
pauses, tremor, a free-space approach and retreat, a real sensor's bias, drift and gravity
residual); ``precise`` is the earlier teacher with fixed parameters (constant push, a few
degrees of error, a clean sensor, the tool starting on the surface), the default before;
the explicit teacher and sensor options override the draw.
"""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

from pathlib import Path
from typing import Annotated

import typer

from cprim.services.cli_errors import one_line_errors
from cprim.services.robotbus.cli_options import (
    ZenohPassword,
    ZenohPasswordFile,
    ZenohTlsCert,
    ZenohTlsKey,
    ZenohTlsRootCa,
    ZenohUser,
    credential_flags,
)

sim_app = typer.Typer(help="The simulated robot cell (MuJoCo).", no_args_is_help=True)

SceneOption = Annotated[str, typer.Option("--scene", help="Scene name (see `cprim sim scenes`).")]
MuOption = Annotated[float | None, typer.Option("--mu", help="Coulomb friction (0.25).")]
TimestepOption = Annotated[
    float | None, typer.Option("--timestep-s", help="Physics time step, s (0.001).")
]
MassOption = Annotated[float | None, typer.Option("--tool-mass-kg", help="Tool mass, kg (0.5).")]
RadiusOption = Annotated[
    float | None, typer.Option("--tool-radius-m", help="Tool radius, m (0.005).")
]
TeacherOption = Annotated[
    str,
    typer.Option(
        "--teacher",
        help="human (the default: each demonstration drawn from a person) or precise "
        "(the earlier fixed, nearly perfect teacher).",
    ),
]
StartOption = Annotated[
    list[str] | None,
    typer.Option(
        "--start",
        help="A start point X,Y,Z on the scene's surfaces, m (repeatable; used first).",
    ),
]


@sim_app.command("scenes")
def scenes() -> None:
    """List the scenes of the robot cell."""
    from rich.console import Console  # noqa: PLC0415

    from cprim.services.sim.commands import list_scenes  # noqa: PLC0415

    list_scenes(Console())


@sim_app.command("demonstrate")
def demonstrate(
    *,
    scene: SceneOption,
    out: Annotated[Path, typer.Option("--out", help="Directory for the MCAP files.")],
    count: Annotated[int, typer.Option("--count", help="Number of demonstrations.")] = 2,
    seed: Annotated[int, typer.Option("--seed", help="Seed of starts, push and noise.")] = 0,
    mu: MuOption = None,
    timestep_s: TimestepOption = None,
    tool_mass_kg: MassOption = None,
    tool_radius_m: RadiusOption = None,
    push_n: Annotated[
        float | None, typer.Option("--push-n", help="Push, N (precise 7; human drawn).")
    ] = None,
    speed_m_s: Annotated[
        float | None, typer.Option("--speed-m-s", help="Free-space speed, m/s (precise 0.05).")
    ] = None,
    deviation_deg: Annotated[
        float | None, typer.Option("--deviation-deg", help="Peak slow deviation, deg (precise 3).")
    ] = None,
    bias_deg: Annotated[
        float | None, typer.Option("--bias-deg", help="Per-demonstration bias, deg (precise 1).")
    ] = None,
    duration_s: Annotated[
        float | None, typer.Option("--duration-s", help="Time limit, s (the scene's).")
    ] = None,
    force_noise_n: Annotated[
        float | None, typer.Option("--force-noise-n", help="Force noise std, N (0.1).")
    ] = None,
    position_noise_m: Annotated[
        float | None, typer.Option("--position-noise-m", help="Position noise std, m (5e-5).")
    ] = None,
    rate_hz: Annotated[
        float | None, typer.Option("--rate-hz", help="Sensor and pose rate, Hz (100).")
    ] = None,
    start: StartOption = None,
    random_starts: Annotated[
        bool, typer.Option("--random-starts", help="Random starts instead of spread-out ones.")
    ] = False,
    direction: Annotated[
        str | None, typer.Option("--direction", help="Desired push direction X,Y,Z.")
    ] = None,
    robot: Annotated[str, typer.Option("--robot", help="Robot name (topic namespace).")] = "sim",
    teacher: TeacherOption = "human",
) -> None:
    """Let the simulated teacher demonstrate; one MCAP file each."""
    from rich.console import Console  # noqa: PLC0415

    with one_line_errors():
        from cprim.services.sim.commands import run_demonstrate  # noqa: PLC0415

        run_demonstrate(
            scene=scene,
            out=out,
            count=count,
            seed=seed,
            teacher_name=teacher,
            cell_values={
                "mu": mu,
                "timestep_s": timestep_s,
                "tool_mass_kg": tool_mass_kg,
                "tool_radius_m": tool_radius_m,
            },
            teacher_values={
                "push_n": push_n,
                "speed_m_s": speed_m_s,
                "deviation_deg": deviation_deg,
                "bias_deg": bias_deg,
                "max_duration_s": duration_s,
            },
            sensor_values={
                "force_noise_n": force_noise_n,
                "position_noise_m": position_noise_m,
                "rate_hz": rate_hz,
            },
            starts=start or [],
            random_starts=random_starts,
            direction=direction,
            robot=robot,
            console=Console(),
        )


@sim_app.command("robot")
def robot(
    *,
    scene: SceneOption,
    robot: Annotated[
        str, typer.Option("--robot", help="Robot name (its namespace on the bus).")
    ] = "sim_robot",
    mode: Annotated[str, typer.Option("--mode", help="Zenoh mode: peer or client.")] = "peer",
    listen: Annotated[
        list[str] | None,
        typer.Option("--listen", help="Endpoint to listen on, peer mode (tcp/127.0.0.1:7448)."),
    ] = None,
    connect: Annotated[
        list[str] | None,
        typer.Option("--connect", help="Endpoint to connect to (tcp/127.0.0.1:7447)."),
    ] = None,
    teach: Annotated[
        int,
        typer.Option(
            "--teach",
            help="Demonstrations the scripted teacher gives first (a peg scene: those of "
            "cprim sim demonstrate --count N --seed S, replayed on the robot's clock).",
        ),
    ] = 0,
    label: Annotated[
        str | None, typer.Option("--label", help="Label of the teach events (the scene).")
    ] = None,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the pushes and the noise.")] = 0,
    exit_after_teach: Annotated[
        bool, typer.Option("--exit-after-teach", help="Exit after the last demonstration.")
    ] = False,
    real_time_factor: Annotated[
        float, typer.Option("--real-time-factor", help="Robot seconds per wall second.")
    ] = 1.0,
    command_timeout_ms: Annotated[
        float,
        typer.Option("--command-timeout-ms", help="Stop following after this, robot-time ms."),
    ] = 100.0,
    teach_wait_s: Annotated[
        float,
        typer.Option("--teach-wait-s", help="Longest wait for a teach-event subscriber, s."),
    ] = 10.0,
    mu: MuOption = None,
    timestep_s: TimestepOption = None,
    tool_mass_kg: MassOption = None,
    tool_radius_m: RadiusOption = None,
    rate_hz: Annotated[
        float | None, typer.Option("--rate-hz", help="Sensor and pose rate, Hz (100).")
    ] = None,
    force_noise_n: Annotated[
        float | None, typer.Option("--force-noise-n", help="Force noise std, N (0.1).")
    ] = None,
    position_noise_m: Annotated[
        float | None, typer.Option("--position-noise-m", help="Position noise std, m (5e-5).")
    ] = None,
    teacher: TeacherOption = "human",
    zenoh_user: ZenohUser = None,
    zenoh_password: ZenohPassword = None,
    zenoh_password_file: ZenohPasswordFile = None,
    zenoh_tls_root_ca: ZenohTlsRootCa = None,
    zenoh_tls_cert: ZenohTlsCert = None,
    zenoh_tls_key: ZenohTlsKey = None,
) -> None:
    """Run the cell as a simulated robot on Zenoh.

    It runs until SIGINT or SIGTERM.
    """
    with one_line_errors():
        from cprim.services.sim.robot_run import run_robot  # noqa: PLC0415

        run_robot(
            robot=robot,
            scene=scene,
            teacher_name=teacher,
            mode=mode,
            listen=["tcp/127.0.0.1:7448"] if listen is None else listen,
            connect=["tcp/127.0.0.1:7447"] if connect is None else connect,
            robot_values={
                "teach": teach,
                "label": label,
                "seed": seed,
                "exit_after_teach": exit_after_teach,
                "real_time_factor": real_time_factor,
                "command_timeout_ms": command_timeout_ms,
                "teach_wait_s": teach_wait_s,
            },
            cell_values={
                "mu": mu,
                "timestep_s": timestep_s,
                "tool_mass_kg": tool_mass_kg,
                "tool_radius_m": tool_radius_m,
            },
            sensor_values={
                "force_noise_n": force_noise_n,
                "position_noise_m": position_noise_m,
                "rate_hz": rate_hz,
            },
            credentials=credential_flags(
                zenoh_user,
                zenoh_password,
                zenoh_password_file,
                zenoh_tls_root_ca,
                zenoh_tls_cert,
                zenoh_tls_key,
            ),
        )


def register(app: typer.Typer) -> None:
    """Add the ``sim`` command group to ``app``."""
    app.add_typer(sim_app, name="sim")
