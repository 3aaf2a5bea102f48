"""The ``cprim`` command: the root that puts the command groups together.

``learn`` and ``demo`` are defined here; the services' groups register themselves
(``services/*/cli.py``). Being the root, this module also composes what no package may: it
hands ``cprim execute`` the MuJoCo cell for ``--backend sim`` and adds the deprecated
``cprim sim reproduce`` to the ``sim`` group (both in :mod:`services.cell_run`'s terms).
"""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from cprim.services.cli_errors import CliError, one_line_errors
from cprim.services.cli_inputs import (
    ContactTorqueOption,
    DrivenShareOption,
    HoldSigmaOption,
    MinRotationOption,
    MinTotalRotationOption,
    ReferencePointOption,
    RotationSigmaOption,
    TorqueResidualOption,
    TranslationOnlyOption,
    cut_seconds,
    parse_span,
    split_file_span,
)
from cprim.services.sim.cli import MassOption, MuOption, RadiusOption, SceneOption, TimestepOption

if TYPE_CHECKING:
    from cprim.services.executor.backend import CellBackend

app = typer.Typer(
    name="cprim",
    help="Learn compliant motion primitives from kinesthetic demonstrations.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)


def _print_version(value: bool) -> None:
    if value:
        from cprim import __version__

        print(f"cprim {__version__}")
        raise typer.Exit


@app.callback()
def _root(
    _version: Annotated[
        bool,
        typer.Option(
            "--version",
            callback=_print_version,
            is_eager=True,
            help="Print the version and exit.",
        ),
    ] = False,
) -> None:
    """Learn compliant motion primitives from kinesthetic demonstrations."""


@app.command()
def learn(
    files: Annotated[
        list[Path],
        typer.Argument(
            help="Demonstration files (.mcap or .csv), one demonstration each. "
            "FILE@START:END learns from a span of one, in seconds from its first sample."
        ),
    ],
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the primitive record as JSON.")
    ] = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write the learning figures to this PNG.")
    ] = None,
    param: Annotated[
        list[str] | None,
        typer.Option("--param", help="Learning parameter NAME=VALUE (repeatable)."),
    ] = None,
    wrench_topic: Annotated[
        str | None, typer.Option(help="MCAP topic of the WrenchStamped.")
    ] = None,
    pose_topic: Annotated[str | None, typer.Option(help="MCAP topic of the PoseStamped.")] = None,
    span: Annotated[
        str | None,
        typer.Option(
            "--span",
            help="Learn from START:END of every file, seconds from its first sample "
            "(either end may be empty); FILE@START:END sets one file's own span.",
        ),
    ] = None,
    reference_point: ReferencePointOption = None,
    translation_only: TranslationOnlyOption = False,
    contact_torque_nm: ContactTorqueOption = None,
    torque_residual_nm: TorqueResidualOption = None,
    min_rotation_deg: MinRotationOption = None,
    sigma_rad2: RotationSigmaOption = None,
    hold_sigma_rad2: HoldSigmaOption = None,
    min_total_rotation_deg: MinTotalRotationOption = None,
    driven_share: DrivenShareOption = None,
) -> None:
    """Learn a primitive from demonstrations and print it.

    Version 2 (with a rotational part) when every file carries orientation and torque (not
    identity and zeros throughout), else version 1; --json says which in schema_version.

    MCAP decoding is bounded by CPRIM_MAX_CHUNK_BYTES and CPRIM_MAX_DECOMPRESSED_BYTES.
    """
    from rich.console import Console

    from cprim.pipeline.logs import read_demonstration
    from cprim.schemas import LearningWarning
    from cprim.schemas.params import STABILITY_WINDOWS_S
    from cprim.services.cli_inputs import learning_params, require_rotation, rotation_choices
    from cprim.services.limits import decode_limits_from_env

    console = Console(stderr=as_json)
    with one_line_errors():
        point, rotation, flag = rotation_choices(
            reference_point,
            translation_only,
            {
                "contact_torque_nm": contact_torque_nm,
                "torque_residual_nm": torque_residual_nm,
                "min_rotation_deg": min_rotation_deg,
                "sigma_rad2": sigma_rad2,
                "hold_sigma_rad2": hold_sigma_rad2,
                "min_total_rotation_deg": min_total_rotation_deg,
                "driven_share": driven_share,
            },
        )
        items = param or []
        # A person reads this record: check the window lengths unless told otherwise.
        if not any(item.partition("=")[0].strip() == "stability_windows_s" for item in items):
            items = [*items, "stability_windows_s=" + ",".join(map(str, STABILITY_WINDOWS_S))]
        params = learning_params(items)
        if span is not None:
            parse_span(span, "--span")
        files_spans = [split_file_span(argument) for argument in files]
        limits = decode_limits_from_env()
        loaded = [
            read_demonstration(
                path, wrench_topic=wrench_topic, pose_topic=pose_topic, limits=limits
            )
            for path, _ in files_spans
        ]
        demonstrations = []
        for item, (path, own) in zip(loaded, files_spans, strict=True):
            chosen = own if own is not None else span  # a file's own span wins over --span
            demo = item.demonstration
            demonstrations.append(demo if chosen is None else cut_seconds(demo, chosen, str(path)))
        if flag is not None:
            require_rotation(demonstrations, flag)
        from cprim.pipeline.learn_any import learn_any  # the learning stack: only now

        learned = learn_any(
            demonstrations,
            params,
            reference_point_m=point,
            rotation_params=rotation,
            translation_only=translation_only,
        )
        result = learned.translation
        record = learned.record
        read_warnings = [
            LearningWarning(code="log_read", message=message)
            for item in loaded
            for message in item.warnings
        ]
        if read_warnings and record.evidence is not None:
            evidence = record.evidence.model_copy(
                update={"warnings": [*read_warnings, *record.evidence.warnings]}
            )
            record = record.model_copy(update={"evidence": evidence})
        if plot is not None:
            from cprim.pipeline.figures import plot_learning

            plot_learning(result, plot)
    if as_json:
        print(record.model_dump_json())
    else:
        from cprim.services.client.summary import print_record

        print_record(record, console)
        if plot is not None:
            console.print(f"figures written to {plot}")


@app.command()
def demo(
    out: Annotated[
        Path, typer.Option(help="Directory for the data, logs, records, figures and report.")
    ] = Path("demo-out"),
    seed: Annotated[int, typer.Option(help="Seed of the teachers and the starts.")] = 7,
    starts: Annotated[int, typer.Option(min=1, help="Random starts per execution.")] = 10,
    backend: Annotated[
        str, typer.Option(help="Execute on a simulated robot over 'zenoh', or in-process 'sim'.")
    ] = "zenoh",
    primitive: Annotated[
        list[str] | None,
        typer.Option(help="Only these lessons (funnel, groove; repeatable)."),
    ] = None,
    teacher: Annotated[
        str,
        typer.Option(
            help="How the simulated robots teach: 'human' (a person's errors, pauses and "
            "sensor) or 'precise' (the cell's fixed teacher, faster)."
        ),
    ] = "human",
) -> None:
    """Teach simulated robots, learn via the API, execute, report.

    The robots teach over Zenoh; every service runs on loopback.
    """
    from rich.console import Console

    from cprim.services.demo.run import LESSONS, run_demo

    with one_line_errors():
        if backend not in ("zenoh", "sim"):
            raise CliError(f"--backend {backend!r}: expected zenoh or sim")
        if teacher not in ("precise", "human"):
            raise CliError(f"--teacher {teacher!r}: expected precise or human")
        known = {lesson.name: lesson for lesson in LESSONS}
        unknown = sorted(set(primitive or []) - set(known))
        if unknown:
            raise CliError(f"--primitive {unknown[0]!r}: expected one of {', '.join(known)}")
        lessons = tuple(known[name] for name in primitive) if primitive else LESSONS
        # SIGTERM unwinds like Ctrl-C, so that the demo's services are stopped, not orphaned.
        signal.signal(signal.SIGTERM, _exit_on_signal)
        console = Console()
        if not console.is_terminal:  # a log or a pipe: wide enough for the summary table
            console = Console(width=120)
        run_demo(
            out,
            seed=seed,
            starts=starts,
            console=console,
            backend="zenoh" if backend == "zenoh" else "sim",
            lessons=lessons,
            teacher=teacher,
        )


def _exit_on_signal(signum: int, _frame: object) -> None:
    raise SystemExit(128 + signum)


def _open_cell(scene: str) -> "CellBackend":
    # `cprim execute --backend sim`: the executor runs on the MuJoCo cell through its
    # backend protocol; the composition is here, so that neither package imports the other.
    from cprim.services.sim.backend import open_backend

    return open_backend(scene)


def _sim_reproduce(
    record: Annotated[Path, typer.Argument(help="The primitive record (JSON).")],
    *,
    scene: SceneOption,
    starts: Annotated[int, typer.Option("--starts", help="Number of random starts.")] = 20,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the random starts.")] = 0,
    axes: Annotated[
        int | None, typer.Option("--axes", help="Override the number of compliant axes (0-2).")
    ] = None,
    start: Annotated[
        list[str] | None,
        typer.Option(
            "--start",
            help="A start point X,Y,Z on the scene's surfaces, m (repeatable; replaces --starts).",
        ),
    ] = None,
    mu: MuOption = None,
    timestep_s: TimestepOption = None,
    tool_mass_kg: MassOption = None,
    tool_radius_m: RadiusOption = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
) -> None:
    """Deprecated: use `cprim execute --backend sim`.

    In full: `cprim execute --record FILE --backend sim --scene NAME`.

    Runs a primitive record on the cell from many starts and reports each run.
    """
    from rich.console import Console

    with one_line_errors():
        from cprim.services.cell_run import sim_reproduce_command

        sim_reproduce_command(
            record_path=record,
            scene=scene,
            starts=starts,
            seed=seed,
            axes=axes,
            chosen=start or [],
            cell_values={
                "mu": mu,
                "timestep_s": timestep_s,
                "tool_mass_kg": tool_mass_kg,
                "tool_radius_m": tool_radius_m,
            },
            as_json=as_json,
            console=Console(),
        )


def _register_services() -> None:
    from cprim.services.api.cli import register as register_api
    from cprim.services.client.cli import register as register_client
    from cprim.services.executor.cli import register as register_executor
    from cprim.services.ingest.cli import register as register_ingest
    from cprim.services.sim.cli import register as register_sim
    from cprim.services.sim.cli import sim_app
    from cprim.services.worker.cli import register as register_worker

    # The deprecated alias of `cprim execute --backend sim` (services.cell_run).
    sim_app.command("reproduce")(_sim_reproduce)
    register_sim(app)
    register_ingest(app)
    register_api(app)
    register_worker(app)
    register_executor(app, open_cell=_open_cell)
    register_client(app)


_register_services()


def main() -> None:
    """Entry point of the ``cprim`` console script (exits with the command's status).

    The command is typer's, tidied by :func:`services.cli_help.tidy` (plain help, named
    metavars, no pydantic for ``--help``). A usage error (an unknown option, a missing
    argument, a value of the wrong type) is one line, as every other bad input:
    ``cprim: error: cprim learn: missing argument 'FILE' (see cprim learn --help)``, exit 2.
    """
    from cprim.services.cli_help import report_usage_error, tidy

    command = tidy(typer.main.get_command(app))
    try:
        code = command.main(prog_name="cprim", standalone_mode=False)
    except typer.TyperException as exc:  # click's usage errors
        raise SystemExit(report_usage_error(exc)) from None
    except typer.Abort:
        print("cprim: aborted", file=sys.stderr)
        raise SystemExit(1) from None
    raise SystemExit(code if isinstance(code, int) else 0)


if __name__ == "__main__":  # python -m cprim.services.cli
    main()
