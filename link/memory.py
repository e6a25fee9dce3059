"""An in-memory MAVLink transport: the endpoint ``mem:NAME``, two ends of a pair of datagram
queues in one process, for stepping the advisor and the simulator without sockets
(``pairadvisor.inprocess``).

The first ``open_endpoint("mem:NAME")`` makes the pair and takes its first end, the second
takes the other; a third is an error until both are closed. Each ``write`` is one datagram in
the peer's queue; ``receive`` parses each datagram on its own, with the parser reset at its
boundary, exactly as ``link.mavlink.receive`` does for UDP (a malformed datagram cannot swallow
the next ones; BAD_DATA counted once per datagram). The bytes, the decoding and every check
above them are those of the socket path; only the socket is gone.

``on_receive`` (a callable, or None) is called at the start of every ``receive``: the driver
of an in-process run hangs the peer's service there, so that a side that reads (the link
settling its streams, say) gives the other side the chance to answer first, at the same
simulated instant, as a peer process would have between two reads.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from .errors import EndpointError
from .mavlink import mavlink, parse_datagram

_PAIRS: dict[str, list[MemoryConnection | None]] = {}


class MemoryConnection:
    """One end of the pair ``name``: datagrams written go to the peer's queue.

    :param name: the pair's name (``mem:NAME``).
    :param source_system: the system id of this end's parser (``mav``), 1..255.
    :param source_component: its component id, 0..255.
    """

    def __init__(self, name: str, source_system: int = 255, source_component: int = 0):
        self.name = name
        self.inbox: deque[bytes] = deque()
        self.peer: MemoryConnection | None = None
        self.mav = mavlink.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
        self.mav.robust_parsing = True
        self.on_receive: Callable[[], None] | None = None
        self.closed = False
        self.written = 0  # datagrams written, counted

    def __str__(self) -> str:
        return f"mem:{self.name}"

    def write(self, data: bytes) -> None:
        """Queue one datagram for the peer (dropped when there is none, as a UDP send to a
        closed port is).

        :param data: one or more packets.
        """
        self.written += 1
        if self.peer is not None and not self.peer.closed:
            self.peer.inbox.append(bytes(data))

    def unread_by_peer(self) -> int:
        """How many datagrams written here the peer has not read yet."""
        return 0 if self.peer is None else len(self.peer.inbox)

    def receive(self) -> tuple[list, int]:
        """Every datagram waiting, parsed one at a time: ``(messages, malformed)`` (see
        ``link.mavlink.receive``); each message's ``_src_addr`` is None (no address here)."""
        if self.on_receive is not None:
            self.on_receive()
        msgs: list = []
        bad = 0
        while self.inbox:
            got, broken = parse_datagram(self.mav, self.inbox.popleft())
            msgs += got
            bad += broken
        return msgs, bad

    def close(self) -> None:
        """Close this end; the pair's name is free again once both ends are closed."""
        self.closed = True
        ends = _PAIRS.get(self.name)
        if ends is not None and all(e is None or e.closed for e in ends):
            del _PAIRS[self.name]


def connect(name: str, source_system: int = 255, source_component: int = 0) -> MemoryConnection:
    """An end of the in-memory pair ``name``: the first call makes it, the second joins it.

    :param name: the pair's name, not empty.
    :param source_system: the system id of this end's parser, 1..255.
    :param source_component: its component id, 0..255.
    :returns: the connection.
    :raises EndpointError: for an empty name, or a pair whose two ends are both open.
    """
    if not name:
        raise EndpointError("endpoint 'mem:': expected mem:NAME")
    ends = _PAIRS.setdefault(name, [None, None])
    conn = MemoryConnection(name, source_system, source_component)
    if ends[0] is None:
        ends[0] = conn
    elif ends[1] is None:
        ends[1] = conn
        conn.peer, ends[0].peer = ends[0], conn
    else:
        raise EndpointError(f"endpoint mem:{name}: both ends are already open")
    return conn
