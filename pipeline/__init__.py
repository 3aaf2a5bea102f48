"""Computation only: the learning method of Suomalainen & Kyrki and its signal steps.

The public entry is :func:`learn`; :func:`analyse` also returns the intermediate results.
This package never imports ``services``.

The learning stack (numpy, scipy, shapely: about 2 s) loads on first use of these names,
so that a light submodule such as :mod:`pipeline.errors` imports in milliseconds and
``cprim --help`` does not pay for scipy.
"""

from __future__ import annotations

import sys
from importlib import import_module
from types import ModuleType
from typing import TYPE_CHECKING, Any

from cprim.pipeline.errors import PipelineError

if TYPE_CHECKING:
    from cprim.pipeline.learn import LearningResult, analyse, learn  # noqa: TC004 - lazy, see _Package

__all__ = ["LearningResult", "PipelineError", "analyse", "learn"]

_FROM_LEARN = frozenset({"LearningResult", "analyse", "learn"})


class _Package(ModuleType):
    # ``pipeline.learn`` names the function, as it did when this file imported it eagerly:
    # the import system's binding of the submodule to the same attribute is ignored here
    # (the submodule stays in ``sys.modules["cprim.pipeline.learn"]``).
    def __setattr__(self, name: str, value: object) -> None:
        if name in _FROM_LEARN and isinstance(value, ModuleType):
            return
        super().__setattr__(name, value)

    def __getattr__(self, name: str) -> Any:
        if name not in _FROM_LEARN:
            raise AttributeError(f"module 'cprim.pipeline' has no attribute {name!r}")
        value = getattr(import_module("cprim.pipeline.learn"), name)
        super().__setattr__(name, value)
        return value


sys.modules[__name__].__class__ = _Package
