"""Primitive records for the executor: read one, override its axes, check it can run.

Every failure is an :class:`~services.executor.errors.InvalidRecordError` with one line naming the
file and the offending value. :func:`check_record` runs before any motion and rejects what
the schema allows but this executor cannot run safely (another frame, compliant axes that
are not compliant, a set-point speed at which the soft contact lifts off, gains the
explicit control loop cannot integrate, a stall rule that fires at the commanded speed).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from pydantic import ValidationError

from cprim.schemas import PrimitiveRecord
from cprim.services.executor.control import ControllerOptions, frame_basis
from cprim.services.executor.errors import InvalidRecordError

#: Above this set-point speed the default soft contact lifts off
#: (docs/architecture.md#the-simulated-cell).
MAX_SPEED_M_S = 0.1
#: The explicit loop needs ``sqrt(k/m) dt`` and ``d dt / m`` below these.
MAX_STIFFNESS_STEP = 0.3
MAX_DAMPING_STEP = 1.0


def load_record(path: str | Path) -> PrimitiveRecord:
    """Read and validate a primitive record from a JSON file.

    Raises
    ------
    InvalidRecordError
        If the file is missing, is not JSON, or fails the record's validation (e.g. an
        axis not orthogonal to the direction); the message names the file and the field.
    """
    source = Path(path)
    try:
        text = source.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InvalidRecordError(f"{source}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidRecordError(f"{source}: cannot read the record ({exc})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InvalidRecordError(f"{source}: not JSON ({exc})") from None
    try:
        return PrimitiveRecord.model_validate(data)
    except ValidationError as exc:
        error = exc.errors()[0]
        where = ".".join(str(part) for part in error["loc"]) or "record"
        raise InvalidRecordError(
            f"{source}: not a valid primitive record: {where}: {error['msg']}"
        ) from None


def with_axes(record: PrimitiveRecord, n_axes: int) -> PrimitiveRecord:
    """The record with ``n_axes`` compliant axes instead of its learned ones.

    The learned axes are kept in order as far as they go; missing ones complete an
    orthonormal frame around the direction (:func:`~services.executor.control.frame_basis`).

    Raises
    ------
    InvalidRecordError
        If ``n_axes`` is not 0, 1 or 2.
    """
    if n_axes not in (0, 1, 2):
        raise InvalidRecordError(f"axes override {n_axes}: must be 0, 1 or 2")
    basis = frame_basis(record.direction, record.compliant_axes)
    axes = [tuple(float(v) for v in basis[:, i]) for i in range(n_axes)]
    return record.model_copy(update={"compliant_axes": axes})


def check_record(
    record: PrimitiveRecord,
    *,
    frame_id: str,
    mass_kg: float,
    period_s: float,
    options: ControllerOptions | None = None,
) -> None:
    """Reject a record this executor should not run (see the module docstring).

    Parameters
    ----------
    record
        A record that passed its schema's validation.
    frame_id
        The backend's base frame; the record must be expressed in it.
    mass_kg, period_s
        The mass the gains act on and the control period.
    options
        The executor options (the compliant axes' damping share).

    Raises
    ------
    InvalidRecordError
        Naming the offending value.
    """
    options = options or ControllerOptions()
    execution = record.execution
    if record.frame_id != frame_id:
        raise InvalidRecordError(
            f"record frame_id {record.frame_id!r} is not the robot's base frame {frame_id!r}"
        )
    if record.n_compliant_axes and execution.compliant_stiffness_n_m >= execution.stiffness_n_m:
        raise InvalidRecordError(
            f"compliant_stiffness_n_m={execution.compliant_stiffness_n_m:g} is not below "
            f"stiffness_n_m={execution.stiffness_n_m:g}: the compliant axes would not be compliant"
        )
    if execution.speed_m_s > MAX_SPEED_M_S:
        raise InvalidRecordError(
            f"speed_m_s={execution.speed_m_s:g} is above {MAX_SPEED_M_S:g} m/s, where the "
            "contact lifts off and the force reading turns to noise"
        )
    if execution.stall_speed_m_s >= execution.speed_m_s:
        raise InvalidRecordError(
            f"stall_speed_m_s={execution.stall_speed_m_s:g} is not below speed_m_s="
            f"{execution.speed_m_s:g}: the stall rule would stop every motion"
        )
    stiffness_step = math.sqrt(execution.stiffness_n_m / mass_kg) * period_s
    if stiffness_step > MAX_STIFFNESS_STEP:
        raise InvalidRecordError(
            f"stiffness_n_m={execution.stiffness_n_m:g} is too stiff for a {mass_kg:g} kg tool "
            f"at a {1e3 * period_s:g} ms control period (sqrt(k/m) dt = {stiffness_step:.2f} > "
            f"{MAX_STIFFNESS_STEP:g})"
        )
    damping = 2.0 * execution.damping_ratio * math.sqrt(execution.stiffness_n_m * mass_kg)
    damping *= max(1.0, options.compliant_damping_share if record.n_compliant_axes else 1.0)
    damping_step = damping * period_s / mass_kg
    if damping_step > MAX_DAMPING_STEP:
        raise InvalidRecordError(
            f"damping_ratio={execution.damping_ratio:g} gives {damping:.3g} N s/m, too much "
            f"for a {mass_kg:g} kg tool at a {1e3 * period_s:g} ms control period "
            f"(d dt / m = {damping_step:.2f} > {MAX_DAMPING_STEP:g})"
        )
