"""MAVLink 2 over pymavlink: the one place that imports it, and the endpoint strings users type.

pymavlink defaults to MAVLink 1 unless ``MAVLINK20`` is set before ``mavutil`` is first imported,
so this module sets it and must be imported before anything else touches pymavlink. Messages
are packed with one encoder per (system, component) identity, so that one socket can carry
several vehicles (a router, a SITL swarm) and stay honest about who sent what.

Endpoints are written as pymavlink and MAVProxy write them: ``udpin:127.0.0.1:14550`` (listen),
``udpout:127.0.0.1:14551`` (send to), ``tcp:127.0.0.1:5760`` (connect), ``tcpin:…`` (listen).
"""

from __future__ import annotations

import os
import re
import socket

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

__all__ = [
    "Endpoint",
    "Identity",
    "mavlink",
    "mavutil",
    "open_endpoint",
    "parse_endpoint",
    "receive",
]

_ENDPOINT = re.compile(r"^(udpin|udpout|udp|tcp|tcpin):([^:]+):(\d{1,5})$")

#: ArduPilot custom mode numbers (field notes; ArduPilot sources).
PLANE_MODES = {
    "MANUAL": 0,
    "CIRCLE": 1,
    "STABILIZE": 2,
    "FBWA": 5,
    "CRUISE": 7,
    "AUTO": 10,
    "RTL": 11,
    "LOITER": 12,
    "GUIDED": 15,
}
COPTER_MODES = {"STABILIZE": 0, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6}


def guided_mode(fixed_wing: bool) -> int:
    return PLANE_MODES["GUIDED"] if fixed_wing else COPTER_MODES["GUIDED"]


def auto_mode(fixed_wing: bool) -> int:
    return PLANE_MODES["AUTO"] if fixed_wing else COPTER_MODES["AUTO"]


def mode_name(custom_mode: int, fixed_wing: bool) -> str:
    table = PLANE_MODES if fixed_wing else COPTER_MODES
    for k, v in table.items():
        if v == custom_mode:
            return k
    return f"MODE{custom_mode}"


class EndpointError(ValueError):
    """An endpoint string that is not one of the forms above, or that cannot be opened."""


class Endpoint:
    """A parsed endpoint string."""

    def __init__(self, kind: str, host: str, port: int):
        self.kind, self.host, self.port = kind, host, port

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse_endpoint(text: str) -> Endpoint:
    m = _ENDPOINT.match(text.strip())
    if not m:
        raise EndpointError(
            f"endpoint {text!r}: expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT or "
            "tcpin:HOST:PORT"
        )
    port = int(m.group(3))
    if not 0 <= port <= 65535:
        raise EndpointError(f"endpoint {text!r}: port {port} is out of range")
    kind = "udpin" if m.group(1) == "udp" else m.group(1)
    return Endpoint(kind, m.group(2), port)


def open_endpoint(text: str, source_system: int = 255, source_component: int = 0):
    """A pymavlink connection for an endpoint string (MAVLink 2, robust parsing)."""
    ep = parse_endpoint(text)
    try:
        conn = mavutil.mavlink_connection(
            str(ep),
            source_system=source_system,
            source_component=source_component,
            autoreconnect=True,
            dialect="ardupilotmega",
        )
    except OSError as e:
        raise EndpointError(f"endpoint {text}: {e.strerror or e}") from None
    conn.mav.robust_parsing = True
    return conn


class Identity:
    """Packs messages as one (system, component): ``Identity(1, 1).pack(msg)`` → bytes."""

    def __init__(self, system: int, component: int = 1):
        self.mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)

    def pack(self, msg) -> bytes:
        return msg.pack(self.mav)


def receive(conn) -> tuple[list, int]:
    """Everything waiting on a connection: ``(messages, malformed)``.

    Over UDP every datagram holds whole packets, so the parser is reset at each datagram
    boundary: a malformed datagram whose header claims a long payload cannot swallow the
    packets that follow it (pymavlink's stream parser would wait for those bytes, and eat
    the next datagrams). BAD_DATA and undecodable bytes are counted, never raised.
    """
    msgs: list = []
    bad = 0
    mav = conn.mav
    if not hasattr(conn, "port") or conn.port.type != socket.SOCK_DGRAM:
        while True:  # a byte stream (TCP): pymavlink's own framing
            try:
                m = conn.recv_msg()
            except Exception:
                bad += 1
                continue
            if m is None:
                return msgs, bad
            if m.get_type() == "BAD_DATA":
                bad += 1
            else:
                msgs.append(m)
    while True:
        try:
            data = conn.recv()
        except OSError:
            return msgs, bad
        if not data:
            return msgs, bad
        try:
            got = mav.parse_buffer(data) or []
        except Exception:
            got = []
            bad += 1
        for m in got:
            if m.get_type() == "BAD_DATA":
                bad += 1
            else:
                msgs.append(m)
        if mav.buf_len() > 0:  # a partial packet at the end of a datagram: garbage
            bad += 1
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
