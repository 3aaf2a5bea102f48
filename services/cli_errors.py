"""How every ``cprim`` command ends on bad input: one line on stderr, exit status 2.

The line is ``cprim: error: <message>``, the message on one line (whitespace folded), and
no traceback. Every command group (``services/cli.py``, ``services/*/cli.py`` and the
bodies they import) uses this module:

- :func:`one_line_errors`: a ``with`` block that turns a :class:`CliError`, a
  :class:`~services.errors.ServiceError` or a :class:`~pipeline.errors.PipelineError` into
  that line and ``typer.Exit(2)``;
- :class:`~services.errors.CliError`: a usage error found by a command itself (a
  :class:`~services.errors.ServiceError`, defined with the root of the services' errors and
  importable from here as before);
- :func:`parse_point`: ``X,Y,Z`` given to a flag (``--start``, ``--direction``,
  ``--workspace-min``), the one parser the executor's and the sim's commands share.

Nothing heavy is imported here, so that ``cprim --help`` stays fast.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import typer

from cprim.pipeline.errors import LogTooLargeError, PipelineError
from cprim.schemas.arrays import FloatArray
from cprim.services.errors import CliError, InvalidArgumentError, ServiceError


@contextmanager
def one_line_errors() -> Iterator[None]:
    """End the command with one line and exit status 2 on bad input (module docstring)."""
    try:
        yield
    except (PipelineError, ServiceError) as exc:  # CliError is a ServiceError
        message = " ".join(str(exc).split())
        if isinstance(exc, LogTooLargeError):
            from cprim.services.limits import limit_message  # noqa: PLC0415 - pydantic-settings

            message = limit_message(exc)  # names the variable that sets the limit
        print(f"cprim: error: {message}", file=sys.stderr)
        raise typer.Exit(2) from None


def parse_point(text: str, option: str) -> FloatArray:
    """``"X,Y,Z"`` given to ``option`` (metres), as an array of shape (3,).

    Raises
    ------
    InvalidArgumentError
        If it is not three comma-separated finite numbers.
    """
    try:
        values = [float(part) for part in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise InvalidArgumentError(f"{option} {text!r}: expected X,Y,Z, three finite numbers")
    return np.array(values)


__all__ = ["CliError", "one_line_errors", "parse_point"]
