"""The import contract between the packages: who may import whom (issue 12, "Strict layering").

Every module's imports are read with ``ast``: at module level, inside functions (a lazy
import is still a dependency) and under ``TYPE_CHECKING``. Importing ``a.b.c`` imports
``a`` and ``a.b`` too. The layering rules hold on the whole import graph of the project's
modules, transitively, so that no chain through a third module breaks them:

1. ``schemas`` imports neither ``pipeline`` nor ``services``;
2. ``pipeline`` imports nothing of ``services``;
3. ``services.robotbus`` (the bus contract ``ingest``, ``sim`` and ``executor`` build on)
   imports no other service package: only itself and ``services.errors``;
4. ``services.executor`` imports neither ``mujoco`` nor ``services.sim`` (the cell is
   handed to it: ``services.cell_run``);
5. ``services.sim`` imports nothing of ``services.executor``;
6. no product module (``schemas``, ``pipeline``, ``services``) imports the tests (``tests``,
   ``harness``, ``helpers``, ...: any module of ``tests/``);
7. no module imports a private name (``_x``, or a name from a module ``_x``) of another
   package (direct imports, tests and benchmarks included);
8. the project's packages are imported by their installed name, ``cprim.schemas``,
   ``cprim.pipeline``, ``cprim.services`` (``pyproject.toml`` maps the top-level folders
   under ``cprim``): a bare ``import services.x`` would load a second copy of the module
   from a checkout and fail from the wheel.

The rules name the modules by their folders (``services.sim`` is ``cprim.services.sim``).

Run it alone: ``.venv/bin/python -m pytest -q tests/test_layering.py``. The synthetic trees
below show that each rule catches what it forbids.
"""

from __future__ import annotations

import ast
import re
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PRODUCT = ("schemas", "pipeline", "services")
SCANNED = (*PRODUCT, "bench", "tests")


@dataclass(frozen=True)
class Edge:
    """``source`` imports ``target`` at ``line``: a project module, or an external top-level name.

    ``full`` is the dotted name as written (resolved if relative), ``names`` what a
    ``from`` import takes from it.
    """

    source: str
    target: str
    line: int
    full: str
    names: tuple[str, ...] = ()


def module_files(root: Path, packages: tuple[str, ...] = SCANNED) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file under ``root/<package>``."""
    found = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


def _is_package(name: str, files: dict[str, Path]) -> bool:
    return name in files and files[name].name == "__init__.py"


def _package_of(name: str, files: dict[str, Path]) -> str:
    return name if _is_package(name, files) else name.rpartition(".")[0]


def _resolve(source: str, node: ast.ImportFrom, files: dict[str, Path]) -> str:
    if not node.level:
        return node.module or ""
    base = _package_of(source, files).split(".")
    base = base[: len(base) - (node.level - 1)]
    return ".".join([*base, node.module] if node.module else base)


#: The installed name the product folders are mapped under (rule 8).
NAMESPACE = "cprim"


def _folder_name(target: str) -> str:
    """``cprim.services.x`` -> ``services.x``: the module by its folder."""
    head, _, rest = target.partition(".")
    if head == NAMESPACE and rest.split(".")[0] in PRODUCT:
        return rest
    return target


def _with_parents(target: str) -> list[str]:
    parts = target.split(".")
    return [".".join(parts[: i + 1]) for i in range(len(parts))]


def edges_of(source: str, files: dict[str, Path]) -> list[Edge]:
    """What ``source`` imports: project modules (and their parent packages), or externals."""
    tree = ast.parse(files[source].read_text(encoding="utf-8"), str(files[source]))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [(_folder_name(alias.name), ()) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = _folder_name(_resolve(source, node, files))
            names = tuple(alias.name for alias in node.names)
            submodules = [f"{module}.{name}" for name in names if f"{module}.{name}" in files]
            targets = [(module, names), *((sub, ()) for sub in submodules)]
        else:
            continue
        for target, names in targets:
            if target.split(".")[0] not in SCANNED:
                found.append(Edge(source, target.split(".")[0], node.lineno, target, names))
                continue
            for parent in _with_parents(target):
                # The target itself even if it is missing: an import of it all the same.
                if (parent in files or parent == target) and parent != source:
                    taken = names if parent == target else ()
                    found.append(Edge(source, parent, node.lineno, parent, taken))
    return found


def import_graph(files: dict[str, Path]) -> dict[str, list[Edge]]:
    """Module -> its import edges, for every module of ``files``."""
    return {name: edges_of(name, files) for name in files}


def _within(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def chain_to(
    graph: dict[str, list[Edge]], source: str, forbidden: Callable[[str], bool]
) -> list[str] | None:
    """The shortest import chain from ``source`` to a ``forbidden`` module, if there is one."""
    came_from: dict[str, str | None] = {source: None}
    queue = deque([source])
    while queue:
        current = queue.popleft()
        for edge in graph.get(current, []):
            if edge.target in came_from:
                continue
            came_from[edge.target] = current
            if forbidden(edge.target):
                chain = [edge.target]
                step: str | None = current
                while step is not None:
                    chain.append(step)
                    step = came_from[step]
                return chain[::-1]
            queue.append(edge.target)
    return None


def _robotbus_may_not(name: str) -> bool:
    # Only itself and services.errors of the services (``services`` is the root package).
    return (
        _within(name, "services")
        and name not in ("services", "services.errors")
        and not _within(name, "services.robotbus")
    )


#: Rules 1-5: a package, and what it must not import (directly or through others).
LAYERS: tuple[tuple[str, Callable[[str], bool]], ...] = (
    ("schemas", lambda name: _within(name, "pipeline") or _within(name, "services")),
    ("pipeline", lambda name: _within(name, "services")),
    ("services.robotbus", _robotbus_may_not),
    ("services.executor", lambda name: _within(name, "services.sim") or name == "mujoco"),
    ("services.sim", lambda name: _within(name, "services.executor")),
)


def layer_violations(graph: dict[str, list[Edge]]) -> list[str]:
    """Rules 1-5 of the module docstring, one line per module that breaks one, with the chain."""
    problems = []
    for layer, forbidden in LAYERS:
        for source in sorted(name for name in graph if _within(name, layer)):
            chain = chain_to(graph, source, forbidden)
            if chain is not None:
                problems.append(f"{layer} must not import {chain[-1]}: {' -> '.join(chain)}")
    return problems


def names_in_tests(root: Path) -> set[str]:
    """Top-level names the tests' modules are importable as (``tests/`` and its helpers)."""
    return (
        {"tests"}
        | {path.stem for path in (root / "tests").rglob("*.py")}
        | {path.name for path in (root / "tests").rglob("*") if (path / "__init__.py").exists()}
    )


def imports_of_the_tests(graph: dict[str, list[Edge]], root: Path) -> list[str]:
    """Rule 6: product modules import nothing of ``tests/``."""
    names = names_in_tests(root)
    return [
        f"{edge.source} imports the tests' {edge.target} (line {edge.line})"
        for source, edges in graph.items()
        if source.split(".")[0] in PRODUCT
        for edge in edges
        if edge.target.split(".")[0] in names
    ]


def _private(part: str) -> bool:
    return part.startswith("_") and not (part.startswith("__") and part.endswith("__"))


def private_violations(graph: dict[str, list[Edge]], files: dict[str, Path]) -> list[str]:
    """Rule 7: a private module or name is imported only within the package that has it."""
    problems = []
    for source, edges in graph.items():
        package = _package_of(source, files)
        for edge in edges:
            for name in edge.names or ("",):
                parts = [*edge.full.split("."), *([name] if name else [])]
                index = next((i for i, part in enumerate(parts) if _private(part)), None)
                if index is None:
                    continue
                holder = ".".join(parts[:index])
                owner = holder if _is_package(holder, files) else holder.rpartition(".")[0]
                if owner != package:
                    what = ".".join(parts[: index + 1])
                    problems.append(f"{source} imports private {what} (line {edge.line})")
    return sorted(set(problems))


SELF = "tests.test_layering"
#: An import of a product package written as code inside a string (``python -c`` programs,
#: doctests): ``from services.x import y``, ``import pipeline.logs``.
_CODE_IN_TEXT = re.compile(rf"(?:^|[;\s>])(?:from|import) ({'|'.join(PRODUCT)})(?=[.\s])")


def bare_imports(files: dict[str, Path]) -> list[str]:
    """Rule 8: absolute imports of the product packages go through ``cprim``.

    In code and in code held by strings (a child's ``-c`` program, a doctest), which a
    checkout runs from its root but the wheel cannot.
    """
    problems = []
    for source, path in files.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                if source == SELF:  # the synthetic trees below are forbidden code on purpose
                    continue
                problems.extend(
                    f"{source} imports {match[1]} without {NAMESPACE}. in a string "
                    f"(line {node.lineno})"
                    for match in _CODE_IN_TEXT.finditer(node.value)
                )
                continue
            if isinstance(node, ast.Import):
                written = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                written = [node.module or ""]
            else:
                continue
            problems.extend(
                f"{source} imports {name} without {NAMESPACE}. (line {node.lineno})"
                for name in written
                if name.split(".")[0] in PRODUCT
            )
    return problems


def violations(root: Path) -> list[str]:
    """Every breach of the contract in the tree at ``root`` (module docstring)."""
    files = module_files(root)
    graph = import_graph(files)
    return [
        *layer_violations(graph),
        *imports_of_the_tests(graph, root),
        *private_violations(graph, files),
        *bare_imports(files),
    ]


def test_the_tree_keeps_the_import_contract():
    assert violations(ROOT) == []


# ----------------------------------------------------------------- synthetic trees
def write_tree(root: Path, modules: dict[str, str]) -> Path:
    """Write ``{"a/b.py": source}`` under ``root``, with an empty ``__init__.py`` per folder."""
    for relative, source in modules.items():
        path = root / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(source, encoding="utf-8")
        for folder in path.relative_to(root).parents:
            if folder != Path() and not (root / folder / "__init__.py").exists():
                (root / folder / "__init__.py").write_text("", encoding="utf-8")
    for package in SCANNED:
        (root / package).mkdir(exist_ok=True)
    return root


@pytest.mark.parametrize(
    ("modules", "expected"),
    [
        ({"schemas/a.py": "from cprim.pipeline import b\n"}, "schemas must not import pipeline"),
        (
            {"pipeline/a.py": "def f():\n    from cprim.services.x import y\n"},  # a lazy import
            "pipeline must not import services",
        ),
        (
            {"services/robotbus/a.py": "import cprim.services.ingest.keys\n"},
            "services.robotbus must not import services.ingest",
        ),
        (
            {"services/executor/a.py": "import mujoco\n"},
            "services.executor must not import mujoco",
        ),
        (
            {  # through a module outside both packages
                "services/executor/a.py": "from cprim.services import wiring\n",
                "services/wiring.py": "from cprim.services.sim.cell import Cell\n",
            },
            (
                "services.executor must not import services.sim.cell: services.executor.a -> "
                "services.wiring -> services.sim.cell"
            ),
        ),
        (
            {"services/sim/a.py": "from ..executor import run\n"},  # relative
            "services.sim must not import services.executor",
        ),
        (
            {"services/a.py": "from harness import launch\n", "tests/harness/launch.py": ""},
            "services.a imports the tests' harness",
        ),
        (
            {"services/sim/a.py": "from cprim.services.cli import _one_line_errors\n"},
            "services.sim.a imports private services.cli._one_line_errors",
        ),
        (
            {"tests/test_a.py": "from cprim.pipeline.logs._common import build\n"},
            "tests.test_a imports private pipeline.logs._common",
        ),
        (
            {"services/a.py": "import services.errors\n"},
            "services.a imports services.errors without cprim.",
        ),
        (
            {"bench/a.py": "from pipeline import learn\n"},
            "bench.a imports pipeline without cprim.",
        ),
        (
            {"services/a.py": 'CMD = ["python", "-c", "from services.cli import main; main()"]\n'},
            "services.a imports services without cprim. in a string",
        ),
    ],
)
def test_a_forbidden_import_is_caught(tmp_path, modules, expected):
    found = violations(write_tree(tmp_path, modules))
    assert any(problem.startswith(expected) for problem in found), found


def test_what_the_contract_allows_passes(tmp_path):
    tree = {
        "schemas/a.py": "import numpy\n",
        "pipeline/a.py": "from cprim.schemas import a\n",
        "pipeline/logs/__init__.py": "from cprim.pipeline.logs._common import x\n",
        "pipeline/logs/_common.py": "x = 1\n",
        "pipeline/logs/csv.py": "from ._common import x\n",  # private, same package
        "services/errors.py": "",
        "services/robotbus/a.py": "from cprim.services.errors import E\nfrom . import b\n",
        "services/robotbus/b.py": "",
        "services/executor/a.py": "from cprim.services.robotbus import a\n",
        "services/sim/a.py": "from cprim.services.robotbus import a\n",
        "services/wiring.py": (
            "from cprim.services.executor import a\nfrom cprim.services.sim import a\n"
        ),
        "bench/a.py": "from tests.harness import launch\n",
        "tests/harness/launch.py": "from cprim.services.wiring import x\n",
    }
    assert violations(write_tree(tmp_path, tree)) == []
