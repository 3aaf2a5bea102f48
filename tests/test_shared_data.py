"""The rule for tests that need ``../shared/data``: skip outside CI, fail under ``CI=true``.

The data (the real hand-held recordings) lives next to the repository, not in it, so a
fresh clone may lack it. A test that needs it asks :func:`helpers.shared_data`, which skips
the test with a reason naming the path, except under ``CI=true``, where a skipped test
would hide that it never ran: there it fails.
"""

from __future__ import annotations

import re
from pathlib import Path

import helpers
import pytest


@pytest.fixture
def missing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``helpers.SHARED_DATA`` pointed at a folder that does not exist."""
    folder = tmp_path / "no-shared-data"
    monkeypatch.setattr(helpers, "SHARED_DATA", folder)
    return folder


def test_missing_data_fails_under_ci(missing: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception) as failed:
        helpers.shared_data("invariants_mat")
    assert str(missing / "invariants_mat") in str(failed.value)
    assert "CI=true" in str(failed.value)


def test_missing_data_skips_naming_the_path_outside_ci(
    missing: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception) as skipped:
        helpers.shared_data("invariants_mat", "contour")
    assert str(missing / "invariants_mat" / "contour") in str(skipped.value)


def test_present_data_is_returned_under_ci(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "invariants_mat").mkdir()
    monkeypatch.setattr(helpers, "SHARED_DATA", tmp_path)
    monkeypatch.setenv("CI", "true")
    assert helpers.shared_data("invariants_mat") == tmp_path / "invariants_mat"


def test_no_test_finds_the_shared_folder_by_itself() -> None:
    # Every test that needs ../shared goes through helpers, so the rule above holds for it.
    tests = Path(__file__).resolve().parent
    own_path = re.compile(r"""["']shared["']|["']\.\./shared""")
    offenders = [
        f"{path.relative_to(tests)}:{number}"
        for path in sorted(tests.rglob("*.py"))
        if path.name not in {"helpers.py", Path(__file__).name}
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if own_path.search(line)
    ]
    assert not offenders, f"build ../shared paths with helpers.shared_data: {offenders}"
