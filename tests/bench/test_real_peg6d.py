"""The real peg files in 6-D under the readings of their compensation (bench.real_peg6d).

Findings pinned so that the report's claims stay true; without ``../shared/data`` the tests
skip, except under ``CI=true``, where they fail. Measured (11 of 12 files learned in every
reading): documented, 0 angular directions and one nearly horizontal rotational axis in
11; frames only and fitted, an angular direction in 9.
"""

import functools

import numpy as np
import pytest
from helpers import shared_data

from bench.real_peg6d import Peg6DRow, peg_rows, summary, tilt_from_horizontal_deg


@functools.cache
def rows() -> tuple[Peg6DRow, ...]:
    return tuple(peg_rows(shared_data("invariants_mat")))


def of(reading: str) -> list[Peg6DRow]:
    return [row for row in rows() if row.reading == reading]


def test_documented_compensation_reads_every_turn_as_the_contacts() -> None:
    # Removing the documented weight leaves a righting torque along the turn: the chain
    # reads the turn as caused by contact (no angular direction, one compliant axis).
    learned = [row for row in of("documented") if row.learned]
    assert len(learned) >= 10
    assert all(row.angular_direction is None for row in learned)
    assert all(len(row.rotational_axes) == 1 for row in learned)
    assert all(tilt_from_horizontal_deg(row.rotational_axes[0]) < 10.0 for row in learned)


def test_no_reading_removes_what_follows_the_tilt_but_the_fitted_one() -> None:
    # The documented weight over-removes the torque that follows the tilt, frames only
    # under-removes it, and removing the weight's torque about the sensor only (force
    # compensated, torque not) leaves more than frames only: that hypothesis is refuted.
    for documented, frames, force_only, fitted in zip(
        of("documented"), of("frames only"), of("force only"), of("fitted"), strict=True
    ):
        assert documented.torque_mass_kg < 0.0 < frames.torque_mass_kg, documented.name
        assert force_only.torque_mass_kg > frames.torque_mass_kg, documented.name
        assert abs(fitted.torque_mass_kg) < 1e-6, documented.name


def test_without_the_weights_torque_the_turn_is_the_teachers() -> None:
    figures = summary(rows())
    assert figures["fitted"]["angular_direction"] >= 8
    assert figures["frames only"]["angular_direction"] >= 8
    # The b files (one placement) agree on the turn's axis: horizontal, within 15 degrees.
    axes = [
        np.asarray(row.angular_direction)
        for row in of("fitted")
        if row.name.startswith("peg b") and row.angular_direction is not None
    ]
    assert len(axes) >= 3
    mean = np.sum(axes, axis=0) / np.linalg.norm(np.sum(axes, axis=0))
    assert all(np.degrees(np.arccos(np.clip(a @ mean, -1, 1))) < 15.0 for a in axes)
    assert tilt_from_horizontal_deg(mean) < 10.0


@pytest.mark.parametrize("reading", ["documented", "frames only", "force only", "fitted"])
def test_the_file_with_two_opposite_motions_or_the_implausible_force_is_named(reading: str) -> None:
    failed = [row for row in of(reading) if not row.learned]
    assert len(failed) == 1
    assert failed[0].error
