"""TIMESYNC both ways: a vehicle's requests (``Tick``: in lockstep runs the simulator's clock,
answered by the advisor) and the advisor's own requests (``RoundTrips``: in real time, how long
a round trip to each vehicle takes).

Why the round trip. A state is timed on the advisor's clock by the vehicle's SYSTEM_TIME where
that agrees with the receipts, else by its receipt (``link.telemetry``): advisor time = boot
time + R, where R, the least receipt − boot time, is the vehicle's true clock offset θ plus
its fastest recent downlink delay. Receipt timing cannot see that delay: a link with 1.2 s of
latency and a vehicle clock not believed (ArduPlane SITL runs seconds behind its host) gave
states that looked fresh and were 1.2 s old, and the advisor commanded from them. A TIMESYNC
request sent at s (advisor clock) and answered at r bounds every delay on the way:
downlink ≤ r − s. So a state's true age is at most its receipt age plus the least recent
round trip, on any asymmetric link, whatever the vehicle's clock says; ``vehicle_state``
stamps receipt-timed states that much older. Once a vehicle is asked and before its first
answer (about two downlink delays after it is first heard) nothing bounds that delay: its
receipt-timed states are of unknown age, so stale (no command to it, never ``clear`` on it),
and a vehicle that never answers stays so, said once (``SILENT_AFTER_S``). Routers in the way
do not change this: MAVProxy forwards the request to the vehicle and the answer back
(``tests/test_round_trips.py``). ArduPilot answers TIMESYNC with its boot time,
the simulator with its unix time: only the echoed ``ts1`` is used, so either works.

Not in lockstep: there the simulator's ticks are the TIMESYNC traffic, and the clock is its.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

#: A vehicle is asked for a round trip this often, s (advisor clock).
PROBE_PERIOD_S = 1.0
#: The round trip kept is the least over the answers received this recently, s (as long as
#: the receipt offset's window, ``link.telemetry.RECEIPT_WINDOW_S``: a delay that grows is
#: in both at once).
ROUND_TRIP_WINDOW_S = 5.0
#: A request unanswered this long is forgotten, s (a late answer is then ignored).
FORGET_AFTER_S = 10.0
#: A vehicle asked this long without any answer is said not to answer TIMESYNC, s.
SILENT_AFTER_S = 5.0
#: What is said of such a vehicle (after "vehicle N: ").
NO_TIMESYNC = (
    f"no answer to TIMESYNC in {SILENT_AFTER_S:g} s: while its clock is not believed its"
    " telemetry is of unknown age, stale (no command to it)"
)


@dataclass
class Tick:
    """A TIMESYNC request from a vehicle: in lockstep runs, the simulator's clock.

    :param conn: the connection it arrived on (the answer goes back there).
    :param ts1: the sender's clock, ns.
    :param addr: the address it came from (None on a byte stream).
    """

    conn: object
    ts1: int
    addr: tuple | None = None


@dataclass
class RoundTrips:
    """One vehicle's round trips: the requests sent (``ts1`` ns → advisor time s) and the
    answers' round trips (receipt s, round trip s), least first within the window."""

    sent: dict[int, float] = field(default_factory=dict)
    trips: deque = field(default_factory=deque)
    last_probe_s: float = -float("inf")
    first_probe_s: float | None = None  # when it was first asked (None: never, as in lockstep)
    last_s: float | None = None  # the latest answer's round trip, s
    answered: int = 0
    said_silent: bool = False

    @property
    def unmeasured(self) -> bool:
        """Asked, and never answered: the delay on the way has no bound yet."""
        return self.first_probe_s is not None and self.answered == 0

    def newly_silent(self, now: float) -> bool:
        """True once: at the first ``now`` (s, advisor clock) ``SILENT_AFTER_S`` after the first
        request with no answer yet.

        :param now: the advisor's clock, s.
        """
        if self.said_silent or not self.unmeasured or now - self.first_probe_s < SILENT_AFTER_S:
            return False
        self.said_silent = True
        return True

    def due(self, now: float) -> int | None:
        """The ``ts1`` (ns) of a request to send at ``now`` (s), or None: not due yet.

        :param now: the advisor's clock, s.
        """
        if now - self.last_probe_s < PROBE_PERIOD_S:
            return None
        self.last_probe_s = now
        if self.first_probe_s is None:
            self.first_probe_s = now
        for ts1, t in list(self.sent.items()):
            if now - t > FORGET_AFTER_S:
                del self.sent[ts1]
        ts1 = max(1, round(now * 1e9))
        while ts1 in self.sent:
            ts1 += 1
        self.sent[ts1] = now
        return ts1

    def answer(self, ts1: int, now: float) -> float | None:
        """An answer echoing ``ts1`` (ns) received at ``now`` (s): its round trip (s), or None
        when it answers no request of ours (another sender's, a repeat, a forgotten one).

        :param ts1: the answer's ``ts1``, ns.
        :param now: the advisor's clock at receipt, s.
        """
        sent = self.sent.pop(ts1, None)
        if sent is None or now < sent:
            return None
        rtt = now - sent
        q = self.trips
        while q and q[-1][1] >= rtt:
            q.pop()
        q.append((now, rtt))
        self.last_s, self.answered = rtt, self.answered + 1
        return rtt

    def bound_s(self, now: float) -> float | None:
        """The least round trip answered within ``ROUND_TRIP_WINDOW_S`` of ``now`` (s), else the
        latest one; None before any answer.

        :param now: the advisor's clock, s.
        """
        q = self.trips
        while q and q[0][0] < now - ROUND_TRIP_WINDOW_S:
            q.popleft()
        return q[0][1] if q else self.last_s
