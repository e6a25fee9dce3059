"""The simulator's command-line options and scenario names: light, so that a parser can be
built (``pairadvisor --help``, ``demo --list``) without importing pymavlink or numba."""

from __future__ import annotations

import argparse
import sys

#: The named scenarios in ``--list`` order (``sim.scenarios`` builds them on first use), besides
#: the seeded ``random_SEED`` ones.
NAMES: tuple[str, ...] = (
    "head_on",
    "crossing_90",
    "crossing_120",
    "overtaking",
    "fixed_wing_quad",
    "trainer_quad",
    "fast_slow_wing",
    "quad_switch",
    "tie_break",
    "near_triple",
    "intruder",
)
#: The named scenarios of more than two vehicles (system ids 1 to N), listed after ``NAMES``
#: by the simulator's ``--list``. Apart from ``NAMES`` because the advisor's ``demo`` and
#: ``eval`` fly pairs: these are for the simulator and what advises more than two.
MANY_NAMES: tuple[str, ...] = ("three_way", "third_party", "four_way")
#: ``--list``'s last lines: the seeded random encounters (``sim.scenarios.get``).
RANDOM_LINE = (
    "random_SEED   a seeded random encounter, e.g. random_7\n"
    "random3d_SEED the same with vehicle 2 at its drawn altitude offset, e.g. random3d_7"
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``pairadvisor sim`` / ``python -m sim`` on ``p``."""
    p.add_argument("--scenario", default="head_on", help="a scenario name (--list) or random_SEED")
    p.add_argument(
        "--mavlink",
        action="append",
        metavar="ENDPOINT",
        help="where the vehicles talk, e.g. udpout:127.0.0.1:14550 (once per vehicle: one each)",
    )
    # the old spelling, for one release (issue 13): hidden, stored alike, one warning line
    p.add_argument("--out", dest="mavlink", action=_OldOut, help=argparse.SUPPRESS)
    p.add_argument("--airframes-out", metavar="FILE", help="write the scenario's airframe file")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.add_argument("--fast", action="store_true", help="lockstep with the advisor, deterministic")
    p.add_argument("--faults", help='e.g. "loss=0.3,latency=0.3,2.dropout=20:5,gps=2,2.no_turn"')
    p.add_argument("--seed", type=int, default=0, help="seed of the faults")
    p.add_argument("--list", action="store_true", help="print the scenario names")
    p.add_argument(
        "--signing-key",
        metavar="FILE",
        help="MAVLink 2 signing key (32 raw bytes): sign everything, act only on signed frames",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object on stdout (what really happened) instead of text; "
        "anything else (progress, warnings) goes to stderr",
    )


class _OldOut(argparse._AppendAction):
    """``--out ENDPOINT``, the deprecated spelling of ``--mavlink``: warns, then appends."""

    def __call__(self, parser, namespace, values, option_string=None):
        sys.stderr.write("pairadvisor: --out is deprecated, use --mavlink\n")
        super().__call__(parser, namespace, values, option_string)
