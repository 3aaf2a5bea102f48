"""``cprim``'s help, version, completion and usage errors, as a user meets them.

Every command's ``--help`` is rendered at 80 columns (in the process, through the command
that ``cprim`` runs: ``services.cli_help.tidy``) and read line by line; the version, the
completion and the usage errors are the real ``cprim`` in a process.
"""

import os
import re
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest
import typer.main
from helpers import assert_one_line_error

from cprim.services.cli import app
from cprim.services.cli_help import metavar_of, tidy

CPRIM = str(Path(sys.executable).parent / "cprim")
#: A type as typer shows it without a metavar: ``<bool>``, ``<str>``, ``<list[Path]>``.
PYTHON_TYPE = re.compile(r"<[a-z][a-zA-Z\[\], ]*>")


def cprim(*args, env=None):
    return subprocess.run(
        [CPRIM, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
        env={**os.environ, **(env or {})},
    )


def commands():
    """(argv, click command) of every command and group under ``cprim``, the root first."""
    root = tidy(typer.main.get_command(app))
    found = []

    def walk(command, path):
        found.append((path, command))
        for name, sub in getattr(command, "commands", {}).items():
            walk(sub, [*path, name])

    walk(root, [])
    return root, found


ROOT, COMMANDS = commands()


@pytest.mark.parametrize(
    ("path", "command"), COMMANDS, ids=[" ".join(["cprim", *path]) for path, _ in COMMANDS]
)
def test_help_fits_80_columns_and_names_every_option(path, command, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    assert ROOT.main([*path, "--help"], prog_name="cprim", standalone_mode=False) == 0
    text = capsys.readouterr().out
    lines = text.splitlines()
    assert lines[0].startswith(f"Usage: {' '.join(['cprim', *path])} "), lines[0]
    too_long = [line for line in lines if len(line) > 80]
    assert too_long == []
    for param in command.params:
        if param.hidden:
            continue
        if param.param_type_name == "argument":
            assert param.metavar in text, param.metavar
            continue
        for option in (*param.opts, *param.secondary_opts):
            assert option in text, option  # never cut
    # Metavars name what an option takes, never a Python type.
    assert PYTHON_TYPE.findall(text) == []
    # A command's summary in its group's listing is never cut short ("...").
    listing = text.partition("\nCommands:\n")[2]
    assert [line for line in listing.splitlines() if line.endswith("...")] == []


def test_metavars_say_what_options_take(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    ROOT.main(["primitives", "learn", "--help"], prog_name="cprim", standalone_mode=False)
    text = capsys.readouterr().out
    for shown in ("--robot NAME", "--since TIME", "--param NAME=VALUE", "--wait-s SECONDS"):
        assert shown in text
    assert re.search(r"^  --wait  ", text, re.MULTILINE)  # a flag takes nothing


@pytest.mark.parametrize(
    ("name", "annotation", "metavar"),
    [
        ("data_dir", Path, "DIR"),
        ("record", Path, "FILE"),
        ("plot", Path, "FILE"),
        ("wait_s", float, "SECONDS"),
        ("command_timeout_ms", float, "MS"),
        ("speed_m_s", float, "M/S"),
        ("tool_radius_m", float, "METRES"),
        ("max_upload_bytes", int, "BYTES"),
        ("starts", int, "N"),
        ("zzz", int, "N"),
        ("zzz", float, "NUMBER"),
        ("zzz", str, "TEXT"),
        ("start", list[str], "X,Y,Z"),
        ("files", list[Path], "FILE"),
    ],
)
def test_metavar_rules(name, annotation, metavar):
    assert metavar_of(name, annotation) == metavar


def test_version_is_the_package_version():
    done = cprim("--version")
    assert (done.returncode, done.stderr) == (0, "")
    assert done.stdout == f"cprim {version('compliant-primitives')}\n"


def test_shell_completion_completes_commands_and_options():
    # What the script of `cprim --install-completion` (bash) asks cprim for at each Tab.
    def complete(words, cword):
        env = {"_CPRIM_COMPLETE": "complete_bash", "COMP_WORDS": words, "COMP_CWORD": cword}
        done = cprim(env=env)
        assert done.returncode == 0, done.stderr
        return done.stdout.split()

    assert complete("cprim prim", "1") == ["primitives"]
    assert complete("cprim primitives learn --wa", "3") == ["--wait", "--wait-s"]
    script = cprim("--show-completion", env={"SHELL": "/bin/bash"})
    assert script.returncode == 0, script.stderr
    assert "_CPRIM_COMPLETE=complete_bash" in script.stdout


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["learn"], ["cprim learn: missing argument 'FILE'", "see cprim learn --help"]),
        (["learn", "--nosuch", "x.csv"], ["no such option: --nosuch"]),
        (["nosuch"], ["no such command 'nosuch'", "see cprim --help"]),
        (["logs", "list", "--limit", "many"], ["--limit", "valid integer"]),
    ],
)
def test_usage_errors_are_one_line(argv, needles):
    assert_one_line_error(cprim(*argv), *needles)


def test_cprim_alone_prints_its_help():
    done = cprim()
    assert done.returncode == 2
    assert done.stderr.startswith("Usage: cprim [OPTIONS] COMMAND [ARGS]...")
    assert "primitives" in done.stderr
