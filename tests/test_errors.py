"""The error trees (issue 12, item 6): one root per side, an ``errors.py`` per package.

- Every exception class of an ``errors.py`` (``pipeline/``, ``services/``) derives from
  ``PipelineError`` or ``ServiceError``; no module of ``pipeline/`` or ``services/`` defines
  an exception elsewhere (but for :data:`NOT_ERRORS`). ``schemas/`` imports neither tree:
  its few exceptions subclass ``ValueError``, beside their models, as pydantic expects.
- No two classes of the product share a name (a deprecated old name, resolved by a
  module's ``__getattr__``, is the one exception: it warns).
- Each ``errors.py`` draws its tree in its docstring: every class it defines is drawn,
  under its own base; the root (``services/errors.py``) draws every service error and the
  module it lives in.
- The names scripts imported from the old places still import, with a
  ``DeprecationWarning`` naming the new place; the product uses none of them.
- ``one_line_errors`` turns every class of both trees into one line and exit status 2.
"""

from __future__ import annotations

import ast
import builtins
import re
import warnings
from importlib import import_module
from pathlib import Path
from types import ModuleType

import pytest
import typer
from helpers import ROOT, assert_one_line_error
from typer.testing import CliRunner

from cprim.pipeline.errors import LogTooLargeError, PipelineError
from cprim.services.api.errors import RouteError
from cprim.services.cli_errors import one_line_errors
from cprim.services.client.errors import ApiError
from cprim.services.errors import ServiceError

PRODUCT = ("pipeline", "schemas", "services")

#: Exceptions that are not errors, where they are defined, and why they may stay there.
NOT_ERRORS = {
    "services.dashboard.render.PageExit": "ends a page request with its response",
}

#: Every name ``services.errors`` exported before it was split (scripts may import them).
OLD_SERVICE_NAMES = (
    "ApiClientError",
    "ApiRefusedError",
    "ApiUnreachableError",
    "BadKeyError",
    "BadMessageError",
    "CatalogError",
    "ConfigError",
    "ConflictError",
    "DatabaseUnavailableError",
    "IngestError",
    "InvalidParameterError",
    "InvalidRecordError",
    "InvalidStartError",
    "LearningLimitError",
    "LeaseLostError",
    "LogNotFoundError",
    "NotFoundError",
    "RecoveryError",
    "RegistryError",
    "RobotLinkError",
    "ServiceError",
    "SimulationError",
    "StartOffSurfaceError",
    "StorageFullError",
    "UnknownSceneError",
    "UploadError",
    "UploadTooLargeError",
)

#: Modules with deprecated old names: their ``MOVED`` tables.
DEPRECATING = ("cprim.services.errors", "cprim.services.api.errors")

_TREE_LINE = re.compile(r"^(?P<lead>(?:[|' ] {3})*)[|']-- (?P<names>\w+(?:, \w+)*)(?P<rest>.*)$")
_WHERE = re.compile(r"\b((?:pipeline|services)/(?:\w+/)*errors\.py)\b")


def _dotted(path: Path) -> str:
    """``services/ingest/errors.py`` -> ``services.ingest.errors``."""
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


def error_files() -> list[Path]:
    """Every ``errors.py`` of the product packages."""
    return sorted(path for package in PRODUCT for path in (ROOT / package).rglob("errors.py"))


def product_files() -> list[Path]:
    """Every module of the product packages."""
    return sorted(path for package in PRODUCT for path in (ROOT / package).rglob("*.py"))


def load(path: Path) -> ModuleType:
    """The module of ``path`` by its installed name (``cprim.services...``)."""
    return import_module(f"cprim.{_dotted(path)}")


def defined_errors(module: ModuleType) -> list[type[BaseException]]:
    """The exception classes ``module`` defines (not those it imports)."""
    return [
        value
        for value in vars(module).values()
        if isinstance(value, type)
        and issubclass(value, BaseException)
        and value.__module__ == module.__name__
    ]


def all_errors() -> dict[str, type[BaseException]]:
    """Name -> class, for every class of every ``errors.py`` (a repeated name fails)."""
    found: dict[str, type[BaseException]] = {}
    for path in error_files():
        for cls in defined_errors(load(path)):
            assert found.setdefault(cls.__name__, cls) is cls, f"{cls.__name__} defined twice"
    return found


def drawn_tree(docstring: str | None) -> dict[str, tuple[str | None, str | None]]:
    """Name -> (its parent, the ``errors.py`` named beside it) of the docstring's tree.

    The tree is the last literal block (after ``::``): a root line, then one line per
    class (or comma-separated classes) with ``|--`` or ``'--``, four columns a level.
    """
    text = docstring or ""
    assert "::\n" in text, "no tree drawn"
    block = text.rsplit("::\n", 1)[1].splitlines()
    tree: dict[str, tuple[str | None, str | None]] = {}
    parents: list[str] = []
    for indented in block:
        if not indented.strip():
            continue
        if not indented.startswith("    "):
            break
        line = indented[4:]
        match = _TREE_LINE.match(line)
        if match is None:
            root = line.split()[0]
            parents = [root]
            where = _WHERE.search(line)
            tree[root] = (None, where.group(1) if where else None)
            continue
        depth = len(match["lead"]) // 4 + 1
        where = _WHERE.search(match["rest"])
        names = match["names"].split(", ")
        for name in names:
            tree[name] = (parents[depth - 1], where.group(1) if where else None)
        parents[depth:] = [names[-1]]
    return tree


@pytest.mark.parametrize("path", error_files(), ids=_dotted)
def test_each_error_is_rooted(path):
    module = load(path)
    classes = defined_errors(module)
    root = PipelineError if path.relative_to(ROOT).parts[0] == "pipeline" else ServiceError
    assert classes, f"{_dotted(path)} defines no error"
    for cls in classes:
        assert issubclass(cls, root), f"{cls.__qualname__} is not a {root.__name__}"


@pytest.mark.parametrize("path", error_files(), ids=_dotted)
def test_each_tree_draws_its_classes_under_their_bases(path):
    module = load(path)
    tree = drawn_tree(module.__doc__)
    known = all_errors()
    for cls in defined_errors(module):
        assert cls.__name__ in tree, f"{_dotted(path)}: {cls.__name__} is not drawn"
    for name, (parent, _where) in tree.items():
        assert name in known, f"{_dotted(path)} draws {name}, which no errors.py defines"
        if parent is not None:
            base = known[name].__bases__[0].__name__
            assert parent == base, f"{_dotted(path)} draws {name} under {parent}, not {base}"


def test_the_root_draws_every_service_error_where_it_lives():
    tree = drawn_tree(import_module("cprim.services.errors").__doc__)
    for name, cls in all_errors().items():
        if not issubclass(cls, ServiceError):
            continue
        assert name in tree, f"services/errors.py does not draw {name}"
    placed = {name: where for name, (_parent, where) in tree.items() if where is not None}
    assert placed, "the root names no module"
    for name, where in placed.items():
        module = all_errors()[name].__module__
        assert module == "cprim." + where.removesuffix(".py").replace("/", "."), (name, where)


def test_the_pipeline_draws_every_pipeline_error():
    tree = drawn_tree(import_module("cprim.pipeline.errors").__doc__)
    pipeline = {name for name, cls in all_errors().items() if issubclass(cls, PipelineError)}
    assert pipeline <= set(tree)


def _class_definitions() -> dict[str, list[str]]:
    """Class name -> where the product defines a class of that name (``module:line``)."""
    found: dict[str, list[str]] = {}
    for path in product_files():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                found.setdefault(node.name, []).append(f"{_dotted(path)}:{node.lineno}")
    return found


def _base_names(node: ast.ClassDef) -> set[str]:
    return {base.id if isinstance(base, ast.Name) else ast.unparse(base) for base in node.bases}


def test_no_error_name_has_two_meanings():
    errors = all_errors()
    builtin = {name for name in dir(builtins) if name.endswith(("Error", "Exception"))}
    repeated = {
        name: places
        for name, places in _class_definitions().items()
        if len(places) > 1 and (name in errors or name.endswith(("Error", "Exception")))
    }
    assert repeated == {}
    shadowed = sorted(set(errors) & builtin)
    assert shadowed == [], "an error named like a builtin"


def test_errors_are_defined_in_errors_modules():
    errors = set(all_errors())
    exception_bases = errors | {"Exception", "BaseException", "ValueError", "RuntimeError"}
    outside = []
    for path in product_files():
        if path.name == "errors.py" or path.relative_to(ROOT).parts[0] == "schemas":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef) and _base_names(node) & exception_bases:
                where = f"{_dotted(path)}.{node.name}"
                if where not in NOT_ERRORS:
                    outside.append(where)
    assert outside == []


@pytest.mark.parametrize("name", OLD_SERVICE_NAMES)
def test_an_old_services_errors_name_still_imports(name):
    module = import_module("cprim.services.errors")
    moved = module.MOVED.get(name)
    if moved is None:  # it stayed: no warning
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            namespace: dict[str, object] = {}
            exec(f"from cprim.services.errors import {name}", namespace)  # noqa: S102
        assert namespace[name] is getattr(module, name)
        return
    where, new_name = moved
    new = getattr(import_module(where), new_name)
    namespace = {}
    with pytest.warns(DeprecationWarning, match=re.escape(f"use {where}.{new_name}")):
        exec(f"from cprim.services.errors import {name}", namespace)  # noqa: S102
    assert namespace[name] is new
    assert issubclass(new, ServiceError)


@pytest.mark.parametrize("module_name", DEPRECATING)
def test_deprecated_names_warn_and_resolve(module_name):
    module = import_module(module_name)
    assert module.MOVED, "nothing deprecated"
    for name, (where, new_name) in module.MOVED.items():
        assert name not in vars(module), f"{name} is still defined: __getattr__ never runs"
        with pytest.warns(DeprecationWarning, match=re.escape(f"{module_name}.{name}")):
            found = getattr(module, name)
        assert found is getattr(import_module(where), new_name)
    with pytest.raises(AttributeError, match="no attribute 'NoSuchError'"):
        module.NoSuchError  # noqa: B018 - the attribute access is the test


def test_the_api_internal_error_has_its_old_name_deprecated():
    with pytest.warns(DeprecationWarning, match="cprim.services.api.errors.RouteError"):
        old = import_module("cprim.services.api.errors").ApiError
    assert old is RouteError
    assert old is not ApiError  # the public name keeps its meaning (cprim.ApiError)
    assert import_module("cprim").ApiError is ApiError


def test_the_product_imports_no_deprecated_name():
    moved = {name: import_module(name).MOVED for name in DEPRECATING}
    uses = []
    for path in product_files():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module in moved:
                uses.extend(
                    f"{_dotted(path)}:{node.lineno} {alias.name}"
                    for alias in node.names
                    if alias.name in moved[node.module]
                )
    assert uses == []


def _instance(cls: type[BaseException]) -> BaseException:
    """An instance of ``cls`` with a two-line message, whatever its constructor takes."""
    if issubclass(cls, LogTooLargeError):
        return cls("too\nlarge", limit="max_chunk_bytes", limit_bytes=1024)
    exc = cls.__new__(cls)
    Exception.__init__(exc, f"bad {cls.__name__}\n  on two lines")
    return exc


@pytest.mark.parametrize("name", sorted(all_errors()))
def test_cprim_ends_every_error_with_one_line_and_status_2(name):
    exc = _instance(all_errors()[name])
    app = typer.Typer()

    @app.command()
    def fail() -> None:
        with one_line_errors():
            raise exc

    line = assert_one_line_error(CliRunner().invoke(app, []))
    if not isinstance(exc, LogTooLargeError):
        assert line == f"cprim: error: bad {name} on two lines"
