"""Numbers on the command line: plain floats and multiples of pi (``5pi/6``, ``-pi/2``)."""

from __future__ import annotations

import argparse
import math
import re

_ANGLE = re.compile(
    r"^\s*([-+]?(?:\d+(?:\.\d*)?|\.\d+)?)\s*\*?\s*pi\s*(?:/\s*(\d+(?:\.\d*)?))?\s*$"
)


def parse_number(text: str) -> float:
    """A float, or a multiple of pi such as ``pi``, ``5pi/6``, ``2*pi/3``, ``-pi/2``.

    Parameters: ``text``, the argument as typed (an angle in radians when it names pi).
    Returns the value as a float. Raises ``argparse.ArgumentTypeError`` (argparse turns it into
    a one-line usage error) when ``text`` is neither.
    """
    try:
        return float(text)
    except ValueError:
        pass
    m = _ANGLE.match(text.lower())
    if not m:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}")
    k = m.group(1)
    factor = 1.0 if k in ("", "+") else -1.0 if k == "-" else float(k)
    den = float(m.group(2)) if m.group(2) else 1.0
    if den == 0.0:
        raise argparse.ArgumentTypeError(f"division by zero in {text!r}")
    return factor * math.pi / den
