"""``cprim learn`` learns version 2 from files with orientation and torque, else version 1.

The peg cell's MCAP files (orientation and torque) give version 2 about the tip with the
peg's thresholds; funnel files (no orientation, no torque) give the version-1 record,
byte for byte what ``pipeline.analyse`` gives; ``--translation-only`` asks for version 1;
the version-2 flags are checked, one line each.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import assert_one_line_error

from cprim.pipeline import analyse
from cprim.pipeline.logs import (
    read_demonstration,
    write_demonstration_csv,
    write_demonstration_mcap,
)
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas import LearningParams
from cprim.schemas.params import STABILITY_WINDOWS_S

CPRIM = str(Path(sys.executable).parent / "cprim")


def cprim(*args):
    return subprocess.run(
        [CPRIM, *map(str, args)], capture_output=True, text=True, timeout=120, check=False
    )


def peg_flags(peg_recordings):
    params = peg_recordings.rotation_params
    return (
        "--reference-point",
        ",".join(f"{v:g}" for v in peg_recordings.reference_point_m),
        "--contact-torque-nm",
        f"{params.contact_torque_nm!r}",
        "--torque-residual-nm",
        f"{params.torque_residual_nm!r}",
    )


@pytest.fixture(scope="module")
def funnel_files(tmp_path_factory):
    directory = tmp_path_factory.mktemp("funnel-v1")
    a, b = funnel_set([0, 90])
    return [
        write_demonstration_mcap(directory / "a.mcap", a),
        write_demonstration_csv(directory / "b.csv", b),
    ]


def test_peg_files_learn_version_2_about_the_tip(peg_recordings):
    result = cprim("learn", *peg_recordings.paths, *peg_flags(peg_recordings), "--json")
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    assert record["schema_version"] == "2"
    rotation = record["rotation"]
    assert rotation["reference_point_m"] == list(peg_recordings.reference_point_m)
    given = rotation["evidence"]["params"]
    assert given["contact_torque_nm"] == peg_recordings.rotation_params.contact_torque_nm
    assert given["torque_residual_nm"] == peg_recordings.rotation_params.torque_residual_nm
    summary = cprim("learn", *peg_recordings.paths, *peg_flags(peg_recordings))
    assert summary.returncode == 0, summary.stderr
    for needle in ("schema version  2", "rotation", "reference point", "angular direction"):
        assert needle in summary.stdout
    assert "rotational compliant axes" in summary.stdout


def test_version_1_files_learn_the_version_1_record_byte_for_byte(funnel_files):
    result = cprim("learn", *funnel_files, "--json")
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    demos = [read_demonstration(path).demonstration for path in funnel_files]
    expected = analyse(demos, LearningParams(stability_windows_s=STABILITY_WINDOWS_S)).record
    assert result.stdout == expected.model_dump_json() + "\n"
    assert json.loads(result.stdout)["schema_version"] == "1"


def test_translation_only_learns_version_1_from_peg_files(peg_recordings):
    result = cprim("learn", *peg_recordings.paths, "--translation-only", "--json")
    assert result.returncode == 0, result.stderr
    demos = [read_demonstration(path).demonstration for path in peg_recordings.paths]
    expected = analyse(demos, LearningParams(stability_windows_s=STABILITY_WINDOWS_S)).record
    assert result.stdout == expected.model_dump_json() + "\n"


def test_a_file_without_the_rotation_among_peg_files_is_version_1_with_a_warning(
    peg_recordings, tmp_path
):
    demo = read_demonstration(peg_recordings.paths[2]).demonstration
    flat = demo.model_copy(update={"orientation_xyzw": None, "torque_nm": None})
    stripped = write_demonstration_mcap(tmp_path / "flat.mcap", flat)  # identity and zeros
    result = cprim("learn", *peg_recordings.paths[:2], stripped, "--json")
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    assert record["schema_version"] == "1"
    (warning,) = [w for w in record["evidence"]["warnings"] if w["code"] == "rotation_not_learned"]
    assert warning["message"].startswith(
        f"version 1: {stripped} has no orientation and torque, while 2 other demonstration(s) "
        "have orientation and torque"
    )
    summary = cprim("learn", *peg_recordings.paths[:2], stripped)
    assert "warning [rotation_not_learned]" in summary.stdout


def test_version_2_flags_are_checked_in_one_line(funnel_files, peg_recordings):
    assert_one_line_error(
        cprim("learn", *funnel_files, "--reference-point", "0,0,-0.06"),
        "--reference-point: only for a version-2 record",
        f"{funnel_files[0]} has no orientation and torque",
    )
    assert_one_line_error(
        cprim("learn", *funnel_files, "--hold-sigma-rad2", "0.01"), "--hold-sigma-rad2: only"
    )
    assert_one_line_error(
        cprim("learn", *peg_recordings.paths, "--reference-point", "0,0"), "--reference-point"
    )
    assert_one_line_error(
        cprim("learn", *peg_recordings.paths, "--reference-point", "0,0,1e300"),
        "--reference-point '0,0,1e300': a point on the tool, within 10 m of its origin",
    )
    assert_one_line_error(
        cprim("learn", *peg_recordings.paths, "--contact-torque-nm", "-1", "--driven-share", "1"),
        "--contact-torque-nm -1.0: Input should be greater than or equal to 0",
        "--driven-share 1.0: Input should be less than 1",
    )
    assert_one_line_error(
        cprim("learn", *peg_recordings.paths, "--translation-only", "--reference-point", "0,0,0"),
        "--reference-point: only for a version-2 record, and --translation-only asks for version 1",
    )
