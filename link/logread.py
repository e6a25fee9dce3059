"""Reading a tlog as MAVLink messages: ``advisor.formats.tlog`` frames, pymavlink decodes.

Each record's packet is decoded on its own (one ``MAVLink(None)`` parser, no stream state
carried between records), so a damaged record can never swallow the ones after it. Packets
that do not decode (bad CRC, a message this dialect does not know the CRC of) are counted,
not raised; a record whose timestamp is damaged (an outlier alone among its neighbours) is
dropped and counted.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from dataclasses import dataclass
from pathlib import Path

from advisor.formats.tlog import drop_misstamped, open_tlog, packet_msgid

from .announce import is_lockstep_marker
from .mavlink import mavlink
from .modes import kind_of

_HEARTBEAT = mavlink.MAVLINK_MSG_ID_HEARTBEAT
_TIMESYNC = mavlink.MAVLINK_MSG_ID_TIMESYNC
_NAMED_VALUE_INT = mavlink.MAVLINK_MSG_ID_NAMED_VALUE_INT


@dataclass
class LogEntry:
    """One decoded message of a log.

    :param time_s: the record's unix time, s, as logged.
    :param sysid: the sending system id.
    :param kind: the message type name, e.g. "GLOBAL_POSITION_INT".
    :param msg: the pymavlink message (fields in MAVLink's units).
    """

    time_s: float
    sysid: int
    kind: str
    msg: object


@dataclass
class LogCounts:
    """What a pass over a log met: ``packets`` framed (decoded or not), ``undecodable``
    packets among them, ``misstamped`` records among them dropped for a damaged timestamp
    (``advisor.formats.tlog.drop_misstamped``), and ``skipped_bytes`` that belonged to no
    record."""

    packets: int = 0
    undecodable: int = 0
    skipped_bytes: int = 0
    misstamped: int = 0


class TlogMessages:
    """Iterate a tlog's messages as ``LogEntry`` in file order.

    :param path: the tlog file.
    :param msgids: when given, only packets with these message ids are decoded and yielded
        (the others are still counted in ``counts.packets``).
    """

    def __init__(self, path: str | Path, msgids: Collection[int] | None = None):
        self.path = Path(path)
        self.msgids = None if msgids is None else frozenset(msgids)
        self.counts = LogCounts()
        self.fraction = 0.0  # of the file read so far, 0..1
        # the earliest and latest record time (unix s): records are not always in time order
        # (MAVProxy writes several links' traffic as it comes, seconds apart)
        self.first_s: float | None = None
        self.last_s: float | None = None

    def __iter__(self) -> Iterator[LogEntry]:
        mav = mavlink.MAVLink(None)
        c = self.counts

        def dropped(_record) -> None:
            c.packets += 1  # framed, though not yielded
            c.misstamped += 1

        with open_tlog(self.path) as reader:
            size = max(reader.size, 1)
            for time_s, packet in drop_misstamped(iter(reader), dropped):
                c.packets += 1
                if self.first_s is None or time_s < self.first_s:
                    self.first_s = time_s
                if self.last_s is None or time_s > self.last_s:
                    self.last_s = time_s
                c.skipped_bytes = reader.skipped_bytes
                self.fraction = reader.offset / size
                if self.msgids is not None and packet_msgid(packet) not in self.msgids:
                    continue
                try:
                    msg = mav.decode(bytearray(packet))
                except mavlink.MAVError:
                    c.undecodable += 1
                    continue
                yield LogEntry(time_s, msg.get_srcSystem(), msg.get_type(), msg)
            c.skipped_bytes = reader.skipped_bytes
            self.fraction = 1.0


def vehicles_in(
    path: str | Path, *, exclude: Collection[int] = (), limit: int = 20000, want: int = 2
) -> dict[int, str]:
    """The systems of a log that are vehicles, with their airframe kind (a first pass).

    A vehicle is a system whose HEARTBEAT names a real autopilot (not MAV_AUTOPILOT_INVALID,
    which a ground station or companion sends); its kind is "fixed_wing" for MAV_TYPE_FIXED_WING
    and "multirotor" for anything else.

    :param path: the tlog file.
    :param exclude: system ids never taken as vehicles (the advisor's own).
    :param limit: the most HEARTBEATs to read.
    :param want: stop once this many vehicles are found.
    :returns: system id → kind, in the order first heard.
    """
    found: dict[int, str] = {}
    for i, e in enumerate(TlogMessages(path, msgids={_HEARTBEAT})):
        if i >= limit:
            break
        if e.msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID and e.sysid not in exclude:
            found.setdefault(e.sysid, kind_of(e.msg.type == mavlink.MAV_TYPE_FIXED_WING))
        if len(found) >= want:
            break
    return found


@dataclass
class LogSurvey:
    """A first pass over a whole log (HEARTBEAT, TIMESYNC and NAMED_VALUE_INT only).

    :param vehicles: system id → airframe kind of every vehicle (see ``vehicles_in``), in the
        order first heard.
    :param start_s: the earliest record's time (unix s), None for an empty log.
    :param end_s: the latest record's time (unix s).
    :param lockstep_markers: lockstep markers (``link.announce.lockstep_marker``) from
        ``own_sysid``: this project's advisor sends one at the first tick of a lockstep run.
        (Logs older than the marker were told by TIMESYNC answers with ``tc1 == ts1``; that
        rule is gone: it cannot tell a lockstep run from any answerer that echoes the clock.)
    :param requests: TIMESYNC requests (``tc1 == 0``) from the vehicles.
    """

    vehicles: dict[int, str]
    start_s: float | None
    end_s: float | None
    lockstep_markers: int
    requests: int

    @property
    def duration_s(self) -> float:
        """From the earliest record to the latest, s (0 for an empty log)."""
        if self.start_s is None or self.end_s is None:
            return 0.0
        return self.end_s - self.start_s


def survey(path: str | Path, *, own_sysid: int) -> LogSurvey:
    """The vehicles, the time span and the lockstep markers of the tlog at ``path``.

    :param path: the tlog file.
    :param own_sysid: the advisor's system id (never a vehicle; its lockstep markers counted).
    :returns: the ``LogSurvey``.
    """
    log = TlogMessages(path, msgids={_HEARTBEAT, _TIMESYNC, _NAMED_VALUE_INT})
    found: dict[int, str] = {}
    markers = requests = 0
    for e in log:
        m = e.msg
        if e.kind == "HEARTBEAT":
            if m.autopilot != mavlink.MAV_AUTOPILOT_INVALID and e.sysid != own_sysid:
                found.setdefault(e.sysid, kind_of(m.type == mavlink.MAV_TYPE_FIXED_WING))
        elif e.kind == "NAMED_VALUE_INT":
            markers += e.sysid == own_sysid and is_lockstep_marker(m)
        elif m.tc1 == 0:
            requests += e.sysid != own_sysid
    return LogSurvey(found, log.first_s, log.last_s, markers, requests)


def statustext(msg) -> str | None:
    """A STATUSTEXT's text, or None for any other message.

    :param msg: a decoded pymavlink message.
    :returns: the text (as pymavlink decodes it).
    """
    return msg.text if msg.get_type() == "STATUSTEXT" else None


#: Message types that carry one vehicle's half of a strategy (what the advisor commands).
COMMAND_KINDS = frozenset({"SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_LOCAL_NED"})

#: The message ids an advisor replay reads (telemetry, clocks, ticks, the advisor's own).
REPLAY_MSGIDS = frozenset(
    getattr(mavlink, f"MAVLINK_MSG_ID_{k}")
    for k in (
        "HEARTBEAT",
        "SYSTEM_TIME",
        "GLOBAL_POSITION_INT",
        "ATTITUDE",
        "GPS_RAW_INT",
        "TIMESYNC",
        "STATUSTEXT",
        *sorted(COMMAND_KINDS),
    )
)


def in_time_order(path: str | Path) -> tuple[list[LogEntry], LogCounts]:
    """The replay's messages (``REPLAY_MSGIDS``) of the tlog at ``path``, sorted by their
    record time (stable: file order among equal times), and the pass's counts.

    :param path: the tlog file.
    :returns: (entries, counts).
    """
    log = TlogMessages(path, msgids=REPLAY_MSGIDS)
    entries = sorted(log, key=lambda e: e.time_s)
    return entries, log.counts
