"""The simulator's telemetry packed without pymavlink's message objects (issue 14: the streams
are most of what it sends, two vehicles at 50 Hz each, and pymavlink's ``pack`` computes the
X.25 checksum byte by byte in Python).

``Frame(cls).pack(identity, *args)`` makes the same bytes as ``identity.pack(cls(*args))`` on an
unsigned link (``tests/test_sim_emission.py`` compares them): the payload in wire order, its
trailing zeros cut (MAVLink 2 keeps at least one byte), the header, the checksum
(CRC-16/MCRF4XX over header and payload and the message's CRC_EXTRA, computed by
``binascii.crc_hqx``, the same polynomial unreflected, on bit-reversed bytes) and the
identity's next sequence number on its one link. A signing identity goes through pymavlink
(the signature and its timestamp).
"""

from __future__ import annotations

import binascii
import inspect
import operator
import struct

from link.mavlink import Identity, mavlink

_REV8 = bytes(int(f"{i:08b}"[::-1], 2) for i in range(256))  # each byte's bits reversed
_HEADER = struct.Struct("<BBBBBBBHB")  # MAVLink 2: magic, len, flags ×2, seq, sys, comp, id


def _x25(data: bytes) -> int:
    """MAVLink's X.25 checksum (CRC-16/MCRF4XX, pymavlink's ``x25crc``) of ``data``."""
    c = binascii.crc_hqx(data.translate(_REV8), 0xFFFF)
    return (_REV8[c & 0xFF] << 8) | _REV8[c >> 8]


class Frame:
    """How one message class goes on the wire (``cls``: a pymavlink message class)."""

    def __init__(self, cls) -> None:
        self.cls = cls
        params = list(inspect.signature(cls.__init__).parameters.values())[1:]
        self.defaults = tuple(p.default for p in params)  # extension fields: their defaults
        order = [cls.fieldnames.index(f) for f in cls.ordered_fieldnames]
        # the constructor's order → the wire's, a tuple (itemgetter of one index is not)
        self.wire = operator.itemgetter(*order) if len(order) > 1 else lambda a: (a[order[0]],)
        self.n = len(order)
        self.struct = cls.unpacker
        self.extra = bytes([cls.crc_extra])
        self.msgid = cls.id

    def pack(self, identity: Identity, *args) -> bytes:
        """The packet of the message ``cls(*args)`` (``args``: its fields in the constructor's
        order, extensions defaulted) from ``identity`` with its one link's next sequence number
        (``Identity``'s own counter, which it advances): ``identity.pack(cls(*args))``."""
        mav = identity.mav
        if mav.signing.sign_outgoing:
            return identity.pack(self.cls(*args))
        if len(args) < self.n:
            args = args + self.defaults[len(args) :]
        payload = self.struct.pack(*self.wire(args)).rstrip(b"\0") or b"\0"
        seq = mav.seq = identity.next_seq()
        mid = self.msgid
        head = _HEADER.pack(
            253, len(payload), 0, 0, seq, mav.srcSystem, mav.srcComponent, mid & 0xFFFF, mid >> 16
        )
        body = head + payload
        return body + _x25(body[1:] + self.extra).to_bytes(2, "little")


HEARTBEAT = Frame(mavlink.MAVLink_heartbeat_message)
GLOBAL_POSITION_INT = Frame(mavlink.MAVLink_global_position_int_message)
ATTITUDE = Frame(mavlink.MAVLink_attitude_message)
VFR_HUD = Frame(mavlink.MAVLink_vfr_hud_message)
SYSTEM_TIME = Frame(mavlink.MAVLink_system_time_message)
EXTENDED_SYS_STATE = Frame(mavlink.MAVLink_extended_sys_state_message)
SYS_STATUS = Frame(mavlink.MAVLink_sys_status_message)
