"""Test-wide settings: hypothesis runs derandomised and keeps nothing in the tree."""

import tempfile

from hypothesis import settings
from hypothesis.configuration import set_hypothesis_home_dir

set_hypothesis_home_dir(tempfile.mkdtemp(prefix="cprim-hypothesis-"))
settings.register_profile("cprim", database=None, derandomize=True, deadline=None)
settings.load_profile("cprim")
