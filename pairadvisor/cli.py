"""The ``pairadvisor`` command line. Wiring only: parse, call ``advisor``, print.

Angles are radians, lengths and times non-dimensional (units of vehicle 1's minimum turn
radius and of 1/ω1max), as in the paper. ``--json`` output is a contract that later tools read;
without it a short table is printed. Errors print one line on stderr and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn, TextIO

from advisor import (
    DEFAULT_TIE_TOL,
    STRATEGIES,
    AdvisorError,
    Solution,
    dispersal_curve,
    dispersal_point,
    solve,
    triple_point,
)

from . import batch, demo_synthesis, snapshot

EXIT_ERROR = 2

_ANGLE = re.compile(
    r"^\s*([-+]?(?:\d+(?:\.\d*)?|\.\d+)?)\s*\*?\s*pi\s*(?:/\s*(\d+(?:\.\d*)?))?\s*$"
)


def parse_number(text: str) -> float:
    """A float, or a multiple of pi such as ``pi``, ``5pi/6``, ``2*pi/3``, ``-pi/2``."""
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


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (the usage stays available with --help)."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_ERROR, f"{self.prog}: error: {message}\n")


def _json_default(o: Any) -> Any:
    if hasattr(o, "item"):
        return o.item()
    raise TypeError(type(o).__name__)


def _finite(obj: Any) -> Any:
    """JSON has no NaN or infinity: map them to null."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def dump_json(obj: Any, out: TextIO) -> None:
    out.write(json.dumps(_finite(obj), default=_json_default, allow_nan=False))
    out.write("\n")


def _fmt(v: float | None, digits: int = 6) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def print_solution(s: Solution, out: TextIO) -> None:
    out.write(
        f"state     x={s.x:g}  y={s.y:g}  theta={s.theta:g} rad ({math.degrees(s.theta):.1f} deg)"
        f"  omega={s.omega:g}\n"
    )
    out.write(f"optimal   {s.strategy.value}  miss r_T = {s.miss:.6f}  time T = {s.time:.6f}\n")
    if s.tie_break:
        out.write(
            f"tie-break the maneuver time decided (misses within {s.tie_tol:g}); "
            f"{s.time_advantage:.6g} shorter than the next tied strategy\n"
        )
    out.write("strategy  miss r_T    time T\n")
    for strat in STRATEGIES:
        c = s.candidates[strat]
        mark = "  <- chosen" if strat is s.strategy else ""
        if c is None:
            out.write(f"{strat.value:<9} not admissible\n")
        else:
            out.write(f"{strat.value:<9} {c.miss:<11.6f} {c.time:.6f}{mark}\n")


def _cmd_solve(args: argparse.Namespace, out: TextIO) -> int:
    if args.batch is not None:
        if any(v is not None for v in (args.x, args.y, args.theta, args.omega)):
            raise AdvisorError("give either --batch FILE or --x/--y/--theta/--omega, not both")
        if not args.json:
            raise AdvisorError("--batch writes JSON lines: add --json")
        return batch.solve_csv(args.batch, out, tie_tol=args.tie_tol)
    missing = [n for n in ("x", "y", "theta", "omega") if getattr(args, n) is None]
    if missing:
        raise AdvisorError("missing " + ", ".join("--" + n for n in missing) + " (or --batch FILE)")
    s = solve(args.x, args.y, args.theta, args.omega, tie_tol=args.tie_tol)
    if args.json:
        dump_json(s.to_dict(), out)
    else:
        print_solution(s, out)
    return 0


def _cmd_dispersal(args: argparse.Namespace, out: TextIO) -> int:
    if args.miss is not None:
        p = dispersal_point(args.curve, args.theta, args.omega, args.miss)
        if args.json:
            dump_json(p.to_dict(), out)
        else:
            out.write(f"{p.curve.value} dispersal point  theta={p.theta:g}  omega={p.omega:g}\n")
            out.write(f"miss r_T = {p.miss:.6f}   start x = {p.x:.6f}  y = {p.y:.6f}\n")
            for s, t in p.times.items():
                out.write(f"  T_{s.value} = {t:.6f}\n")
        return 0
    c = dispersal_curve(
        args.curve, args.theta, args.omega, points=args.points, miss_max=args.miss_max
    )
    if args.json:
        dump_json(c.to_dict(), out)
        return 0
    names = list(c.times)
    out.write(f"{c.curve.value} dispersal curve  theta={c.theta:g}  omega={c.omega:g}  ")
    out.write(f"{len(c)} points\n")
    out.write("miss r_T    x           y           " + "  ".join(f"T_{s.value:<9}" for s in names))
    out.write("\n")
    for p in c.points():
        out.write(f"{p.miss:<11.6f} {p.x:<11.6f} {p.y:<11.6f} ")
        out.write("  ".join(f"{p.times[s]:<11.6f}" for s in names) + "\n")
    return 0


def _cmd_triple(args: argparse.Namespace, out: TextIO) -> int:
    tp = triple_point(args.theta, args.omega)
    if args.json:
        dump_json(tp.to_dict(), out)
        return 0
    out.write(f"triple point  theta={tp.theta:g}  omega={tp.omega:g}\n")
    out.write(f"miss r_T^tp = {tp.miss:.6f}   start x = {tp.x:.6f}  y = {tp.y:.6f}\n")
    for s, t in tp.times.items():
        out.write(f"  T_{s.value} = {t:.6f}\n")
    return 0


def _cmd_advise(args: argparse.Namespace, out: TextIO) -> int:
    from advisor.formats.airframe_file import load_config
    from advisor.physical.advisory import Advisor

    config = load_config(args.airframes)
    now, states = snapshot.load(args.snapshot)
    for s in states:
        config.airframe_of(s.sysid)  # an unknown system id is bad input, not a quiet skip
    adv = Advisor(config, reference_sysid=args.reference).update(states, now)
    if adv.error:
        raise AdvisorError(adv.error)
    if args.json:
        dump_json(adv.to_dict(), out)
        return 0
    w = out.write
    w(f"state       {adv.state.value}   ({adv.reason})\n")
    if adv.unresolved_miss_m is not None:
        w(
            f"unresolved  miss {adv.unresolved_miss_m:.1f} m in {adv.time_to_cpa_s:.1f} s "
            f"(straight flight), range {adv.range_m:.0f} m\n"
        )
    if adv.last_moment_s is not None:
        w(f"last moment {adv.last_moment_s:.1f} s from now\n")
    if adv.strategy is not None:
        tb = "  (tie-break: shorter maneuver)" if adv.tie_break else ""
        w(f"strategy    {adv.strategy.value}{tb}\n")
        w(
            f"miss        predicted {adv.predicted_miss_m:.1f} m with roll-in, "
            f"ideal {adv.ideal_miss_m:.1f} m; closest approach in {adv.maneuver_time_s:.1f} s\n"
        )
    for sysid, c in sorted(adv.commands.items()):
        d = c.to_dict()
        value = (
            f"bank {d['bank_deg']:+.1f} deg"
            if c.kind == "bank"
            else (f"yaw rate {d['yaw_rate_dps']:+.1f} deg/s")
        )
        w(f"command     vehicle {sysid}: {value}\n")
    if adv.note:
        w(f"note        {adv.note}\n")
    return 0


def _print_run(r: dict, out: TextIO) -> None:
    w = out.write
    w(f"scenario   {r.get('scenario', 'run')}\n")
    w(f"states     {' -> '.join(r['states'])}\n")
    if r["strategy"] is None:
        w("strategy   none: no resolution was needed\n")
    else:
        tb = " (tie-break: the shorter maneuver)" if r["tie_break"] else ""
        w(f"strategy   {r['strategy']}{tb}, engaged at t = {r['engage_time_s']:.1f} s\n")
        w(f"miss       unresolved {r['unresolved_miss_m']:.1f} m, ")
        w(f"predicted {r['predicted_miss_m']:.1f} m")
        if "achieved_miss_m" in r:
            w(f", achieved {r['achieved_miss_m']:.1f} m (truth)")
        w("\n")
    w(
        f"switches   {r['switches']}, stale commands {r['stale_commands']}, "
        f"commands sent {r['commands_sent']}\n"
    )
    w(f"cycle      p50 {r['cycle_ms_p50']:.2f} ms, p99 {r['cycle_ms_p99']:.2f} ms ")
    w(f"over {r['cycles']} cycles\n")
    if r.get("recording"):
        w(f"recording  {r['recording']}   (open it with: rerun {r['recording']})\n")
    for e in r.get("errors", []):
        w(f"note       {e}\n")


def _rerun_args(p: argparse.ArgumentParser, connect_flag: str = "--connect") -> None:
    """rerun's usual choices (the examples' script_add_args): a file is always written."""
    g = p.add_argument_group("rerun")
    g.add_argument("--save", metavar="FILE.rrd", help="write the recording here, not in logs/")
    g.add_argument("--spawn", action="store_true", help="spawn a rerun viewer and stream to it")
    g.add_argument(
        connect_flag,
        dest="rerun_connect",
        nargs="?",
        const="",
        default=None,
        metavar="URL",
        help="stream to a running viewer (default URL if omitted)",
    )


def _viewer(args: argparse.Namespace):
    from .runs import Viewer

    return Viewer(save=args.save, spawn=args.spawn, connect=args.rerun_connect)


def _cmd_replay(args: argparse.Namespace, out: TextIO) -> int:
    from advisor.formats.airframe_file import load_config

    from . import runs
    from .replay import replay

    config = load_config(args.airframes) if args.airframes else None
    rrd = Path(args.out) if args.out else runs.recording_paths(f"replay_{Path(args.tlog).stem}")[0]
    r = replay(args.tlog, config=config, out=rrd, progress=sys.stderr)
    if args.json:
        dump_json(r, out)
        return 0
    w = out.write
    w(
        f"log        {r['log']} ({r['messages']} messages, vehicles {r['vehicles']}, "
        f"cycles at {r['clock']})\n"
    )
    w(f"states     {' -> '.join(r['states'])}\n")
    if r["strategy"]:
        tb = " (tie-break)" if r["tie_break"] else ""
        w(
            f"strategy   {r['strategy']}{tb} at {r['engage_time_s']:.1f}, predicted "
            f"{r['predicted_miss_m']:.1f} m; {r['commands']} commands\n"
        )
    else:
        w("strategy   none: the advisor would not have acted\n")
    w(f"live       {r['live']['commands']} commands sent by the advisor in the log\n")
    w(f"recording  {r['recording']}\n")
    return 0


def _cmd_diagram(args: argparse.Namespace, out: TextIO) -> int:
    from . import runs
    from .recorder import Recorder, diagram_blueprint, log_diagram

    if not 11 <= args.n <= 2001:
        raise AdvisorError("--n must be in [11, 2001]")
    rrd = Path(args.out) if args.out else runs.recording_paths("diagram")[0]
    name = f"synthesis diagram theta={args.theta:g} omega={args.omega:g}"
    rec = Recorder(rrd, recording_name=name, layout=diagram_blueprint())
    try:
        log_diagram(rec.rec, args.theta, args.omega, n=args.n, trajectories=True, strict=True)
    finally:
        rec.close()
    if args.json:
        dump_json({"theta": args.theta, "omega": args.omega, "recording": str(rrd)}, out)
    else:
        out.write(f"synthesis diagram theta0 = {args.theta:g}, omega = {args.omega:g}: {rrd}\n")
    return 0


def _cmd_demo(args: argparse.Namespace, out: TextIO) -> int:
    from sim.options import NAMES

    from . import runs

    if args.list:
        out.write("\n".join(NAMES) + "\n")
        return 0
    if args.synthesis:
        return demo_synthesis.run(out, as_json=args.json)
    r = runs.simulate(
        args.scenario,
        progress=None if args.json else sys.stderr,
        fast=args.fast,
        faults=args.faults,
        seed=args.seed,
        viewer=_viewer(args),
    )
    if args.json:
        keep = (
            "scenario",
            "strategy",
            "tie_break",
            "unresolved_miss_m",
            "predicted_miss_m",
            "achieved_miss_m",
            "maneuver_time_s",
            "engage_time_s",
            "switches",
            "stale_commands",
            "cycle_ms_p50",
            "cycle_ms_p99",
            "recording",
        )
        dump_json(
            {k: r[k] for k in keep} | {"details": {k: v for k, v in r.items() if k not in keep}},
            out,
        )
    else:
        _print_run(r, out)
    return 0


def _cmd_sim(args: argparse.Namespace, out: TextIO) -> int:
    from sim.server import SimError, main

    try:
        return main(args, out)
    except SimError as e:
        raise AdvisorError(str(e)) from None


def _cmd_run(args: argparse.Namespace, out: TextIO) -> int:
    from link.mavlink import EndpointError

    from . import runs

    config = runs.load_airframes(args.airframes)
    if not 1 <= len(args.connect) <= 2:
        raise AdvisorError("give --connect once (both vehicles) or twice (one each)")
    try:
        r = runs.advise_only(
            config, args.connect, duration=args.duration, fast=args.fast, viewer=_viewer(args)
        )
    except EndpointError as e:
        raise AdvisorError(str(e)) from None
    if args.json:
        dump_json(r, out)
    else:
        _print_run(r, out)
    return 0


def _cmd_eval(args: argparse.Namespace, out: TextIO) -> int:
    from . import runs

    if args.n < 1:
        raise AdvisorError("--n must be at least 1")
    r = runs.evaluate(
        args.n, faults=args.faults, seed=args.seed, progress=sys.stderr, viewer=_viewer(args)
    )
    if args.json:
        dump_json(r, out)
        return 0
    q = r["achieved_over_optimal"]
    out.write(
        f"{r['n']} random encounters ({r['engaged']} engaged), faults: {r['faults'] or 'none'}\n"
    )
    if q["p50"] is not None:
        out.write(
            f"achieved / optimal miss: min {q['min']:.3f}  p5 {q['p5']:.3f}  "
            f"median {q['p50']:.3f}  p95 {q['p95']:.3f}  max {q['max']:.3f}\n"
        )
    out.write(f"below the required {r['required_miss_m']:g} m: {r['below_required']}\n")
    out.write(f"stale commands: {r['stale_commands']}, switches: {r['switches']}\n")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="pairadvisor",
        description="Cooperative two-vehicle collision avoidance from the optimal-turn synthesis.",
    )
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    d = sub.add_parser("demo", help="a simulated encounter resolved over real MAVLink/UDP")
    d.add_argument("--scenario", default="head_on", help="scenario name (see --list)")
    d.add_argument("--fast", action="store_true", help="lockstep, faster than real time")
    d.add_argument("--list", action="store_true", help="print the scenario names")
    d.add_argument("--faults", help='simulated faults, e.g. "loss=0.3,latency=0.3"')
    d.add_argument("--seed", type=int, default=0, help="seed of the faults")
    d.add_argument("--synthesis", action="store_true", help="the paper's figures instead")
    d.add_argument("--json", action="store_true")
    _rerun_args(d)
    d.set_defaults(func=_cmd_demo)

    from sim.options import add_arguments as sim_arguments

    sm = sub.add_parser("sim", help="only the simulated pair (real time), for other tools")
    sim_arguments(sm)
    sm.set_defaults(func=_cmd_sim)

    r = sub.add_parser("run", help="only the advisor, against anything that speaks MAVLink")
    r.add_argument("--airframes", required=True, metavar="FILE.toml")
    r.add_argument(
        "--connect",
        action="append",
        required=True,
        metavar="ENDPOINT",
        help="e.g. udpin:127.0.0.1:14550 (twice: one endpoint per vehicle)",
    )
    r.add_argument("--duration", type=float, help="seconds to run (default: until interrupted)")
    r.add_argument("--fast", action="store_true", help="follow a lockstep simulator's clock")
    r.add_argument("--json", action="store_true")
    _rerun_args(r, connect_flag="--rerun-connect")
    r.set_defaults(func=_cmd_run)

    e = sub.add_parser("eval", help="Monte-Carlo over random simulated encounters")
    e.add_argument("--n", type=int, default=20, help="number of encounters")
    e.add_argument("--faults", help='simulated faults for every run, e.g. "loss=0.3"')
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--json", action="store_true")
    _rerun_args(e)
    e.set_defaults(func=_cmd_eval)

    rp = sub.add_parser("replay", help="rerun the advisor over a telemetry log (tlog)")
    rp.add_argument("tlog", metavar="FLIGHT.tlog")
    rp.add_argument("--airframes", metavar="FILE.toml", help="default: generic limits by type")
    rp.add_argument("--out", metavar="FILE.rrd", help="default: logs/DATE_replay_NAME.rrd")
    rp.add_argument("--json", action="store_true")
    rp.set_defaults(func=_cmd_replay)

    dg = sub.add_parser("diagram", help="the synthesis diagram for theta0, omega, as a recording")
    dg.add_argument("--theta", type=parse_number, required=True, help="relative heading, rad")
    dg.add_argument("--omega", type=parse_number, required=True, help="turn-rate ratio")
    dg.add_argument("--n", type=int, default=301, help="grid points per side (301)")
    dg.add_argument("--out", metavar="FILE.rrd", help="default: logs/DATE_diagram.rrd")
    dg.add_argument("--json", action="store_true")
    dg.set_defaults(func=_cmd_diagram)

    s = sub.add_parser("solve", help="optimal strategy for a non-dimensional state")
    s.add_argument("--x", type=parse_number, help="vehicle 2 right of vehicle 1 (units of R1)")
    s.add_argument("--y", type=parse_number, help="vehicle 2 ahead of vehicle 1 (units of R1)")
    s.add_argument("--theta", type=parse_number, help="relative heading, rad (e.g. 5pi/6)")
    s.add_argument("--omega", type=parse_number, help="turn-rate ratio w2max/w1max > 0")
    s.add_argument(
        "--tie-tol",
        type=parse_number,
        default=DEFAULT_TIE_TOL,
        help=f"misses this close tie; the shorter maneuver wins (default {DEFAULT_TIE_TOL:g})",
    )
    s.add_argument(
        "--batch", metavar="FILE.csv", help="CSV with columns x,y,theta,omega ('-' = stdin)"
    )
    s.add_argument(
        "--json", action="store_true", help="JSON output (one line per row with --batch)"
    )
    s.set_defaults(func=_cmd_solve)

    ds = sub.add_parser("dispersal", help="a dispersal curve, or one point of it")
    ds.add_argument(
        "--curve", required=True, help="rr-ll, rl-ll, rl-rr (lr-ll, lr-rr for theta > pi)"
    )
    ds.add_argument("--theta", type=parse_number, required=True, help="relative heading, rad")
    ds.add_argument("--omega", type=parse_number, required=True, help="turn-rate ratio")
    ds.add_argument("--miss", type=parse_number, help="the point with this miss r_T")
    ds.add_argument("--points", type=int, default=200, help="points on the whole curve (200)")
    ds.add_argument("--miss-max", type=parse_number, help="largest r_T on rl-* curves")
    ds.add_argument("--json", action="store_true")
    ds.set_defaults(func=_cmd_dispersal)

    a = sub.add_parser("advise", help="the physical advisory for a two-vehicle snapshot")
    a.add_argument("snapshot", metavar="SNAPSHOT.json", help="both vehicles' states (see README)")
    a.add_argument("--airframes", required=True, metavar="FILE.toml", help="airframe file")
    a.add_argument("--reference", type=int, help="system id taken as vehicle 1 (default: lower)")
    a.add_argument("--json", action="store_true")
    a.set_defaults(func=_cmd_advise)

    t = sub.add_parser("triple", help="the triple point")
    t.add_argument("--theta", type=parse_number, required=True, help="relative heading, rad")
    t.add_argument("--omega", type=parse_number, required=True, help="turn-rate ratio")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=_cmd_triple)
    return p


def main(argv: Sequence[str] | None = None, out: TextIO | None = None) -> int:
    out = sys.stdout if out is None else out
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args, out))
    except AdvisorError as e:
        sys.stderr.write(f"pairadvisor: error: {e}\n")
        return EXIT_ERROR
    except BrokenPipeError:
        return 0
