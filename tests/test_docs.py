"""The documentation cannot rot silently: every link and every section it is pointed at exist.

- Every relative link of ``docs/*.md`` and of the READMEs (``[text](target)`` and
  ``[label]: target``, outside code) names a file or folder that exists, and its
  ``#anchor``, if any, a heading of that file (GitHub's anchors).
- Every ``docs/<page>.md#section`` named anywhere in the code, the tests or the pages
  (comments and docstrings point there) names a page and a heading that exist.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
from helpers import ROOT

#: Folders never searched for pages or code: tools' caches, outputs, environments.
SKIPPED_DIRS = {"__pycache__", "demo-out", "results", "node_modules"}

_FENCE = re.compile(r"^(```|~~~).*?^\1", re.MULTILINE | re.DOTALL)
_CODE_SPAN = re.compile(r"(`+).+?\1", re.DOTALL)
_INLINE = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_REFERENCE = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+\"[^\"]*\")?\s*$", re.MULTILINE)
_HEADING = re.compile(r"^#{1,6}\s+(.+?)\s*#*\s*$", re.MULTILINE)
_SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")
_DOCS_REF = re.compile(r"\bdocs/([A-Za-z0-9_-]+\.md)(#[A-Za-z0-9_-]+)?")


def _files(suffix: str) -> Iterator[Path]:
    """Files of the repository with ``suffix``, outside hidden and generated folders."""
    for folder, subfolders, names in os.walk(ROOT):
        subfolders[:] = sorted(
            name for name in subfolders if not name.startswith(".") and name not in SKIPPED_DIRS
        )
        yield from (Path(folder) / name for name in sorted(names) if name.endswith(suffix))


def pages() -> list[Path]:
    """The pages whose links are checked: ``docs/*.md`` and every README."""
    return sorted({*ROOT.glob("docs/*.md"), *(p for p in _files(".md") if p.name == "README.md")})


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: its text, lower-case, punctuation out, spaces as ``-``."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link shows its text
    text = text.replace("`", "").replace("*", "").lower()
    text = "".join(c for c in text if c.isalnum() or c in " -_")
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """Every heading anchor of ``page``; repeated headings get ``-1``, ``-2``, ... as on GitHub."""
    seen: dict[str, int] = {}
    found: set[str] = set()
    for heading in _HEADING.findall(_FENCE.sub("", page.read_text(encoding="utf-8"))):
        base = slug(heading)
        count = seen.get(base, 0)
        seen[base] = count + 1
        found.add(base if count == 0 else f"{base}-{count}")
    return found


def links(page: Path) -> list[str]:
    """The link targets of ``page``, outside fenced code and code spans."""
    text = _CODE_SPAN.sub("", _FENCE.sub("", page.read_text(encoding="utf-8")))
    return [*_INLINE.findall(text), *_REFERENCE.findall(text)]


def broken_links(page: Path) -> list[str]:
    """``target: why`` for each relative link of ``page`` that leads nowhere."""
    problems = []
    for target in links(page):
        if _SCHEME.match(target):
            continue  # a URL: not checked here (no network)
        path_part, _, anchor = target.partition("#")
        destination = (page.parent / path_part).resolve() if path_part else page
        if not destination.exists():
            problems.append(f"{target}: no such file")
        elif anchor and destination.suffix == ".md" and anchor not in anchors(destination):
            problems.append(f"{target}: no heading #{anchor} in {destination.name}")
    return problems


def broken_docs_refs(text: str) -> list[str]:
    """Each ``docs/<page>.md#section`` in ``text`` whose page or section does not exist."""
    problems = []
    for name, anchor in _DOCS_REF.findall(text):
        page = ROOT / "docs" / name
        if not page.is_file():
            problems.append(f"docs/{name}: no such page")
        elif anchor and anchor[1:] not in anchors(page):
            problems.append(f"docs/{name}{anchor}: no such section")
    return problems


def test_the_pages_exist_and_the_readme_links_them() -> None:
    names = {page.name for page in ROOT.glob("docs/*.md")}
    assert {"README.md", "architecture.md", "contracts.md", "algorithm.md"} <= names
    assert "decisions.md" in names
    targets = set(links(ROOT / "README.md"))
    assert "docs/README.md" in targets


@pytest.mark.parametrize("page", pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_leads_somewhere(page: Path) -> None:
    assert broken_links(page) == [], page


def test_every_docs_section_named_in_the_tree_exists() -> None:
    problems = [
        f"{path.relative_to(ROOT)}: {problem}"
        for suffix in (".py", ".md", ".toml", ".yml", ".json5")
        for path in _files(suffix)
        if path != Path(__file__).resolve()  # its own examples of broken references
        for problem in broken_docs_refs(path.read_text(encoding="utf-8"))
    ]
    assert problems == []


def test_the_checker_finds_a_broken_link_and_a_missing_section(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text(
        "# A page\n\n## Second part\n\nSee [here](#second-part), [there](other.md), "
        "[self](page.md#a-page), [gone](#first-part) and `[not a link](nowhere.md)`.\n"
        "```\n[in code](nowhere.md)\n```\n",
        encoding="utf-8",
    )
    assert broken_links(page) == [
        "other.md: no such file",
        "#first-part: no heading #first-part in page.md",
    ]
    assert broken_docs_refs("see docs/algorithm.md#windows") == []
    assert broken_docs_refs("see docs/algorithm.md#no-such-step") == [
        "docs/algorithm.md#no-such-step: no such section"
    ]
    assert broken_docs_refs("see docs/no-such-page.md") == ["docs/no-such-page.md: no such page"]


def test_slugs_follow_github() -> None:
    assert slug("Back to 3-D") == "back-to-3-d"
    assert slug("The `cprim` metadata, again!") == "the-cprim-metadata-again"
    assert slug("Step 1: windows") == "step-1-windows"
