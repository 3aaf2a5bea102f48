"""Primitive records for the executor: read one, override its axes, check it can run.

Records of either known major version are read (:func:`read_record`); one of a major
version this executor does not know is refused in one line before anything else
(:func:`~schemas.primitive_v2.record_major_version`). What the 3-D backends run is a
version-1 record (:func:`runnable_record`): a version-1 record as it is, a version-2 record
without a rotational part as its translational record (the same motion); a version-2
record with a rotational part is refused rather than run without its rotation (the 6-D
law, :mod:`services.executor.control6d`, has no backend yet).

Every failure is an :class:`~services.executor.errors.InvalidRecordError` with one line
naming the file and the offending value. :func:`check_record` runs before any motion and
rejects what the schema allows but this executor cannot run safely (another frame,
compliant axes that are not compliant, a set-point speed at which the soft contact lifts
off, gains the explicit control loop cannot integrate, a stall rule that fires at the
commanded speed); :func:`check_record_6d` does so for the 6-D law.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from pydantic import ValidationError

from cprim.schemas import PrimitiveRecord
from cprim.schemas.primitive_v2 import (
    AnyRecord,
    PrimitiveRecordV2,
    UnknownRecordVersionError,
    parse_record,
    record_major_version,
)
from cprim.services.executor.control import ControllerOptions, frame_basis
from cprim.services.executor.errors import InvalidRecordError

#: Above this set-point speed the default soft contact lifts off
#: (docs/architecture.md#the-simulated-cell).
MAX_SPEED_M_S = 0.1
#: The explicit loop needs ``sqrt(k/m) dt`` and ``d dt / m`` below these.
MAX_STIFFNESS_STEP = 0.3
MAX_DAMPING_STEP = 1.0


def validate_record(data: object, where: str) -> AnyRecord:
    """A record of either known major version, from its parsed JSON.

    Raises
    ------
    InvalidRecordError
        ``<where>: ...`` in one line: not a JSON object, a major version this executor does
        not know (before any other check), or the field that fails its version's schema.
    """
    if not isinstance(data, dict):
        raise InvalidRecordError(f"{where}: not a valid primitive record: not a JSON object")
    try:
        record_major_version(data)
    except UnknownRecordVersionError as exc:
        raise InvalidRecordError(f"{where}: {exc}") from None
    try:
        return parse_record(data)
    except ValidationError as exc:
        error = exc.errors()[0]
        field = ".".join(str(part) for part in error["loc"]) or "record"
        message = str(error["msg"]).removeprefix("Value error, ")
        raise InvalidRecordError(
            f"{where}: not a valid primitive record: {field}: {message}"
        ) from None


def read_record(path: str | Path) -> AnyRecord:
    """Read and validate a primitive record of either known major version from a JSON file.

    Raises
    ------
    InvalidRecordError
        If the file is missing, is not JSON, is of a major version this executor does not
        know, or fails its version's validation; the message names the file and the field.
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
    return validate_record(data, str(source))


def runnable_record(record: AnyRecord, where: str) -> PrimitiveRecord:
    """The version-1 record the 3-D backends run for ``record`` (module docstring).

    Raises
    ------
    InvalidRecordError
        For a version-2 record with a rotational part, naming ``where``.
    """
    if isinstance(record, PrimitiveRecord):
        return record
    if record.rotation is None:
        return record.translational_record()
    raise InvalidRecordError(
        f"{where}: a version-2 record with a rotational part: this executor's robots take "
        "3-D commands only, and it will not run the translation without the rotation"
    )


def load_record(path: str | Path) -> PrimitiveRecord:
    """Read a record file and return what the 3-D backends run (:func:`runnable_record`).

    Raises
    ------
    InvalidRecordError
        As :func:`read_record` and :func:`runnable_record`; naming the file.
    """
    return runnable_record(read_record(path), str(Path(path)))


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


def check_record_6d(
    record: PrimitiveRecordV2,
    *,
    frame_id: str,
    mass_kg: float,
    inertia_kg_m2: float,
    period_s: float,
    options: ControllerOptions | None = None,
) -> None:
    """Reject a version-2 record the 6-D law should not run (before any motion).

    The translational part as :func:`check_record`; the rotational part: compliant axes
    that are not compliant, and gains the explicit loop cannot integrate for a tool of
    ``inertia_kg_m2`` about the reference point (``sqrt(k/I) dt`` and ``d dt / I``, the
    bounds of the translation).

    Raises
    ------
    InvalidRecordError
        Naming the offending value; also for a record without a rotational part.
    """
    check_record(
        record.translational_record(),
        frame_id=frame_id,
        mass_kg=mass_kg,
        period_s=period_s,
        options=options,
    )
    if record.rotation is None:
        raise InvalidRecordError("the record has no rotational part: it runs with the 3-D law")
    rotation = record.rotation.execution
    stiff, compliant = rotation.stiffness_nm_rad, rotation.compliant_stiffness_nm_rad
    if record.rotation.n_compliant_axes and compliant >= stiff:
        raise InvalidRecordError(
            f"rotation.execution.compliant_stiffness_nm_rad={compliant:g} is not below "
            f"stiffness_nm_rad={stiff:g}: the compliant axes would not be compliant"
        )
    where = f"for {inertia_kg_m2:g} kg m^2 at a {1e3 * period_s:g} ms control period"
    stiffness_step = math.sqrt(stiff / inertia_kg_m2) * period_s
    if stiffness_step > MAX_STIFFNESS_STEP:
        raise InvalidRecordError(
            f"rotation.execution.stiffness_nm_rad={stiff:g} is too stiff {where} "
            f"(sqrt(k/I) dt = {stiffness_step:.2f} > {MAX_STIFFNESS_STEP:g})"
        )
    damping_step = rotation.damping_nms_rad * period_s / inertia_kg_m2
    if damping_step > MAX_DAMPING_STEP:
        raise InvalidRecordError(
            f"rotation.execution.damping_nms_rad={rotation.damping_nms_rad:g} is too much "
            f"{where} (d dt / I = {damping_step:.2f} > {MAX_DAMPING_STEP:g})"
        )
