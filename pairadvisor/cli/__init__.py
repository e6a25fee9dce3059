"""The ``pairadvisor`` command line. Wiring only: parse, call ``advisor``, print.

Units: the synthesis commands (``solve``, ``dispersal``, ``triple``, ``diagram``) take and give
the paper's non-dimensional units (lengths in vehicle 1's minimum turn radius, times in
1/ω1max, angles in radians); the flight commands (``demo``, ``sim``, ``run``, ``eval``,
``replay``, ``advise``) are SI (metres, seconds; their JSON names the unit in every key).
``--json`` output is a contract that later tools read; without it a short table is printed.
Errors print one line on stderr and exit with status 2.

Building the parser imports nothing heavy (no numpy, numba, scipy, pymavlink or rerun): each
command imports what it needs when it runs.

- ``synthesis``: ``solve`` (and ``--batch``), ``dispersal``, ``triple``, ``diagram``;
- ``flight``: ``demo``, ``sim``, ``advise`` (and the shared rerun and signing options);
- ``evaluation``: ``eval`` (Monte-Carlo, ``pairadvisor.montecarlo``);
- ``live``: ``run`` (with its live console, ``pairadvisor.console``) and ``replay``;
- ``flags``: the one flag scheme and its deprecated old spellings;
- ``output``: JSON (NaN → null) and the text tables;
- ``numbers``: ``parse_number`` (floats and multiples of pi).
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from typing import NoReturn, TextIO

from . import evaluation, flight, live, synthesis

EXIT_ERROR = 2


#: What argparse takes as a negative value, not an option: ``-1.5``, ``-1e-3``, and the
#: angles ``-30deg``, ``-0.5rad``, ``-pi/2``, ``-2pi/3`` (argparse's own rule knows only
#: ``-1`` and ``-.5``, and said "expected one argument" for ``--theta -30deg``).
NEGATIVE_VALUE = re.compile(
    r"^-(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?(?:deg|°|rad)?$|^-(?:\d+\.?\d*)?\*?pi(?:/\d+\.?\d*)?$",
    re.IGNORECASE,
)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (the usage stays available with --help) and
    negative angles with their unit taken as values (``NEGATIVE_VALUE``)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_VALUE

    def error(self, message: str) -> NoReturn:
        """Print ``prog: error: message`` on one line and exit with status 2."""
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n")


def version() -> str:
    """The installed package's version (its metadata), or the source tree's when pairadvisor
    runs uninstalled."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("pairadvisor")
    except PackageNotFoundError:
        from .. import __version__

        return __version__


def build_parser() -> argparse.ArgumentParser:
    """The ``pairadvisor`` parser with every subcommand; each sets ``func(args, out) -> int``."""
    p = _Parser(
        prog="pairadvisor",
        description="Cooperative two-vehicle collision avoidance from the optimal-turn synthesis.",
    )
    p.add_argument("-V", "--version", action="version", version=f"pairadvisor {version()}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    flight.add_demo(sub)
    flight.add_sim(sub)
    live.add_run(sub)
    evaluation.add_eval(sub)
    live.add_replay(sub)
    synthesis.add_diagram(sub)
    synthesis.add_solve(sub)
    synthesis.add_dispersal(sub)
    flight.add_advise(sub)
    synthesis.add_triple(sub)
    return p


def main(argv: Sequence[str] | None = None, out: TextIO | None = None) -> int:
    """Run ``pairadvisor`` with ``argv`` (default: the process's), printing on ``out`` (default
    stdout). Returns the exit status: 0, or 2 after a one-line error on stderr."""
    out = sys.stdout if out is None else out
    args = build_parser().parse_args(argv)
    from advisor import AdvisorError

    try:
        return int(args.func(args, out))
    except AdvisorError as e:
        sys.stderr.write(f"pairadvisor: error: {e}\n")
        return EXIT_ERROR
    except BrokenPipeError:
        return 0
