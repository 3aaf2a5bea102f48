"""Bad input to ``cprim sim ...``: one line on stderr naming the value, exit status 2.

In-process through typer's runner (the real command functions and error handling, without
a process start per case); ``test_sim_cli.py`` checks the same in real processes.
"""

import json

import pytest
from helpers import assert_one_line_error
from typer.testing import CliRunner

from cprim.schemas import PrimitiveRecord
from cprim.services.cli import app


@pytest.fixture
def record_file(tmp_path):
    record = PrimitiveRecord(
        frame_id="base",
        direction=(0.0, 0.0, -1.0),
        compliant_axes=[(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)],
    )
    path = tmp_path / "record.json"
    path.write_text(record.model_dump_json())
    return path


def assert_rejected(args, *needles):
    """``cprim sim ARGS`` (in-process) ends with the one-line bad-input error."""
    assert_one_line_error(CliRunner().invoke(app, [str(arg) for arg in args]), *needles)


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--scene", "bowl"], ["unknown scene 'bowl'", "known scenes: free, groove"]),
        (["--scene", "funnel", "--mu", "-1"], ["cell parameter mu=-1.0"]),
        (["--scene", "funnel", "--timestep-s", "0"], ["timestep_s=0.0"]),
        (["--scene", "funnel", "--tool-mass-kg", "-0.5"], ["tool_mass_kg=-0.5"]),
        (["--scene", "funnel", "--push-n", "-3"], ["teacher parameter push_n=-3.0"]),
        (["--scene", "funnel", "--force-noise-n", "-1"], ["sensor parameter force_noise_n"]),
        (["--scene", "funnel", "--rate-hz", "300"], ["rate_hz=300"]),
        (["--scene", "funnel", "--start", "0.05,0,0.09"], ["off the surfaces", "0.05, 0, 0.09"]),
        (["--scene", "funnel", "--start", "1,2"], ["--start '1,2'", "X,Y,Z"]),
        (["--scene", "funnel", "--start", "0,0,0"], ["already at the goal"]),
        (["--scene", "free", "--direction", "0,0,0"], ["direction"]),
        (["--scene", "funnel", "--count", "0"], ["count=0"]),
        (["--scene", "funnel", "--robot", "a/b"], ["robot='a/b'"]),
    ],
)
def test_demonstrate_bad_input(tmp_path, args, needles):
    assert_rejected(["sim", "demonstrate", "--out", tmp_path, *args], *needles)


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--axes", "3"], ["--axes 3"]),
        (["--starts", "0"], ["--starts 0"]),
        (["--scene", "nowhere"], ["unknown scene 'nowhere'", "funnel"]),
        (["--start", "0,0,0.2"], ["off the surfaces"]),
        (["--mu", "-0.2"], ["mu=-0.2"]),
        (["--tool-mass-kg", "0"], ["tool_mass_kg=0.0"]),
    ],
)
def test_reproduce_bad_input(record_file, args, needles):
    scene = [] if "--scene" in args else ["--scene", "funnel"]
    assert_rejected(["sim", "reproduce", record_file, *scene, *args], *needles)


@pytest.mark.parametrize(
    ("edit", "needles"),
    [
        (lambda r: r.update(compliant_axes=[[0.0, 0.6, -0.8]]), ["not orthogonal to direction"]),
        (lambda r: r.update(direction=[0.0, 0.0, 0.0]), ["direction"]),
        (lambda r: r.update(frame_id="world"), ["frame_id 'world'", "'base'"]),
        (lambda r: r["execution"].update(speed_m_s=0.5), ["speed_m_s=0.5"]),
        (lambda r: r["execution"].update(compliant_stiffness_n_m=900), ["compliant_stiffness"]),
        (lambda r: r.pop("direction"), ["direction"]),
    ],
)
def test_reproduce_rejects_bad_records(record_file, edit, needles):
    record = json.loads(record_file.read_text())
    edit(record)
    record_file.write_text(json.dumps(record))
    assert_rejected(["sim", "reproduce", record_file, "--scene", "funnel"], "record.json", *needles)


def test_missing_record_file(tmp_path):
    missing = tmp_path / "none.json"
    assert_rejected(["sim", "reproduce", missing, "--scene", "funnel"], "none.json", "no such file")
