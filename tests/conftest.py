"""Fixtures shared by the tests (the shapes themselves are in shapes.py)."""

import os
from pathlib import Path

import pytest
from hypothesis import settings
from shapes import DATA_PAIRS, data_contour

# CI runs the property tests on a fixed sequence of examples: a submission must not fail by the
# luck of the draw (locally they stay random, and find new cases).
settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(params=DATA_PAIRS, ids=lambda p: f"{Path(p[0]).name}-{Path(p[1]).name}")
def data_pair(request):
    a, b = request.param
    return data_contour(a), data_contour(b)
