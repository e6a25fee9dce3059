"""Numbers on the command line: plain floats and multiples of pi (``5pi/6``, ``-pi/2``), and
angles with their unit (``150deg``, ``2.6rad``; ``angle``)."""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Callable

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


_UNIT = re.compile(r"^\s*(.+?)\s*(deg|°|rad)\s*$")


def angle(flag: str) -> Callable[[str], float]:
    """The ``type=`` of an angle option ``flag`` (e.g. ``"--theta"``): radians from

    - ``150deg``, ``-30deg``, ``150°`` (degrees), ``2.6rad`` (radians), ``5pi/6``, ``pi``;
    - a bare number, in radians. One whose magnitude exceeds 2π is surely degrees typed
      without the unit: it is still read as radians (a script's value keeps its meaning, and
      the paper's θ is defined modulo 2π) and warned about on stderr, one line:
      ``--theta 150 is read as radians (150 rad = 8594°): did you mean 150deg?``.

    Parameters: ``flag``, the option's name, for the warning. Returns the parser of one
    argument (radians as a float; ``argparse.ArgumentTypeError`` for what is not an angle).
    """

    def parse(text: str) -> float:
        m = _UNIT.match(text.lower())
        if m:
            value = parse_number(m.group(1))
            return math.radians(value) if m.group(2) in ("deg", "°") else value
        value = parse_number(text)
        if "pi" not in text.lower() and abs(value) > 2.0 * math.pi:
            sys.stderr.write(
                f"pairadvisor: {flag} {text} is read as radians "
                f"({text} rad = {math.degrees(value):.0f}°): did you mean {text}deg?\n"
            )
        return value

    return parse
