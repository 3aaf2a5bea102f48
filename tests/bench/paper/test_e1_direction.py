"""bench.paper.e1_direction.bias_limit_deg: the error a random per-demonstration bias leaves."""

import math

import numpy as np
import pytest

from bench.paper.e1_direction import bias_limit_deg
from cprim.pipeline.synthetic.person import HUMAN


def test_one_demonstration_keeps_its_whole_bias():
    assert bias_limit_deg((7.0, 7.0), 1, np.random.default_rng(0), 1000) == pytest.approx(7.0)


def test_two_equal_biases_at_random_azimuths_average_to_cos_45_deg():
    # |b1 + b2| / 2 = b |cos(d / 2)|, d uniform: the median of |cos| is cos(45 deg).
    limit = bias_limit_deg((8.0, 8.0), 2, np.random.default_rng(1), 200_000)
    assert limit == pytest.approx(8.0 * math.cos(math.radians(45.0)), rel=0.01)


def test_the_human_bias_limits_are_those_of_design():
    rng = np.random.default_rng(2)
    limits = [bias_limit_deg(HUMAN.bias_deg, n, rng, 200_000) for n in (2, 4, 8)]
    assert limits == pytest.approx([5.2, 3.3, 2.3], abs=0.1)
