"""The plan of a run: the timeline of the output frames."""

import numpy as np
import pytest
from shapes import DATA

from pipeline import InputError
from pipeline.plan import timeline

BAT, BIRD, RAY = (DATA / "mpeg7" / f"{n}.png" for n in ("bat-1", "bird-1", "ray-1"))


def test_timeline_hold_pingpong_ease():
    seg, t = timeline(3, 2)
    assert seg.tolist() == [0, 0, 1, 1, 1] and t.tolist() == [0.0, 0.5, 0.0, 0.5, 1.0]
    seg, t = timeline(2, 4, pingpong=True)
    assert t.tolist() == [0.0, 0.25, 0.5, 0.75, 1.0, 0.75, 0.5, 0.25]
    _, t = timeline(2, 4, ease="smooth")
    np.testing.assert_allclose(t, [0.0, 0.15625, 0.5, 0.84375, 1.0])
    with pytest.raises(InputError, match="ease"):
        timeline(2, 4, ease="bounce")
