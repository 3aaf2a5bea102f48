"""Which record the data supports (pipeline.learn_any): version 2 with the rotation, else 1.

The rule is decided from the data: orientation and torque present and not placeholders
(identity and zeros throughout, what a recorder without them writes). Version-1 data gives
the record ``pipeline.analyse`` gives, byte for byte.
"""

from __future__ import annotations

import numpy as np
import pytest

from cprim.pipeline import analyse
from cprim.pipeline.errors import EmptyIntersectionError, InvalidParameterError
from cprim.pipeline.learn_6d import learn_6d
from cprim.pipeline.learn_any import (
    PLACEHOLDER_TOLERANCE,
    ROTATION_HINT,
    carries_rotation,
    has_orientation,
    has_torque,
    learn_any,
    missing_rotation,
)
from cprim.pipeline.synthetic.rotation import TIP_M, contact_tilt, rotational_funnel
from cprim.pipeline.synthetic.sets import funnel_set
from cprim.schemas import PrimitiveRecord
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.schemas.rotation import RotationParams


def placeholders(demo):
    """``demo`` as a recorder without orientation and torque writes it: identity, zeros."""
    n_pose, n_wrench = len(demo.pose_t_ns), len(demo.wrench_t_ns)
    identity = np.tile([0.0, 0.0, 0.0, 1.0], (n_pose, 1))
    return demo.model_copy(
        update={"orientation_xyzw": identity, "torque_nm": np.zeros((n_wrench, 3))}
    )


@pytest.fixture(scope="module")
def funnel():
    return funnel_set([0.0, 90.0])


@pytest.fixture(scope="module")
def tilt():
    return contact_tilt()


def test_version_1_data_gives_the_analyse_record_byte_for_byte(funnel):
    expected = analyse(funnel).record.model_dump_json()
    for demos in (funnel, [placeholders(d) for d in funnel]):
        learned = learn_any(demos)
        assert isinstance(learned.record, PrimitiveRecord)
        assert learned.schema_version == "1"
        assert learned.record.model_dump_json() == expected


def test_the_rule_reads_placeholders_as_absent(funnel, tilt):
    bare = funnel[0]
    assert missing_rotation(bare) == "orientation and torque"
    filled = placeholders(bare)
    assert not has_orientation(filled)
    assert not has_torque(filled)
    real = tilt[0]
    assert carries_rotation(real)
    assert missing_rotation(real) is None
    # Either stream a placeholder is enough to lack the rotation.
    no_torque = real.model_copy(update={"torque_nm": np.zeros_like(real.torque_nm)})
    assert missing_rotation(no_torque) == "torque"
    still = real.model_copy(update={"orientation_xyzw": placeholders(real).orientation_xyzw})
    assert missing_rotation(still) == "orientation"
    # -1 is the identity too (q and -q are one orientation).
    flipped = placeholders(real).orientation_xyzw * -1.0
    assert not has_orientation(real.model_copy(update={"orientation_xyzw": flipped}))


def test_a_measured_stream_above_the_tolerance_is_not_a_placeholder(tilt):
    # One sample off by ten times the tolerance: a measurement, however small.
    real = tilt[0]
    torque = np.zeros_like(real.torque_nm)
    torque[3, 1] = 10.0 * PLACEHOLDER_TOLERANCE
    assert has_torque(real.model_copy(update={"torque_nm": torque}))
    quaternion = placeholders(real).orientation_xyzw.copy()
    angle = 20.0 * PLACEHOLDER_TOLERANCE  # quaternion component sin(angle / 2) = 10 tol
    quaternion[5] = [np.sin(angle / 2.0), 0.0, 0.0, np.cos(angle / 2.0)]
    assert has_orientation(real.model_copy(update={"orientation_xyzw": quaternion}))


def test_data_with_the_rotation_gives_version_2_as_learn_6d(tilt):
    learned = learn_any(tilt, reference_point_m=TIP_M)
    assert isinstance(learned.record, PrimitiveRecordV2)
    assert learned.schema_version == "2"
    assert learned.lacking == ()
    assert learned.record.rotation is not None
    assert (
        learned.record.model_dump_json()
        == learn_6d(tilt, reference_point_m=TIP_M).model_dump_json()
    )
    assert learned.translation.record.direction == learned.record.direction


def test_rotation_params_reach_the_rotational_chain(tilt):
    params = RotationParams(min_total_rotation_deg=1.0)
    learned = learn_any(tilt, reference_point_m=TIP_M, rotation_params=params)
    assert learned.record.rotation.evidence.params == params


def test_some_without_the_rotation_is_version_1_naming_them(funnel, tilt):
    # A 3-D file among 6-D ones: one base frame, one learning; its lack is named.
    mixed = [*tilt, placeholders(funnel[0]).model_copy(update={"source": "flat.mcap"})]
    learned = learn_any(mixed)
    assert isinstance(learned.record, PrimitiveRecord)
    assert learned.lacking == (("flat.mcap", "orientation and torque"),)
    (warning,) = [w for w in learned.record.evidence.warnings if w.code == "rotation_not_learned"]
    assert warning.message.startswith("version 1: flat.mcap has no orientation and torque")
    # Only the warning differs from the plain version-1 learning.
    plain = analyse(mixed).record
    assert learned.record.evidence.warnings == [*plain.evidence.warnings, warning]
    assert learned.record.model_copy(update={"evidence": plain.evidence}) == plain


def test_translation_only_gives_version_1_from_data_with_the_rotation(tilt):
    learned = learn_any(tilt, translation_only=True)
    assert isinstance(learned.record, PrimitiveRecord)
    assert learned.record.model_dump_json() == analyse(tilt).record.model_dump_json()


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"reference_point_m": TIP_M}, "reference_point_m"),
        ({"rotation_params": RotationParams()}, "rotation_params"),
    ],
)
def test_version_2_choices_for_version_1_learning_are_refused(funnel, tilt, kwargs, needle):
    with pytest.raises(InvalidParameterError, match=f"^{needle}: .*has no orientation and torque"):
        learn_any(funnel, **kwargs)
    with pytest.raises(InvalidParameterError, match=f"^{needle}: .*translation_only"):
        learn_any(tilt, translation_only=True, **kwargs)


def test_a_rotation_that_cannot_be_learned_says_what_it_was_learned_with():
    # Two turns about opposite axes share no angular direction: the rotational chain fails.
    turns = [
        *rotational_funnel((0.0, 0.0, 1.0), sides_deg=(0.0,), face_deg=90.0),
        *rotational_funnel((0.0, 0.0, -1.0), sides_deg=(0.0,), face_deg=90.0, seed=1),
    ]
    with pytest.raises(EmptyIntersectionError) as caught:
        learn_any(turns, reference_point_m=TIP_M)
    message = str(caught.value)
    assert message.startswith("rotation: ")
    assert "(learned about the reference point (0.0, 0.0, -0.1) m, tool frame, with " in message
    assert "contact_torque_nm = 0.05" in message
    assert message.endswith(ROTATION_HINT + ")")
    # Version 1 is still there to be had.
    assert learn_any(turns, translation_only=True).schema_version == "1"
