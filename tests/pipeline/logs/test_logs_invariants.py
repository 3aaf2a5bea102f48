"""The invariants_mat ``.dat`` reader: the real recordings, repeated rows, and bad files.

The real files are read from ``../shared/data/invariants_mat`` next to the repository; the
tests that need them are skipped when that folder is absent (and fail under ``CI=true``).
Expected frames are rebuilt here from the numbers of the data README with scipy, not taken
from the reader's table.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from helpers import shared_data, shared_data_path
from scipy.spatial.transform import Rotation, Slerp

from cprim.pipeline.errors import DatFormatError, ToolConfigError
from cprim.pipeline.logs import read_demonstration, read_recording
from cprim.pipeline.logs.invariants import (
    COLUMNS,
    INVARIANTS_TOOLS,
    InvariantsStreams,
    configuration_of,
    read_demonstration_invariants,
    read_invariants_streams,
)
from cprim.schemas import Demonstration

DATA = shared_data_path("invariants_mat")
G = 9.81


@pytest.fixture
def invariants_data() -> Path:
    return shared_data("invariants_mat")


needs_data = pytest.mark.usefixtures("invariants_data")


def rot(axes: str, degrees: list[float]) -> Rotation:
    return Rotation.from_euler(axes, degrees, degrees=True)  # uppercase: intrinsic


# The data README, "Tool properties": tcp in the tracker, by configuration; tcp in {lc}.
TRACKER_FROM_TCP = {
    "a": (rot("X", [135]), [0, -99.69, 35.5]),
    "b": (rot("YX", [180, 135]), [0, -99.69, 35.5]),
    "c": (rot("X", [135]), [0, -261.69, 35.5]),
    "d": (rot("YX", [90, 135]), [0, -261.69, 35.5]),
    "e": (rot("YX", [180, 135]), [0, -261.69, 35.5]),
    "f": (rot("YX", [-90, 135]), [0, -261.69, 35.5]),
    "peg": (rot("Y", [180]), [0, -217.5, 45.5]),
}
LC_FROM_TCP = {"contour": rot("ZX", [-90, 225]), "peg": rot("ZX", [45, 90])}
MASS_KG = {"contour": 1.96138 / 9.806, "peg": 1.80234 / 9.81}
BASE_FROM_WORLD = rot("X", [90])  # y-up world turned z-up


def trials(kind: str) -> list[Path]:
    return sorted((DATA / kind).glob("*.dat"))


@functools.cache
def real_streams(path: Path) -> InvariantsStreams:
    return read_invariants_streams(path)


@functools.cache
def real_demo(path: Path) -> Demonstration:
    return read_demonstration_invariants(path).demonstration


def base_from_sensor(path: Path, at_ns: np.ndarray) -> Rotation:
    """The load cell's orientation in the z-up base at ``at_ns``, from the README's numbers."""
    kind = path.parent.name
    letter = "peg" if kind == "peg" else path.name.split("_")[2]
    streams = real_streams(path)
    world_from_tracker = Slerp(
        streams.pose_t_ns.astype(float), Rotation.from_quat(streams.orientation_world_xyzw)
    )(np.clip(at_ns, streams.pose_t_ns[0], streams.pose_t_ns[-1]).astype(float))
    tracker_from_lc = TRACKER_FROM_TCP[letter][0] * LC_FROM_TCP[kind].inv()
    return BASE_FROM_WORLD * world_from_tracker * tracker_from_lc


def apparent_mass_xy(force_sensor: np.ndarray, gravity_sensor: np.ndarray) -> float:
    """Least-squares k in ``F_xy = k g_xy + offset_xy``, kg: how much the force in the
    sensor's x-y plane follows the gravity direction seen by the sensor."""
    design = np.zeros((2 * len(force_sensor), 3))
    design[0::2, 0], design[1::2, 0] = gravity_sensor[:, 0], gravity_sensor[:, 1]
    design[0::2, 1], design[1::2, 2] = 1.0, 1.0
    target = force_sensor[:, :2].reshape(-1)
    return float(np.linalg.lstsq(design, target, rcond=None)[0][0])


@needs_data
def test_every_real_recording_loads_with_the_documented_rates() -> None:
    files = trials("contour") + trials("peg")
    assert len(files) == 24
    for path in files:
        demo = read_demonstration(path).demonstration
        streams = real_streams(path)
        seconds = demo.duration_s
        assert demo.frame_id == "base"
        assert demo.source == str(path)
        assert 25 < len(demo.pose_t_ns) / seconds < 35, path  # ~30 Hz tracker
        assert 180 < len(demo.wrench_t_ns) / seconds < 220, path  # ~200 Hz JR3
        assert streams.n_rows > len(demo.pose_t_ns) + len(demo.wrench_t_ns)  # rows repeat


def test_the_tool_table_is_the_readme() -> None:
    for letter, (rotation, offset_mm) in TRACKER_FROM_TCP.items():
        tool = INVARIANTS_TOOLS["peg" if letter == "peg" else f"contour_{letter}"]
        kind = "peg" if letter == "peg" else "contour"
        np.testing.assert_allclose(
            Rotation.from_quat(tool.tracked_from_tool_xyzw).as_matrix(),
            rotation.as_matrix(),
            atol=1e-12,
        )
        np.testing.assert_allclose(tool.tracked_from_tool_m, np.array(offset_mm) / 1000)
        np.testing.assert_allclose(
            Rotation.from_quat(tool.sensor_from_tool_xyzw).as_matrix(),
            LC_FROM_TCP[kind].as_matrix(),
            atol=1e-12,
        )
        assert tool.mass_kg == pytest.approx(MASS_KG[kind], rel=1e-12)


@needs_data
def test_frames_world_turned_z_up_and_contact_force_pushes_up() -> None:
    for path in trials("contour"):
        demo = real_demo(path)
        # The teacher starts holding the tool upright: the load cell's z axis is vertical.
        sensor_z = base_from_sensor(path, demo.pose_t_ns[:1]).apply([0.0, 0.0, 1.0])[0]
        assert np.degrees(np.arccos(sensor_z[2])) < 10.0, path
        # Pressed down onto the contour, the contact force on the tool points up, with the
        # README's magnitude (about 18-24 N).
        magnitude = np.linalg.norm(demo.force_n, axis=1)
        assert np.median(demo.force_n[:, 2] / magnitude) > 0.5, path
        assert 12.0 < np.median(magnitude) < 35.0, path
    for path in trials("peg"):  # the peg ends upright in its hole
        demo = real_demo(path)
        sensor_z = base_from_sensor(path, demo.pose_t_ns[-1:]).apply([0.0, 0.0, 1.0])[0]
        assert np.degrees(np.arccos(sensor_z[2])) < 10.0, path


@needs_data
def test_compensation_removes_the_documented_weight_along_the_sensed_gravity() -> None:
    # Seen from the sensor, the weight is m * g_sensor: the part of the force that follows
    # the orientation. After compensation (read back into the sensor frame with the
    # README's frames) that part must drop by exactly the documented mass: this fails if
    # the reader used other frames, another letter's tracker mounting, or the wrong sign.
    for path in trials("contour") + trials("peg"):
        kind = path.parent.name
        streams = real_streams(path)
        demo = real_demo(path)
        sensor = base_from_sensor(path, streams.wrench_t_ns)
        gravity = sensor.inv().apply([0.0, 0.0, -G])
        before = apparent_mass_xy(streams.force_sensor_n, gravity)
        after = apparent_mass_xy(sensor.inv().apply(np.array(demo.force_n)), gravity)
        assert before - after == pytest.approx(MASS_KG[kind], abs=2e-3), path


@needs_data
def test_raw_peg_force_does_not_follow_the_orientation() -> None:
    # A finding, pinned so that the report's claim stays true: while the peg turns from
    # about 60 degrees of tilt to upright, its raw force in the sensor's x-y plane does not
    # follow the gravity direction (|k| below a third of the documented 0.184 kg in at least
    # 10 of 12 trials), i.e. the peg files behave as if already compensated; compensating
    # them with the documented mass makes the force follow the orientation by about -m.
    raw = []
    for path in trials("peg"):
        streams = real_streams(path)
        gravity = base_from_sensor(path, streams.wrench_t_ns).inv().apply([0.0, 0.0, -G])
        raw.append(apparent_mass_xy(streams.force_sensor_n, gravity))
    assert sum(abs(k) < MASS_KG["peg"] / 3 for k in raw) >= 10, raw


@needs_data
def test_configuration_comes_from_the_folder_and_name() -> None:
    assert configuration_of(DATA / "contour" / "data_demo_d_2.dat") == "contour_d"
    assert configuration_of(DATA / "peg" / "data_demo_b_3.dat") == "peg"
    recording = read_recording(DATA / "contour" / "data_demo_a_1.dat")
    assert recording.events == ()


HEADER = " ".join(COLUMNS)
ROW = "{t} 0.1 0.2 {z} 1 0 0 0 {fx} 0.5 5.0 0.01 0.02 0.03"


def write_dat(tmp_path: Path, lines: list[str], name: str = "data_demo_c_1.dat") -> Path:
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_repeated_rows_are_dropped_and_each_stream_keeps_its_own_times(tmp_path: Path) -> None:
    # Rows at 2 ms; the pose changes every 10th row, the wrench every 2nd.
    rows = [HEADER] + [
        ROW.format(t=k * 0.002, z=0.01 * (k // 10), fx=0.1 * (k // 2)) for k in range(60)
    ]
    path = write_dat(tmp_path, rows)
    streams = read_invariants_streams(path)
    np.testing.assert_array_equal(streams.pose_t_ns, np.arange(0, 60, 10) * 2_000_000)
    np.testing.assert_array_equal(streams.wrench_t_ns, np.arange(0, 60, 2) * 2_000_000)
    assert streams.n_rows == 60
    assert streams.n_same_tick == 0
    np.testing.assert_allclose(streams.orientation_world_xyzw[0], [0, 0, 0, 1])  # w first in file
    loaded = read_demonstration_invariants(path)
    assert loaded.demonstration.position_m.shape == (6, 3)


def test_a_change_in_the_same_tick_keeps_the_later_value(tmp_path: Path) -> None:
    rows = [HEADER] + [ROW.format(t=k * 0.002, z=0.001 * k, fx=0.1 * k) for k in range(5)]
    rows.insert(3, ROW.format(t=0.002, z=0.001, fx=9.0))  # a second row at t = 2 ms
    loaded = read_demonstration_invariants(write_dat(tmp_path, rows))
    streams = read_invariants_streams(tmp_path / "data_demo_c_1.dat")
    assert streams.force_sensor_n[1, 0] == 9.0
    assert len(streams.wrench_t_ns) == 5
    assert "1 changes shared a tick" in loaded.warnings[0]


@pytest.mark.parametrize(
    ("lines", "message"),
    [
        ([], r"empty file"),
        (
            [HEADER.replace(" jr3.sensor_0.wrench_filter_0.torque.z", ""), "0 " * 13],
            r"line 1: missing columns jr3\.sensor_0\.wrench_filter_0\.torque\.z",
        ),
        (
            [HEADER, ROW.format(t=0, z=0, fx=1), ROW.format(t=0.1, z=0, fx="abc")],
            r"line 3, column jr3\.sensor_0\.wrench_filter_0\.force\.x: 'abc' is not a number",
        ),
        (
            [HEADER, ROW.format(t=0, z=0, fx=1), "0.1 1 2"],
            r"line 3 has 3 fields, the header has 14",
        ),
        (
            [HEADER, ROW.format(t=0.2, z=0, fx=1), ROW.format(t=0.1, z=0, fx=2)],
            r"line 3, column TimeStamp: time goes back",
        ),
        (
            [HEADER, ROW.format(t=0, z="nan", fx=1), ROW.format(t=0.1, z=0, fx=2)],
            r"line 2, column read_tf\.outport_pose\.2: value is not finite",
        ),
        ([HEADER, ROW.format(t=0, z=0, fx=1)], r"needs at least 2 data rows"),
    ],
)
def test_corrupt_files_name_the_file_and_line(
    tmp_path: Path, lines: list[str], message: str
) -> None:
    path = write_dat(tmp_path, lines)
    with pytest.raises(DatFormatError, match=rf"data_demo_c_1\.dat: {message}"):
        read_demonstration(path)


def test_unknown_configuration_letter_is_a_clear_error(tmp_path: Path) -> None:
    rows = [HEADER] + [ROW.format(t=k * 0.01, z=0.001 * k, fx=k) for k in range(5)]
    bad = write_dat(tmp_path, rows, "data_demo_g_1.dat")
    with pytest.raises(
        ToolConfigError, match=r"data_demo_g_1\.dat: unknown tool configuration 'g'"
    ):
        read_demonstration(bad)
    odd = write_dat(tmp_path, rows, "trial.dat")
    with pytest.raises(ToolConfigError, match=r"trial\.dat: cannot tell the tool configuration"):
        read_demonstration(odd)
    with pytest.raises(ToolConfigError, match="unknown tool configuration 'contour_z'"):
        read_demonstration_invariants(odd, configuration="contour_z")
    assert len(read_demonstration_invariants(odd, configuration="peg").demonstration.pose_t_ns) == 5
