"""``pairadvisor eval``: Monte-Carlo over the encounter model (``pairadvisor.montecarlo``), in
process by default, over UDP with ``--udp``, on Dask with ``--workers`` / ``--scheduler``.

Registered from light modules only; the loop, the simulator and Dask are imported when it runs.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import TextIO

from .output import dump_json

#: What ``eval --save/--spawn/--connect`` says (it writes no single recording).
NO_RECORDING = (
    "eval writes no recording; replay one encounter as a demo: "
    "pairadvisor demo --scenario random_SEED --fast --seed SEED"
)


def _positive(text: str) -> int:
    try:
        k = int(text)
    except ValueError:
        k = 0
    if k < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number ≥ 1, got {text!r}")
    return k


def add_eval(sub: argparse._SubParsersAction) -> None:
    """Register ``eval`` on the subparsers ``sub``."""
    e = sub.add_parser(
        "eval",
        help="Monte-Carlo over random simulated encounters: risk ratio, misses",
        description="Monte-Carlo over the encounter model (docs/encounter-model.md): each "
        "random_SEED flown in lockstep, in this process (default) or over UDP (--udp).",
    )
    e.add_argument("--n", type=_positive, default=20, help="number of encounters")
    e.add_argument("--seed", type=int, default=0, help="the first encounter's seed")
    e.add_argument("--faults", help='simulated faults for every encounter, e.g. "loss=0.3"')
    e.add_argument(
        "--model-faults",
        action="store_true",
        help="also each encounter's own drawn telemetry faults and non-compliance",
    )
    e.add_argument(
        "--altitude-offsets",
        action="store_true",
        help="vehicle 2 at each encounter's drawn altitude offset (random3d_SEED: uniform in "
        "±60 m), else co-altitude (random_SEED)",
    )
    e.add_argument(
        "--robust-engagement",
        action="store_true",
        help="the advisor's [alerting] robust_engagement: engage while either vehicle alone "
        "could still make the required miss",
    )
    e.add_argument(
        "--udp", action="store_true", help="each encounter over UDP, the simulator a process"
    )
    e.add_argument(
        "--workers",
        type=_positive,
        metavar="N",
        help="a local Dask cluster of N worker processes (default from "
        "2000 encounters on: one per CPU, if Dask is installed)",
    )
    e.add_argument(
        "--scheduler", metavar="tcp://HOST:8786", help="an existing Dask cluster's scheduler"
    )
    e.add_argument("--batch", type=_positive, metavar="K", help="seeds per Dask task")
    _add_outputs(e)
    g = e.add_argument_group("MAVLink 2 signing")
    g.add_argument("--signing-key", metavar="FILE", help="32-byte key: both sides sign")
    g.add_argument("--require-signing", action="store_true", help="reject unsigned frames")
    for flag in ("--save", "--connect", "--viewer"):  # gone: one line, exit 2 (cmd_eval)
        e.add_argument(flag, dest=f"gone_{flag[2:]}", nargs="?", const="", help=argparse.SUPPRESS)
    e.add_argument("--spawn", dest="gone_spawn", action="store_true", help=argparse.SUPPRESS)
    e.set_defaults(func=cmd_eval)


def _add_outputs(e: argparse.ArgumentParser) -> None:
    """``eval``'s outputs on its parser ``e``: the rows file (and going on from it), JSON, the
    plot."""
    e.add_argument(
        "--rows",
        metavar="FILE.jsonl",
        help="write each encounter's row to FILE as it finishes (JSON lines)",
    )
    e.add_argument(
        "--resume",
        action="store_true",
        help="go on from the rows --rows FILE holds: fly only the seeds it lacks, append the "
        "rest, summarize them all (a long run in pieces)",
    )
    e.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object on stdout (the summary) instead of text; anything else "
        "(progress, warnings) goes to stderr",
    )
    e.add_argument(
        "--plot",
        metavar="FILE.png",
        help="draw the miss distributions and where failures sit (needs matplotlib)",
    )


def cmd_eval(args: argparse.Namespace, out: TextIO) -> int:
    """``eval`` (from the parsed ``args``, printing on ``out``). Returns the exit status."""
    from advisor import AdvisorError

    from ..montecarlo.runner import CLUSTER_FROM
    from ..trust import Signing

    for flag in ("save", "connect", "viewer", "spawn"):
        if getattr(args, f"gone_{flag}") not in (None, False):
            raise AdvisorError(f"--{flag}: {NO_RECORDING}")
    workers = args.workers
    if workers is None and args.scheduler is None and args.n >= CLUSTER_FROM:
        try:
            import dask.distributed  # noqa: F401

            workers = os.cpu_count() or 1
        except ImportError:
            sys.stderr.write("eval: Dask not installed, running serially\n")
    signing = None
    if args.signing_key or args.require_signing:
        signing = Signing(args.signing_key, args.require_signing)
    done, rows_out = _rows_file(args, signing)
    try:
        r = _evaluate(args, workers, signing, rows_out, done)
    finally:
        if rows_out is not None:
            rows_out.close()
    if args.plot:
        from ..montecarlo.plots import plot

        plot(r.rows, args.plot)
    if args.json:
        dump_json(r.to_dict(), out)
    else:
        print_eval(r, out)
    return 0


def _rows_file(args: argparse.Namespace, signing):
    """``(done, rows_out)``: what ``--rows FILE`` holds when ``--resume`` is given (checked
    against this run's settings, with ``signing``) or None, and FILE open for writing or None.
    A FILE with rows is not overwritten without ``--resume``.

    :param args: the parsed arguments.
    :param signing: the run's key, or None.
    :raises AdvisorError: one line, for every refusal.
    """
    from advisor import AdvisorError

    from ..montecarlo.encounters import Settings
    from ..montecarlo.resume import check_compatible, code_record, read_rows

    if not args.rows:
        if args.resume:
            raise AdvisorError("--resume needs --rows FILE.jsonl (the rows to go on from)")
        return None, None
    got = read_rows(args.rows)
    if got.rows and not args.resume:
        raise AdvisorError(
            f"--rows {args.rows} already holds {len(got.rows)} encounters: add --resume to go "
            "on from them, or name another file"
        )
    done = None
    if args.resume:
        settings = Settings(
            faults=args.faults,
            model_faults=args.model_faults,
            signing=signing,
            altitudes=args.altitude_offsets,
            robust_engagement=args.robust_engagement,
        )
        check_compatible(got, settings, args.rows, code_record())
        done = got
        if got.broken or got.untimed:
            sys.stderr.write(
                f"eval: {args.rows}: {len(got.rows)} encounters"
                + (f", {got.broken} unreadable lines skipped" if got.broken else "")
                + (f", {got.untimed} of unknown wall time" if got.untimed else "")
                + "\n"
            )
    try:
        out = open(args.rows, "a" if args.resume else "w", encoding="utf-8")  # noqa: SIM115
    except OSError as e:
        raise AdvisorError(f"--rows {args.rows}: {e.strerror or e}") from None
    return done, out


def _evaluate(args: argparse.Namespace, workers, signing, rows_out, done):
    """``evaluate`` as the parsed ``args`` say, on ``workers`` (or None), with ``signing``,
    rows written to ``rows_out`` (or None), going on from ``done`` (or None)."""
    from ..montecarlo import evaluate

    return evaluate(
        args.n,
        seed=args.seed,
        faults=args.faults,
        model_faults=args.model_faults,
        altitudes=args.altitude_offsets,
        robust_engagement=args.robust_engagement,
        udp=args.udp,
        workers=workers,
        scheduler=args.scheduler,
        batch=args.batch,
        signing=signing,
        progress=sys.stderr,
        rows_out=rows_out,
        done=done,
    )


def _q(q, fmt: str = ".3f") -> str:
    if q is None or q.p50 is None:
        return "-"
    return (
        f"min {q.min:{fmt}}  p5 {q.p5:{fmt}}  median {q.p50:{fmt}}  p95 {q.p95:{fmt}}  "
        f"max {q.max:{fmt}}"
    )


def print_eval(r, out: TextIO) -> None:
    """``eval``'s table of ``r`` (an ``EvalResult``) on ``out``.

    :param r: the summary.
    :param out: where it goes.
    """
    w = out.write
    alone = f", {r.one_sided} of them one-sided" if r.one_sided else ""
    own = " + each encounter's own" if r.model_faults else ""
    alt = ", with altitude offsets" if r.altitudes else ""
    alt += ", robust engagement" if r.robust_engagement else ""
    w(
        f"{r.n} random encounters{alt} ({r.engaged} engaged{alone}), "
        f"faults: {r.faults or 'none'}{own}\n"
    )
    if r.risk_ratio is None:
        w(f"risk ratio       - (no unequipped NMAC in {r.n})\n")
    else:
        lo, hi = r.risk_ratio_ci95
        w(f"risk ratio       {r.risk_ratio:.4f}  (95 % CI {lo:.4f} - {hi:.4f})\n")
    w(
        f"NMAC (< {r.nmac_m:g} m)   with the logic {r.nmac}, unequipped {r.nmac_unequipped} "
        f"of {r.n}\n"
    )
    w(f"achieved / optimal miss  {_q(r.achieved_over_optimal)}\n")
    w(f"achieved miss (m)        {_q(r.achieved_miss_m, '.1f')}\n")
    w(f"unequipped miss (m)      {_q(r.unequipped_miss_m, '.1f')}\n")
    w(f"below the required {r.required_miss_m:g} m: {r.below_required}\n")
    w(
        f"alerts {r.alerts}, late engagements {r.late_engagements}, switches {r.switches}, "
        f"stale commands {r.stale_commands}, non-compliant {r.noncompliant}\n"
    )
    if r.failed:
        seeds = ", ".join(str(x["seed"]) for x in r.failed[:10])
        w(f"could not be flown: {len(r.failed)} (seeds {seeds}); first: {r.failed[0]['error']}\n")
    if r.resumed:
        w(f"{r.resumed} of the {r.n} from earlier pieces of the run (--resume)\n")
    if r.encounters_per_min:
        w(f"{r.encounters_per_min:.1f} encounters per minute ({r.wall_s:.1f} s)\n")
    if r.worst:
        w("closest encounters:\n")
        for x in r.worst[:5]:
            w(f"  {x['min_separation_m']:7.1f} m  {x['replay']}\n")
