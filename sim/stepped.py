"""The simulator stepped by its caller instead of by its own loop: ``SimServer``'s lockstep run
(``--fast``) cut into calls, for an in-process run on a ``mem:NAME`` endpoint
(``link.memory``, ``pairadvisor.inprocess``).

The very same ``SimServer`` (its vehicles, dynamics, faults, truth, TIMESYNC ticks) with the
same order of things: at each 0.1 s of simulator time a TIMESYNC request on every endpoint;
once every one is answered, ten physics steps of 0.01 s, their telemetry out; then the next
tick. Where the process waits on its sockets, this waits for its caller: ``service()``
handles what arrived (commands, mode changes, requests, answers) at the current instant,
``advance()`` also steps once the tick is answered, or repeats the instant's telemetry and the
tick when it is not though the advisor has read everything sent (the process does that after
1 s of waiting: the advisor holds the simulator until it knows both vehicles). The simulator
never imports the advisor.
"""

from __future__ import annotations

from link.mavlink import mavlink

from .errors import SimError
from .scenarios import Scenario
from .server import PHYSICS_DT, TICK_S, SimServer

#: ``advance()`` calls without an answer before giving up (the process's ``ACK_TIMEOUT_S``).
MAX_UNANSWERED = 300


class SteppedSim:
    """``scenario``'s vehicles on the endpoint ``out`` (e.g. ``mem:NAME``), in lockstep, with
    the seeded ``faults`` (``sim.faults`` syntax) and ``seed``, for ``duration_s`` simulator
    seconds (None: the scenario's), signing with ``signing_key`` (32 bytes) if not None."""

    def __init__(
        self,
        scenario: Scenario,
        out: str,
        *,
        faults: str | None = None,
        seed: int = 0,
        duration_s: float | None = None,
        signing_key: bytes | None = None,
    ):
        self.server = SimServer(
            scenario, [out], fast=True, faults=faults, seed=seed, signing_key=signing_key
        )
        self.duration_s = scenario.duration_s if duration_s is None else duration_s
        self.steps_per_tick = round(TICK_S / PHYSICS_DT)
        self.finished = False  # the run is over (its truth is in ``summary``)
        self.reported = False  # ``advance`` has said so once
        self._waiting: set[int] = set()
        self._t_ns = 0
        self._unanswered = 0
        s = self.server
        s.truth.update(0.0, *s.vehicles)
        s._emit()
        self._next_tick()

    def _next_tick(self) -> None:
        """The next tick out, or the end of the run."""
        s = self.server
        if s.t >= self.duration_s - 1e-9 or s.stopped:
            self.finished = True
            for c in s.conns:
                c.close()
            return
        self._t_ns = round((s.epoch + s.t) * 1e9)
        self._waiting = set()
        for conn in s.conns:
            conn.write(self._tick_packet(conn))
            self._waiting.add(id(conn))

    def _tick_packet(self, conn) -> bytes:
        s = self.server
        v = next(v for v in s.vehicles if s.conn_of[v.sysid] is conn)
        return v.identity.pack(mavlink.MAVLink_timesync_message(0, self._t_ns))

    def service(self) -> None:
        """Handle whatever arrived, at the current simulator instant (no step)."""
        if self.finished:
            return
        for conn, ts1 in self.server._receive(0.0):
            if ts1 == self._t_ns:
                self._waiting.discard(id(conn))

    def advance(self) -> bool:
        """Handle what arrived; once the tick is answered, step to the next tick (or end the
        run), else repeat this instant's telemetry and tick. Returns True from the call after
        the one that ended the run (so that its last telemetry is read first, as from a
        process). Raises ``SimError`` after ``MAX_UNANSWERED`` calls without an answer."""
        if self.finished:
            done, self.reported = self.reported, True
            return done
        self.service()
        s = self.server
        if self._waiting:
            if any(getattr(c, "unread_by_peer", lambda: 0)() for c in s.conns):
                return False  # the advisor has not read the tick yet: no repeat
            self._unanswered += 1
            if self._unanswered > MAX_UNANSWERED:
                raise SimError(f"lockstep: no answer from the advisor in {MAX_UNANSWERED} tries")
            for v in s.vehicles:
                conn = s.conn_of[v.sysid]
                for name in ("HEARTBEAT", "SYSTEM_TIME", "GLOBAL_POSITION_INT", "ATTITUDE"):
                    conn.write(v._message(name, s.t, repeat=True))
            for conn in s.conns:
                if id(conn) in self._waiting:
                    conn.write(self._tick_packet(conn))
            return False
        self._unanswered = 0
        s.counts["ticks"] += 1
        for _ in range(self.steps_per_tick):
            s._step()
        self._next_tick()
        return False

    def summary(self) -> dict:
        """What really happened (``SimServer.summary``)."""
        return self.server.summary()
