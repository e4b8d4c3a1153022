"""Fixtures shared by the tests (the shapes themselves are in shapes.py)."""

from pathlib import Path

import pytest
from shapes import DATA_PAIRS, data_contour


@pytest.fixture(params=DATA_PAIRS, ids=lambda p: f"{Path(p[0]).name}-{Path(p[1]).name}")
def data_pair(request):
    a, b = request.param
    return data_contour(a), data_contour(b)
