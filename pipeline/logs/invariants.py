"""Read the invariants_mat ``.dat`` recordings (hand-held tool, optical tracker, JR3 sensor).

File format (see ``../shared/data/README.md``): one header line of column names, then one
space-separated row per log tick: ``TimeStamp`` (s from the first row), the tracker pose
``read_tf.outport_pose.0..6`` (position in m, quaternion w, x, y, z) in the tracker's y-up
world, and the raw wrench ``jr3.sensor_0.wrench_filter_0.force.x..z`` (N) and
``...torque.x..z`` (N m) in the load-cell frame.

Rows are written at 400-600 Hz but the pose changes at about 30 Hz and the wrench at about
200 Hz; the other rows repeat the last value. Each stream keeps the rows where it changes,
with their own timestamps (of several changes in one tick, the last). Then the tool model
of the file's configuration (:data:`INVARIANTS_TOOLS`) turns the world z-up, composes
tracker -> tool tip, and removes the tool's weight and the sensor's zero offset: the
demonstration's position is the tool tip, its force the contact force on the tool, both in
the z-up base frame.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from cprim.pipeline.compensation import apply_tool
from cprim.pipeline.errors import DatFormatError, LogReadError, ToolConfigError
from cprim.pipeline.frames import quaternions_from_wxyz
from cprim.pipeline.logs._common import LoadedDemonstration, build_demonstration
from cprim.schemas.arrays import FloatArray, IntArray
from cprim.schemas.tool import STANDARD_GRAVITY_M_S2, ToolModel, quaternion_from_axes

TIME_COLUMN = "TimeStamp"
POSE_COLUMNS = tuple(f"read_tf.outport_pose.{i}" for i in range(7))
FORCE_COLUMNS = tuple(f"jr3.sensor_0.wrench_filter_0.force.{a}" for a in "xyz")
TORQUE_COLUMNS = tuple(f"jr3.sensor_0.wrench_filter_0.torque.{a}" for a in "xyz")
COLUMNS = (TIME_COLUMN, *POSE_COLUMNS, *FORCE_COLUMNS, *TORQUE_COLUMNS)

_NAME = re.compile(r"^data_demo_([A-Za-z0-9]+)_\d+\.dat$", re.IGNORECASE)
_MM = 1e-3


def _tool(
    name: str,
    *,
    weight_n: float,
    gravity_m_s2: float,
    cog_m: tuple[float, float, float],
    sensor_from_tool: tuple[str, list[float], float],
    tracker_from_tool: tuple[str, list[float], tuple[float, float, float]],
) -> ToolModel:
    """A tool of the data README; the sensor was zeroed hanging with its z axis up."""
    mass_kg = weight_n / gravity_m_s2
    tare_n = np.array([0.0, 0.0, mass_kg * STANDARD_GRAVITY_M_S2])
    axes, degrees, tip_z_mm = sensor_from_tool
    tracker_axes, tracker_degrees, tracker_mm = tracker_from_tool
    return ToolModel(
        name=name,
        mass_kg=mass_kg,
        center_of_gravity_m=cog_m,
        sensor_from_tool_xyzw=tuple(quaternion_from_axes(axes, degrees)),
        sensor_from_tool_m=(0.0, 0.0, tip_z_mm * _MM),
        tracked_from_tool_xyzw=tuple(quaternion_from_axes(tracker_axes, tracker_degrees)),
        tracked_from_tool_m=tuple(v * _MM for v in tracker_mm),
        force_bias_n=tuple(tare_n),
        torque_bias_nm=tuple(np.cross(cog_m, tare_n)),
        base_from_world_xyzw=tuple(quaternion_from_axes("x", [90.0])),
    )


def _contour(letter: str, axes: str, degrees: list[float], y_mm: float) -> ToolModel:
    return _tool(
        f"invariants_mat contour tool, configuration {letter}",
        weight_n=1.96138,
        gravity_m_s2=9.806,
        cog_m=(0.00181208, 0.000785471, -0.0273515),
        sensor_from_tool=("ZX", [-90.0, 225.0], -55.17),
        tracker_from_tool=(axes, degrees, (0.0, y_mm, 35.5)),
    )


#: The tools of the invariants_mat recordings, by configuration (data README, "Tool
#: properties"). ``base_from_world`` is Rx(90 deg): the tracker's y-up world made z-up, as
#: the original authors do. The bias is the reading of the tool hanging with the load
#: cell's z axis up, which the authors' code removes as a "virtual force": the sensor was
#: zeroed in that pose, so ``bias = -weight(zeroing pose)``.
INVARIANTS_TOOLS = MappingProxyType(
    {
        "contour_a": _contour("a", "X", [135.0], -99.69),
        "contour_b": _contour("b", "YX", [180.0, 135.0], -99.69),
        "contour_c": _contour("c", "X", [135.0], -261.69),
        "contour_d": _contour("d", "YX", [90.0, 135.0], -261.69),
        "contour_e": _contour("e", "YX", [180.0, 135.0], -261.69),
        "contour_f": _contour("f", "YX", [-90.0, 135.0], -261.69),
        "peg": _tool(
            "invariants_mat peg tool",
            weight_n=1.80234,
            gravity_m_s2=9.81,
            cog_m=(-0.000250788, 0.00179623, -0.0435305),
            sensor_from_tool=("ZX", [45.0, 90.0], -170.5),
            tracker_from_tool=("Y", [180.0], (0.0, -217.5, 45.5)),
        ),
    }
)


def configuration_of(path: str | Path) -> str:
    """The tool configuration of a recording (a key of :data:`INVARIANTS_TOOLS`).

    ``"peg"`` for a file in a folder named ``peg``, else ``"contour_<letter>"`` from the
    name ``data_demo_<letter>_<trial>.dat``.

    Raises
    ------
    ToolConfigError
        If the name does not follow the pattern or the letter is not a contour
        configuration (a-f).
    """
    source = Path(path)
    if source.parent.name.lower() == "peg":
        return "peg"
    match = _NAME.match(source.name)
    if match is None:
        raise ToolConfigError(
            f"{source}: cannot tell the tool configuration: the name is not "
            "data_demo_<letter>_<trial>.dat; pass configuration= or a tool"
        )
    key = f"contour_{match.group(1).lower()}"
    if key not in INVARIANTS_TOOLS:
        known = ", ".join(sorted(INVARIANTS_TOOLS))
        raise ToolConfigError(
            f"{source}: unknown tool configuration {match.group(1)!r} (contour "
            f"configurations are a-f; peg files are in a folder named 'peg'); known: {known}"
        )
    return key


@dataclass(frozen=True)
class InvariantsStreams:
    """The two streams of one ``.dat`` file, repeats removed, in the file's own frames.

    Attributes
    ----------
    pose_t_ns, wrench_t_ns
        Shapes (N,) and (M,), int64, increasing: times of the rows where each stream
        changes, ns from the first row.
    position_world_m, orientation_world_xyzw
        Shapes (N, 3) m and (N, 4): the tracker in the tracker's (y-up) world.
    force_sensor_n, torque_sensor_nm
        Shapes (M, 3): the raw wrench in the load-cell frame, N and N m.
    n_rows
        Data rows in the file.
    n_same_tick
        Changes dropped because a later change in the same tick (same timestamp) replaced
        them.
    """

    pose_t_ns: IntArray
    position_world_m: FloatArray
    orientation_world_xyzw: FloatArray
    wrench_t_ns: IntArray
    force_sensor_n: FloatArray
    torque_sensor_nm: FloatArray
    n_rows: int
    n_same_tick: int


def _parse(path: Path) -> tuple[FloatArray, list[int]]:
    """The rows as floats (R, 14) in :data:`COLUMNS` order, and their 1-based line numbers."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise DatFormatError(f"{path}: not a text file ({exc})") from exc
    except OSError as exc:
        raise LogReadError(f"{path}: cannot read ({exc.strerror or exc})") from exc
    if not any(line.strip() for line in lines):
        raise DatFormatError(f"{path}: empty file (needs a header line {TIME_COLUMN} ...)")
    header = lines[0].split()
    missing = [name for name in COLUMNS if name not in header]
    if missing:
        raise DatFormatError(f"{path}: line 1: missing columns {', '.join(missing)}")
    order = [header.index(name) for name in COLUMNS]
    rows: list[list[str]] = []
    numbers: list[int] = []
    for number, line in enumerate(lines[1:], start=2):
        cells = line.split()
        if not cells:
            continue
        if len(cells) != len(header):
            raise DatFormatError(
                f"{path}: line {number} has {len(cells)} fields, the header has {len(header)}"
            )
        rows.append(cells)
        numbers.append(number)
    try:
        table = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))[:, order]
    except ValueError:
        for cells, number in zip(rows, numbers, strict=True):
            for name, column in zip(COLUMNS, order, strict=True):
                try:
                    float(cells[column])
                except ValueError:
                    raise DatFormatError(
                        f"{path}: line {number}, column {name}: {cells[column]!r} is not a number"
                    ) from None
        raise DatFormatError(f"{path}: not a table of numbers") from None
    finite = np.isfinite(table)
    if not finite.all():
        row, column = np.argwhere(~finite)[0]
        raise DatFormatError(
            f"{path}: line {numbers[row]}, column {COLUMNS[column]}: value is not finite"
        )
    return table, numbers


def _changes(t_s: FloatArray, values: FloatArray) -> tuple[IntArray, int]:
    """Rows where ``values`` change (the first row counts), the last one per tick.

    Also returns how many changes were dropped for a later change in the same tick.
    """
    changed = np.concatenate([[True], (np.diff(values, axis=0) != 0.0).any(axis=1)])
    index = np.flatnonzero(changed)
    replaced = np.concatenate([t_s[index[1:]] == t_s[index[:-1]], [False]])
    return index[~replaced].astype(np.int64), int(replaced.sum())


def read_invariants_streams(path: str | Path) -> InvariantsStreams:
    """Parse a ``.dat`` file and split it into its pose and wrench streams.

    Raises
    ------
    LogReadError
        If the file cannot be read.
    DatFormatError
        If columns are missing, a row has the wrong width, a value is not a number or not
        finite, or the time goes back; the message names the file, line and column.
    """
    source = Path(path)
    table, lines = _parse(source)
    if len(table) < 2:
        raise DatFormatError(f"{source}: needs at least 2 data rows, has {len(table)}")
    t_s = table[:, 0]
    back = np.flatnonzero(np.diff(t_s) < 0.0)
    if back.size:
        row = int(back[0]) + 1
        raise DatFormatError(
            f"{source}: line {lines[row]}, column {TIME_COLUMN}: time goes back "
            f"({t_s[row]!r} s after {t_s[row - 1]!r} s)"
        )
    pose, wrench = table[:, 1:8], table[:, 8:14]
    pose_rows, pose_replaced = _changes(t_s, pose)
    wrench_rows, wrench_replaced = _changes(t_s, wrench)
    t_ns = np.round((t_s - t_s[0]) * 1e9).astype(np.int64)
    return InvariantsStreams(
        pose_t_ns=t_ns[pose_rows],
        position_world_m=pose[pose_rows, 0:3],
        orientation_world_xyzw=quaternions_from_wxyz(pose[pose_rows, 3:7]),
        wrench_t_ns=t_ns[wrench_rows],
        force_sensor_n=wrench[wrench_rows, 0:3],
        torque_sensor_nm=wrench[wrench_rows, 3:6],
        n_rows=len(table),
        n_same_tick=pose_replaced + wrench_replaced,
    )


def read_demonstration_invariants(
    path: str | Path, *, tool: ToolModel | None = None, configuration: str | None = None
) -> LoadedDemonstration:
    """Read one ``.dat`` recording as a compensated demonstration in the z-up base frame.

    Parameters
    ----------
    path
        The ``.dat`` file.
    tool
        The tool model; by default :data:`INVARIANTS_TOOLS` of the configuration.
    configuration
        A key of :data:`INVARIANTS_TOOLS`; by default from the path
        (:func:`configuration_of`).

    Returns
    -------
    LoadedDemonstration
        Frame ``"base"``: the tool tip's position (m) and orientation at the pose changes;
        the contact force on the tool (N) and torque about the tip (N m) at the wrench
        changes. Warnings say how many same-tick changes were merged.

    Raises
    ------
    ToolConfigError
        If the configuration is unknown or cannot be told from the name.
    DatFormatError, LogReadError, InvalidDemonstrationError
        If the file is unreadable, malformed, or its streams do not make a demonstration.
    """
    source = Path(path)
    if tool is None:
        key = configuration if configuration is not None else configuration_of(source)
        if key not in INVARIANTS_TOOLS:
            raise ToolConfigError(
                f"{source}: unknown tool configuration {key!r}; known: "
                f"{', '.join(sorted(INVARIANTS_TOOLS))}"
            )
        tool = INVARIANTS_TOOLS[key]
    streams = read_invariants_streams(source)
    compensated = apply_tool(
        tool,
        pose_t_ns=streams.pose_t_ns,
        position_world_m=streams.position_world_m,
        orientation_world_xyzw=streams.orientation_world_xyzw,
        wrench_t_ns=streams.wrench_t_ns,
        force_sensor_n=streams.force_sensor_n,
        torque_sensor_nm=streams.torque_sensor_nm,
    )
    fields = {
        "frame_id": "base",
        "pose_t_ns": streams.pose_t_ns,
        "position_m": compensated.position_base_m,
        "orientation_xyzw": compensated.orientation_base_xyzw,
        "wrench_t_ns": streams.wrench_t_ns,
        "force_n": compensated.force_base_n,
        "torque_nm": compensated.torque_base_nm,
    }
    labels = {"pose": "tracker pose", "wrench": "JR3 wrench"}
    demo = build_demonstration(str(source), fields, stream_labels=labels)
    warnings: tuple[str, ...] = ()
    if streams.n_same_tick:
        warnings = (
            (
                f"{source}: {streams.n_same_tick} changes shared a tick (timestamp) with a "
                "later one; the later value was kept"
            ),
        )
    return LoadedDemonstration(demonstration=demo, warnings=warnings)
