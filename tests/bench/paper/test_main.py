"""bench.paper.__main__: the teachers of a run and the exit status of ``--check``."""

import argparse
import io
import re

import pytest
from rich.console import Console

from bench.paper import Claim, Outcome
from bench.paper.__main__ import EXPERIMENTS, check, experiments, teachers
from cprim.pipeline.synthetic.person import HUMAN, PRECISE


def test_the_chosen_teacher_comes_first_and_compare_adds_the_other():
    assert teachers("human", compare=False) == [HUMAN]
    assert teachers("precise", compare=False) == [PRECISE]
    assert teachers("human", compare=True) == [HUMAN, PRECISE]
    assert teachers("precise", compare=True) == [PRECISE, HUMAN]


def _outcomes(met: bool | None) -> list[Outcome]:
    claims = [
        Claim("E1", "median at 2", "4.0°", "<= 6°", True, "human"),
        Claim("E2", "wall: 1 axis", "40%", ">= 95%", met, "human"),
    ]
    return [Outcome("e1", "E1", claims=claims, teacher="human")]


def test_check_is_0_when_every_goal_is_met_and_baselines_do_not_count():
    for met in (True, None):
        text = io.StringIO()
        assert check(Console(file=text, width=80), _outcomes(met)) == 0
        assert text.getvalue() == ""


def test_check_is_1_and_names_each_missed_goal():
    text = io.StringIO()
    assert check(Console(file=text, width=80), _outcomes(False)) == 1
    lines = text.getvalue().splitlines()
    assert lines == ["goal missed: E2 [human] wall: 1 axis: 40% (goal >= 95%)"]


def test_only_names_experiments_in_the_reports_order_and_refuses_unknown_ones():
    assert experiments("e3, E1") == ("e1", "e3")
    assert experiments(",".join(reversed(EXPERIMENTS))) == EXPERIMENTS
    refused = re.escape("unknown experiment(s) e6, speed; known: e1,e2,e3,e4,e5")
    with pytest.raises(argparse.ArgumentTypeError, match=refused):
        experiments("e1,e6,speed")
    with pytest.raises(argparse.ArgumentTypeError, match=re.escape("unknown experiment(s) (none)")):
        experiments(" , ")
