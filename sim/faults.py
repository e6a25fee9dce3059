"""Seeded faults on one vehicle's downlink: loss, latency, reordering, dropout, GPS noise.

    --faults "loss=0.3,latency=0.3,2.dropout=20:5,gps=2,reorder=0.05"

A key applies to every vehicle, or to one when prefixed by its system id (``2.dropout``).
``dropout=START:DURATION`` silences the vehicle's telemetry over that span of simulator time;
``garbage=P`` sends a malformed datagram with probability P per telemetry message. Faults act
on what the vehicle sends (telemetry, acknowledgements); the lockstep clock is exempt.

Not of the link but of the vehicle: ``clock=S`` puts its SYSTEM_TIME S seconds off real time
(negative: behind, as ArduPlane SITL's ran ~3 s behind its host); ``mode=NAME`` starts it in
that mode of its kind (``MANUAL``, ``STABILIZE``…: a pilot's mode); ``disarmed=1`` has it
disarmed (HEARTBEAT without MAV_MODE_FLAG_SAFETY_ARMED); ``no_timesync`` has it leave
TIMESYNC requests unanswered (an autopilot or a router that does not answer them);
``loop_rate=HZ`` is its SCHED_LOOP_RATE (50 by default, ArduPlane's: a stream faster than 0.8 ×
it is denied, so 50 Hz telemetry needs ``loop_rate=100``).

A partner that does not comply (the vehicle's faults too; a flag is ``KEY=1``, ``KEY=0`` or
the bare ``KEY``, e.g. ``2.no_turn``):

- ``refuse_guided``: a mode change to GUIDED (MAV_CMD_DO_SET_MODE in a COMMAND_LONG, or
  SET_MODE) is answered with COMMAND_ACK MAV_RESULT_DENIED and the vehicle stays in its mode
  (AUTO: it flies on along its mission). Other mode changes are taken as usual. (ArduPilot
  answers a mode it cannot enter with MAV_RESULT_FAILED; DENIED is this fault's: a vehicle
  that will not be commanded.)
- ``no_turn``: GUIDED is accepted (ACK ACCEPTED, HEARTBEAT in GUIDED) but its targets are
  ignored: it flies straight on at the course and speed it has, wings level or at zero yaw
  rate (not the loiter or the stop of a real GUIDED without a target), whatever arrives.
- ``wrong_way``: GUIDED is accepted and every target flown mirrored: a fixed wing's roll
  from SET_ATTITUDE_TARGET negated (a right bank flown as the same left one); a multirotor's
  SET_POSITION_TARGET_LOCAL_NED velocity and feed-forward acceleration reflected about its
  ground course when the command sequence started (the first target with none in force, or
  one after a gap of ``sim.compliance.MIRROR_GAP_S``) and its yaw rate negated, so that its
  path turns the other way at the commanded rate.

``no_turn`` and ``wrong_way`` together on one vehicle are an error.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, replace

import numpy as np

from .errors import FaultSpecError


@dataclass(frozen=True)
class FaultSpec:
    """The faults on one vehicle's downlink: probabilities per datagram (``loss``,
    ``reorder``, ``garbage``), added latency (s), a dropout span (start s, duration s) of
    simulator time, GPS noise (m, standard deviation per horizontal axis)."""

    loss: float = 0.0
    latency_s: float = 0.0
    reorder: float = 0.0
    dropout: tuple[float, float] | None = None
    gps_sigma_m: float = 0.0
    garbage: float = 0.0
    clock_s: float = 0.0  # SYSTEM_TIME's error, s (negative: behind real time)
    mode: str | None = None  # the mode it starts in (a name of its kind's table), or AUTO
    disarmed: bool = False
    no_timesync: bool = False  # TIMESYNC requests left unanswered
    loop_rate_hz: int | None = None  # SCHED_LOOP_RATE, Hz (None: the vehicle's default)
    refuse_guided: bool = False  # GUIDED denied (COMMAND_ACK DENIED), stays in its mode
    no_turn: bool = False  # GUIDED accepted, targets ignored: straight on
    wrong_way: bool = False  # GUIDED accepted, targets flown mirrored (the other turn)


_KEYS = {
    "loss": "loss",
    "latency": "latency_s",
    "reorder": "reorder",
    "dropout": "dropout",
    "gps": "gps_sigma_m",
    "garbage": "garbage",
    "clock": "clock_s",
    "mode": "mode",
    "disarmed": "disarmed",
    "no_timesync": "no_timesync",
    "loop_rate": "loop_rate_hz",
    "refuse_guided": "refuse_guided",
    "no_turn": "no_turn",
    "wrong_way": "wrong_way",
}
#: The keys that are flags (0 or 1; the bare key is 1).
_FLAGS = frozenset({"disarmed", "no_timesync", "refuse_guided", "no_turn", "wrong_way"})


def parse_faults(text: str | None, sysids: list[int]) -> dict[int, FaultSpec]:
    """Per-vehicle fault specs from the ``--faults`` string.

    ``text``: the comma-separated ``KEY=VALUE`` items (module docstring; probabilities in
    [0, 1], latency in s, dropout ``START:DURATION`` in s of simulator time, gps in m, clock in
    s (either sign), loop_rate an integer in Hz (1–2000), mode a mode name, the flags
    disarmed, no_timesync, refuse_guided, no_turn and wrong_way 0 or 1 or bare), or
    ``None``/empty for no faults. ``sysids``: the system ids of the simulated vehicles; an
    unprefixed key applies to all of them, a prefixed one only to that id. Returns a
    ``FaultSpec`` for every id in ``sysids``. Raises ``FaultSpecError`` for a malformed item,
    an unknown key or system id, a value out of range, or ``no_turn`` with ``wrong_way`` on
    one vehicle."""
    specs = {s: FaultSpec() for s in sysids}
    if not text:
        return specs
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if "=" not in item and item.rsplit(".", 1)[-1] in _FLAGS:
            item += "=1"  # a bare flag: set
        if "=" not in item:
            raise FaultSpecError(f"fault {item!r}: expected KEY=VALUE")
        key, value = (p.strip() for p in item.split("=", 1))
        targets = sysids
        if "." in key:
            sid, key = key.split(".", 1)
            try:
                targets = [int(sid)]
            except ValueError:
                raise FaultSpecError(f"fault {item!r}: {sid!r} is not a system id") from None
            if targets[0] not in specs:
                raise FaultSpecError(f"fault {item!r}: no vehicle with system id {sid}")
        if key not in _KEYS:
            raise FaultSpecError(f"fault {item!r}: unknown key (known: {', '.join(_KEYS)})")
        try:
            parsed = _value(key, value)
        except ValueError:
            raise FaultSpecError(f"fault {item!r}: bad value {value!r}") from None
        for t in targets:
            specs[t] = replace(specs[t], **{_KEYS[key]: parsed})
    for sid, sp in specs.items():
        if sp.no_turn and sp.wrong_way:
            raise FaultSpecError(
                f"faults no_turn and wrong_way on vehicle {sid}: it cannot both ignore its "
                "commands and fly them mirrored"
            )
    return specs


def _value(key: str, value: str) -> object:
    """The value of fault ``key`` from its text ``value`` (``parse_faults``'s ranges).

    :param key: a known key, without a system id prefix.
    :param value: its text.
    :raises ValueError: for a malformed value or one out of range.
    """
    if key == "mode":
        if not value.upper().isidentifier():
            raise ValueError
        return value.upper()
    if key in _FLAGS:
        if value not in ("0", "1"):
            raise ValueError
        return value == "1"
    if key == "loop_rate":
        rate = int(value)
        if not 1 <= rate <= 2000:
            raise ValueError
        return rate
    if key == "clock":
        clock = float(value)
        if not (math.isfinite(clock) and abs(clock) <= 1e7):
            raise ValueError
        return clock
    if key == "dropout":
        a, b = (float(v) for v in value.split(":"))
        if not (a >= 0 and b > 0):
            raise ValueError
        return (a, b)
    x = float(value)
    lim = 1.0 if key in ("loss", "reorder", "garbage") else 1e4
    if not (math.isfinite(x) and 0.0 <= x <= lim):
        raise ValueError
    return x


class FaultyDownlink:
    """Datagrams from one vehicle pass through here on their way out (faults seeded by
    ``seed``); ``counts`` tallies what happened to them.

    Three generators, so that what the advisor does cannot shift the draws of the flight:
    ``rng`` for the telemetry streams (one draw sequence per simulated instant, whatever
    happens), ``reply_rng`` for the replies to what the advisor sends (how many requests it
    repeats depends on its wall-clock timeouts, so on the machine's load) and ``noise_rng``
    for the GPS error."""

    def __init__(self, spec: FaultSpec, seed: int):
        self.spec = spec
        self.rng = np.random.default_rng(seed)
        self.reply_rng = np.random.default_rng([seed, 1])
        self.noise_rng = np.random.default_rng([seed, 2])
        self._queue: list[tuple[float, int, bytes]] = []
        self._n = 0
        self.counts = {"sent": 0, "lost": 0, "silenced": 0, "garbage": 0, "reordered": 0}

    def gps_noise(self) -> tuple[float, float]:
        """One draw of the GPS position error (north m, east m)."""
        s = self.spec.gps_sigma_m
        rng = self.noise_rng
        return (0.0, 0.0) if s <= 0 else (rng.normal(0, s), rng.normal(0, s))

    def silent(self, now_s: float) -> bool:
        """True while the dropout silences the vehicle at simulator time ``now_s`` (s)."""
        d = self.spec.dropout
        return d is not None and d[0] <= now_s < d[0] + d[1]

    def submit(self, now_s: float, data: bytes, reply: bool = False) -> None:
        """Queue datagram ``data`` sent at ``now_s`` (s), or drop it (dropout, loss); ``reply``:
        an answer to the advisor (its faults drawn from ``reply_rng``)."""
        sp = self.spec
        rng = self.reply_rng if reply else self.rng
        if self.silent(now_s):
            self.counts["silenced"] += 1
            return
        if sp.loss > 0 and rng.random() < sp.loss:
            self.counts["lost"] += 1
            return
        due = now_s + sp.latency_s
        if sp.reorder > 0 and rng.random() < sp.reorder:
            due += 0.05  # held back behind the datagrams that follow
            self.counts["reordered"] += 1
        self._n += 1
        heapq.heappush(self._queue, (due, self._n, data))
        if sp.garbage > 0 and rng.random() < sp.garbage:
            self._n += 1
            junk = bytes(rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8))
            heapq.heappush(self._queue, (due, self._n, b"\xfd" + junk))
            self.counts["garbage"] += 1

    def release(self, now_s: float) -> list[bytes]:
        """The queued datagrams due by ``now_s`` (s), in order of their due time."""
        out = []
        while self._queue and self._queue[0][0] <= now_s + 1e-9:
            out.append(heapq.heappop(self._queue)[2])
        self.counts["sent"] += len(out)
        return out
