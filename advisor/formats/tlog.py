"""Telemetry logs (tlog): the byte-level framing, pure Python (no pymavlink).

A tlog is a sequence of records ``[uint64 big-endian unix time, µs][one MAVLink packet]``, the
format MAVProxy, Mission Planner, QGroundControl and this project write. A packet's length is
read from its header: MAVLink 1 (magic 0xFE) is 6 header bytes + payload + 2 CRC bytes,
MAVLink 2 (magic 0xFD) 10 + payload + 2, plus a 13-byte signature when incompat_flags has the
signed bit 0x01 (any other incompat bit makes the packet invalid, as the MAVLink spec says).

Real logs are not always clean (the two MAVProxy logs in the project's test data hold records
shorter than their headers claim and stray bytes between records): garbage may sit between
records, a file may end mid-packet. A record is taken outright when what follows it is the end
of the file or another record whose timestamp is within ``MAX_GAP_S`` of its own. Otherwise
it is read as cut short if a record near it in time starts inside it (reading resumes there),
else taken as it is if its own time is near the previous record's. Anything else is garbage:
the reader moves on to the next candidate magic byte whose record is near the previous one in
time or followed by a neighbour. Each test is O(1), so the work per byte is bounded and bad
input never hangs it or raises. The CRC is not checked here (it needs each message's
CRC_EXTRA): decoding, and so rejecting what survives framing but is damaged, is ``link``'s.
"""

from __future__ import annotations

import contextlib
import math
import mmap
import struct
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import BinaryIO, NamedTuple

from ..errors import FormatError

STAMP = struct.Struct(">Q")
STAMP_LEN = STAMP.size  # 8
MAGIC_V1 = 0xFE
MAGIC_V2 = 0xFD
HEADER_LEN_V1 = 6
HEADER_LEN_V2 = 10
CRC_LEN = 2
SIGNATURE_LEN = 13
IFLAG_SIGNED = 0x01
#: Two consecutive records' timestamps further apart than this are not taken as neighbours
#: (pymavlink's tlog reader uses the same three days).
MAX_GAP_S = 3 * 24 * 3600.0
_MAX_GAP_US = int(MAX_GAP_S * 1e6)


class TlogRecord(NamedTuple):
    """One record: ``time_s`` (unix time, s, as logged) and ``packet`` (one MAVLink packet)."""

    time_s: float
    packet: bytes


def packet_length(buf, i: int) -> int | None:
    """The length in bytes of the MAVLink packet whose header starts at ``buf[i]``.

    :param buf: bytes-like data.
    :param i: the index of the packet's magic byte.
    :returns: header + payload + CRC (+ signature) length, or None when ``buf[i]`` is no
        magic byte, the header is cut off, or a MAVLink 2 header has unknown incompat flags.
    """
    n = len(buf)
    if i >= n:
        return None
    magic = buf[i]
    if magic == MAGIC_V1:
        if i + HEADER_LEN_V1 > n:
            return None
        return HEADER_LEN_V1 + buf[i + 1] + CRC_LEN
    if magic == MAGIC_V2:
        if i + HEADER_LEN_V2 > n:
            return None
        flags = buf[i + 2]
        if flags & ~IFLAG_SIGNED:
            return None
        sig = SIGNATURE_LEN if flags & IFLAG_SIGNED else 0
        return HEADER_LEN_V2 + buf[i + 1] + CRC_LEN + sig
    return None


def packet_msgid(packet: bytes) -> int | None:
    """The message id in a MAVLink 1 or 2 packet's header, or None if it has no valid header.

    :param packet: one packet, starting with its magic byte.
    :returns: the message id (0..255 for MAVLink 1, 0..2**24-1 for MAVLink 2).
    """
    if packet_length(packet, 0) is None:
        return None
    if packet[0] == MAGIC_V1:
        return packet[5]
    return packet[7] | packet[8] << 8 | packet[9] << 16


class TlogWriter:
    """Appends records to a binary file.

    :param f: a file opened for binary writing.
    """

    def __init__(self, f: BinaryIO):
        self.f = f

    def write(self, time_s: float, packet: bytes) -> None:
        """Write one record, in one ``write`` call.

        :param time_s: unix time of the packet, s (stored as whole µs, truncated).
        :param packet: one MAVLink packet.
        :raises ValueError: for a negative or non-finite time.
        """
        if not (math.isfinite(time_s) and time_s >= 0):
            raise FormatError(f"tlog record time must be a finite time >= 0 s, got {time_s!r}")
        self.f.write(STAMP.pack(int(time_s * 1e6)) + bytes(packet))


class TlogReader:
    """The records of a tlog held in ``data`` (bytes, or a memory map of the file).

    Iterate it for ``TlogRecord`` s in file order. While and after iterating, ``offset`` is
    the number of bytes consumed, ``records`` the records yielded, ``skipped_bytes`` the
    bytes that belonged to no accepted record (garbage, truncated records, a cut-off tail).

    :param data: the file's bytes.
    """

    def __init__(self, data):
        self.data = data
        self.size = len(data)
        self.offset = 0
        self.records = 0
        self.skipped_bytes = 0

    # --- record tests: each is O(1) -----------------------------------------------------

    def _record_len(self, p: int) -> int | None:
        """Length of a complete record (stamp + packet) starting at ``p``, or None."""
        n = packet_length(self.data, p + STAMP_LEN)
        if n is None or p + STAMP_LEN + n > self.size:
            return None
        return STAMP_LEN + n

    def _stamp_us(self, p: int) -> int:
        return STAMP.unpack_from(self.data, p)[0]

    def _near(self, p: int, ref_us: int) -> bool:
        """A complete record at ``p`` whose timestamp is within MAX_GAP_S of ``ref_us``."""
        return self._record_len(p) is not None and abs(self._stamp_us(p) - ref_us) <= _MAX_GAP_US

    def _confirmed(self, p: int, length: int) -> bool:
        """The record at ``p`` is followed by the end of the file or a neighbouring record."""
        end = p + length
        return end == self.size or self._near(end, self._stamp_us(p))

    def _chained(self, p: int) -> bool:
        """A complete record at ``p`` followed by a complete record near it in time."""
        length = self._record_len(p)
        return length is not None and self._near(p + length, self._stamp_us(p))

    # --- searching ----------------------------------------------------------------------

    def _candidates(self, start: int, stop: int) -> Iterator[int]:
        """Record starts ``p`` in [start, stop) whose packet begins with a magic byte."""
        data = self.data
        i1 = data.find(b"\xfe", start + STAMP_LEN, stop + STAMP_LEN)
        i2 = data.find(b"\xfd", start + STAMP_LEN, stop + STAMP_LEN)
        while i1 >= 0 or i2 >= 0:
            if i2 < 0 or 0 <= i1 < i2:
                yield i1 - STAMP_LEN
                i1 = data.find(b"\xfe", i1 + 1, stop + STAMP_LEN)
            else:
                yield i2 - STAMP_LEN
                i2 = data.find(b"\xfd", i2 + 1, stop + STAMP_LEN)

    def _start_inside(self, p: int, length: int, ref_us: int) -> int | None:
        """The first complete record inside the record at ``p`` whose time is near ``ref_us``."""
        for q in self._candidates(p + 1, p + length):
            if self._near(q, ref_us):
                return q
        return None

    def _resync(self, p: int, last_us: int | None) -> int:
        """From garbage at ``p``: the next record start near ``last_us`` or chained to the next
        record, else the end of the data."""
        for q in self._candidates(p + 1, self.size):
            if (last_us is not None and self._near(q, last_us)) or self._chained(q):
                return q
        return self.size

    def _step(self, p: int, last_us: int | None) -> tuple[bool, int]:
        """At ``p``: ``(True, length)`` when the record there is taken, else ``(False, the
        next position to try)``. A record not followed by a neighbour is cut short when a
        record near in time starts inside it, and is otherwise taken if its own time is near
        the previous record's; anything else is garbage, skipped up to the next record."""
        length = self._record_len(p)
        if length is not None and self._confirmed(p, length):
            return True, length
        if length is not None:
            plausible = last_us is None or self._near(p, last_us)
            ref_us = self._stamp_us(p) if plausible or last_us is None else last_us
            inside = self._start_inside(p, length, ref_us)
            if inside is not None:
                return False, inside
            if plausible:
                return True, length
        return False, self._resync(p, last_us)

    def __iter__(self) -> Iterator[TlogRecord]:
        p = 0
        last_us: int | None = None
        while p < self.size:
            taken, n = self._step(p, last_us)
            if not taken:
                self.skipped_bytes += n - p
                p = n
                continue
            last_us = self._stamp_us(p)
            packet = bytes(self.data[p + STAMP_LEN : p + n])
            p += n
            self.offset = p
            self.records += 1
            yield TlogRecord(last_us * 1e-6, packet)
        self.offset = self.size


#: A record whose timestamp is further than this (s) from both neighbours, while the two
#: neighbours are this close to each other, has a damaged timestamp (``drop_misstamped``).
MISSTAMP_S = 5.0


def drop_misstamped(
    records: Iterator[TlogRecord], on_drop: Callable[[TlogRecord], None] | None = None
) -> Iterator[TlogRecord]:
    """``records`` without those whose timestamp is an outlier: further than ``MISSTAMP_S``
    from both the record kept before it and the record after it, where the record kept before
    agrees within it with one of the next two (the log goes on around it). A stamp is not
    covered by the packet's CRC, so a damaged one frames and decodes: one flipped high bit put
    a message hours or years away from its neighbours, and a replay cycled every 0.1 s through
    the invented time (1218 -> 4536 cycles for 1 % of a real log's stamps). Two damaged
    stamps in a row go too (each is far from the other). Logs that reorder records
    (MAVProxy's, by tens of seconds) move runs of records, which agree among themselves; a
    sparse log (records seconds apart) has no context to judge by and is kept whole, as are
    the first and the last two records.

    :param records: records in file order.
    :param on_drop: called with each record dropped (e.g. to count it).
    :returns: the records kept, in file order.
    """

    def near(a: TlogRecord, b: TlogRecord | None) -> bool:
        return b is not None and abs(a.time_s - b.time_s) <= MISSTAMP_S

    prev: TlogRecord | None = None
    window: list[TlogRecord] = []  # the record judged, then the next two

    def judge() -> TlogRecord | None:
        cur, nxt1 = window[0], window[1]
        nxt2 = window[2] if len(window) > 2 else None
        around = prev is not None and (near(prev, nxt1) or near(prev, nxt2))
        if around and not near(cur, prev) and not near(cur, nxt1):
            if on_drop is not None:
                on_drop(cur)
            return None
        return cur

    for rec in records:
        window.append(rec)
        if len(window) == 3:
            kept = judge()
            window.pop(0)
            if kept is not None:
                prev = kept
                yield kept
    yield from window


@contextlib.contextmanager
def open_tlog(path: str | Path) -> Iterator[TlogReader]:
    """A ``TlogReader`` over the file at ``path``, memory-mapped while the ``with`` lasts.

    :param path: the tlog file.
    :returns: (as a context manager) the reader; iterate it for ``TlogRecord`` (time_s, packet).
    :raises OSError: when the file cannot be opened.
    """
    with open(path, "rb") as f:
        if f.seek(0, 2) == 0:
            yield TlogReader(b"")
            return
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            yield TlogReader(mm)


def read_tlog(data: bytes) -> list[TlogRecord]:
    """All records of a tlog held in memory.

    :param data: the file's bytes.
    :returns: the records, in file order.
    """
    return list(TlogReader(data))
