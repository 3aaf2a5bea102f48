"""Pydantic models that cross a boundary: demonstrations, learning parameters, primitive records.

This package imports neither ``pipeline`` nor ``services``.
"""

from cprim.schemas.demonstration import Demonstration
from cprim.schemas.params import LearningParams, PolygonMode
from cprim.schemas.primitive import (
    CutSpan,
    DemonstrationEvidence,
    Evidence,
    ExecutionParams,
    LearningWarning,
    PrimitiveRecord,
    Provenance,
    SourceRange,
)

__all__ = [
    "CutSpan",
    "Demonstration",
    "DemonstrationEvidence",
    "Evidence",
    "ExecutionParams",
    "LearningParams",
    "LearningWarning",
    "PolygonMode",
    "PrimitiveRecord",
    "Provenance",
    "SourceRange",
]
