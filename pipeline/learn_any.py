"""Learn the record the data supports: version 2 with orientation and torque, else version 1.

docs/algorithm.md#which-version. ``cprim learn`` and the worker call :func:`learn_any`; it
learns with :func:`pipeline.learn_6d.analyse_6d` when every demonstration carries the
rotation (:func:`carries_rotation`), and with :func:`pipeline.learn.analyse` otherwise, so
that version-1 data gives the version-1 record byte for byte as before.

**The rule.** A demonstration carries the rotation when it has an orientation stream and a
torque stream and neither is a placeholder. Log formats always have both fields (a ROS 2
``PoseStamped`` has an orientation, a ``WrenchStamped`` a torque), and a recorder without
them writes identity and zeros (``pipeline.logs.write_demonstration_mcap`` does). So:

- the orientation is a placeholder when every sample is within
  :data:`PLACEHOLDER_TOLERANCE` of the identity (``(0, 0, 0, +-1)``): 1e-9 in a quaternion
  component is 2e-9 rad, five orders below a tracker's or a robot's kinematic noise
  (0.05-0.1 degrees, about 1e-3 rad), so no measured orientation stays that still;
- the torque is a placeholder when every sample's every component is within
  :data:`PLACEHOLDER_TOLERANCE` N m of zero: a force/torque sensor's resolution is about
  1e-3 N m (noise shows far above 1e-9), so an all-zero stream is a sensor without torque.

Some demonstrations carrying it and others not is version-1 data (the rotation is learned
from all of them or none): :attr:`Learned.lacking` names those that do not, and the
record's evidence warns (``rotation_not_learned``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from cprim.pipeline.errors import EmptyIntersectionError, InvalidParameterError
from cprim.pipeline.learn import LearningResult, analyse
from cprim.pipeline.learn_6d import analyse_6d
from cprim.schemas import Demonstration, LearningParams, LearningWarning
from cprim.schemas.primitive_v2 import AnyRecord
from cprim.schemas.rotation import RotationParams

#: Samples this close to identity (quaternion components) or to zero (N m) are placeholders.
PLACEHOLDER_TOLERANCE = 1e-9
#: What to try when the rotational chain finds no answer.
ROTATION_HINT = (
    "refer the wrench to the tool's centre of compliance and scale the torque threshold to "
    "its radius (reference_point_m, rotation_params; cprim learn --reference-point, "
    "--contact-torque-nm), or learn version 1 (translation_only, --translation-only)"
)


def has_orientation(demo: Demonstration) -> bool:
    """Whether ``demo`` has a measured orientation (not absent, not identity throughout)."""
    q = demo.orientation_xyzw
    if q is None:
        return False
    identity = (np.abs(q[:, :3]) <= PLACEHOLDER_TOLERANCE).all(axis=1) & (
        np.abs(np.abs(q[:, 3]) - 1.0) <= PLACEHOLDER_TOLERANCE
    )
    return not bool(identity.all())


def has_torque(demo: Demonstration) -> bool:
    """Whether ``demo`` has a measured torque (not absent, not zero throughout)."""
    torque = demo.torque_nm
    return torque is not None and not bool((np.abs(torque) <= PLACEHOLDER_TOLERANCE).all())


def carries_rotation(demo: Demonstration) -> bool:
    """Whether the rotation can be learned from ``demo`` (module docstring: the rule)."""
    return has_orientation(demo) and has_torque(demo)


def missing_rotation(demo: Demonstration) -> str | None:
    """What ``demo`` lacks for the rotation (``"orientation"``, ``"torque"``, both) or None."""
    lacking = [
        name
        for name, present in (("orientation", has_orientation(demo)), ("torque", has_torque(demo)))
        if not present
    ]
    return " and ".join(lacking) or None


@dataclass(frozen=True)
class Learned:
    """The record learned and what the figures are drawn from.

    Attributes
    ----------
    record
        Version 2 when every demonstration carries the rotation (and it was not turned
        off), else version 1.
    translation
        The translational chain's results (:func:`pipeline.figures.plot_learning`).
    lacking
        ``(source, what it lacks)`` of each demonstration without the rotation; empty when
        all carry it, or when ``translation_only``.
    """

    record: AnyRecord
    translation: LearningResult
    lacking: tuple[tuple[str, str], ...]

    @property
    def schema_version(self) -> str:
        """``"1"`` or ``"2"``."""
        return self.record.schema_version


def learn_any(
    demonstrations: Sequence[Demonstration],
    params: LearningParams | None = None,
    *,
    reference_point_m: npt.ArrayLike | None = None,
    rotation_params: RotationParams | None = None,
    translation_only: bool = False,
) -> Learned:
    """Learn version 2 from data with the rotation, version 1 otherwise (module docstring).

    Parameters
    ----------
    demonstrations
        One or more demonstrations in one base frame.
    params
        The shared learning parameters.
    reference_point_m
        Shape (3,): the centre of compliance in the tool frame, metres; ``None``: the tool
        origin. Only for version 2.
    rotation_params
        The rotational thresholds; ``None``: the defaults. Only for version 2.
    translation_only
        Learn version 1 whatever the data carries (the old record, for scripts).

    Raises
    ------
    InvalidParameterError
        A reference point or rotational parameters for a version-1 learning: with
        ``translation_only``, or data without the rotation (naming the first demonstration
        that lacks it and what it lacks).
    EmptyIntersectionError
        The rotational chain's (``rotation: ...``) with the reference point and torque
        threshold it used, and :data:`ROTATION_HINT`.
    pipeline.errors.PipelineError
        As :func:`pipeline.learn.analyse` and :func:`pipeline.learn_6d.analyse_6d`.
    """
    given = [
        name
        for name, value in (
            ("reference_point_m", reference_point_m),
            ("rotation_params", rotation_params),
        )
        if value is not None
    ]
    if translation_only:
        if given:
            raise InvalidParameterError(
                f"{given[0]}: only for a version-2 record, and translation_only asks for version 1"
            )
        return _version_1(demonstrations, params, ())
    lacking = tuple(
        (demo.source or f"demonstration {index + 1}", what)
        for index, demo in enumerate(demonstrations)
        if (what := missing_rotation(demo)) is not None
    )
    if lacking or not demonstrations:
        if given and lacking:
            source, what = lacking[0]
            raise InvalidParameterError(
                f"{given[0]}: only for a version-2 record, and {source} has no {what} "
                "(learning version 1)"
            )
        return _version_1(demonstrations, params, lacking)
    point = (0.0, 0.0, 0.0) if reference_point_m is None else reference_point_m
    try:
        learned = analyse_6d(demonstrations, params, point, rotation_params)
    except EmptyIntersectionError as exc:
        if not str(exc).startswith("rotation:"):
            raise
        threshold = (rotation_params or RotationParams()).contact_torque_nm
        raise EmptyIntersectionError(
            f"{exc} (learned about the reference point {_point(point)} m, tool "
            f"frame, with contact_torque_nm = {threshold:g}: {ROTATION_HINT})"
        ) from None
    return Learned(learned.record, learned.translation, ())


def _point(point: npt.ArrayLike) -> tuple[float, ...]:
    return tuple(float(v) for v in np.asarray(point, dtype=np.float64).reshape(-1))


def _version_1(
    demonstrations: Sequence[Demonstration],
    params: LearningParams | None,
    lacking: tuple[tuple[str, str], ...],
) -> Learned:
    result = analyse(demonstrations, params)
    record = result.record
    others = len(demonstrations) - len(lacking)
    if lacking and others and record.evidence is not None:  # some with, some without
        source, what = lacking[0]
        more = f" (and {len(lacking) - 1} more)" if len(lacking) > 1 else ""
        warning = LearningWarning(
            code="rotation_not_learned",
            message=f"version 1: {source}{more} has no {what}, while {others} other "
            "demonstration(s) have orientation and torque; the rotation is learned from all "
            "of them or none: leave those without out to learn version 2",
        )
        evidence = record.evidence.model_copy(
            update={"warnings": [*record.evidence.warnings, warning]}
        )
        record = record.model_copy(update={"evidence": evidence})
    return Learned(record, result, lacking)


__all__ = [
    "PLACEHOLDER_TOLERANCE",
    "ROTATION_HINT",
    "Learned",
    "carries_rotation",
    "has_orientation",
    "has_torque",
    "learn_any",
    "missing_rotation",
]
