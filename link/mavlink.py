"""MAVLink 2 over pymavlink: the one place that imports it, and the endpoint strings users type.

pymavlink defaults to MAVLink 1 unless ``MAVLINK20`` is set before ``mavutil`` is first imported,
so this module sets it and must be imported before anything else touches pymavlink. Messages
are packed with one encoder per (system, component) identity, so that one socket can carry
several vehicles (a router, a SITL swarm) and stay honest about who sent what.

Endpoints are written as pymavlink and MAVProxy write them: ``udpin:127.0.0.1:14550`` (listen),
``udpout:127.0.0.1:14551`` (send to), ``tcp:127.0.0.1:5760`` (connect), ``tcpin:…`` (listen).
"""

from __future__ import annotations

import contextlib
import os
import re
import socket
import time

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from .errors import EndpointError
from .signing import now_stamp

__all__ = [
    "Endpoint",
    "EndpointError",
    "Identity",
    "mavlink",
    "mavutil",
    "open_endpoint",
    "parse_endpoint",
    "receive",
    "send_to",
]

_ENDPOINT = re.compile(r"^(udpin|udpout|udp|tcp|tcpin):([^:]+):(\d{1,5})$")


class Endpoint:
    """A parsed endpoint string.

    :param kind: "udpin" (listen), "udpout" (send to), "tcp" (connect) or "tcpin" (listen).
    :param host: the host name or address.
    :param port: the UDP or TCP port, 0..65535.
    """

    def __init__(self, kind: str, host: str, port: int):
        self.kind, self.host, self.port = kind, host, port

    def __str__(self) -> str:
        return f"{self.kind}:{self.host}:{self.port}"


def parse_endpoint(text: str) -> Endpoint:
    """Parse an endpoint string (``udp`` is read as ``udpin``).

    :param text: e.g. ``udpin:127.0.0.1:14550``.
    :returns: the parsed ``Endpoint``.
    :raises EndpointError: when the string is not one of the accepted forms.
    """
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
    """A connection for an endpoint string (MAVLink 2, robust parsing): pymavlink's, or for
    ``tcp:`` a ``link.tcp.TcpClient``, which connects in the background and reconnects (an
    autopilot that is not up yet is no error), or for ``mem:NAME`` one end of an in-process
    pair of datagram queues (``link.memory``: no socket).

    :param text: the endpoint string (see ``parse_endpoint``).
    :param source_system: the system id this side sends as (1..255).
    :param source_component: the component id this side sends as (0..255).
    :returns: a ``mavutil`` connection.
    :raises EndpointError: when the string is malformed or the socket cannot be opened.
    """
    if text.startswith("mem:"):  # in-process, no socket (``link.memory``)
        from .memory import connect

        return connect(text[4:], source_system, source_component)
    ep = parse_endpoint(text)
    if ep.kind == "tcp":
        from .tcp import TcpClient  # it builds on this module

        return TcpClient(ep.host, ep.port, source_system, source_component)
    if ep.kind == "tcpin":  # pymavlink's has no socket before its first peer
        from .tcp import TcpServer

        try:
            return TcpServer(ep.host, ep.port, source_system, source_component)
        except OSError as e:
            raise EndpointError(f"endpoint {text}: {e.strerror or e}") from None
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
    """Packs messages as one (system, component): ``Identity(1, 1).pack(msg)`` → bytes.

    Each packet carries the next sequence number (0, 1, …, 255, 0, …) of this identity on
    the link it is sent over, as a MAVLink channel does (ArduPilot counts per channel), so a
    receiver counting gaps per (system, component), as pymavlink and MAVProxy do, sees none.

    :param system: the sending system id (1..255).
    :param component: the sending component id (0..255).
    """

    def __init__(self, system: int, component: int = 1):
        self.mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
        self._seq: dict[int, int] = {}  # link (id of its connection, 0: the only one) → next

    def pack(self, msg, link: object = None) -> bytes:
        """One MAVLink 2 packet of ``msg`` from this identity, with the link's next sequence
        number.

        :param msg: a pymavlink message object.
        :param link: the connection the packet goes out on (each has its own sequence), a
            tuple naming a link (a connection's id and a peer's address), or None where this
            identity uses one link only.
        :returns: the packet's bytes.
        """
        self.mav.seq = self.next_seq(link)
        if self.mav.signing.sign_outgoing:  # the timestamp keeps up with the host's clock
            self.mav.signing.timestamp = max(self.mav.signing.timestamp, now_stamp())
        return msg.pack(self.mav)

    def next_seq(self, link: object = None) -> int:
        """The sequence number of this identity's next packet on ``link`` (as in ``pack``),
        taken: the link's count moves on (for a packer of its own, ``sim.frames``).

        :param link: as in ``pack``.
        """
        key = 0 if link is None else link if isinstance(link, tuple) else id(link)
        seq = self._seq.get(key, 0)
        self._seq[key] = (seq + 1) % 256
        return seq


def receive(conn, guard=None, *, learn: bool = True) -> tuple[list, int]:
    """Everything waiting on a connection: ``(messages, malformed)``.

    Over UDP every datagram holds whole packets, so the parser is reset at each datagram
    boundary: a malformed datagram whose header claims a long payload cannot swallow the
    packets that follow it (pymavlink's stream parser would wait for those bytes, and eat
    the next datagrams). BAD_DATA and undecodable bytes are counted once per datagram (not
    per fragment), never raised; only pymavlink's own decoding error (``MAVError``) is
    caught, anything else propagates. Each message read from a datagram carries the address
    it came from as ``msg._src_addr`` (None on a byte stream), so that a receiver can tell
    who sent it (``link.identity``).

    :param conn: a connection from ``open_endpoint``.
    :param guard: a ``link.signing.Guard`` that checks each packet's signature before it is
        decoded (rejected packets are counted there, not as malformed), or None.
    :param learn: add each sender to a listening UDP connection's peers, as pymavlink does
        (its ``write`` then goes to every one of them); False to leave them untouched.
    :returns: the decoded messages and the number of malformed datagrams (or, on a byte
        stream, packets).
    """
    if hasattr(conn, "receive"):  # a TcpClient frames its own stream
        msgs, bad = conn.receive()
        if guard is not None:
            msgs = [m for m in msgs if guard.accepts(bytes(m.get_msgbuf()))]
        return msgs, bad
    msgs: list = []
    bad = 0
    mav = conn.mav
    if not hasattr(conn, "port") or conn.port.type != socket.SOCK_DGRAM:
        while True:  # a byte stream (TCP): pymavlink's own framing
            try:
                m = conn.recv_msg()
            except mavlink.MAVError:
                bad += 1
                continue
            if m is None:
                return msgs, bad
            if m.get_type() == "BAD_DATA":
                bad += 1
            elif guard is None or guard.accepts(bytes(m.get_msgbuf())):
                m._src_addr = None
                msgs.append(m)
    while True:
        try:
            data, addr = conn.port.recvfrom(65535)
        except OSError:  # nothing waiting (EAGAIN), or an ICMP error from a closed peer
            return msgs, bad
        if not data:
            return msgs, bad
        if learn and getattr(conn, "udp_server", False):
            conn.clients.add(addr)
            conn.clients_last_alive[addr] = time.time()
        screened = False
        if guard is not None:
            data, screened = guard.screen(data)
        got, broken = parse_datagram(mav, data, addr)
        msgs += got
        bad += screened or broken


def parse_datagram(mav, data: bytes, addr=None) -> tuple[list, bool]:
    """One datagram's packets with pymavlink's parser ``mav``, which is reset after it (a
    datagram holds whole packets: ``receive``). Returns the messages, each carrying ``addr``
    as ``msg._src_addr``, and whether the datagram was malformed (BAD_DATA, an undecodable
    packet, or a partial one at its end).

    :param mav: a pymavlink ``MAVLink`` parser.
    :param data: the datagram's bytes.
    :param addr: where it came from (None: no address, e.g. an in-memory link).
    """
    msgs: list = []
    broken = False
    try:
        got = mav.parse_buffer(data) or []
    except mavlink.MAVError:
        got = []
        broken = True
    for m in got:
        if m.get_type() == "BAD_DATA":
            broken = True
        else:
            m._src_addr = addr
            msgs.append(m)
    if mav.buf_len() > 0:  # a partial packet at the end of a datagram: garbage
        broken = True
    mav.buf = bytearray()
    mav.buf_index = 0
    mav.expected_length = mavlink.HEADER_LEN_V1 + 2
    return msgs, broken


def send_to(conn, data: bytes, addr=None) -> None:
    """Send ``data`` on ``conn``: to ``addr`` alone on a listening UDP connection (never to
    every peer that ever wrote to it, as pymavlink's ``write`` would), else to the
    connection's own peer. Socket errors are dropped, as pymavlink drops them.

    :param conn: a connection from ``open_endpoint``.
    :param data: one or more packets.
    :param addr: the (host, port) to send to on a listening UDP connection; None there sends
        nothing.
    """
    if getattr(conn, "udp_server", False):
        if addr is not None:
            with contextlib.suppress(OSError):
                conn.port.sendto(data, addr)
        return
    conn.write(data)
