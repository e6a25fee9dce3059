"""Who a vehicle is: the connection and source address its autopilot's HEARTBEAT first came
from, and the vehicle type and autopilot it said.

A MAVLink header's system id is only a claim: any sender on the link can write 1 or 2 there.
Without signing (``link.signing``) what sets a vehicle apart is where its frames come from. A
vehicle is bound to the (connection, source address) of the first HEARTBEAT from its autopilot
(MAV_AUTOPILOT_INVALID is a GCS or companion sharing the id, not the vehicle); from then on a
frame with its system id from any other connection or address is a spoof: ignored, counted
(``spoofed``) and said once per source in the events. Before that HEARTBEAT frames are taken
from wherever they come (a vehicle that sends no HEARTBEAT is still advised), and the vehicle's
commands go to where its frames last came from. A HEARTBEAT that changes the vehicle's type or
autopilot is ignored and counted (``heartbeat_changed``): an aircraft does not become another
in flight. A vehicle silent from its bound source for ``REBIND_S`` may be bound anew by an
autopilot HEARTBEAT of the same type from elsewhere (a restarted router speaks from a new
port; said in the events): a spoofer can take over only a vehicle that has gone quiet, whose
states are stale by then.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from .mavlink import mavlink

#: A vehicle silent this long from its bound source may be bound to a new one, s.
REBIND_S = 5.0


@dataclass(frozen=True)
class Binding:
    """Where a vehicle's autopilot speaks from, and what it said it is.

    :param conn: the connection its first autopilot HEARTBEAT arrived on.
    :param addr: the (host, port) it came from, or None on a byte stream (TCP).
    :param mav_type: its MAV_TYPE.
    :param autopilot: its MAV_AUTOPILOT.
    """

    conn: object
    addr: tuple | None
    mav_type: int
    autopilot: int


def where(conn, addr) -> str:
    """A source in words: ``127.0.0.1:5501 on udpin:127.0.0.1:14550``.

    :param conn: the connection.
    :param addr: the source address, or None.
    """
    name = getattr(conn, "address", None) or str(conn)
    return name if addr is None else f"{addr[0]}:{addr[1]} on {name}"


class Identities:
    """The vehicles' bindings; ``admit`` says whether a frame is taken.

    :param counts: the link's counters (``spoofed``, ``heartbeat_changed`` are added).
    :param events: the link's events (one line per new spoofing source or changed identity).
    """

    def __init__(self, counts: dict, events: list[str]):
        self.bound: dict[int, Binding] = {}
        self.counts = counts
        self.events = events
        self._said: set = set()
        self.last_heard: dict[int, float] = {}  # sysid → when last admitted, s
        counts.setdefault("spoofed", 0)
        counts.setdefault("heartbeat_changed", 0)

    def admit(self, sysid: int, conn, addr, msg, now: float | None = None) -> bool:
        """True when the frame ``msg`` claiming ``sysid`` is the vehicle's own.

        :param sysid: the frame's system id (one of the vehicles).
        :param conn: the connection it arrived on.
        :param addr: the address it came from (None on TCP).
        :param msg: the decoded message.
        :param now: the time of receipt, s (None: the host's monotonic clock now).
        """
        now = time.monotonic() if now is None else now
        b = self.bound.get(sysid)
        if (
            b is not None
            and (conn is not b.conn or addr != b.addr)
            and self._rebind(sysid, b, conn, addr, msg, now)
        ):
            b = self.bound[sysid]
        if b is not None and (conn is not b.conn or addr != b.addr):
            self.counts["spoofed"] += 1
            key = ("spoof", sysid, id(conn), addr)
            if key not in self._said:
                self._said.add(key)
                self.events.append(
                    f"vehicle {sysid}: frames from {where(conn, addr)} claim its system id, "
                    f"but it speaks from {where(b.conn, b.addr)}: ignored (spoofed)"
                )
            return False
        self.last_heard[sysid] = now
        if msg.get_type() != "HEARTBEAT" or msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
            return True
        if b is None:
            self.bound[sysid] = Binding(conn, addr, int(msg.type), int(msg.autopilot))
            return True
        if (msg.type, msg.autopilot) != (b.mav_type, b.autopilot):
            self.counts["heartbeat_changed"] += 1
            key = ("changed", sysid)
            if key not in self._said:
                self._said.add(key)
                self.events.append(
                    f"vehicle {sysid}: a HEARTBEAT says type {msg.type} autopilot "
                    f"{msg.autopilot}, it said type {b.mav_type} autopilot {b.autopilot}: ignored"
                )
            return False
        return True

    def _rebind(self, sysid: int, b: Binding, conn, addr, msg, now: float) -> bool:
        """Bind ``sysid`` to a new source when its bound one has been silent ``REBIND_S`` and
        ``msg`` is an autopilot HEARTBEAT of the same type and autopilot (said once)."""
        if now - self.last_heard.get(sysid, now) < REBIND_S or msg.get_type() != "HEARTBEAT":
            return False
        if (msg.type, msg.autopilot) != (b.mav_type, b.autopilot):
            return False
        self.bound[sysid] = Binding(conn, addr, b.mav_type, b.autopilot)
        self.events.append(
            f"vehicle {sysid}: silent from {where(b.conn, b.addr)} for "
            f"{now - self.last_heard[sysid]:.1f} s, now speaks from {where(conn, addr)}"
        )
        return True
