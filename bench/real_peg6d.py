"""The real peg recordings learned in 6-D, under three readings of their compensation.

Run as ``.venv/bin/python -m bench.real_peg6d [--data DIR] [--out DIR]`` (also a section of
``bench.real_recordings``). Each ``peg/*.dat`` file is learned alone with
:func:`cprim.pipeline.learn_6d.analyse_6d`, reference point at the tool tip (the reader
returns the tip's pose and the torque about it), and with the thresholds of a peg of the
recordings' tool (:data:`ROTATION_PARAMS`).

The question the ingest issue left open: the files' raw force does not follow the
orientation (``bench.real_metrics``' ``k_xy`` is about 0, not the documented 0.184 kg), as
if the weight had been removed already, while the raw torque about the tip still does, by
about half the documented mass. Three readings, each a physical hypothesis:

- ``documented``: the reading is raw; remove the tare bias and the documented weight from
  force and torque (what :func:`read_demonstration_invariants` does by default).
- ``frames only``: force and torque are already compensated; only the frames are applied.
- ``force only``: the force was compensated but the torque was not: the weight's torque
  about the sensor, ``c x m g``, is still in it and is removed here.
- ``fitted``: the force as recorded, and from the torque the weight's torque about the tip
  with the mass this file's own torque follows (:func:`torque_weight_fit`): what is left
  if whatever of the torque follows the tilt is a weight (it could be the contact's).

Which reading the data support is told by :func:`torque_weight_fit`: the weight's torque
about the tip that is left in each reading, as an apparent mass (kg): the right reading
leaves about 0 (a contact torque that follows the tilt would also show here, so this is
evidence, not proof).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rich.console import Console
from rich.table import Table

from bench.real_metrics import G, Trial, apparent_mass_torque, load_trial
from cprim.pipeline.errors import PipelineError
from cprim.pipeline.learn_6d import analyse_6d
from cprim.pipeline.logs.invariants import INVARIANTS_TOOLS, read_demonstration_invariants
from cprim.schemas import Demonstration, LearningParams
from cprim.schemas.arrays import FloatArray
from cprim.schemas.rotation import RotationParams

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data" / "invariants_mat"
READINGS = ("documented", "frames only", "force only", "fitted")
#: The rotational thresholds: the defaults (2 N at 25 mm, a hand-held tool), since the
#: data's README does not give the peg's size.
ROTATION_PARAMS = RotationParams()


def _weight_torque_base(trial: Trial, lever_sensor_m: FloatArray, mass_kg: float) -> FloatArray:
    """``(R l) x m g`` (N, 3), base frame, at the wrench times: a weight's torque for lever l."""
    lever_base = trial.sensor_from_base.inv().apply(np.array(lever_sensor_m))
    return np.asarray(np.cross(lever_base, [0.0, 0.0, -mass_kg * G]), dtype=np.float64)


def readings(path: Path) -> dict[str, Demonstration]:
    """The demonstration of one file under each reading of :data:`READINGS`."""
    tool = INVARIANTS_TOOLS["peg"]
    documented = read_demonstration_invariants(path, tool=tool).demonstration
    bare = tool.model_copy(
        update={"mass_kg": 0.0, "force_bias_n": (0.0,) * 3, "torque_bias_nm": (0.0,) * 3}
    )
    frames_only = read_demonstration_invariants(path, tool=bare).demonstration
    trial = load_trial(path)
    assert frames_only.torque_nm is not None
    torque = np.asarray(frames_only.torque_nm)
    cog = np.asarray(tool.center_of_gravity_m)
    tip_lever = cog - np.asarray(tool.sensor_from_tool_m)
    fitted_kg = torque_weight_fit(path, frames_only)
    return {
        "documented": documented,
        "frames only": frames_only,
        "force only": frames_only.model_copy(
            update={"torque_nm": torque - _weight_torque_base(trial, cog, tool.mass_kg)}
        ),
        "fitted": frames_only.model_copy(
            update={"torque_nm": torque - _weight_torque_base(trial, tip_lever, fitted_kg)}
        ),
    }


def torque_weight_fit(path: Path, demonstration: Demonstration) -> float:
    """The apparent mass (kg) of the weight's torque about the tip left in a reading."""
    trial = load_trial(path)
    assert demonstration.torque_nm is not None
    tool = trial.tool
    lever = np.asarray(tool.center_of_gravity_m) - np.asarray(tool.sensor_from_tool_m)
    torque_sensor = trial.sensor_from_base.apply(np.array(demonstration.torque_nm))
    return apparent_mass_torque(torque_sensor, trial.gravity_sensor, lever)


@dataclass(frozen=True)
class Peg6DRow:
    """One file under one reading: what the 6-D learning gives."""

    name: str
    reading: str
    torque_mass_kg: float
    translation: tuple[float, float, float] | None
    translational_axes: int
    angular_direction: tuple[float, float, float] | None
    rotational_axes: tuple[tuple[float, float, float], ...]
    rotation_deg: float
    error: str = ""

    @property
    def learned(self) -> bool:
        return not self.error


def _vector(values: Sequence[float]) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def learn_file(path: Path, reading: str, demonstration: Demonstration) -> Peg6DRow:
    """Learn one reading of one file alone, tip as reference point."""
    name = f"peg {path.stem.removeprefix('data_demo_')}"
    mass = torque_weight_fit(path, demonstration)
    try:
        record = analyse_6d([demonstration], LearningParams(), (0.0, 0.0, 0.0), ROTATION_PARAMS)
    except PipelineError as exc:
        return Peg6DRow(name, reading, mass, None, 0, None, (), 0.0, str(exc).split(": ", 1)[-1])
    rotation = record.record.rotation
    assert rotation is not None  # the files carry orientation and torque
    evidence = rotation.evidence.demonstrations
    return Peg6DRow(
        name=name,
        reading=reading,
        torque_mass_kg=mass,
        translation=_vector(record.record.direction),
        translational_axes=len(record.record.compliant_axes),
        angular_direction=None if rotation.direction is None else _vector(rotation.direction),
        rotational_axes=tuple(_vector(a) for a in rotation.compliant_axes),
        rotation_deg=float(evidence[0].rotation_deg) if evidence else 0.0,
    )


def peg_rows(data: Path) -> list[Peg6DRow]:
    """Every peg file under every reading."""
    rows = []
    for path in sorted((data / "peg").glob("*.dat")):
        for reading, demonstration in readings(path).items():
            rows.append(learn_file(path, reading, demonstration))
    return rows


def tilt_from_horizontal_deg(axis: Sequence[float]) -> float:
    """How far an axis is from the horizontal plane, degrees."""
    return float(np.degrees(np.arcsin(min(1.0, abs(float(axis[2]))))))


def _fmt(vector: Sequence[float] | None) -> str:
    return "-" if vector is None else "(" + ", ".join(f"{v:+.2f}" for v in vector) + ")"


def cells(row: Peg6DRow) -> list[str]:
    """The table cells of one row (shared by the terminal table and the report)."""
    axes = "; ".join(
        f"{_fmt(a)} {tilt_from_horizontal_deg(a):.0f} deg" for a in row.rotational_axes
    )
    return [
        row.name,
        row.reading,
        f"{row.torque_mass_kg:+.3f}",
        f"{row.rotation_deg:.0f}",
        _fmt(row.translation) if row.learned else row.error[:60],
        str(row.translational_axes) if row.learned else "-",
        _fmt(row.angular_direction) if row.learned else "-",
        axes or ("none" if row.learned else "-"),
    ]


HEADER = (
    "file", "reading", "torque weight kg", "turn deg", "translation", "t. axes",
    "angular direction", "rotational axes (tilt from horizontal)",
)  # fmt: skip


def peg_table(rows: Sequence[Peg6DRow]) -> Table:
    table = Table(title="Real peg recordings in 6-D, each file alone, about the tip")
    for column in HEADER:
        table.add_column(column)
    for row in rows:
        table.add_row(*cells(row))
    return table


def summary(rows: Sequence[Peg6DRow]) -> dict[str, dict[str, float]]:
    """Per reading: files learned, with an angular direction, with 1 rotational axis, and
    the median torque weight left (kg)."""
    out: dict[str, dict[str, float]] = {}
    for reading in READINGS:
        mine = [r for r in rows if r.reading == reading]
        learned = [r for r in mine if r.learned]
        out[reading] = {
            "files": len(mine),
            "learned": len(learned),
            "angular_direction": sum(r.angular_direction is not None for r in learned),
            "one_rotational_axis": sum(len(r.rotational_axes) == 1 for r in learned),
            "torque_weight_kg": float(np.median([r.torque_mass_kg for r in mine])),
        }
    return out


def markdown_section(rows: Sequence[Peg6DRow]) -> str:
    """The report's section: the readings, the table and what it shows."""
    figures = summary(rows)
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(cells(row)) + " |" for row in rows]
    counts = "; ".join(
        f"{reading}: {f['learned']:.0f} of {f['files']:.0f} learned, "
        f"{f['angular_direction']:.0f} with an angular direction, "
        f"{f['one_rotational_axis']:.0f} with one rotational compliant axis, "
        f"torque weight left {f['torque_weight_kg']:+.3f} kg (median)"
        for reading, f in figures.items()
    )
    return "\n\n".join(
        [
            "## 5. The peg files in 6-D: does the compensation change the answer?",
            (
                "Each file alone, `pipeline.learn_6d.analyse_6d`, reference point at the tool "
                "tip, default parameters. Made by `.venv/bin/python -m bench.real_peg6d`. "
                "Readings (module docstring): *documented* removes the tare and the "
                "documented weight (0.184 kg) from force and torque; *frames only* takes "
                "the wrench as already compensated; *force only* takes the force as "
                "compensated and removes the weight's torque about the sensor; *fitted* "
                "removes from the torque the weight's torque about the tip with the mass "
                "the file's torque itself follows. 'torque weight kg': that apparent mass "
                "left in the reading (0 when the reading removed exactly what follows the "
                "tilt)."
            ),
            "\n".join(lines),
            counts + ".",
        ]
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA)
    args = parser.parse_args(argv)
    console = Console(width=200)
    if not (args.data / "peg").is_dir():
        console.print(f"[red]no peg recordings at {args.data / 'peg'}[/]")
        return 2
    rows = peg_rows(args.data)
    console.print(peg_table(rows))
    for reading, figures in summary(rows).items():
        console.print(f"{reading}: {figures}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
