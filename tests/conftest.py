"""Test-wide settings: hypothesis runs derandomised and keeps nothing in the tree.

The shared helpers (``tests/helpers.py``, ``tests/person_checks.py``) are importable from
every test.
"""

import sys
import tempfile
from pathlib import Path

from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

sys.path.insert(0, str(Path(__file__).resolve().parent))  # helpers

set_hypothesis_home_dir(tempfile.mkdtemp(prefix="cprim-hypothesis-"))
settings.register_profile("cprim", database=None, derandomize=True, deadline=None)
settings.load_profile("cprim")
