"""Options checked once, without numpy: parsing, ranges, contradictions, outputs."""

import pytest
from shapes import DATA

from pipeline import InputError
from pipeline.options import parse_anchors, parse_color, parse_size

BAT, BIRD, RAY = (DATA / "mpeg7" / f"{n}.png" for n in ("bat-1", "bird-1", "ray-1"))


def test_parse_anchors():
    assert parse_anchors("1,2 3,4 5,6") == ((1.0, 2.0), (3.0, 4.0), (5.0, 6.0))
    for bad in ("1;2 3", "1,2,3 4,5", "1,2 3"):
        with pytest.raises(InputError, match="x,y"):
            parse_anchors(bad)


def test_colours_and_sizes():
    assert parse_color("#000000") == (0, 0, 0)
    with pytest.raises(InputError, match="not a colour"):
        parse_color("sky")
    with pytest.raises(InputError, match="not a size"):
        parse_size("big")
    with pytest.raises(InputError, match="out of range"):
        parse_size("0x10")
