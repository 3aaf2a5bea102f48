"""Read a tool model from a JSON or TOML file (``--tool FILE``).

The file holds the fields of :class:`~schemas.tool.ToolModel` at its top level, e.g. (TOML)::

    name = "contour tool"
    mass_kg = 0.2
    center_of_gravity_m = [0.0018, 0.0008, -0.0274]
    sensor_from_tool_xyzw = { axes = "ZX", degrees = [-90, 225] }
    sensor_from_tool_m = [0.0, 0.0, -0.05517]
    base_from_world_xyzw = { axes = "X", degrees = [90] }   # a y-up world

Every failure is a one-line :class:`~pipeline.errors.ToolConfigError` naming the file and,
where it applies, the line or the field.
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from cprim.pipeline.errors import ToolConfigError
from cprim.schemas.tool import ToolModel

#: Suffixes :func:`load_tool` reads, and how.
TOOL_SUFFIXES = (".json", ".toml")


def _parse(path: Path, text: str) -> Any:
    if path.suffix.lower() == ".json":
        try:
            return json.loads(text)
        except json.JSONDecodeError as exc:
            raise ToolConfigError(
                f"{path}: line {exc.lineno}, column {exc.colno}: not valid JSON ({exc.msg})"
            ) from exc
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ToolConfigError(f"{path}: not valid TOML ({exc})") from exc


def _describe(error: Mapping[str, Any]) -> str:
    location = ".".join(str(part) for part in error.get("loc", ()))
    message = str(error.get("msg", "invalid value")).removeprefix("Value error, ")
    return f"{location}: {message}" if location else message


def tool_from_mapping(source: str, fields: Any) -> ToolModel:
    """Validate ``fields`` (the parsed file) into a ``ToolModel``.

    Raises
    ------
    ToolConfigError
        ``<source>: <field>: <reason>`` for the first problem (and how many more).
    """
    if not isinstance(fields, dict):
        raise ToolConfigError(
            f"{source}: a tool file holds one table of fields, got {type(fields).__name__}"
        )
    try:
        return ToolModel.model_validate(fields)
    except ValidationError as exc:
        errors = exc.errors(include_url=False, include_input=False)
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise ToolConfigError(f"{source}: {_describe(errors[0])}{more}") from exc


def load_tool(path: str | Path) -> ToolModel:
    """Read a tool model from ``path`` (``.json`` or ``.toml``).

    Parameters
    ----------
    path
        The file; its fields are those of :class:`~schemas.tool.ToolModel` (unknown fields
        are rejected; rotations as quaternions or ``{axes, degrees}`` tables).

    Returns
    -------
    ToolModel
        The validated, immutable model.

    Raises
    ------
    ToolConfigError
        If the file is missing, has another suffix, is not valid JSON/TOML (with line), or a
        field is missing, unknown or invalid (with the field's name).
    """
    source = Path(path)
    if source.suffix.lower() not in TOOL_SUFFIXES:
        raise ToolConfigError(
            f"{source}: unknown tool file format {source.suffix or '(no suffix)'!r}; "
            f"accepted suffixes are {', '.join(TOOL_SUFFIXES)}"
        )
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ToolConfigError(f"{source}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ToolConfigError(f"{source}: cannot read ({exc})") from exc
    return tool_from_mapping(str(source), _parse(source, text))
