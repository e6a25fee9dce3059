"""The synthesis commands, in the paper's non-dimensional units (lengths in vehicle 1's minimum
turn radius, times in 1/ω1max, angles in radians): ``solve`` (one state, or ``--batch`` CSV to
JSON lines), ``dispersal``, ``triple``, ``diagram`` and ``demo --synthesis``.

Each ``add_*`` registers its subcommand; the advisor (numpy, numba) is imported only when a
command runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TextIO

from .flags import FORMATTER, JSON_HELP, deprecated_alias, epilog
from .numbers import angle, parse_number
from .output import (
    dump_json,
    print_dispersal_curve,
    print_dispersal_point,
    print_solution,
    print_triple,
)

#: ``solve --tie-tol``'s default as its help shows it; a test checks it is
#: ``advisor.DEFAULT_TIE_TOL``, the value used when the option is not given.
TIE_TOL_SHOWN = "1e-09"
#: ``--theta``'s help, wherever an angle is read.
THETA_HELP = "relative heading: radians, or with a unit: 5pi/6, 150deg, 2.6rad"


def add_solve(sub: argparse._SubParsersAction) -> None:
    """Register ``solve`` on the subparsers ``sub``."""
    s = sub.add_parser(
        "solve",
        help="optimal strategy for a non-dimensional state",
        epilog=epilog(
            "pairadvisor solve --x -0.3 --y 1.1 --theta 150deg --omega 4",
            "pairadvisor solve --batch states.csv --json > solutions.jsonl",
            note="--json: " + JSON_HELP + " (with --batch: one JSON line per row).",
        ),
        formatter_class=FORMATTER,
    )
    s.add_argument("--x", type=parse_number, help="vehicle 2 right of vehicle 1 (units of R1)")
    s.add_argument("--y", type=parse_number, help="vehicle 2 ahead of vehicle 1 (units of R1)")
    s.add_argument("--theta", type=angle("--theta"), help=THETA_HELP)
    s.add_argument("--omega", type=parse_number, help="turn-rate ratio w2max/w1max > 0")
    s.add_argument(
        "--tie-tol",
        type=parse_number,
        default=None,
        help=f"misses this close tie; the shorter maneuver wins (default {TIE_TOL_SHOWN})",
    )
    s.add_argument(
        "--speed-ratio",
        type=parse_number,
        default=1.0,
        metavar="NU",
        help="nu = V2/V1 in [0.25, 4] (default 1, the paper's equal speeds)",
    )
    s.add_argument(
        "--batch",
        metavar="FILE.csv",
        help="CSV with columns x,y,theta,omega[,speed_ratio] ('-' = stdin)",
    )
    s.add_argument(
        "--json", action="store_true", help=JSON_HELP + " (one line per row with --batch)"
    )
    s.set_defaults(func=cmd_solve)


def add_dispersal(sub: argparse._SubParsersAction) -> None:
    """Register ``dispersal`` on the subparsers ``sub``."""
    ds = sub.add_parser(
        "dispersal",
        help="a dispersal curve, or one point of it",
        epilog=epilog(
            "pairadvisor dispersal --curve rr-ll --theta 5pi/6 --omega 4",
            "pairadvisor dispersal --curve rr-ll --theta 150deg --omega 4 --miss 0.6 --json",
        ),
        formatter_class=FORMATTER,
    )
    ds.add_argument(
        "--curve", required=True, help="rr-ll, rl-ll, rl-rr (lr-ll, lr-rr for theta > pi)"
    )
    ds.add_argument("--theta", type=angle("--theta"), required=True, help=THETA_HELP)
    ds.add_argument("--omega", type=parse_number, required=True, help="turn-rate ratio")
    ds.add_argument("--miss", type=parse_number, help="the point with this miss r_T")
    ds.add_argument("--points", type=int, default=200, help="points on the whole curve (200)")
    ds.add_argument("--miss-max", type=parse_number, help="largest r_T on rl-* curves")
    ds.add_argument("--json", action="store_true", help=JSON_HELP)
    ds.set_defaults(func=cmd_dispersal)


def add_triple(sub: argparse._SubParsersAction) -> None:
    """Register ``triple`` on the subparsers ``sub``."""
    t = sub.add_parser(
        "triple",
        help="the triple point",
        epilog=epilog(
            "pairadvisor triple --theta 5pi/6 --omega 4",
            "pairadvisor triple --theta 150deg --omega 4 --json",
        ),
        formatter_class=FORMATTER,
    )
    t.add_argument("--theta", type=angle("--theta"), required=True, help=THETA_HELP)
    t.add_argument("--omega", type=parse_number, required=True, help="turn-rate ratio")
    t.add_argument("--json", action="store_true", help=JSON_HELP)
    t.set_defaults(func=cmd_triple)


def add_diagram(sub: argparse._SubParsersAction) -> None:
    """Register ``diagram`` on the subparsers ``sub``."""
    dg = sub.add_parser(
        "diagram",
        help="the synthesis diagram for theta0, omega, as a recording",
        epilog=epilog(
            "pairadvisor diagram --theta 5pi/6 --omega 4",
            "pairadvisor diagram --theta 120deg --omega 0.5 --n 201 --save diagram.rrd",
        ),
        formatter_class=FORMATTER,
    )
    dg.add_argument("--theta", type=angle("--theta"), required=True, help=THETA_HELP)
    dg.add_argument("--omega", type=parse_number, required=True, help="turn-rate ratio")
    dg.add_argument(
        "--speed-ratio",
        type=parse_number,
        default=1.0,
        metavar="NU",
        help="nu = V2/V1 in [0.25, 4] (default 1: the paper's equal speeds, with dispersal "
        "curves and triple point; otherwise regions with the slower vehicle's switch)",
    )
    dg.add_argument("--n", type=int, default=301, help="grid points per side (301)")
    dg.add_argument("--save", metavar="FILE.rrd", help="default: logs/DATE_diagram.rrd")
    deprecated_alias(dg, "--out", "--save", dest="save", metavar="FILE.rrd")
    dg.add_argument("--json", action="store_true", help=JSON_HELP)
    dg.set_defaults(func=cmd_diagram)


def cmd_solve(args: argparse.Namespace, out: TextIO) -> int:
    """``solve`` (from the parsed ``args``, printing on ``out``): one state (``--x --y --theta
    --omega``) or ``--batch FILE`` (with ``--json``). Returns the exit status; raises
    ``AdvisorError`` on bad input."""
    from advisor import DEFAULT_TIE_TOL, AdvisorError, solve

    tie_tol = DEFAULT_TIE_TOL if args.tie_tol is None else args.tie_tol
    if args.batch is not None:
        if any(v is not None for v in (args.x, args.y, args.theta, args.omega)):
            raise AdvisorError("give either --batch FILE or --x/--y/--theta/--omega, not both")
        if not args.json:
            raise AdvisorError("--batch writes JSON lines: add --json")
        return solve_csv(args.batch, out, tie_tol=tie_tol)
    missing = [n for n in ("x", "y", "theta", "omega") if getattr(args, n) is None]
    if missing:
        raise AdvisorError("missing " + ", ".join("--" + n for n in missing) + " (or --batch FILE)")
    s = solve(args.x, args.y, args.theta, args.omega, tie_tol=tie_tol, speed_ratio=args.speed_ratio)
    if args.json:
        dump_json(s.to_dict(), out)
    else:
        print_solution(s, out)
    return 0


def solve_csv(path: str, out: TextIO, *, tie_tol: float) -> int:
    """Solve every row of the CSV ``path`` (``-`` for stdin) chunk by chunk, writing one JSON
    line per row on ``out`` with the schema of ``solve --json``; a row that cannot be solved gets
    ``"error"`` and null fields and the run goes on. ``tie_tol`` is non-dimensional.
    Returns the exit status: 2 when some row failed (said on stderr), else 0."""
    import numpy as np

    from advisor import solve_batch
    from advisor.formats import batch_csv

    n_rows = n_bad = 0
    for chunk in batch_csv.read_chunks(path):
        a = np.array(chunk.rows, dtype=np.float64)
        sol = solve_batch(a[:, 0], a[:, 1], a[:, 2], a[:, 3], tie_tol=tie_tol, speed_ratio=a[:, 4])
        lines = []
        for i, perr in enumerate(chunk.errors):
            row = sol.row(i)
            if perr is not None:
                row = {k: None for k in row} | {"error": perr}
            if "error" in row:
                n_bad += 1
            lines.append(json.dumps(row, allow_nan=False))
        out.write("\n".join(lines) + "\n")
        n_rows += len(chunk.rows)
    if n_bad:
        sys.stderr.write(
            f"pairadvisor: error: {n_bad} of {n_rows} rows could not be solved "
            '(their lines carry an "error" field)\n'
        )
        return 2
    return 0


def cmd_dispersal(args: argparse.Namespace, out: TextIO) -> int:
    """``dispersal`` (from the parsed ``args``, printing on ``out``): the whole curve, or its
    point with ``--miss``. Returns the exit status."""
    from advisor import dispersal_curve, dispersal_point

    if args.miss is not None:
        p = dispersal_point(args.curve, args.theta, args.omega, args.miss)
        if args.json:
            dump_json(p.to_dict(), out)
        else:
            print_dispersal_point(p, out)
        return 0
    c = dispersal_curve(
        args.curve, args.theta, args.omega, points=args.points, miss_max=args.miss_max
    )
    if args.json:
        dump_json(c.to_dict(), out)
    else:
        print_dispersal_curve(c, out)
    return 0


def cmd_triple(args: argparse.Namespace, out: TextIO) -> int:
    """``triple`` (from the parsed ``args``, printing on ``out``): the triple point for
    ``--theta`` and ``--omega``. Returns the exit status."""
    from advisor import triple_point

    tp = triple_point(args.theta, args.omega)
    if args.json:
        dump_json(tp.to_dict(), out)
    else:
        print_triple(tp, out)
    return 0


def cmd_diagram(args: argparse.Namespace, out: TextIO) -> int:
    """``diagram`` (from the parsed ``args``, printing on ``out``): the synthesis diagram on an
    ``--n`` × ``--n`` grid as a rerun recording (``--out``, or under ``logs/``). Returns the exit
    status."""
    import math

    from advisor import AdvisorError
    from advisor.synthesis.domain import SPEED_RATIO_MAX, SPEED_RATIO_MIN

    from .. import runs
    from ..recorder import Recorder, diagram_blueprint, diagram_title, log_diagram

    if not 11 <= args.n <= 2001:
        raise AdvisorError("--n must be in [11, 2001]")
    nu = args.speed_ratio
    if not (math.isfinite(nu) and SPEED_RATIO_MIN <= nu <= SPEED_RATIO_MAX):
        raise AdvisorError(
            f"--speed-ratio must be in [{SPEED_RATIO_MIN:g}, {SPEED_RATIO_MAX:g}] "
            f"(nu = V2/V1), got {nu:g}"
        )
    rrd = Path(args.save) if args.save else runs.recording_paths("diagram")[0]
    name = f"synthesis diagram theta={args.theta:g} omega={args.omega:g} nu={nu:g}"
    title = diagram_title(args.theta, args.omega, nu)
    rec = Recorder(rrd, recording_name=name, layout=diagram_blueprint(title))
    try:
        log_diagram(
            rec.rec,
            args.theta,
            args.omega,
            speed_ratio=nu,
            n=args.n,
            trajectories=True,
            strict=True,
            note_event=True,
        )
    finally:
        rec.close()
    if args.json:
        dump_json(
            {"theta": args.theta, "omega": args.omega, "speed_ratio": nu, "recording": str(rrd)},
            out,
        )
    else:
        out.write(
            f"synthesis diagram theta0 = {args.theta:g}, omega = {args.omega:g}, "
            f"nu = {nu:g}: {rrd}\n"
        )
    return 0


def demo_figures(out: TextIO, *, as_json: bool) -> int:
    """``demo --synthesis``: the synthesis against the paper's own figures, printed on ``out``
    (one JSON line when ``as_json``). Returns 0."""
    from .. import demo_synthesis

    return demo_synthesis.run(out, as_json=as_json)
