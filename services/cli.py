"""The ``cprim`` command: the root that puts the command groups together.

``learn`` and ``demo`` are defined here; the services' groups register themselves
(``services/*/cli.py``). Being the root, this module also composes what no package may: it
hands ``cprim execute`` the MuJoCo cell for ``--backend sim`` and adds the deprecated
``cprim sim reproduce`` to the ``sim`` group (both in :mod:`services.cell_run`'s terms).
"""

from __future__ import annotations

import math
import re
import signal
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from pydantic import ValidationError
from rich.console import Console

from cprim.pipeline.errors import InvalidParameterError
from cprim.schemas import Demonstration, LearningParams, LearningWarning
from cprim.schemas.params import STABILITY_WINDOWS_S
from cprim.services.cli_errors import CliError, one_line_errors
from cprim.services.sim.cli import MassOption, MuOption, RadiusOption, SceneOption, TimestepOption

if TYPE_CHECKING:
    from cprim.services.executor.backend import CellBackend

app = typer.Typer(
    name="cprim",
    help="Learn compliant motion primitives from kinesthetic demonstrations.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _parse_params(items: list[str]) -> dict[str, str]:
    values: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InvalidParameterError(f"--param {item!r}: expected NAME=VALUE")
        values[name.strip()] = value.strip()
    return values


def learning_params(items: list[str]) -> LearningParams:
    """Parse ``--param NAME=VALUE`` items into ``LearningParams`` (one-line errors)."""
    values = _parse_params(items)
    try:
        return LearningParams.model_validate(values)
    except ValidationError as exc:
        error = exc.errors()[0]
        name = ".".join(str(part) for part in error["loc"]) or "?"
        given = values.get(name, "")
        raise InvalidParameterError(f"--param {name}={given}: {error['msg']}") from None


#: ``FILE@START:END``: a trailing span (no ``/`` or ``@`` in it) after the last ``@``.
_FILE_SPAN = re.compile(r"^(?P<path>.+)@(?P<span>[^@/]*:[^@/]*)$")
_NUMBERS = re.compile(r"^[0-9eE.+\- ]*:[0-9eE.+\- ]*$")


def split_file_span(argument: Path) -> tuple[Path, str | None]:
    """``FILE@START:END`` -> (FILE, "START:END"); a path that exists is never split.

    The tail is a span when the path before it exists or the tail is made of numbers, so
    ``rec@home.mcap`` or an existing ``a@b:c.csv`` stay file names.
    """
    text = str(argument)
    match = _FILE_SPAN.match(text)
    if match is None or argument.exists():
        return argument, None
    path = Path(match["path"])
    if path.exists() or _NUMBERS.match(match["span"]):
        return path, match["span"]
    return argument, None


def parse_span(text: str, where: str) -> tuple[float | None, float | None]:
    """``START:END`` in seconds, either end empty -> (start_s, end_s); one-line errors."""
    start, sep, end = text.partition(":")
    if not sep:
        raise CliError(f"{where}: span {text!r}: expected START:END in seconds")
    values: list[float | None] = []
    for name, part in (("start", start.strip()), ("end", end.strip())):
        if not part:
            values.append(None)
            continue
        try:
            value = float(part)
        except ValueError:
            raise CliError(
                f"{where}: span {text!r}: {name} {part!r} is not a number of seconds"
            ) from None
        if not math.isfinite(value):
            raise CliError(f"{where}: span {text!r}: {name} {part!r} is not a number of seconds")
        values.append(value)
    start_s, end_s = values
    if start_s is not None and end_s is not None and end_s <= start_s:
        raise CliError(f"{where}: span {text!r}: end {end_s:g} s is not after start {start_s:g} s")
    return start_s, end_s


def cut_seconds(demo: Demonstration, text: str, where: str) -> Demonstration:
    """The part of ``demo`` in span ``text``, seconds from its first sample (either stream).

    The cut keeps the samples with stamps in the span (``pipeline.segmentation.cut_span``);
    its source becomes ``FILE@START:END``.
    """
    from cprim.pipeline.segmentation import cut_span

    start_s, end_s = parse_span(text, where)
    first_ns = min(int(demo.pose_t_ns[0]), int(demo.wrench_t_ns[0]))
    last_ns = max(int(demo.pose_t_ns[-1]), int(demo.wrench_t_ns[-1]))
    duration_s = (last_ns - first_ns) * 1e-9
    low_s = 0.0 if start_s is None else start_s
    high_s = duration_s if end_s is None else end_s
    if low_s < 0.0 or low_s >= duration_s or high_s > duration_s:
        raise CliError(
            f"{where}: span {text!r} is outside the file, which covers 0-{duration_s:.3f} s "
            "from its first sample"
        )
    cut = cut_span(demo, first_ns + round(low_s * 1e9), first_ns + round(high_s * 1e9))
    return cut.model_copy(update={"source": f"{demo.source}@{text}"})


@app.command()
def learn(
    files: Annotated[
        list[Path],
        typer.Argument(
            help="Demonstration files (.mcap or .csv), one each; FILE@START:END: a span of "
            "it, seconds from its first sample."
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
) -> None:
    """Learn a primitive from demonstrations and print it.

    MCAP decoding is bounded by ``CPRIM_MAX_CHUNK_BYTES`` and ``CPRIM_MAX_DECOMPRESSED_BYTES``
    (:mod:`services.limits`).
    """
    from cprim.pipeline.logs import read_demonstration
    from cprim.services.limits import decode_limits_from_env

    console = Console(stderr=as_json)
    with one_line_errors():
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
        from cprim.pipeline import analyse  # the learning stack: only once the inputs are read

        result = analyse(demonstrations, params)
        record = result.record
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
        from cprim.services.demo.summary import print_record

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
    """Teach simulated robots over Zenoh, learn through the API, execute, report."""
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


def _open_cell(scene: str) -> CellBackend:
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
    """Deprecated: use `cprim execute --record FILE --backend sim --scene NAME`.

    Runs a primitive record on the cell from many starts and reports each run.
    """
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
    """Entry point of the ``cprim`` console script."""
    app()
