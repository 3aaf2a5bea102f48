"""6-D learning: the translation and the rotation, both referred to one point of the tool.

docs/algorithm.md#the-rotation. :func:`learn_6d` refers every demonstration to the
reference point (:mod:`pipeline.wrench_point`), learns the translation from the point's
motion and the force with the version-1 chain (:func:`pipeline.learn.analyse`, unchanged),
then the rotation from the turns and the torque about the point over the same spans
(:mod:`pipeline.rotation`), and returns a version-2 record. :func:`pipeline.learn` is
unchanged for version-1 callers.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy.typing as npt

from cprim.pipeline.errors import InvalidDemonstrationError
from cprim.pipeline.learn import LearningResult, analyse
from cprim.pipeline.rotation import learn_rotation
from cprim.pipeline.rotation_windows import RotationWindows, make_rotation_windows
from cprim.pipeline.wrench_point import at_reference_point, check_reference_point
from cprim.schemas import Demonstration, LearningParams
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.schemas.rotation import RotationParams


@dataclass(frozen=True)
class Learning6D:
    """A version-2 record and what it was learned from.

    Attributes
    ----------
    record
        The version-2 primitive record.
    translation
        The translational chain's intermediate results (on the referred demonstrations).
    rotation_windows
        The rotation windows of each demonstration (empty without orientation and torque).
    demonstrations
        The demonstrations referred to the reference point.
    """

    record: PrimitiveRecordV2
    translation: LearningResult
    rotation_windows: tuple[RotationWindows, ...]
    demonstrations: tuple[Demonstration, ...]


def analyse_6d(
    demonstrations: Sequence[Demonstration],
    params: LearningParams | None = None,
    reference_point_m: npt.ArrayLike = (0.0, 0.0, 0.0),
    rotation_params: RotationParams | None = None,
) -> Learning6D:
    """Learn a 6-D primitive and keep the intermediate results.

    Parameters
    ----------
    demonstrations
        One or more demonstrations in one base frame. With orientations and torques (all
        of them) the record has a rotational part; without (none of them), it has none,
        and the reference point must be the tool origin.
    params
        The shared learning parameters.
    reference_point_m
        Shape (3,): the centre of compliance in the tool frame, metres (the frame of the
        poses; for a tool model, the tool tip's frame).
    rotation_params
        The rotational thresholds; defaults by default.

    Raises
    ------
    pipeline.errors.PipelineError
        A subclass naming what is wrong; ``InvalidDemonstrationError`` when some
        demonstrations carry orientation and torque and others do not.
    """
    params = params or LearningParams()
    rotation_params = rotation_params or RotationParams()
    point = check_reference_point(reference_point_m)
    has = [d.orientation_xyzw is not None and d.torque_nm is not None for d in demonstrations]
    names = [d.source or f"demonstration {i + 1}" for i, d in enumerate(demonstrations)]
    if any(has) and not all(has):
        lacking = ", ".join(n for n, h in zip(names, has, strict=True) if not h)
        raise InvalidDemonstrationError(
            f"{lacking}: no orientation or no torque, while the others have both: learn the "
            "rotation from all of them or from none"
        )
    if not any(has) and point.any():
        raise InvalidDemonstrationError(
            "reference_point_m is not the tool origin, but no demonstration has orientations "
            "to place it"
        )
    referred = tuple(
        at_reference_point(d, point) if h else d for d, h in zip(demonstrations, has, strict=True)
    )
    translation = analyse(referred, params)
    v1 = translation.record
    rotation = None
    windows: tuple[RotationWindows, ...] = ()
    if referred and all(has) and v1.evidence is not None:
        spans = [
            (e.used_start_ns, e.used_end_ns)
            if e.used_start_ns is not None and e.used_end_ns is not None
            else None
            for e in v1.evidence.demonstrations
        ]
        windows = tuple(
            make_rotation_windows(d, params, rotation_params, span)
            for d, span in zip(referred, spans, strict=True)
        )
        rotation = learn_rotation(windows, names, point, params, rotation_params)
    record = PrimitiveRecordV2(
        frame_id=v1.frame_id,
        direction=v1.direction,
        compliant_axes=v1.compliant_axes,
        execution=v1.execution,
        evidence=v1.evidence,
        provenance=v1.provenance,
        rotation=rotation,
    )
    return Learning6D(
        record=record, translation=translation, rotation_windows=windows, demonstrations=referred
    )


def learn_6d(
    demonstrations: Sequence[Demonstration],
    params: LearningParams | None = None,
    reference_point_m: npt.ArrayLike = (0.0, 0.0, 0.0),
    rotation_params: RotationParams | None = None,
) -> PrimitiveRecordV2:
    """Learn a 6-D compliant motion primitive: a version-2 record (:func:`analyse_6d`)."""
    return analyse_6d(demonstrations, params, reference_point_m, rotation_params).record
