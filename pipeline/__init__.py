"""Computation only: the learning method of Suomalainen & Kyrki and its signal steps.

The public entry is :func:`learn`; :func:`analyse` also returns the intermediate results.
This package never imports ``services``.
"""

from pipeline.errors import PipelineError
from pipeline.learn import LearningResult, analyse, learn

__all__ = ["LearningResult", "PipelineError", "analyse", "learn"]
