"""bench.paper.demonstration_params: one draw of a teaching style onto the cell's parameters."""

import numpy as np
import pytest

from bench.paper import demonstration_params
from pipeline.synthetic.person import HUMAN, PRECISE


@pytest.mark.parametrize("style", [HUMAN, PRECISE], ids=lambda s: s.name)
def test_the_draw_is_mapped_field_by_field(style):
    draw = style.draw(np.random.default_rng(7))
    teacher, sensor = demonstration_params(
        style, np.random.default_rng(7), goal_radius_m=0.0005, max_duration_s=3.0
    )
    assert teacher.push_n == pytest.approx(0.5 * (draw.push_n[0] + draw.push_n[1]))
    assert teacher.speed_m_s == draw.speed_m_s
    assert teacher.deviation_deg == draw.wander_deg
    assert teacher.bias_deg == draw.bias_deg
    assert teacher.goal_radius_m == 0.0005
    assert teacher.max_duration_s == 3.0
    assert sensor.force_bias_n == draw.ft_bias_n
    assert sensor.force_noise_n == draw.force_noise_n
    assert sensor.position_noise_m == draw.position_noise_m


def test_each_demonstration_draws_anew_within_the_ranges():
    rng = np.random.default_rng(3)
    teachers = [demonstration_params(HUMAN, rng)[0] for _ in range(50)]
    wander = np.array([t.deviation_deg for t in teachers])
    bias = np.array([t.bias_deg for t in teachers])
    speed = np.array([t.speed_m_s for t in teachers])
    assert wander.min() >= HUMAN.wander_deg[0]
    assert wander.max() <= HUMAN.wander_deg[1]
    assert bias.min() >= HUMAN.bias_deg[0]
    assert bias.max() <= HUMAN.bias_deg[1]
    assert speed.min() >= HUMAN.speed_m_s[0]
    assert speed.max() <= HUMAN.speed_m_s[1]
    assert len(set(wander)) == len(wander)
