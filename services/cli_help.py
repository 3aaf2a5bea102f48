"""How ``cprim``'s help reads, and what it costs: plain help, metavars, the help option.

:func:`tidy` runs once over the click command that typer builds from the root (every group
and command below it), before the command line is parsed:

- **Plain help** (click's formatter, not typer's rich panels): it wraps to the terminal and
  never cuts an option (at 80 columns typer's rich table cut ``--no-rotate-on-teach-stop``
  and long help words), and rendering it imports nothing: ``typer.rich_utils`` imports
  rich, ``rich.markdown``, ``markdown_it`` and ``rich.traceback``, 130 ms of CPU that put
  ``cprim --help`` over 0.3 s. ``rich_help_panel`` declarations are kept (they are ignored).

- **Metavars** say what an option takes, in the words of its name and type: ``--wait-s
  SECONDS``, ``--data-dir DIR``, ``--robot NAME``, ``--start X,Y,Z`` (typer's default is
  the Python type, ``<str>``, ``<float>``). An explicit ``metavar=`` in a declaration wins.
- **Arguments** show their metavar only (typer adds their type, ``FILE <list[Path]>``);
  flags (``--json``, ``--worker/--no-worker``) get an empty metavar (typer's rich help
  shows ``<bool>``).
- **The help option and the completion options** get ``False`` for a default instead of
  ``None``: typer (0.29) builds a pydantic ``TypeAdapter`` for a parameter whose value is
  not already a ``bool``, so every ``cprim COMMAND --help`` imported pydantic (50-100 ms)
  for the root's ``--help`` that was not given.

Only typer is imported here.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, get_args, get_origin

import typer
import typer.core

#: Metavars by parameter name (an option's or an argument's Python name).
BY_NAME = {
    "alias_name": "ALIAS",
    "api": "URL",
    "axes": "N",
    "backend": "NAME",
    "connect": "ENDPOINT",
    "count": "N",
    "database_url": "URL",
    "direction": "X,Y,Z",
    "files": "FILE",
    "host": "ADDRESS",
    "job_id": "JOB",
    "key": "KEY",
    "label": "LABEL",
    "limit": "N",
    "listen": "ENDPOINT",
    "log": "LOG",
    "log_id": "LOG",
    "log_level": "LEVEL",
    "mode": "MODE",
    "mu": "MU",
    "name": "NAME",
    "out": "DIR",
    "param": "NAME=VALUE",
    "path": "PATH",
    "port": "PORT",
    "pose_topic": "TOPIC",
    "primitive": "NAME",
    "record": "FILE",
    "ref": "REF",
    "reference_point": "X,Y,Z",
    "robot": "NAME",
    "scene": "NAME",
    "scope": "SCOPE",
    "seed": "SEED",
    "segment": "SEGMENT",
    "since": "TIME",
    "span": "START:END",
    "start": "X,Y,Z",
    "starts": "N",
    "state": "STATE",
    "status": "STATE",
    "teach": "N",
    "teacher": "NAME",
    "token": "TOKEN",
    "token_id": "TOKEN_ID",
    "until": "TIME",
    "url": "URL",
    "version": "VERSION",
    "workspace_max": "X,Y,Z",
    "workspace_min": "X,Y,Z",
    "wrench_topic": "TOPIC",
    "zenoh_password": "PASSWORD",
    "zenoh_user": "USER",
}
#: Metavars of numbers by the unit their name ends in (the longest suffix first).
BY_UNIT = (
    ("_m_s", "M/S"),
    ("_bytes", "BYTES"),
    ("_factor", "FACTOR"),
    ("_deg", "DEGREES"),
    ("_nm", "NEWTON-METRES"),
    ("_rad2", "RAD^2"),
    ("_share", "SHARE"),
    ("_ms", "MS"),
    ("_hz", "HZ"),
    ("_kg", "KG"),
    ("_s", "SECONDS"),
    ("_m", "METRES"),
    ("_n", "NEWTONS"),
)


def _element(annotation: Any) -> Any:
    # list[X] -> X (a repeatable option or a variadic argument takes one X each time)
    if get_origin(annotation) is list:
        (inner,) = get_args(annotation)
        return inner
    return annotation


def metavar_of(name: str, annotation: Any) -> str:
    """The metavar of parameter ``name`` of type ``annotation`` (module docstring)."""
    if name in BY_NAME:
        return BY_NAME[name]
    kind = _element(annotation)
    if kind in (int, float):
        for suffix, unit in BY_UNIT:
            if name.endswith(suffix):
                return unit
        return "N" if kind is int else "NUMBER"
    if isinstance(kind, type) and issubclass(kind, Path):
        return "DIR" if name.endswith("_dir") else "FILE"
    return "TEXT"


class _Argument(typer.core.TyperArgument):
    """An argument whose help shows its metavar, not also its Python type."""

    def display_type_rich(self, ctx: Any) -> str | None:  # noqa: ARG002 - typer's signature
        return None


def _tidy_parameter(param: Any) -> None:
    flag = bool(getattr(param, "is_flag", False))
    if flag and not param.expose_value and param.default is None:
        param.default = False  # the help and completion options (module docstring)
    if param.metavar is None:
        param.metavar = "" if flag else metavar_of(param.name, param.type_descriptor.annotation)
    if type(param) is typer.core.TyperArgument:
        param.__class__ = _Argument  # same fields; only the help's type column differs


def tidy(command: Any) -> Any:
    """Tidy ``command`` and everything below it (module docstring); return it."""
    command.rich_markup_mode = None  # click's plain formatter
    help_option = command.get_help_option(typer.Context(command))
    if help_option is not None:
        _tidy_parameter(help_option)
    for param in command.params:
        _tidy_parameter(param)
    for sub in getattr(command, "commands", {}).values():
        tidy(sub)
    return command


def report_usage_error(exc: typer.TyperException) -> int:
    """Print a usage error of click on stderr; return the exit status.

    ``cprim`` alone (a group without its command) prints the group's help, as click does;
    any other usage error is :func:`usage_error_line`.
    """
    if type(exc).__name__ == "NoArgsIsHelpError":  # typer tells it by name too (rich_utils)
        print(exc.format_message(), file=sys.stderr)
    else:
        print(f"cprim: error: {usage_error_line(exc)}", file=sys.stderr)
    return int(getattr(exc, "exit_code", 2))


def usage_error_line(exc: typer.TyperException) -> str:
    """A usage error of click in one line: the command, the problem, where the help is.

    ``cprim learn: missing argument 'FILE' (see cprim learn --help)``.
    """
    message = " ".join(exc.format_message().split())
    message = message[:1].lower() + message[1:]
    ctx = getattr(exc, "ctx", None)
    if ctx is None:
        return message
    return f"{ctx.command_path}: {message.rstrip('.')} (see {ctx.command_path} --help)"


__all__ = ["BY_NAME", "BY_UNIT", "metavar_of", "report_usage_error", "tidy", "usage_error_line"]
