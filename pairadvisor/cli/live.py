"""``run`` (the advisor against MAVLink endpoints, its live console on stderr) and ``replay``
(the advisor over a telemetry log), in SI units: their parsers and commands.

Registered from light modules only; the loop, the link and rerun are imported when a command
runs.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path
from typing import TextIO

from .flags import FORMATTER, JSON_HELP, deprecated_alias, epilog
from .flight import _quiet_arg, _rerun_args, _signing, _signing_args, _viewer, check_output_path
from .output import dump_json, print_encounter, print_replay


def add_run(sub: argparse._SubParsersAction) -> None:
    """Register ``run`` on the subparsers ``sub``."""
    r = sub.add_parser(
        "run",
        help="only the advisor, against anything that speaks MAVLink",
        description="The advisor against MAVLink endpoints (a router such as MAVProxy, SITL, "
        "pairadvisor sim, real vehicles). A live console on stderr: vehicles detected, mode "
        "and alerting changes, engage / switch / release, link problems. Stop it with Ctrl-C "
        "(or --duration): the vehicles are given back and the summary printed.",
        epilog=epilog(
            "pairadvisor run --airframes pair.toml --mavlink udpin:127.0.0.1:14550",
            "pairadvisor run --airframes pair.toml --mavlink udpin:0.0.0.0:14550 "
            "--mavlink udpin:0.0.0.0:14560 --duration 600 --json",
            note="exit status: 0; 2 on bad input; 3 when nothing at all was received "
            "(the summary says received: 0).",
        ),
        formatter_class=FORMATTER,
    )
    r.add_argument("--airframes", required=True, metavar="FILE.toml")
    r.add_argument(
        "--mavlink",
        action="append",
        metavar="ENDPOINT",
        help="e.g. udpin:127.0.0.1:14550 (twice: one endpoint per vehicle)",
    )
    deprecated_alias(r, "--connect", "--mavlink", dest="mavlink", action="append")
    r.add_argument(
        "--gcs",
        metavar="ENDPOINT",
        help="also send the announcements (STATUSTEXT, COLLISION) to a ground station, "
        "e.g. udpout:127.0.0.1:14551 (never commands)",
    )
    r.add_argument(
        "--duration",
        type=_duration,
        help="seconds to run, finite and > 0 (default: until interrupted)",
    )
    r.add_argument("--fast", action="store_true", help="follow a lockstep simulator's clock")
    r.add_argument("--json", action="store_true", help=JSON_HELP)
    _quiet_arg(r)
    _signing_args(r)
    _rerun_args(r, connect_flag="--rerun-connect")
    r.set_defaults(func=cmd_run)


def _duration(text: str) -> float:
    """``run --duration S``: seconds from ``text``, finite and above zero (``nan`` never ended
    a run and ``-1`` ended it at once, exit 0)."""
    import math

    try:
        s = float(text)
    except ValueError:
        s = math.nan
    if not (math.isfinite(s) and s > 0.0):
        raise argparse.ArgumentTypeError(f"expected seconds, finite and > 0, got {text!r}")
    return s


def add_replay(sub: argparse._SubParsersAction) -> None:
    """Register ``replay`` on the subparsers ``sub``."""
    rp = sub.add_parser(
        "replay",
        help="rerun the advisor over a telemetry log (tlog)",
        epilog=epilog(
            "pairadvisor replay logs/20260101-120000_head_on.tlog",
            "pairadvisor replay flight.tlog --airframes pair.toml --save flight.rrd --json",
            note="without --airframes, FLIGHT.toml beside FLIGHT.tlog is used when there is "
            "one (every run and demo writes it), else generic limits by vehicle type.",
        ),
        formatter_class=FORMATTER,
    )
    rp.add_argument("tlog", metavar="FLIGHT.tlog", nargs="+", help="one, or one per vehicle")
    rp.add_argument(
        "--airframes",
        metavar="FILE.toml",
        help="default: FLIGHT.toml beside the log, else generic limits by type",
    )
    rp.add_argument("--save", metavar="FILE.rrd", help="default: logs/DATE_replay_NAME.rrd")
    deprecated_alias(rp, "--out", "--save", dest="save", metavar="FILE.rrd")
    rp.add_argument(
        "--sysids", metavar="A,B", type=_sysid_pair, help="the pair (default: every pair)"
    )
    rp.add_argument("--json", action="store_true", help=JSON_HELP)
    rp.set_defaults(func=cmd_replay)


def _sysid_pair(text: str) -> tuple[int, int]:
    """``--sysids A,B``: two MAVLink system ids (1..255) from ``text``."""
    parts = text.split(",")
    try:
        ids = tuple(int(p) for p in parts)
    except ValueError:
        ids = ()
    if len(ids) != 2 or not all(1 <= i <= 255 for i in ids):
        raise argparse.ArgumentTypeError(f"expected two system ids A,B in 1..255, got {text!r}")
    return ids


#: ``run``'s exit status when nothing at all was received (the summary says ``received: 0``).
EXIT_NOTHING_RECEIVED = 3


def cmd_run(args: argparse.Namespace, out: TextIO) -> int:
    """``run`` (from the parsed ``args``, printing on ``out``): the advisor against one or two
    MAVLink endpoints, its live console on stderr (unless ``--quiet``). Returns the exit
    status: 0, or ``EXIT_NOTHING_RECEIVED`` when no message at all arrived."""
    from advisor import AdvisorError
    from advisor.formats.airframe_file import load_config
    from link.errors import EndpointError

    from .. import runs
    from ..console import Console

    config = load_config(args.airframes)
    endpoints = args.mavlink or []
    if not 1 <= len(endpoints) <= max(2, len(config.vehicles)):
        raise AdvisorError(
            "give --mavlink ENDPOINT once (every vehicle, e.g. through a router) or once per "
            "vehicle"
        )
    from ..loop import stop_signals

    console = Console(None if args.quiet else sys.stderr)
    try:
        # SIGTERM, SIGINT: the vehicles given back, the summary printed; stdout is the summary's
        with stop_signals(), contextlib.redirect_stdout(sys.stderr):
            r = runs.run_advisor(
                config,
                endpoints,
                duration=args.duration,
                fast=args.fast,
                viewer=_viewer(args),
                listen=sys.stderr,
                gcs=args.gcs,
                signing=_signing(args),
                console=console,
                airframes_text=Path(args.airframes).read_text(encoding="utf-8"),
            )
    except EndpointError as e:
        raise AdvisorError(str(e)) from None
    if args.json:
        dump_json(r.to_dict(), out)
    else:
        print_encounter(r, out, t0=console.t0)
    return EXIT_NOTHING_RECEIVED if r.link.get("received", 0) == 0 else 0


def cmd_replay(args: argparse.Namespace, out: TextIO) -> int:
    """``replay`` (from the parsed ``args``, printing on ``out``): the advisor over a tlog,
    written as a recording; without ``--airframes``, the airframe file beside the first log
    (``FLIGHT.toml``, written by every run) when there is one, said in one line on stderr.
    Returns the exit status."""
    from advisor.formats.airframe_file import load_config

    from .. import runs
    from ..replay import replay

    airframes = args.airframes
    beside = runs.airframes_beside(Path(args.tlog[0]))
    if airframes is None and beside.is_file():
        airframes = str(beside)
        sys.stderr.write(
            f"replay: airframes from {beside} (the run's own; --airframes overrides)\n"
        )
    config = load_config(airframes) if airframes else None
    stem = Path(args.tlog[0]).stem
    if args.save:
        check_output_path(args.save, "--save")
    rrd = Path(args.save) if args.save else runs.recording_paths(f"replay_{stem}")[0]
    r = replay(args.tlog, config=config, out=rrd, progress=sys.stderr, sysids=args.sysids)
    if args.json:
        dump_json(r.to_dict(), out)
    else:
        print_replay(r, out)
    return 0
