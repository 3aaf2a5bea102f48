"""The 6-D synthetic teacher's ground truth (pipeline/synthetic/rotation.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cprim.pipeline.geometry import angle_between_deg
from cprim.pipeline.synthetic.rotation import TIP_M, contact_tilt, rotational_funnel


@pytest.mark.parametrize("face_deg", [60.0, 75.0])
def test_a_face_deflects_the_turn_by_its_tilt(face_deg):
    axis = np.array([0.0, 0.0, 1.0])
    demo = rotational_funnel(axis, (0.0,), face_deg=face_deg, error_deg=0.0)[0]
    turn = (
        Rotation.from_quat(demo.orientation_xyzw[-1])
        * Rotation.from_quat(demo.orientation_xyzw[0]).inv()
    ).as_rotvec()
    assert float(angle_between_deg(turn, axis)) == pytest.approx(90.0 - face_deg, abs=0.5)


def test_the_recorded_pose_and_torque_are_the_tool_origin_s():
    demo = contact_tilt(1)[0]
    start = Rotation.from_quat(demo.orientation_xyzw[0])
    # The tip starts at the base origin: the tool origin is 0.1 m above it.
    np.testing.assert_allclose(demo.position_m[0], -start.apply(TIP_M), atol=3e-4)
    # About the origin the force at the tip adds (R p) x f to the lever's -0.1 N m about y.
    expected = np.array([0.0, -0.1, 0.0]) + np.cross(start.apply(TIP_M), [0.0, 0.0, 5.0])
    np.testing.assert_allclose(demo.torque_nm[0], expected, atol=0.015)
