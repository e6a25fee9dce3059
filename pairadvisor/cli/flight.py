"""The flight commands, in SI units (metres, seconds; degrees only in the text output):
``demo`` (a simulated encounter), ``sim`` and ``advise`` (one
snapshot), and the options ``run`` and ``replay`` (``cli.live``) share with them: rerun's
(``--save``, ``--spawn``, ``--viewer``), signing's and ``--quiet``.

Each ``add_*`` registers its subcommand from light modules only (``sim.options``); the loop,
the link, the simulator and rerun are imported when a command runs.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from sim.options import MANY_NAMES, NAMES, RANDOM_LINE
from sim.options import add_arguments as sim_arguments

from .flags import FORMATTER, JSON_HELP, deprecated_alias, epilog
from .output import (
    dump_json,
    print_advisory,
    print_encounter,
    print_sitl,
)
from .synthesis import demo_figures

if TYPE_CHECKING:
    from ..runs import Viewer


def _rerun_args(p: argparse.ArgumentParser, connect_flag: str = "--connect") -> None:
    """rerun's choices in the one flag scheme (``cli.flags``): ``--save FILE.rrd``,
    ``--spawn``, ``--viewer [URL]``; ``connect_flag``, the old spelling of ``--viewer`` on
    this command, stays as a deprecated alias. A file is always written."""
    g = p.add_argument_group("rerun")
    g.add_argument("--save", metavar="FILE.rrd", help="write the recording here, not in logs/")
    g.add_argument("--spawn", action="store_true", help="spawn a rerun viewer and stream to it")
    g.add_argument(
        "--viewer",
        dest="rerun_connect",
        nargs="?",
        const="",
        default=None,
        metavar="URL",
        help="stream to a running viewer (default URL if omitted)",
    )
    deprecated_alias(
        g, connect_flag, "--viewer", dest="rerun_connect", nargs="?", const="", metavar="URL"
    )


def _quiet_arg(p: argparse.ArgumentParser) -> None:
    """``--quiet``: no live console on stderr (the summary is still printed)."""
    p.add_argument(
        "--quiet",
        "-q",
        action="store_true",
        help="no live console (vehicles, alerts, engage/release, link problems) on stderr",
    )


def _signing_args(p: argparse.ArgumentParser) -> None:
    """MAVLink 2 signing: ``--signing-key FILE`` (32 raw bytes) and ``--require-signing``."""
    g = p.add_argument_group("MAVLink 2 signing")
    g.add_argument(
        "--signing-key", metavar="FILE", help="32-byte key: sign every frame sent, check received"
    )
    g.add_argument(
        "--require-signing",
        action="store_true",
        help="reject unsigned, MAVLink 1, wrong-key and replayed frames",
    )


def _signing(args: argparse.Namespace):
    from ..trust import Signing

    return Signing(args.signing_key, args.require_signing)


def _viewer(args: argparse.Namespace) -> Viewer:
    from ..runs import Viewer

    if args.save:
        check_output_path(args.save, "--save")
        check_output_path(str(Path(args.save).with_suffix(".tlog")), "--save (its .tlog)")
    return Viewer(save=args.save, spawn=args.spawn, connect=args.rerun_connect)


def check_output_path(path: str, flag: str) -> None:
    """Refuse, before anything runs, an output file ``path`` (given with ``flag``) that cannot
    be written: a directory, or under a regular file (no directory can be made there).
    Raises ``AdvisorError`` (one line)."""
    from advisor import AdvisorError

    p = Path(path)
    if p.is_dir():
        raise AdvisorError(f"{flag} {path}: is a directory, expected a file name")
    parent = p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise AdvisorError(f"{flag} {path}: {parent} is a file, not a directory")


def add_demo(sub: argparse._SubParsersAction) -> None:
    """Register ``demo`` on the subparsers ``sub``."""
    d = sub.add_parser(
        "demo",
        help="a simulated encounter resolved over real MAVLink/UDP",
        description="A simulated pair (its own process) and the advisor, over real "
        "MAVLink/UDP on loopback; the recording and the tlog (and the airframe file beside it) "
        "under logs/ or where --save says. Events are printed on stderr as they happen.",
        epilog=epilog(
            "pairadvisor demo --fast",
            "pairadvisor demo --scenario crossing_90 --spawn",
            "pairadvisor demo --scenario random_7 --fast --save /tmp/r7.rrd --json",
        ),
        formatter_class=FORMATTER,
    )
    d.add_argument("--scenario", default="head_on", help="scenario name (see --list)")
    d.add_argument("--fast", action="store_true", help="lockstep, faster than real time")
    d.add_argument("--list", action="store_true", help="print the scenario names (and random_SEED)")
    d.add_argument("--faults", help='simulated faults, e.g. "loss=0.3,latency=0.3"')
    d.add_argument("--seed", type=int, default=0, help="seed of the faults")
    d.add_argument("--synthesis", action="store_true", help="the paper's figures instead")
    d.add_argument(
        "--sitl",
        action="store_true",
        help="fly it with two real ArduPilot SITL vehicles (in a network namespace)",
    )
    d.add_argument(
        "--sitl-dir",
        metavar="DIR",
        help="the ArduPilot checkout built for SITL (default: $PAIRADVISOR_SITL_DIR)",
    )
    d.add_argument("--json", action="store_true", help=JSON_HELP)
    _quiet_arg(d)
    _signing_args(d)
    _rerun_args(d)
    d.set_defaults(func=cmd_demo)


def add_sim(sub: argparse._SubParsersAction) -> None:
    """Register ``sim`` (the options of ``python -m sim``) on the subparsers ``sub``."""
    sm = sub.add_parser(
        "sim",
        help="only the simulated pair (real time), for other tools",
        epilog=epilog(
            "pairadvisor sim --scenario head_on --mavlink udpout:127.0.0.1:14550 "
            "--airframes-out pair.toml",
            "pairadvisor sim --list",
        ),
        formatter_class=FORMATTER,
    )
    sim_arguments(sm)
    sm.set_defaults(func=cmd_sim)


def add_advise(sub: argparse._SubParsersAction) -> None:
    """Register ``advise`` on the subparsers ``sub``."""
    a = sub.add_parser(
        "advise",
        help="the physical advisory for a two-vehicle snapshot",
        epilog=epilog(
            "pairadvisor advise snapshot.json --airframes examples/airframes.toml",
            "pairadvisor advise snap.json --airframes pair.toml --reference 2 --json",
        ),
        formatter_class=FORMATTER,
    )
    a.add_argument("snapshot", metavar="SNAPSHOT.json", help="both vehicles' states (see README)")
    a.add_argument("--airframes", required=True, metavar="FILE.toml", help="airframe file")
    a.add_argument("--reference", type=int, help="system id taken as vehicle 1 (default: lower)")
    a.add_argument("--json", action="store_true", help=JSON_HELP)
    a.set_defaults(func=cmd_advise)


def cmd_demo(args: argparse.Namespace, out: TextIO) -> int:
    """``demo`` (from the parsed ``args``, printing on ``out``): one simulated encounter (or
    ``--list``, or ``--synthesis``). Returns the exit status; raises ``AdvisorError`` when the
    run fails."""
    if args.list and not args.sitl:
        out.write("\n".join((*NAMES, *MANY_NAMES, RANDOM_LINE)) + "\n")
        return 0
    if args.synthesis:
        return demo_figures(out, as_json=args.json)
    if args.sitl:
        return _demo_sitl(args, out)
    from .. import runs
    from ..loop import stop_signals

    # SIGTERM, SIGINT: the vehicles given back, the summary printed; stdout is the summary's
    with stop_signals(), contextlib.redirect_stdout(sys.stderr):
        r = runs.simulate(
            args.scenario,
            progress=None if args.json or args.quiet else sys.stderr,  # the console: text mode
            fast=args.fast,
            faults=args.faults,
            seed=args.seed,
            viewer=_viewer(args),
            signing=_signing(args),
        )
    if args.json:
        dump_json(r.to_dict(), out)
    else:
        print_encounter(r, out)
    return 0


def _demo_sitl(args: argparse.Namespace, out: TextIO) -> int:
    """``demo --sitl``: the encounter flown by ArduPilot SITL (``pairadvisor.sitl``)."""
    from advisor import AdvisorError

    from ..runs import LOGS, recording_paths
    from ..sitl.scenarios import SCENARIOS

    if args.list:
        out.write("\n".join(f"{n}  {s.description}" for n, s in SCENARIOS.items()) + "\n")
        return 0
    if args.scenario not in SCENARIOS:
        raise AdvisorError(f"no SITL scenario {args.scenario!r}: one of {', '.join(SCENARIOS)}")
    from ..sitl.demo import SetupError, fly
    from ..sitl.isolation import IsolationError
    from ..sitl.launch import SitlNotFoundError

    rrd, _ = recording_paths(f"sitl_{args.scenario}", LOGS, _viewer(args))
    try:
        r = fly(
            args.scenario,
            sitl_dir=args.sitl_dir,
            workdir=rrd.with_suffix(""),
            progress=sys.stderr,
        )
    except (SitlNotFoundError, IsolationError, SetupError) as e:
        raise AdvisorError(str(e)) from None
    if args.json:
        dump_json(r.to_dict(), out)
    else:
        print_sitl(r, out)
    return 0


def cmd_sim(args: argparse.Namespace, out: TextIO) -> int:
    """``sim`` (from the parsed ``args``, printing on ``out``): only the simulated pair
    (``sim.server``). Returns its exit status."""
    from advisor import AdvisorError
    from sim.server import SimError, main

    try:
        return main(args, out)
    except SimError as e:
        raise AdvisorError(str(e)) from None


def cmd_advise(args: argparse.Namespace, out: TextIO) -> int:
    """``advise`` (from the parsed ``args``, printing on ``out``): the physical advisory for one
    two-vehicle snapshot. Returns the exit status; raises ``AdvisorError`` on bad input or when
    the advisor cannot advise."""
    from advisor import AdvisorError
    from advisor.formats import snapshot_json
    from advisor.formats.airframe_file import load_config
    from advisor.physical.advisory import Advisor

    config = load_config(args.airframes)
    now, states = snapshot_json.load(args.snapshot)
    for s in states:
        config.airframe_of(s.sysid)  # an unknown system id is bad input, not a quiet skip
    if args.reference is not None and args.reference not in {s.sysid for s in states}:
        found = " and ".join(str(s.sysid) for s in states)
        raise AdvisorError(f"--reference {args.reference}: the snapshot's vehicles are {found}")
    adv = Advisor(config, reference_sysid=args.reference).update(states, now)
    if adv.error:
        raise AdvisorError(adv.error)
    if args.json:
        dump_json(adv.to_dict(), out)
    else:
        print_advisory(adv, out)
    return 0
