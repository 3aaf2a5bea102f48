"""`cprim execute` in-process (typer's runner): settings from the environment, local records,
exit statuses, one-line errors; and a refused cache entry moves nothing on a robot."""

import json

import pytest
from executor_helpers import ROBOT, Observer, cprim, error_line, free_endpoint
from typer.testing import CliRunner

from cprim.schemas import PrimitiveRecord
from cprim.services.cli import app
from cprim.services.executor.pull import pull

DOWN_RECORD = PrimitiveRecord(
    frame_id="base", direction=(0.0, 0.0, -1.0), compliant_axes=[(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]
)


def invoke(args, env=None):
    return CliRunner().invoke(app, ["execute", *map(str, args)], env=env)


def test_settings_come_from_the_environment_and_flags_win(api, funnel, tmp_path):
    env = {
        "CPRIM_API_URL": api.url,
        "CPRIM_TOKEN": api.token,
        "CPRIM_CACHE_DIR": str(tmp_path / "env-cache"),
    }
    result = invoke([funnel, "--backend", "sim", "--scene", "funnel", "--json"], env=env)
    assert result.exit_code == 0, result.stderr
    (row,) = [json.loads(line) for line in result.stdout.splitlines()]
    assert (row["primitive"], row["source"], row["robot"]) == (funnel, "pulled", "cell/funnel")
    assert (tmp_path / "env-cache" / funnel / "@latest.json").is_file()
    flagged = tmp_path / "flag-cache"
    result = invoke(
        [funnel, "--backend", "sim", "--scene", "funnel", "--cache-dir", flagged], env=env
    )
    assert result.exit_code == 0, result.stderr
    assert (flagged / funnel / "@latest.json").is_file()
    assert "runs successful" in result.stdout
    assert api.token not in result.stdout + result.stderr


def test_a_local_record_runs_without_the_api_and_unsuccessful_runs_exit_0(tmp_path):
    path = tmp_path / "record.json"
    path.write_text(DOWN_RECORD.model_dump_json())
    args = ["--record", path, "--backend", "sim", "--scene", "funnel", "--starts", "2"]
    result = invoke([*args, "--workspace-min", "-1,-1,0.03"], env={"CPRIM_API_URL": None})
    assert result.exit_code == 0, result.stderr
    assert "0/2 runs successful" in result.stdout
    assert "not reported (a local record)" in result.stdout


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["Funnel", "--backend", "sim", "--scene", "funnel"], "invalid primitive reference"),
        (["funnel", "--backend", "robot"], "--backend 'robot': expected zenoh or sim"),
        (["funnel", "--backend", "sim"], "--backend sim needs --scene NAME"),
        (["funnel", "--backend", "sim", "--scene", "bowl"], "--scene 'bowl': unknown"),
        (["funnel", "--starts", "2", "--start", "0,0,0"], "not both"),
        (["funnel", "--workspace-min", "0,0"], "--workspace-min '0,0': expected X,Y,Z"),
        (["funnel", "--workspace-min", "0,0,1"], "workspace_min_m[2]=1 is not below"),
        (["funnel", "--max-force-n", "-3"], "--max-force-n: Input should be greater than 0"),
        (["funnel", "--stale-ms", "0"], "--stale-ms"),
        (["funnel", "--mass-kg", "0"], "--mass-kg 0"),
        (["funnel", "--robot", "robot/7"], "invalid robot name 'robot/7'"),
        (["funnel", "--connect", "localhost"], "invalid connect endpoint 'localhost'"),
        (["funnel", "--api", "ftp://x"], "setting api_url: 'ftp://x' is not an http"),
        ([], "give a primitive reference"),
    ],
)
def test_bad_input_is_one_line(tmp_path, args, needle):
    env = {"CPRIM_API_URL": "http://127.0.0.1:9", "CPRIM_CACHE_DIR": str(tmp_path)}
    result = invoke(args, env=env)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("cprim: error: ")
    assert needle in lines[0], lines[0]


def test_no_api_for_a_reference(tmp_path):
    result = invoke(["funnel"], env={"CPRIM_API_URL": None, "CPRIM_CACHE_DIR": str(tmp_path)})
    assert result.exit_code == 2
    assert "no API to pull funnel from: give --api URL or CPRIM_API_URL" in result.stderr


def test_a_refused_cache_entry_publishes_no_command(api, funnel, robot, tmp_path, cache_dir):
    pull(f"{funnel}/1", api.url, token=api.token, cache_dir=cache_dir)
    entry = cache_dir / funnel / "1.json"
    data = json.loads(entry.read_text())
    data["record"]["compliant_axes"][0] = [0.0, 0.6, -0.8]
    entry.write_text(json.dumps(data))
    observer = Observer(free_endpoint())
    try:
        result = cprim(
            tmp_path,
            *("execute", f"{funnel}/1", "--api", api.url, "--token", api.token),
            *("--backend", "zenoh", "--robot", ROBOT),
            *("--connect", robot.endpoint, "--connect", observer.endpoint),
        )
        assert result.returncode == 2
        assert "compliant_axes[0] is not orthogonal to direction" in error_line(result)
        assert str(entry) in error_line(result)
        assert observer.seen() == ([], [])
    finally:
        observer.close()
    assert robot.status()["commands"] == 0  # the robot never got a command
    assert api.executions(funnel) == []
