"""What a process imports before it needs it: the API's start-up, a refused command.

Every ``cprim serve`` (and every test that starts one) pays for what ``services.api.app``
imports, and a command that refuses its input pays for everything it imported first. The
learning stack (scipy, shapely) and the readers' rosbags load when first used; ``cprim
serve`` loads the application (fastapi, alembic) once its settings are good.
"""

import json
import subprocess
import sys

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
