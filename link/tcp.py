"""TCP endpoints that never block and never give up: a client (``tcp:HOST:PORT``) and a
server (``tcpin:HOST:PORT``).

An autopilot that is not up yet, or one that restarts, is normal (MAVProxy keeps retrying):
the client's connection is attempted without blocking, again after a backoff while nothing
listens (``RETRY_S``, doubling up to ``MAX_RETRY_S``, back to ``RETRY_S`` once connected),
and again after the peer closes or resets it. Meanwhile reads return nothing and writes are
dropped (counted), so the loop keeps cycling and reading its other endpoint. pymavlink's own
``autoreconnect`` sleeps inside ``recv`` and prints on stdout; this does neither. Packets are
framed by a pymavlink parser kept across reads (a byte stream), reset on each new connection.

The server listens without blocking and takes any number of peers (as MAVProxy's ``tcpin``):
each has its own parser, what is written goes to every peer, a peer that closes or fails is
dropped and the others go on. (pymavlink's ``tcpin`` had no socket before its first peer: the
loop's ``select`` failed on it, AttributeError in ``run``, TypeError in ``sim``.)
"""

from __future__ import annotations

import contextlib
import errno
import socket
import time

from .mavlink import mavlink

RETRY_S = 0.5  # the first retry of a client whose server is not there, s...
MAX_RETRY_S = 2.0  # ...doubling up to this
MAX_PENDING_BYTES = 65536  # unsent bytes kept while the peer is slow; beyond: dropped


def _parse(mav, data: bytes, msgs: list) -> int:
    """Bytes of a TCP stream through the parser ``mav`` (which keeps a partial packet for the
    next bytes): the messages appended to ``msgs``; returns how many were malformed."""
    try:
        got = mav.parse_buffer(data) or []
    except mavlink.MAVError:
        return 1
    bad = 0
    for m in got:
        if m.get_type() == "BAD_DATA":
            bad += 1
        else:
            msgs.append(m)
    return bad


class TcpClient:
    """A reconnecting, non-blocking MAVLink 2 TCP client.

    :param host: the server's host name or address.
    :param port: the server's TCP port.
    :param source_system: the system id of pymavlink's own encoder (``mav``), 1..255.
    :param source_component: its component id, 0..255.
    :param clock: monotonic time, s (the retry schedule).
    """

    def __init__(
        self,
        host: str,
        port: int,
        source_system: int = 255,
        source_component: int = 0,
        clock=time.monotonic,
    ):
        self.address = (host, port)
        self.source = (source_system, source_component)
        self.clock = clock
        self.port: socket.socket | None = None  # the socket once connected (select() on it)
        self._connecting: socket.socket | None = None
        self._next_try = 0.0
        self._retry_s = RETRY_S
        self._pending = b""
        self.counts = {"connects": 0, "disconnects": 0, "dropped_writes": 0}
        self.mav = self._parser()
        self.service()

    def _parser(self):
        mav = mavlink.MAVLink(None, srcSystem=self.source[0], srcComponent=self.source[1])
        mav.robust_parsing = True
        return mav

    @property
    def connected(self) -> bool:
        """True while a connection is up."""
        return self.port is not None

    def service(self) -> None:
        """Advance the connection: start an attempt when due, finish one in progress."""
        if self.port is not None:
            return
        now = self.clock()
        if self._connecting is None:
            if now < self._next_try:
                return
            self._next_try = now + self._retry_s
            self._retry_s = min(2.0 * self._retry_s, MAX_RETRY_S)
            s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            s.setblocking(False)
            err = s.connect_ex(self.address)
            if err not in (0, errno.EINPROGRESS, errno.EWOULDBLOCK):
                s.close()
                return
            self._connecting = s
        s = self._connecting
        err = s.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR)
        if err != 0:
            s.close()
            self._connecting = None
            return
        try:
            s.getpeername()
        except OSError:  # still in progress
            if now >= self._next_try:  # no answer for RETRY_S: try afresh
                s.close()
                self._connecting = None
            return
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._connecting, self.port = None, s
        self.mav = self._parser()
        self._pending = b""
        self._retry_s = RETRY_S
        self.counts["connects"] += 1

    def _drop(self) -> None:
        with contextlib.suppress(OSError):
            self.port.close()
        self.port = None
        self._pending = b""
        self._next_try = self.clock() + self._retry_s
        self.counts["disconnects"] += 1

    def write(self, data: bytes) -> None:
        """Send ``data`` (whole packets), or drop it while not connected.

        :param data: the bytes.
        """
        self.service()
        if self.port is None:
            self.counts["dropped_writes"] += 1
            return
        if len(self._pending) + len(data) > MAX_PENDING_BYTES:
            self.counts["dropped_writes"] += 1
            data = b""
        buf = self._pending + data
        try:
            n = self.port.send(buf) if buf else 0
        except BlockingIOError:
            n = 0
        except OSError:
            self._drop()
            return
        self._pending = buf[n:]

    def receive(self) -> tuple[list, int]:
        """Every whole packet waiting: ``(messages, malformed)`` (see ``link.mavlink.receive``)."""
        self.service()
        msgs: list = []
        bad = 0
        while self.port is not None:
            try:
                data = self.port.recv(65536)
            except BlockingIOError:
                break
            except OSError:
                self._drop()
                break
            if not data:  # the peer closed it
                self._drop()
                break
            bad += _parse(self.mav, data, msgs)
        if self.port is not None and self._pending:
            self.write(b"")
        return msgs, bad

    def close(self) -> None:
        """Close the connection and any attempt in progress."""
        for s in (self.port, self._connecting):
            if s is not None:
                with contextlib.suppress(OSError):
                    s.close()
        self.port = self._connecting = None

    def __str__(self) -> str:
        return f"tcp:{self.address[0]}:{self.address[1]}"


class _Peer:
    """One connected peer of a ``TcpServer``: its socket, its parser and its unsent bytes."""

    def __init__(self, sock: socket.socket, mav):
        self.sock, self.mav, self.pending = sock, mav, b""


class TcpServer:
    """A non-blocking MAVLink 2 TCP server for any number of peers (module docstring).

    :param host: the address to listen on.
    :param port: the TCP port (0: the OS chooses; ``listening_on`` says which).
    :param source_system: the system id of pymavlink's own encoder (``mav``), 1..255.
    :param source_component: its component id, 0..255.
    :raises OSError: when the port cannot be listened on.
    """

    def __init__(self, host: str, port: int, source_system: int = 255, source_component: int = 0):
        self.source = (source_system, source_component)
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
            s.listen(8)
        except OSError:
            s.close()
            raise
        s.setblocking(False)
        self.port = s  # the listening socket (select() on it: a new peer wakes the loop)
        self.peers: list[_Peer] = []
        self.counts = {"connects": 0, "disconnects": 0, "dropped_writes": 0}
        self.mav = self._parser()

    def _parser(self):
        mav = mavlink.MAVLink(None, srcSystem=self.source[0], srcComponent=self.source[1])
        mav.robust_parsing = True
        return mav

    @property
    def listening_on(self) -> str:
        """``tcpin:HOST:PORT`` with the port listened on."""
        host, port = self.port.getsockname()[:2]
        return f"tcpin:{host}:{port}"

    def _accept(self) -> None:
        while True:
            try:
                sock, _ = self.port.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            sock.setblocking(False)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self.peers.append(_Peer(sock, self._parser()))
            self.counts["connects"] += 1

    def _drop(self, peer: _Peer) -> None:
        with contextlib.suppress(OSError):
            peer.sock.close()
        self.peers.remove(peer)
        self.counts["disconnects"] += 1

    def write(self, data: bytes) -> None:
        """Send ``data`` (whole packets) to every peer; dropped (counted) when there is none
        or a peer is too slow.

        :param data: the bytes.
        """
        self._accept()
        if not self.peers:
            self.counts["dropped_writes"] += 1
        for peer in list(self.peers):
            if len(peer.pending) + len(data) > MAX_PENDING_BYTES:
                self.counts["dropped_writes"] += 1
                buf = peer.pending
            else:
                buf = peer.pending + data
            try:
                n = peer.sock.send(buf) if buf else 0
            except BlockingIOError:
                n = 0
            except OSError:
                self._drop(peer)
                continue
            peer.pending = buf[n:]

    def receive(self) -> tuple[list, int]:
        """Every whole packet waiting from every peer: ``(messages, malformed)``."""
        self._accept()
        msgs: list = []
        bad = 0
        for peer in list(self.peers):
            while True:
                try:
                    data = peer.sock.recv(65536)
                except BlockingIOError:
                    break
                except OSError:
                    self._drop(peer)
                    break
                if not data:  # the peer closed it
                    self._drop(peer)
                    break
                bad += _parse(peer.mav, data, msgs)
        if any(p.pending for p in self.peers):
            self.write(b"")
        return msgs, bad

    def close(self) -> None:
        """Close every peer and the listening socket."""
        for peer in list(self.peers):
            self._drop(peer)
        with contextlib.suppress(OSError):
            self.port.close()

    def __str__(self) -> str:
        return self.listening_on
