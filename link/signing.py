"""MAVLink 2 message signing, as ArduPilot, MAVProxy and pymavlink do it.

A signed MAVLink 2 packet has the incompat flag 0x01 and ends with a 13-byte block: the link
id (1 byte), a timestamp (48 bits, little-endian, in 10 µs units since 2015-01-01 00:00 UTC)
and the first 6 bytes of SHA-256(secret key + the packet up to and including the timestamp).
The key is 32 bytes. Outgoing packets are signed by pymavlink's own encoder
(``MAVLink.signing``, set up here as ``mavutil``'s ``setup_signing`` does, the timestamp kept
at least the host's clock); incoming ones are checked here, before pymavlink decodes them
(``Guard``), in the order of the reference C library (``mavlink_signature_check``): the
signature first, then the timestamp, which must grow on each (link id, system, component)
stream, and a stream first seen may be at most one minute older than the newest time known.
A packet that fails is dropped and counted by reason:

- ``bad_signature``: signed, but not with this key (or altered);
- ``replay``: correctly signed, but its timestamp is not newer than its stream's last;
- ``unsigned`` and ``mavlink1``: only when signing is required (``require``).

Without ``require``, unsigned MAVLink 2 and MAVLink 1 frames are accepted (pymavlink's
``allow_unsigned_callback`` returning True); a frame that carries a signature must still be
right. pymavlink's own check is not used for incoming frames: it records a stream's timestamp
before checking the signature, so one forged frame with a far-future timestamp would make
every genuine frame of that stream look like a replay.
"""

from __future__ import annotations

import hashlib
import hmac
import time
from pathlib import Path

from advisor.formats.tlog import MAGIC_V1, MAGIC_V2, packet_length, packet_msgid

from .errors import LinkError

KEY_LEN = 32
SIGNATURE_BLOCK_LEN = 13
IFLAG_SIGNED = 0x01
#: 2015-01-01 00:00 UTC, unix s: the signing timestamps' epoch.
SIGNING_EPOCH_S = 1420070400
#: A new stream's first timestamp may lag the newest time known by this much (1 min, 10 µs).
NEW_STREAM_SLACK = 6000 * 1000
#: The reasons a frame is rejected, in the order the summary lists them.
REASONS = ("unsigned", "bad_signature", "mavlink1", "replay")


class SigningError(LinkError):
    """A signing key that cannot be used (missing file, wrong size)."""


def read_key(path: str | Path) -> bytes:
    """A signing key from a file holding exactly 32 raw bytes.

    :param path: the key file.
    :returns: the key.
    :raises SigningError: when the file cannot be read or is not 32 bytes long.
    """
    p = Path(path)
    try:
        key = p.read_bytes()
    except OSError as e:
        raise SigningError(f"signing key {p}: cannot read: {e.strerror or e}") from None
    if len(key) != KEY_LEN:
        raise SigningError(
            f"signing key {p}: {len(key)} bytes; a MAVLink signing key is exactly {KEY_LEN}"
        )
    return key


def now_stamp(now_s: float | None = None) -> int:
    """A signing timestamp (10 µs units since 2015-01-01) of unix time ``now_s``.

    :param now_s: unix time, s (None: the host's clock now).
    """
    t = time.time() if now_s is None else now_s
    return int(max(t - SIGNING_EPOCH_S, 0.0) * 100_000)


def sign_outgoing(mav, key: bytes, link_id: int = 0) -> None:
    """Make a pymavlink encoder (``MAVLink`` object) sign everything it packs, as
    ``mavutil``'s ``setup_signing(key, sign_outgoing=True, link_id=…)`` does.

    :param mav: the encoder (e.g. ``Identity.mav``).
    :param key: the 32-byte secret key.
    :param link_id: the link id written into each signature (0..255).
    """
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.link_id = link_id
    mav.signing.timestamp = max(mav.signing.timestamp, now_stamp())


def signature(key: bytes, packet: bytes) -> bytes:
    """The 6-byte signature of a signed packet (over everything before the signature).

    :param key: the secret key.
    :param packet: the whole signed packet.
    """
    return hashlib.sha256(key + packet[:-6]).digest()[:6]


class Guard:
    """Checks incoming packets against a key: ``screen`` a datagram, or ``accepts`` a packet.

    :param key: the 32-byte secret key.
    :param require: reject unsigned MAVLink 2 and all MAVLink 1 frames too.
    :param exempt: message ids accepted unsigned even when ``require`` (ArduPilot accepts
        RADIO_STATUS so; a simulator its lockstep TIMESYNC), checked only if signed.
    """

    def __init__(self, key: bytes, *, require: bool = False, exempt: frozenset[int] = frozenset()):
        if len(key) != KEY_LEN:
            raise SigningError(f"a MAVLink signing key is {KEY_LEN} bytes, got {len(key)}")
        self.key = key
        self.require = require
        self.exempt = exempt
        self.rejected = dict.fromkeys(REASONS, 0)
        self.accepted_signed = 0
        self.streams: dict[tuple[int, int, int], int] = {}  # (link, sys, comp) → timestamp
        self.newest = now_stamp()

    def check(self, packet: bytes) -> str | None:
        """Why ``packet`` (one whole MAVLink packet) is rejected, or None when it is accepted
        (a good signature also advances its stream's timestamp).

        :param packet: the packet's bytes.
        """
        if packet[0] == MAGIC_V1:
            return "mavlink1" if self.require and _msgid(packet) not in self.exempt else None
        if not packet[2] & IFLAG_SIGNED:
            return "unsigned" if self.require and _msgid(packet) not in self.exempt else None
        if not hmac.compare_digest(signature(self.key, packet), packet[-6:]):
            return "bad_signature"
        link_id = packet[-13]
        stamp = int.from_bytes(packet[-12:-6], "little")
        stream = (link_id, packet[5], packet[6])
        last = self.streams.get(stream)
        if last is not None:
            if stamp <= last:
                return "replay"
        elif stamp + NEW_STREAM_SLACK < max(self.newest, now_stamp()):
            return "replay"
        self.streams[stream] = stamp
        self.newest = max(self.newest, stamp)
        self.accepted_signed += 1
        return None

    def accepts(self, packet: bytes) -> bool:
        """True when ``packet`` passes (``check``); a rejection is counted by its reason.

        :param packet: one whole MAVLink packet.
        """
        why = self.check(packet)
        if why is None:
            return True
        self.rejected[why] += 1
        return False

    def screen(self, data: bytes) -> tuple[bytes, bool]:
        """The packets of one datagram that pass, and whether any bytes in it were not a
        packet at all (malformed: skipped to the next magic byte, never passed on, so that
        nothing unchecked reaches the decoder).

        :param data: the datagram.
        :returns: (the accepted packets concatenated, malformed).
        """
        out = bytearray()
        broken = False
        i, n = 0, len(data)
        while i < n:
            if data[i] not in (MAGIC_V1, MAGIC_V2):
                broken = True
                i += 1
                continue
            size = packet_length(data, i)
            if size is None or i + size > n:
                broken = True
                i += 1
                continue
            packet = bytes(data[i : i + size])
            if self.accepts(packet):
                out += packet
            i += size
        return bytes(out), broken


def _msgid(packet: bytes) -> int | None:
    """The message id in a MAVLink 1 or 2 header."""
    return packet_msgid(packet)
