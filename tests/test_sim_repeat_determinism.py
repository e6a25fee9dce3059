"""Lockstep's repeated telemetry draws nothing: while a tick is unanswered the simulator repeats
its instant's telemetry (after 1 s of wall time in the process, or when the advisor has read
everything in process), and how many repeats there are depends on the machine's load. A repeat
that drew its GPS noise afresh from the seeded fault generator shifted every later draw (the
noise and the datagram losses), so one seed flew a different encounter on a loaded machine
(test_loop's test_lockstep_runs_are_deterministic failed once under load)."""

from __future__ import annotations

import itertools

from link.mavlink import mavlink
from link.memory import connect
from sim.scenarios import get
from sim.stepped import SteppedSim

_names = itertools.count()


def _positions_after_repeats(repeats: int, ticks: int = 300) -> list[tuple]:
    """The GLOBAL_POSITION_INT fields the simulator sends over ``ticks`` ticks of
    crossing_120 with GPS noise and loss, its first tick answered after ``repeats`` repeats."""
    name = f"repeat-{next(_names)}"
    peer = connect(name)
    sim = SteppedSim(get("crossing_120"), f"mem:{name}", faults="loss=0.1,gps=1.5", seed=7)
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    got: list[tuple] = []
    held = repeats
    for _ in range(ticks + repeats):
        msgs, _bad = peer.receive()
        tick = None
        for m in msgs:
            if m.get_type() == "TIMESYNC" and m.tc1 == 0:
                tick = m.ts1
            elif m.get_type() == "GLOBAL_POSITION_INT" and held == 0:
                got.append((m.get_srcSystem(), m.time_boot_ms, m.lat, m.lon))
        if tick is not None and held == 0:
            peer.write(mavlink.MAVLink_timesync_message(1, tick).pack(mav))
        elif tick is not None:
            held -= 1
        sim.advance()
    peer.close()
    return got


def test_how_many_repeats_there_were_does_not_change_the_encounter():
    once = _positions_after_repeats(1)
    thrice = _positions_after_repeats(3)
    # the first instant is seen again in the repeats; from the first step on, the same flight
    first = {v: min(t for s, t, _, _ in once if s == v) for v in (1, 2)}
    a = [p for p in once if p[1] > first[p[0]]]
    b = [p for p in thrice if p[1] > first[p[0]]]
    assert len(a) > 40 and a == b
