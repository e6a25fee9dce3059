"""The simulated pair as a process: two MAVLink 2 vehicles on real UDP (or TCP) endpoints (or
three or four, for the scenarios of ``sim.options.MANY_NAMES``: one endpoint for all of them,
or one each).

Real time (default): physics at 100 Hz paced by the wall clock, for use with any MAVLink tool.

Lockstep (``--fast``): deterministic and faster than real time. After each 0.1 s of simulator
time the simulator sends a TIMESYNC request (tc1 = 0, ts1 = its clock in ns) from a vehicle on
every endpoint and waits until the advisor answers it (tc1 ≠ 0, same ts1), handling whatever
else arrives meanwhile (commands, mode changes, requests) at that simulator time. The advisor
keeps its clock from these ticks and from telemetry time, never the wall, and seeded faults
then repeat exactly. The simulator does not move before the first answer.

Signing (``--signing-key``): as ArduPilot once a key is set, every frame the vehicles send is
signed and only correctly signed frames are acted on (unsigned, MAVLink 1, wrong-key and
replayed ones are dropped and counted in ``counts["rejected"]``); the lockstep TIMESYNC, the
simulator's own clock protocol, is accepted unsigned too.

Truth (the minimum separation, from the dynamics, not from telemetry) is printed at the end:
over every pair of vehicles, and per pair (``pair_min_separation_m``, keyed "1-2", "1-3"…).
"""

from __future__ import annotations

import argparse
import json
import math
import select
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from link.mavlink import EndpointError, mavlink, open_endpoint, receive
from link.modes import modes_of
from link.signing import Guard, SigningError, read_key, sign_outgoing

from . import dynamics
from .compliance import Compliance
from .errors import SimError
from .faults import FaultSpec, FaultSpecError, FaultyDownlink, parse_faults
from .options import MANY_NAMES, NAMES, RANDOM_LINE
from .scenarios import Scenario, get
from .vehicle import SimVehicle

PHYSICS_DT = 0.01
TICK_S = 0.1
FAST_EPOCH = 1_700_000_000.0  # unix time at simulator time 0 in lockstep runs (deterministic)
ACK_TIMEOUT_S = 30.0  # wall seconds to wait for the advisor in lockstep before giving up


@dataclass
class Truth:
    """Separation from the dynamics at every physics step: the overall minimum (over every
    pair), the minimum over each 0.1 s bin (so that a window of the run can be judged
    afterwards), and each pair's minimum (``pairs``, by system ids)."""

    min_separation_m: float = math.inf
    time_of_min_s: float = 0.0
    bins: list[float] = field(default_factory=list)
    pairs: dict[tuple[int, int], float] = field(default_factory=dict)
    vertical_at_min_m: float = math.inf  # the first pair's height difference then (m)

    def update(self, t: float, a: SimVehicle, b: SimVehicle, *more: SimVehicle) -> None:
        """Record the vehicles' horizontal separation (m) at simulator time ``t`` (s).

        ``a``, ``b`` and ``more``: the ``SimVehicle`` (two or more); their models' (truth)
        north and east positions (m) give each pair's separation, kept per pair and, the
        closest pair's, as the overall minimum and in ``t``'s 0.1 s bin; for a pair, also
        their height difference at that minimum (``vertical_at_min_m``, m)."""
        if not more:  # a pair (the loop below, unrolled: the same operations)
            mu, mw = a.model, b.model
            duw = math.hypot(mu.north_m - mw.north_m, mu.east_m - mw.east_m)
            key, pairs = (a.sysid, b.sysid), self.pairs
            pairs[key] = min(pairs.get(key, math.inf), duw)
            d = min(math.inf, duw)
            if d < self.min_separation_m:
                self.min_separation_m, self.time_of_min_s = d, t
                self.vertical_at_min_m = abs(mu.alt_m - mw.alt_m)
            k, bins = int(t / TICK_S + 1e-9), self.bins
            while len(bins) <= k:
                bins.append(math.inf)
            bins[k] = min(bins[k], d)
            return
        vs = (a, b, *more)
        d = math.inf
        for i, u in enumerate(vs):
            for w in vs[i + 1 :]:
                mu, mw = u.model, w.model
                duw = math.hypot(mu.north_m - mw.north_m, mu.east_m - mw.east_m)
                key = (u.sysid, w.sysid)
                self.pairs[key] = min(self.pairs.get(key, math.inf), duw)
                d = min(d, duw)
        self._record(t, d)

    def _record(self, t: float, d: float) -> None:
        """The closest pair's separation ``d`` (m) at ``t`` (s): the minimum and its bin."""
        if d < self.min_separation_m:
            self.min_separation_m, self.time_of_min_s = d, t
        k = int(t / TICK_S + 1e-9)
        while len(self.bins) <= k:
            self.bins.append(math.inf)
        self.bins[k] = min(self.bins[k], d)


def _vehicle_faults(v: SimVehicle, sp: FaultSpec, downlink: FaultyDownlink) -> None:
    """The faults of the vehicle itself: GPS noise (drawn from ``downlink``'s generator), a
    clock error, disarmed, TIMESYNC unanswered, its loop rate, a starting mode, how far it complies
    (``sim.compliance``). ``v``: the vehicle; ``sp``: its ``FaultSpec``; ``downlink``: its
    seeded downlink. Raises ``FaultSpecError`` for a mode its kind has not."""
    if sp.gps_sigma_m > 0:
        v.gps_noise = downlink.gps_noise
    v.clock_error_s, v.armed = sp.clock_s, not sp.disarmed
    v.answers_timesync = not sp.no_timesync
    if sp.loop_rate_hz is not None:
        v.loop_rate_hz = sp.loop_rate_hz
    v.compliance = Compliance(sp.refuse_guided, sp.no_turn, sp.wrong_way)
    if sp.mode is not None:
        table = modes_of(v.model.spec.kind)
        if sp.mode not in table:
            raise FaultSpecError(
                f"fault mode={sp.mode}: not a mode of a {v.model.spec.kind} "
                f"(known: {', '.join(table)})"
            )
        v.mode = table[sp.mode]


class SimServer:
    """The vehicles of ``scenario`` on one endpoint (all) or one each, with
    seeded ``faults`` (``sim.faults`` syntax); ``fast`` runs in lockstep with the advisor,
    ``epoch_s`` is the unix time at simulator time 0 (default: fixed in lockstep, else now);
    ``signing_key`` (32 bytes, or None): sign every frame, act only on signed ones."""

    def __init__(
        self,
        scenario: Scenario,
        outs: list[str],
        *,
        fast: bool = False,
        faults: str | None = None,
        seed: int = 0,
        epoch_s: float | None = None,
        signing_key: bytes | None = None,
    ):
        n = len(scenario.starts)
        if len(outs) not in (1, n):
            raise SimError(
                "give one endpoint (both vehicles) or two (one each)"
                if n == 2
                else f"give one endpoint (all {n} vehicles) or {n} (one each)"
            )
        self.scenario = scenario
        self.fast = fast
        self.epoch = (FAST_EPOCH if fast else time.time()) if epoch_s is None else epoch_s
        self.vehicles = scenario.vehicles(epoch_s=self.epoch)
        sysids = [v.sysid for v in self.vehicles]
        specs = parse_faults(faults, sysids)
        self.downlinks = {
            v.sysid: FaultyDownlink(specs[v.sysid], seed * 1000 + v.sysid) for v in self.vehicles
        }
        for v in self.vehicles:
            _vehicle_faults(v, specs[v.sysid], self.downlinks[v.sysid])
        self.conns = [
            open_endpoint(o, source_system=self.vehicles[0].sysid, source_component=1) for o in outs
        ]
        # vehicle → connection: one shared, or one each
        self.conn_of = {
            v.sysid: self.conns[min(i, len(self.conns) - 1)] for i, v in enumerate(self.vehicles)
        }
        self.truth = Truth()
        self.t = 0.0
        self.stopped = False  # set from a signal handler to end the run early
        self.counts = {"received": 0, "bad_data": 0, "ticks": 0}
        self.guard = None
        if signing_key is not None:
            exempt = frozenset(
                {mavlink.MAVLINK_MSG_ID_TIMESYNC, mavlink.MAVLINK_MSG_ID_RADIO_STATUS}
            )
            self.guard = Guard(signing_key, require=True, exempt=exempt)
            for v in self.vehicles:
                sign_outgoing(v.identity.mav, signing_key, link_id=v.sysid)
            self.counts["rejected"] = self.guard.rejected

    def listening(self) -> list[str]:
        """The UDP endpoints this simulator listens on (``udpin:HOST:PORT``), with the port the
        OS chose where it was given as 0."""
        out = []
        for conn in self.conns:
            if getattr(conn, "udp_server", False):
                host, port = conn.port.getsockname()[:2]
                out.append(f"udpin:{host}:{port}")
        return out

    # --- I/O ---------------------------------------------------------------------------

    def _emit(self) -> None:
        for v in self.vehicles:
            dl = self.downlinks[v.sysid]
            for _, data in v.due(self.t):
                dl.submit(self.t, data)
            conn = self.conn_of[v.sysid]
            for data in dl.release(self.t):
                conn.write(data)

    def _receive(self, timeout: float) -> list:
        """Read what arrived (waiting up to ``timeout``), dispatch it, return TIMESYNC answers."""
        answers = []
        socks = [p for c in self.conns if (p := getattr(c, "port", None)) is not None]
        if timeout > 0 and socks:
            select.select(socks, [], [], timeout)
        for conn in self.conns:
            msgs, bad = receive(conn, self.guard)
            self.counts["bad_data"] += bad
            for msg in msgs:
                self.counts["received"] += 1
                if msg.get_type() == "TIMESYNC" and msg.tc1 != 0:
                    answers.append((conn, msg.ts1))
                    continue
                for v in self.vehicles:
                    if self.conn_of[v.sysid] is not conn:
                        continue
                    for reply in v.handle(msg, self.t):
                        self.downlinks[v.sysid].submit(self.t, reply, reply=True)
        for v in self.vehicles:
            conn = self.conn_of[v.sysid]
            for data in self.downlinks[v.sysid].release(self.t):
                conn.write(data)
        return answers

    def _tick(self) -> None:
        """Lockstep: announce the simulator time on every endpoint and wait for the answers."""
        t_ns = round((self.epoch + self.t) * 1e9)
        waiting = set()
        for conn in self.conns:
            v = next(v for v in self.vehicles if self.conn_of[v.sysid] is conn)
            conn.write(v.identity.pack(mavlink.MAVLink_timesync_message(0, t_ns)))
            waiting.add(id(conn))
        deadline = time.monotonic() + ACK_TIMEOUT_S
        last_resend = time.monotonic()
        while waiting:
            for conn, ts1 in self._receive(0.05):
                if ts1 == t_ns:
                    waiting.discard(id(conn))
            now = time.monotonic()
            if now > deadline:
                raise SimError(f"lockstep: no answer from the advisor for {ACK_TIMEOUT_S:g} s")
            if waiting and now - last_resend > 1.0:
                # nothing yet: repeat this instant's telemetry (a router may have dropped it
                # while starting) and the tick; the advisor answers once it sees both vehicles
                for v in self.vehicles:
                    conn = self.conn_of[v.sysid]
                    for name in ("HEARTBEAT", "SYSTEM_TIME", "GLOBAL_POSITION_INT", "ATTITUDE"):
                        conn.write(v._message(name, self.t, repeat=True))
                for conn in self.conns:
                    if id(conn) in waiting:
                        v = next(v for v in self.vehicles if self.conn_of[v.sysid] is conn)
                        conn.write(v.identity.pack(mavlink.MAVLink_timesync_message(0, t_ns)))
                last_resend = now
        self.counts["ticks"] += 1

    def _step(self) -> None:
        for v in self.vehicles:
            v.control(self.t)
        for v in self.vehicles:
            v.model.step(PHYSICS_DT)
        self.t = round(self.t + PHYSICS_DT, 9)
        self.truth.update(self.t, *self.vehicles)
        self._emit()

    # --- the run -----------------------------------------------------------------------

    def run(self, duration_s: float) -> dict:
        """Fly for ``duration_s`` simulator seconds (or until ``stopped``); the summary."""
        self.truth.update(0.0, *self.vehicles)
        self._emit()
        steps_per_tick = round(TICK_S / PHYSICS_DT)
        start = time.monotonic()
        self.stopped = False
        while self.t < duration_s - 1e-9 and not self.stopped:
            if self.fast:
                self._tick()
                for _ in range(steps_per_tick):
                    self._step()
            else:
                wall = time.monotonic() - start
                while self.t + PHYSICS_DT <= wall and self.t < duration_s:
                    self._step()
                self._receive(max(0.0, min(PHYSICS_DT, self.t + PHYSICS_DT - wall)))
        for c in self.conns:
            c.close()
        return self.summary()

    def summary(self) -> dict:
        """What really happened: the truth's separations (m), counts, final modes (JSON-able)."""
        return {
            "scenario": self.scenario.name,
            "min_separation_m": self.truth.min_separation_m,
            "time_of_min_s": self.truth.time_of_min_s,
            "vertical_at_min_m": self.truth.vertical_at_min_m,
            "separation_bin_s": TICK_S,
            "separation_bins_m": [round(b, 3) for b in self.truth.bins],
            "pair_min_separation_m": {f"{a}-{b}": d for (a, b), d in self.truth.pairs.items()},
            "duration_s": self.t,
            "epoch_s": self.epoch,
            "faults": {str(k): d.counts for k, d in self.downlinks.items()},
            "counts": self.counts,
            "vehicles": {
                str(v.sysid): {
                    "mode": v.mode,
                    "handled": v.counts["handled"],
                    "foreign": v.counts["foreign"],
                }
                for v in self.vehicles
            },
        }


def main(args: argparse.Namespace, out=sys.stdout) -> int:
    """Run the simulator with the parsed ``sim.options`` ``args``, reporting on ``out``;
    the exit status (0). Raises ``SimError`` for bad options or endpoints."""
    if args.list:
        out.write("\n".join((*NAMES, *MANY_NAMES, RANDOM_LINE)) + "\n")
        return 0
    try:
        scenario = get(args.scenario)
    except KeyError as e:
        raise SimError(str(e.args[0])) from None
    if args.airframes_out:
        Path(args.airframes_out).write_text(scenario.airframe_toml(), encoding="utf-8")
    if not args.mavlink:
        raise SimError("give --mavlink ENDPOINT (for example udpout:127.0.0.1:14550)")
    duration = scenario.duration_s if args.duration is None else args.duration
    if not (math.isfinite(duration) and duration > 0):
        raise SimError(f"--duration must be > 0, got {duration!r}")
    try:
        key = None if args.signing_key is None else read_key(args.signing_key)
        server = SimServer(
            scenario,
            args.mavlink,
            fast=args.fast,
            faults=args.faults,
            seed=args.seed,
            signing_key=key,
        )
    except (EndpointError, FaultSpecError, SigningError) as e:
        raise SimError(str(e)) from None

    def stop(signum, frame):  # SIGTERM / SIGINT: end the run and still report the truth
        server.stopped = True

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    for text in server.listening():
        # a port chosen by the OS (udpin:HOST:0) is told, so that a peer can be pointed at it
        sys.stderr.write(f"sim: listening on {text}\n")
        sys.stderr.flush()
    dynamics.COMPILED = False  # a process of its own: numba's start costs more than it saves
    summary = server.run(duration)
    if args.json:
        out.write(json.dumps(summary) + "\n")
    else:
        out.write(
            f"{summary['scenario']}: minimum separation {summary['min_separation_m']:.1f} m "
            f"at t = {summary['time_of_min_s']:.1f} s\n"
        )
    out.flush()
    return 0
