"""CSV reading and writing: round trip, column rules, bad values with file and line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cprim.pipeline.errors import CsvFormatError, InvalidDemonstrationError
from cprim.pipeline.logs import read_demonstration, write_demonstration_csv
from cprim.schemas import Demonstration

T0_NS = 1_700_000_000_123_456_789
HEADER = "t,px,py,pz,fx,fy,fz"


def make_demo(n: int = 300, *, full: bool = True) -> Demonstration:
    rng = np.random.default_rng(3)
    t_ns = T0_NS + np.arange(n, dtype=np.int64) * 10_000_000
    quat = rng.normal(size=(n, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    return Demonstration(
        pose_t_ns=t_ns,
        position_m=rng.uniform(-1, 1, size=(n, 3)),
        orientation_xyzw=quat if full else None,
        wrench_t_ns=t_ns,
        force_n=rng.normal(0, 10, size=(n, 3)),
        torque_nm=rng.normal(0, 1, size=(n, 3)) if full else None,
    )


def write_text(tmp_path: Path, text: str, name: str = "demo.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trip_is_exact(tmp_path: Path) -> None:
    demo = make_demo()
    path = write_demonstration_csv(tmp_path / "run1.csv", demo)
    loaded = read_demonstration(path)
    back = loaded.demonstration
    assert loaded.warnings == ()
    assert back.source == str(path)
    assert back.frame_id == "base"
    np.testing.assert_array_equal(back.pose_t_ns, demo.pose_t_ns)
    np.testing.assert_array_equal(back.wrench_t_ns, demo.pose_t_ns)
    np.testing.assert_array_equal(back.position_m, demo.position_m)
    np.testing.assert_array_equal(back.force_n, demo.force_n)
    np.testing.assert_array_equal(back.torque_nm, demo.torque_nm)
    np.testing.assert_allclose(back.orientation_xyzw, demo.orientation_xyzw, rtol=0, atol=1e-15)


def test_round_trip_without_optional_columns(tmp_path: Path) -> None:
    demo = make_demo(full=False)
    path = write_demonstration_csv(tmp_path / "bare.csv", demo)
    assert path.read_text().splitlines()[0] == HEADER
    back = read_demonstration(path).demonstration
    assert back.orientation_xyzw is None
    assert back.torque_nm is None
    np.testing.assert_array_equal(back.force_n, demo.force_n)


def test_ten_thousand_rows(tmp_path: Path) -> None:
    demo = make_demo(10_000)
    back = read_demonstration(write_demonstration_csv(tmp_path / "big.csv", demo)).demonstration
    np.testing.assert_array_equal(back.pose_t_ns, demo.pose_t_ns)
    np.testing.assert_array_equal(back.force_n, demo.force_n)


@settings(max_examples=50, deadline=None, database=None)
@given(st.lists(st.integers(-(2**62), 2**62), min_size=2, max_size=20, unique=True).map(sorted))
def test_times_survive_the_seconds_text_exactly(tmp_path_factory, t_ns: list[int]) -> None:
    n = len(t_ns)
    demo = Demonstration(
        pose_t_ns=t_ns, position_m=np.zeros((n, 3)), wrench_t_ns=t_ns, force_n=np.ones((n, 3))
    )
    path = write_demonstration_csv(tmp_path_factory.mktemp("t") / "t.csv", demo)
    assert read_demonstration(path).demonstration.pose_t_ns.tolist() == t_ns


def test_column_order_is_free_and_extra_columns_are_ignored(tmp_path: Path) -> None:
    text = (
        "note,fz,fy,fx,t,pz,py,px,qw,qz,qy,qx\n"
        "a,3,2,1,0.0000000015,0.3,0.2,0.1,1,0,0,0\n"
        "b,6,5,4,1.2345678904,0.6,0.5,0.4,0,0,0,1\n"
    )
    back = read_demonstration(write_text(tmp_path, text)).demonstration
    assert back.pose_t_ns.tolist() == [2, 1_234_567_890]  # seconds to ns, half-even rounding
    np.testing.assert_array_equal(back.force_n, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(back.position_m, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    np.testing.assert_array_equal(back.orientation_xyzw, [[0, 0, 0, 1], [1, 0, 0, 0]])
    assert back.torque_nm is None


def test_missing_columns_are_named(tmp_path: Path) -> None:
    path = write_text(tmp_path, "t,px,py,pz,fx\n0,0,0,0,0\n", "cols.csv")
    with pytest.raises(CsvFormatError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: missing columns fy, fz ")


def test_partial_optional_group_names_the_missing_members(tmp_path: Path) -> None:
    path = write_text(tmp_path, f"{HEADER},qx,qy,tx,ty,tz\n0,0,0,0,0,0,0,0,0,0,0,0\n", "q.csv")
    with pytest.raises(CsvFormatError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert "q.csv" in message
    assert "misses qz, qw" in message


def test_bad_number_names_line_and_column(tmp_path: Path) -> None:
    text = f"{HEADER}\n0,0,0,0,0,0,0\n0.01,0,0,0,0,0,0\n\n0.02,0,0,0,0,oops,0\n"
    path = write_text(tmp_path, text, "bad.csv")
    with pytest.raises(CsvFormatError) as caught:
        read_demonstration(path)
    assert str(caught.value) == f"{path}: line 5, column fy: 'oops' is not a number"


def test_empty_cell_is_not_a_number(tmp_path: Path) -> None:
    path = write_text(tmp_path, f"{HEADER}\n0,0,0,0,0,0,0\n0.01,0,,0,0,0,0\n", "hole.csv")
    with pytest.raises(CsvFormatError, match=r"hole\.csv: line 3, column py: '' is not a number"):
        read_demonstration(path)


def test_short_row_names_its_line(tmp_path: Path) -> None:
    path = write_text(tmp_path, f"{HEADER}\n0,0,0,0,0,0,0\n0.01,0,0\n", "short.csv")
    with pytest.raises(CsvFormatError, match=r"short\.csv: line 3 has 3 fields"):
        read_demonstration(path)


def test_nan_force_names_file_field_sample_and_line(tmp_path: Path) -> None:
    text = f"{HEADER}\n0,0,0,0,0,0,0\n0.01,0,0,0,0,0,0\n0.02,0,0,0,nan,0,0\n"
    path = write_text(tmp_path, text, "nan.csv")
    with pytest.raises(InvalidDemonstrationError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert message.startswith(f"{path}: force_n: sample 2 is not finite")
    assert message.endswith("(line 4)")


def test_time_going_back_names_the_sample(tmp_path: Path) -> None:
    text = f"{HEADER}\n0,0,0,0,0,0,0\n0.02,0,0,0,0,0,0\n0.01,0,0,0,0,0,0\n"
    path = write_text(tmp_path, text, "back.csv")
    with pytest.raises(InvalidDemonstrationError) as caught:
        read_demonstration(path)
    message = str(caught.value)
    assert "back.csv" in message
    assert "pose_t_ns: timestamps must increase; sample 2" in message


def test_empty_file_and_header_only(tmp_path: Path) -> None:
    with pytest.raises(CsvFormatError, match=r"empty\.csv: empty file"):
        read_demonstration(write_text(tmp_path, "", "empty.csv"))
    with pytest.raises(InvalidDemonstrationError, match=r"head\.csv: .*needs at least 2 samples"):
        read_demonstration(write_text(tmp_path, f"{HEADER}\n", "head.csv"))


def test_writing_streams_on_different_times_is_refused(tmp_path: Path) -> None:
    demo = make_demo(10, full=False)
    shifted = demo.model_copy(update={"wrench_t_ns": demo.wrench_t_ns + 1})
    with pytest.raises(InvalidDemonstrationError, match=r"out\.csv: CSV holds one time per row"):
        write_demonstration_csv(tmp_path / "out.csv", shifted)
    assert not (tmp_path / "out.csv").exists()
