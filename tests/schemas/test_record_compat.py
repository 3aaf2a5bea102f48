"""Records written before window stability and merged windows still validate."""

from __future__ import annotations

import json

from cprim.pipeline import learn
from cprim.pipeline.synthetic.sets import groove_set
from cprim.schemas import LearningParams, PrimitiveRecord
from cprim.schemas.params import STABILITY_WINDOWS_S


def test_a_record_without_the_new_fields_validates() -> None:
    record = learn(groove_set(), LearningParams(stability_windows_s=STABILITY_WINDOWS_S))
    data = json.loads(record.model_dump_json())
    assert data["evidence"]["window_stability"]["runs"]
    del data["evidence"]["window_stability"]
    del data["provenance"]["params"]["max_window_s"]
    del data["provenance"]["params"]["stability_windows_s"]
    old = PrimitiveRecord.model_validate(data)
    assert old.evidence.window_stability is None
    assert old.provenance.params.max_window_s == 1.0
    assert old.provenance.params.stability_windows_s == ()


def test_the_stability_evidence_round_trips() -> None:
    record = learn(groove_set(), LearningParams(stability_windows_s=(0.1, 0.5)))
    again = PrimitiveRecord.model_validate_json(record.model_dump_json())
    assert again.evidence.window_stability == record.evidence.window_stability
