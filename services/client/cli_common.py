"""What the registry's commands share: ``--url``/``--token``/``--json``, errors, output.

Only typer is imported here at module level: httpx, the models and rich load inside the
commands, so that ``cprim --help`` stays fast.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Annotated

import typer

if TYPE_CHECKING:
    from pydantic import BaseModel
    from rich.console import Console

    from cprim.services.client.client import Client

UrlOption = Annotated[
    str | None,
    typer.Option("--url", help="The API's URL (env CPRIM_API_URL; default http://127.0.0.1:8000)."),
]
TokenOption = Annotated[str | None, typer.Option("--token", help="Bearer token (env CPRIM_TOKEN).")]
JsonOption = Annotated[
    bool, typer.Option("--json", help="Print the API's JSON body instead of a table.")
]


@contextmanager
def failures() -> Iterator[None]:
    """Every failure in one line, ``cprim: error: ...``, exit 2.

    An API error names its request, status, code and field; a 401 says how to give a token.
    """
    from cprim.services.cli_errors import CliError, one_line_errors
    from cprim.services.client.errors import UnauthorizedError

    with one_line_errors():
        try:
            yield
        except UnauthorizedError as exc:
            raise CliError(f"{exc}: give a token with --token or CPRIM_TOKEN") from None
        except OSError as exc:
            raise CliError(f"{exc.filename or 'file'}: {exc.strerror or exc}") from None


def connect(url: str | None, token: str | None) -> Client:
    """A client of the API named by ``--url``/``--token`` or the environment."""
    from cprim.services.client.client import Client

    return Client.from_env(url, token)


def console() -> Console:
    """Rich output on stdout; wide enough for the tables when it is a pipe or a file."""
    from rich.console import Console

    out = Console()
    return out if out.is_terminal else Console(width=160)


def print_json(body: BaseModel | bytes) -> None:
    """One JSON body on one line of stdout (a model as the API serialises it)."""
    text = body.decode("utf-8") if isinstance(body, bytes) else body.model_dump_json()
    sys.stdout.write(text.strip() + "\n")


def note(message: str) -> None:
    """A line for people on stderr (stdout stays the result)."""
    print(message, file=sys.stderr)


__all__ = [
    "JsonOption",
    "TokenOption",
    "UrlOption",
    "connect",
    "console",
    "failures",
    "note",
    "print_json",
]
