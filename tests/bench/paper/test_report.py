"""bench.paper.report: claim order with several teachers, the missed goals, the teacher table."""

from bench.paper import Claim, Outcome
from bench.paper.report import missed, ordered_claims, teacher_table
from cprim.pipeline.synthetic.person import HUMAN, PRECISE


def _claim(experiment: str, text: str, met: bool | None, teacher: str = "") -> Claim:
    return Claim(experiment, text, "measured", "goal", met, teacher)


def _outcome(key: str, teacher: str, *claims: Claim) -> Outcome:
    return Outcome(key, f"{key} {teacher}", teacher=teacher, claims=list(claims))


def test_each_claim_of_every_teacher_is_adjacent():
    outcomes = [
        _outcome("e1", "human", _claim("E1", "a", True, "human"), _claim("E1", "b", None, "human")),
        _outcome("e1", "precise", _claim("E1", "a", True, "precise")),
        _outcome("e4", "", _claim("E4", "c", False)),
    ]
    order = [(c.claim, c.teacher) for c in ordered_claims(outcomes)]
    assert order == [("a", "human"), ("a", "precise"), ("b", "human"), ("c", "")]


def test_missed_is_the_goals_not_met_and_never_a_baseline():
    outcomes = [
        _outcome("e1", "human", _claim("E1", "a", True), _claim("E1", "b", None)),
        _outcome("e2", "human", _claim("E2", "c", False), _claim("E2", "d", True)),
    ]
    assert [c.claim for c in missed(outcomes)] == ["c"]
    assert missed(outcomes[:1]) == []


def test_the_teacher_table_names_each_style_with_its_ranges():
    table = teacher_table([HUMAN, PRECISE])
    rows = {row[0]: dict(zip(table.header, row, strict=True)) for row in table.rows}
    assert rows["human"]["wander, deg"] == "8-12"
    assert rows["human"]["bias, deg"] == "5-10"
    assert rows["human"]["push, N"] == "3-12 (varies within)"
    assert rows["precise"]["bias, deg"] == "0-4"
    assert rows["precise"]["speed, m/s"] == "0.04-0.06"
    assert "bias sd 0.3 N" in rows["human"]["sensor"]
