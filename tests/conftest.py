"""Test-wide settings: hypothesis runs derandomised and keeps nothing in the tree.

``tests/helpers`` is on ``sys.path`` for ``person_checks`` (what a person's recording shows,
shared by the tests of both simulated teachers).
"""

import sys
import tempfile
from pathlib import Path

from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

sys.path.insert(0, str(Path(__file__).parent / "helpers"))
set_hypothesis_home_dir(tempfile.mkdtemp(prefix="cprim-hypothesis-"))
settings.register_profile("cprim", database=None, derandomize=True, deadline=None)
settings.load_profile("cprim")
