"""Helpers every test tree shares (imported as ``helpers``: tests/conftest.py puts it on the path).

- :func:`wait_until` polls observable state until it holds, instead of sleeping;
- :data:`STARTUP_TIMEOUT_S` bounds the wait for a child process (``cprim serve``, an
  ingest, a robot) to start;
- :func:`assert_one_line_error` checks the CLI's bad-input contract (one line, exit 2);
- :func:`shared_data` finds ``../shared/data`` next to the repository, and skips the test
  when it is missing, except under ``CI=true``, where it fails (CI must run those tests).
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import TYPE_CHECKING, Protocol, TypeVar

import pytest
from harness.launch import STARTUP_TIMEOUT_S  # noqa: F401 - re-exported: one value

if TYPE_CHECKING:
    from collections.abc import Callable

ROOT = Path(__file__).resolve().parents[1]
#: ``../shared/data`` next to the repository: the real recordings some tests read.
SHARED_DATA = ROOT.parent / "shared" / "data"
T = TypeVar("T")


def wait_until(predicate: Callable[[], T], timeout_s: float = 60.0, what: str = "condition") -> T:
    """Poll ``predicate`` until it returns something true, and return that.

    The poll interval only bounds how late the change is seen; the timeout is generous so
    that a loaded machine is slow, not wrong. Fails naming ``what`` after ``timeout_s``.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        time.sleep(0.01)


class _Finished(Protocol):
    stderr: str


def assert_one_line_error(result: _Finished, *needles: str) -> str:
    """``result`` (a ``subprocess`` run or a typer ``CliRunner`` result) is a bad-input exit.

    Exit status 2, exactly one line on stderr starting with ``cprim: error: ``, no
    traceback, and every needle in that line. Returns the line.
    """
    code = getattr(result, "returncode", getattr(result, "exit_code", None))
    stdout = getattr(result, "stdout", "")
    assert code == 2, (code, stdout, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("cprim: error: "), lines[0]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    return lines[0]


def shared_data_path(*parts: str) -> Path:
    """``../shared/data/<parts>`` next to the repository (whether or not it exists)."""
    return SHARED_DATA.joinpath(*parts)


def shared_data(*parts: str) -> Path:
    """``../shared/data/<parts>`` next to the repository, which must exist.

    Missing, the calling test is skipped, or fails under ``CI=true``.
    """
    path = shared_data_path(*parts)
    if not path.exists():
        message = f"real recordings not found at {path} (../shared/data next to the repository)"
        if os.environ.get("CI") == "true":
            pytest.fail(f"{message}; CI=true: the tests that read them must run")
        pytest.skip(message)
    return path
