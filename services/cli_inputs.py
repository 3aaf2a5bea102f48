"""The learning inputs given on the command line: ``--param NAME=VALUE`` and spans.

``cprim learn`` (local files) and ``cprim primitives learn`` (through the API) share
:func:`learning_params`; ``cprim learn`` takes the rotational thresholds as flags
(:func:`rotation_params`) and cuts its files with :func:`split_file_span`,
:func:`parse_span` and :func:`cut_seconds`. Every error is one line naming the flag or the
file, and a ``--param`` that fails several ways names each problem.

Only the standard library and typer (for the version-2 flags' declarations, shared by both
commands) are imported at module level: pydantic, the schemas and the pipeline load inside
the functions, so that ``cprim --help`` (which imports this module's
users) stays fast.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from cprim.services.cli_errors import CliError, validation_problems
from cprim.services.errors import InvalidArgumentError

if TYPE_CHECKING:
    from cprim.schemas import Demonstration, LearningParams
    from cprim.schemas.arrays import FloatArray
    from cprim.schemas.rotation import RotationParams


# The version-2 flags of `cprim learn` and `cprim primitives learn` (rotation_choices).
ReferencePointOption = Annotated[
    str | None,
    typer.Option(
        "--reference-point",
        help="Version 2: the centre of compliance X,Y,Z in the tool frame, m "
        "(default: the tool origin; a peg's tip, 0,0,-LENGTH).",
    ),
]
TranslationOnlyOption = Annotated[
    bool,
    typer.Option(
        "--translation-only", help="Learn the version-1 record even from data with rotation."
    ),
]
ContactTorqueOption = Annotated[
    float | None, typer.Option(help="Version 2: free space below this torque, N m (0.05).")
]
TorqueResidualOption = Annotated[
    float | None, typer.Option(help="Version 2: torque the sensor may be off by, N m.")
]
MinRotationOption = Annotated[
    float | None, typer.Option(help="Version 2: a window turns at least this, degrees.")
]
RotationSigmaOption = Annotated[
    float | None, typer.Option(help="Version 2: error of the rotation axis, rad^2.")
]
HoldSigmaOption = Annotated[
    float | None, typer.Option(help="Version 2: orientation drift of a held tool, rad^2.")
]
MinTotalRotationOption = Annotated[
    float | None, typer.Option(help="Version 2: a demonstration turning less holds, deg.")
]
DrivenShareOption = Annotated[
    float | None,
    typer.Option(help="Version 2: above this share of the turn, the teacher's (0-1)."),
]


def _parse_params(items: list[str]) -> dict[str, str]:
    values: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InvalidArgumentError(f"--param {item!r}: expected NAME=VALUE")
        values[name.strip()] = value.strip()
    return values


def learning_params(items: list[str]) -> LearningParams:
    """Parse ``--param NAME=VALUE`` items into ``LearningParams``.

    Raises
    ------
    InvalidArgumentError
        One line naming every bad item: ``--param alpha_deg=abc: ...; --param nosuch=1:
        ...``.
    """
    from pydantic import ValidationError  # noqa: PLC0415 - not at `cprim --help`

    from cprim.schemas import LearningParams  # noqa: PLC0415

    values = _parse_params(items)
    try:
        return LearningParams.model_validate(values)
    except ValidationError as exc:
        problems = [
            f"--param {name}={values.get(name, '')}: {message}"
            for name, message in validation_problems(exc)
        ]
        raise InvalidArgumentError("; ".join(problems)) from None


def rotation_params(values: dict[str, float | None]) -> RotationParams | None:
    """The rotational thresholds given as flags (``{field: value or None}``); None if none.

    A flag is the field's name in kebab case (``contact_torque_nm`` is
    ``--contact-torque-nm``); the fields not given keep their defaults.

    Raises
    ------
    InvalidArgumentError
        One line naming every flag out of range.
    """
    from pydantic import ValidationError  # noqa: PLC0415 - not at `cprim --help`

    from cprim.schemas.rotation import RotationParams  # noqa: PLC0415

    given = {name: value for name, value in values.items() if value is not None}
    if not given:
        return None
    try:
        return RotationParams.model_validate(given)
    except ValidationError as exc:
        problems = [
            f"--{name.replace('_', '-')} {given.get(name, '')}: {message}"
            for name, message in validation_problems(exc)
        ]
        raise InvalidArgumentError("; ".join(problems)) from None


def rotation_choices(
    reference_point: str | None, translation_only: bool, values: dict[str, float | None]
) -> tuple[FloatArray | None, RotationParams | None, str | None]:
    """``cprim learn``'s version-2 flags: (point, rotational thresholds, first flag given).

    The flag is ``None`` when neither ``--reference-point`` nor a threshold was given.

    Raises
    ------
    InvalidArgumentError
        A bad point or threshold, or either beside ``--translation-only``.
    """
    from cprim.schemas.rotation import MAX_REFERENCE_OFFSET_M  # noqa: PLC0415
    from cprim.services.cli_errors import parse_point  # noqa: PLC0415 - numpy

    rotation = rotation_params(values)
    point = None if reference_point is None else parse_point(reference_point, "--reference-point")
    if point is not None and abs(point).max() > MAX_REFERENCE_OFFSET_M:
        raise InvalidArgumentError(
            f"--reference-point {reference_point!r}: a point on the tool, within "
            f"{MAX_REFERENCE_OFFSET_M:g} m of its origin in each coordinate"
        )
    flag = None
    if point is not None:
        flag = "--reference-point"
    elif rotation is not None:
        flag = "--" + sorted(rotation.model_fields_set)[0].replace("_", "-")
    if translation_only and flag is not None:
        raise InvalidArgumentError(
            f"{flag}: only for a version-2 record, and --translation-only asks for version 1"
        )
    return point, rotation, flag


def require_rotation(demonstrations: list[Demonstration], flag: str) -> None:
    """A version-2 ``flag`` was given: every demonstration must carry the rotation.

    Raises
    ------
    InvalidArgumentError
        Naming the flag, the first demonstration without it and what it lacks
        (:func:`pipeline.learn_any.missing_rotation`).
    """
    from cprim.pipeline.learn_any import missing_rotation  # noqa: PLC0415 - numpy

    for demo in demonstrations:
        what = missing_rotation(demo)
        if what is not None:
            raise InvalidArgumentError(
                f"{flag}: only for a version-2 record, and {demo.source} has no {what} "
                "(identity or zeros throughout): it learns version 1"
            )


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
    from cprim.pipeline.segmentation import cut_span  # noqa: PLC0415 - numpy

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


__all__ = [
    "ContactTorqueOption",
    "DrivenShareOption",
    "HoldSigmaOption",
    "MinRotationOption",
    "MinTotalRotationOption",
    "ReferencePointOption",
    "RotationSigmaOption",
    "TorqueResidualOption",
    "TranslationOnlyOption",
    "cut_seconds",
    "learning_params",
    "parse_span",
    "require_rotation",
    "rotation_choices",
    "rotation_params",
    "split_file_span",
]
