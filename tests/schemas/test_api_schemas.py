import pytest
from pydantic import ValidationError

from cprim.schemas.api import DemonstrationRef


def test_span_accepts_the_issue_names_and_the_unit_names():
    short = DemonstrationRef.model_validate({"log_id": "a", "start": 10, "end": 20})
    long = DemonstrationRef.model_validate({"log_id": "a", "start_ns": 10, "end_ns": 20})
    assert short == long
    assert (short.start_ns, short.end_ns) == (10, 20)


def test_span_must_be_ordered():
    with pytest.raises(ValidationError, match="must be after"):
        DemonstrationRef.model_validate({"log_id": "a", "start": 20, "end": 10})
