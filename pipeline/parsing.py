"""The values of the command's words: anchors, levels, colours and sizes from their text (standard library only).

Each parser takes the text a user typed (or the value the Python API was given) and returns the value
the options hold, or raises an :class:`~pipeline.errors.InputError` that says how to write it.
:mod:`pipeline.options` checks the values in their context.
"""

from .errors import InputError

__all__ = ["parse_anchors", "parse_levels", "parse_color", "parse_size"]

_NAMED = {
    "white": (255, 255, 255), "black": (0, 0, 0), "red": (220, 30, 30), "green": (30, 160, 60),
    "blue": (30, 80, 220), "yellow": (240, 200, 20), "orange": (245, 130, 20), "gray": (128, 128, 128),
    "grey": (128, 128, 128),
}


def parse_anchors(text):
    """``"x,y x,y x,y"`` as a tuple of (x, y) points.

    Examples
    --------
    >>> parse_anchors("10,20 30.5,40 50,60")
    ((10.0, 20.0), (30.5, 40.0), (50.0, 60.0))
    """
    try:
        values = [float(v) for pair in str(text).split() for v in pair.split(",")]
        if len(values) % 2 or any(len(pair.split(",")) != 2 for pair in str(text).split()):
            raise ValueError
    except ValueError:
        raise InputError(f"{text!r} are not anchors: write them as \"x,y x,y x,y\" in pixels") from None
    return tuple(zip(values[0::2], values[1::2]))


def parse_levels(text):
    """``"13,10,8"`` as a list of levels.

    Examples
    --------
    >>> parse_levels("8, 6,4")
    [8, 6, 4]
    """
    try:
        levels = [int(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        raise InputError(f"{text!r} is not a list of levels such as 13,10,8") from None
    if not levels:
        raise InputError(f"{text!r} names no level")
    return levels


def parse_color(text):
    """A colour from a name (white, black, red, ...), ``#rrggbb``, ``r,g,b`` or three 0-255 values.

    Examples
    --------
    >>> parse_color("#ff8000"), parse_color("10,20,30"), parse_color("white"), parse_color((1, 2, 3))
    ((255, 128, 0), (10, 20, 30), (255, 255, 255), (1, 2, 3))
    """
    if not isinstance(text, str):
        try:
            given = list(text)
            values = tuple(int(v) for v in given)
        except (TypeError, ValueError):
            given, values = [], ()
        if len(values) == 3 and all(0 <= v <= 255 and v == c for v, c in zip(values, given)):
            return values
        raise InputError(f"{text!r} is not a colour: give three values from 0 to 255")
    s = text.strip().lower()
    if s in _NAMED:
        return _NAMED[s]
    try:
        if s.startswith("#") and len(s) == 7:
            return tuple(int(s[i : i + 2], 16) for i in (1, 3, 5))
        parts = tuple(int(v) for v in s.split(","))
        if len(parts) == 3 and all(0 <= v <= 255 for v in parts):
            return parts
    except ValueError:
        pass
    names = ", ".join(sorted(_NAMED))
    raise InputError(f"{text!r} is not a colour: use a name ({names}), #rrggbb or r,g,b")


def parse_size(text):
    """``'WxH'`` (or a pair) as a pair of positive integers (width, height).

    Examples
    --------
    >>> parse_size("640x480"), parse_size((32, 24))
    ((640, 480), (32, 24))
    """
    try:
        parts = text if isinstance(text, (tuple, list)) else str(text).lower().split("x")
        w, h = (int(v) for v in parts)
        if isinstance(text, (tuple, list)) and (w, h) != tuple(text):
            raise ValueError
    except (TypeError, ValueError):
        raise InputError(f"{text!r} is not a size, use WIDTHxHEIGHT such as 640x480") from None
    if not (8 <= w <= 16384 and 8 <= h <= 16384):
        raise InputError(f"size {text!r} is out of range: width and height must be 8 to 16384 pixels")
    return w, h
