"""bench.paper.demonstration_params: one draw of a teaching style onto the cell's parameters."""

import numpy as np
import pytest

from bench.paper import demonstration_params
from cprim.pipeline.synthetic.person import HUMAN, PRECISE
from cprim.services.sim.params import SensorParams, TeacherParams


@pytest.mark.parametrize("style", [HUMAN, PRECISE], ids=lambda s: s.name)
def test_the_draw_is_mapped_field_by_field(style):
    draw = style.draw(np.random.default_rng(7))
    teacher, sensor = demonstration_params(
        style, np.random.default_rng(7), goal_radius_m=0.0005, max_duration_s=3.0
    )
    assert teacher == TeacherParams.from_draw(draw, goal_radius_m=0.0005, max_duration_s=3.0)
    assert sensor == SensorParams.from_draw(draw)
    assert (teacher.push_n, teacher.push_max_n or teacher.push_n) == pytest.approx(draw.push_n)
    assert teacher.deviation_deg == draw.wander_deg
    assert teacher.bias_deg == draw.bias_deg
    assert teacher.approach_m == draw.approach_m
    assert teacher.retreat_m == draw.retreat_m
    assert teacher.goal_radius_m == 0.0005
    assert teacher.max_duration_s == 3.0
    assert sensor.force_bias_n == draw.ft_bias_n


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
