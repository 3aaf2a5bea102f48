"""What a process imports before it needs it: the API's start-up, a refused command.

Every ``cprim serve`` (and every test that starts one) pays for what ``services.api.app``
imports, and a command that refuses its input pays for everything it imported first. The
learning stack (scipy, shapely) and the readers' rosbags load when first used; ``cprim
serve`` loads the application (fastapi, alembic) once its settings are good. The ``cprim``
command itself is typer alone until a command runs: its help and ``--version`` load none of
pydantic, rich or numpy (``services/cli_help.py``).
"""

import json
import subprocess
import sys

import pytest

HEAVY = ("scipy", "shapely", "rosbags", "matplotlib", "mujoco")
APPLICATION = ("fastapi", "uvicorn", "alembic")


def loaded_after(code: str, heavy: tuple[str, ...] = HEAVY) -> list[str]:
    """The ``heavy`` top-level packages in ``sys.modules`` once ``code`` ran in a new process."""
    probe = (
        f"{code}\nimport json, sys\n"
        f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}} & {set(heavy)!r})))"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=False
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


#: What the root command may not load when imported: ``cprim --help`` is typer alone.
NOT_AT_CPRIM_IMPORT = (
    "scipy",
    "mujoco",
    "zenoh",
    "matplotlib",
    "numpy",
    "pydantic",
    "pydantic_settings",
    "sqlalchemy",
    "fastapi",
    "httpx",
    "rich",
)


def test_importing_the_cprim_command_loads_typer_alone():
    assert loaded_after("import cprim.services.cli", NOT_AT_CPRIM_IMPORT) == []
    assert loaded_after("import cprim.services.cli", ("typer",)) == ["typer"]  # it does run


def cprim_run(*argv: str) -> str:
    """Code that runs ``cprim *argv`` in the process and checks that it exits 0."""
    return (
        "import contextlib, io, sys\n"
        f"sys.argv = ['cprim', *{list(argv)!r}]\n"
        "from cprim.services.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n        main()\n"
        "    except SystemExit as exit:\n        assert exit.code == 0, exit.code\n"
    )


@pytest.mark.parametrize(
    "argv",
    [("--help",), ("learn", "--help"), ("--version",), ("primitives", "learn", "--help")],
)
def test_help_and_version_load_no_pydantic_rich_or_numpy(argv):
    # typer builds a pydantic TypeAdapter for a parameter not yet a bool (the help option's
    # None), and its rich help imports rich, rich.markdown and markdown_it: neither here.
    assert loaded_after(cprim_run(*argv), NOT_AT_CPRIM_IMPORT) == []


def test_the_api_app_imports_no_learning_stack():
    assert loaded_after("import cprim.services.api.app") == []


def test_pipeline_logs_loads_a_reader_on_first_use():
    assert loaded_after("from cprim.pipeline.logs import DecodeLimits") == []
    assert "rosbags" in loaded_after("from cprim.pipeline.logs import read_demonstration_mcap")


def refused(*argv: str) -> str:
    """Code that runs ``cprim *argv`` in the process and checks that it exits 2."""
    return (
        "import sys\n"
        f"sys.argv = ['cprim', *{list(argv)!r}]\n"
        "from cprim.services.cli import main\n"
        "try:\n    main()\nexcept SystemExit as exit:\n    assert exit.code == 2, exit.code\n"
    )


def test_a_refused_learn_stops_before_the_learning_stack(tmp_path):
    assert loaded_after(refused("learn", str(tmp_path / "missing.csv"))) == []


def test_a_refused_serve_stops_before_the_application(tmp_path):
    code = refused("serve", "--data-dir", str(tmp_path), "--port", "-5")
    assert loaded_after(code, APPLICATION) == []
