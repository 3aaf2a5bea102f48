"""The wheel installs one top-level name, ``cprim``, and imports from itself (issue 12).

The wheel is built with uv (``uv build``; setuptools builds it) from a copy of the
checkout's sources in a temporary folder (a build writes ``build/`` and ``*.egg-info`` next
to the sources), unpacked into ``tmp_path`` and imported from there by a child Python that
puts the unpacked folder first on its path, so each module comes from the wheel.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
UV = Path(sys.executable).with_name("uv")
PRODUCT = ("pipeline", "schemas", "services")
SOURCES = ("pyproject.toml", "README.md", "cprim", *PRODUCT)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    source = out / "source"
    source.mkdir()
    ignore = shutil.ignore_patterns("__pycache__")
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, symlinks=True, ignore=ignore)
        else:
            shutil.copy2(ROOT / name, source / name)
    subprocess.run(
        [str(UV), "build", "--wheel", "--quiet", "--out-dir", str(out), str(source)],
        check=True,
        capture_output=True,
        cwd=out,
    )
    (found,) = out.glob("*.whl")
    return found


def test_the_wheel_holds_cprim_only_with_every_module_and_its_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    tops = {name.split("/")[0] for name in names}
    assert {top for top in tops if not top.endswith(".dist-info")} == {"cprim"}
    expected = {
        f"cprim/{path.relative_to(ROOT).as_posix()}"
        for package in PRODUCT
        for path in (ROOT / package).rglob("*")
        if path.suffix in {".py", ".msg", ".mako", ".html", ".js", ".css"}
        and "__pycache__" not in path.parts
    }
    assert expected - names == set()
    assert "cprim/__init__.py" in names
    entry_points = next(name for name in names if name.endswith("entry_points.txt"))
    assert "cprim = cprim.services.cli:main" in zipfile.ZipFile(wheel).read(entry_points).decode()


def test_import_cprim_from_the_wheel_gives_the_public_api(wheel, tmp_path):
    zipfile.ZipFile(wheel).extractall(tmp_path)
    probe = (
        "import sys, json; sys.path.insert(0, sys.argv[1]); import cprim;"
        "import cprim.services.api.app, cprim.services.registry.migrate;"
        "print(json.dumps({'file': cprim.__file__, 'learn': cprim.learn.__module__,"
        "'read': cprim.read_demonstration.__module__, 'client': cprim.Client.__module__,"
        "'app': cprim.services.api.app.__file__,"
        "'bare': sorted({m.split('.')[0] for m in sys.modules} & {'pipeline', 'schemas',"
        "'services'})}))"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe, str(tmp_path)],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    found = json.loads(out.stdout)
    assert Path(found["file"]).is_relative_to(tmp_path)
    assert Path(found["app"]).is_relative_to(tmp_path)
    assert found["learn"] == "cprim.pipeline.learn"
    assert found["read"] == "cprim.pipeline.logs"
    assert found["client"].startswith("cprim.services.client")
    assert found["bare"] == []  # nothing imported under the folders' own names
