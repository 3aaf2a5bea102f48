"""``cprim token list`` (a table, ``--json``) and ``cprim serve``'s settings errors.

The real ``cprim`` in a process, on a SQLite registry in a temporary data directory.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

from helpers import assert_one_line_error

CPRIM = str(Path(sys.executable).parent / "cprim")


def cprim(*args, env=None):
    # The user's CPRIM_* settings are not this test's (a CPRIM_DATA_DIR would be used).
    base = {name: value for name, value in os.environ.items() if not name.startswith("CPRIM_")}
    return subprocess.run(
        [CPRIM, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env={**base, "COLUMNS": "100", **(env or {})},
    )


def test_token_list_is_a_table_and_json(tmp_path):
    data = ("--data-dir", tmp_path)
    made = cprim("token", "create", "--scope", "admin", "--label", "ci bot", *data)
    assert made.returncode == 0, made.stderr
    bound = cprim("token", "create", "--scope", "primitives:read", "--robot", "cell_7", *data)
    assert bound.returncode == 0, bound.stderr
    revoked_id = bound.stderr.split()[1]
    assert cprim("token", "revoke", revoked_id, *data).returncode == 0

    listed = cprim("token", "list", *data)
    assert listed.returncode == 0, listed.stderr
    header, *rows = listed.stdout.strip().splitlines()
    assert header.split() == ["id", "scopes", "robot", "state", "created", "label"]
    assert len(rows) == 2
    by_id = {row.split()[0]: row for row in rows}
    assert "cell_7" in by_id[revoked_id]
    assert "revoked" in by_id[revoked_id]
    (admin_row,) = [row for token_id, row in by_id.items() if token_id != revoked_id]
    assert "active" in admin_row
    assert admin_row.rstrip().endswith("ci bot")
    for secret in (made.stdout.strip(), bound.stdout.strip()):
        assert secret not in listed.stdout

    as_json = cprim("token", "list", "--json", *data)
    assert as_json.returncode == 0, as_json.stderr
    tokens = json.loads(as_json.stdout)["tokens"]  # GET /tokens's body
    assert {token["id"] for token in tokens} == set(by_id)
    robot = {token["id"]: token["robot"] for token in tokens}
    assert robot[revoked_id] == "cell_7"
    assert all(token["token"] is None for token in tokens)  # never the secret
    assert next(t for t in tokens if t["id"] == revoked_id)["revoked_at"] is not None


def test_serve_without_a_data_directory_names_the_flag_and_the_variable():
    assert_one_line_error(cprim("serve"), "--data-dir", "CPRIM_DATA_DIR")


def test_serve_names_every_bad_setting_with_its_variable(tmp_path):
    done = cprim("serve", "--data-dir", tmp_path, "--port", "-5", "--max-upload-bytes", "3")
    line = assert_one_line_error(done, "CPRIM_PORT", "CPRIM_MAX_UPLOAD_BYTES")
    assert "more problem" not in line


def test_a_bad_learning_parameter_names_every_problem(tmp_path):
    csv = tmp_path / "a.csv"
    csv.write_text("t,px,py,pz,fx,fy,fz\n0,0,0,0,0,0,1\n0.01,0,0,0,0,0,1\n")
    done = cprim("learn", csv, "--param", "alpha_deg=abc", "--param", "nosuch=1")
    assert_one_line_error(done, "--param alpha_deg=abc: ", "; --param nosuch=1: ")
