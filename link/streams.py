"""Stream rates the autopilot accepts: MAV_CMD_SET_MESSAGE_INTERVAL, one request at a time.

ArduPilot (``GCS_MAVLINK::set_message_interval``) refuses an interval shorter than 1.25 loop
periods (faster than 0.8 × SCHED_LOOP_RATE: 40 Hz on ArduPlane's 50 Hz loop) with
MAV_RESULT_DENIED and a STATUSTEXT "Requested rate for message ID … too fast"; a refused
request changes nothing, and repeating it only repeats the warning. So each vehicle's streams
are negotiated once: the first rate asked, then down a ladder (e.g. 25 → 20 → 10 → 5 Hz) on
each refusal, settled on the first acceptance. COMMAND_ACK does not say which message it
answers (it echoes the command id only), so a vehicle has one request outstanding at a time
and its messages are asked in turn; a request without an answer is sent again after
``ACK_TIMEOUT_S``, ``MAX_SENDS`` times at most, then given up (said in the events). The
outcome per vehicle and message is in ``report()`` (the run's summary: ``link.streams``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .mavlink import mavlink

#: The rates below the first ask that a refusal steps down to, Hz.
STEP_DOWN_HZ = (25.0, 20.0, 10.0, 5.0)
ACK_TIMEOUT_S = 1.0
MAX_SENDS = 3  # sends of one rate without any answer before giving up on that message

_NAMES = {
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: "GLOBAL_POSITION_INT",
    mavlink.MAVLINK_MSG_ID_ATTITUDE: "ATTITUDE",
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME: "SYSTEM_TIME",
}
_RESULTS = {
    mavlink.MAV_RESULT_ACCEPTED: "accepted",
    mavlink.MAV_RESULT_DENIED: "denied",
    mavlink.MAV_RESULT_FAILED: "failed",
    mavlink.MAV_RESULT_UNSUPPORTED: "unsupported",
    mavlink.MAV_RESULT_TEMPORARILY_REJECTED: "temporarily rejected",
}


def ladder(first_hz: float) -> tuple[float, ...]:
    """The rates to try, in order: ``first_hz`` (Hz), then every ``STEP_DOWN_HZ`` below it."""
    return (first_hz, *(r for r in STEP_DOWN_HZ if r < first_hz))


@dataclass
class StreamRequest:
    """One message's rate, negotiated with one vehicle.

    :param sysid: the vehicle.
    :param msgid: the MAVLink message id whose interval is set.
    :param rates_hz: the rates to try in order, Hz.
    :param step: the index in ``rates_hz`` of the rate asked now.
    :param sends: how many requests were sent for this message, in all.
    :param unanswered: sends of the current rate without an answer.
    :param sent_at: the advisor's clock at the last send, s.
    :param result: None while open, else "accepted", "refused" (every rate) or "unanswered".
    :param refusals: "RATE Hz: RESULT" for each refused rate.
    """

    sysid: int
    msgid: int
    rates_hz: tuple[float, ...]
    step: int = 0
    sends: int = 0
    unanswered: int = 0
    sent_at: float = 0.0
    result: str | None = None
    refusals: list[str] = field(default_factory=list)

    @property
    def rate_hz(self) -> float:
        """The rate asked now (or settled on), Hz."""
        return self.rates_hz[self.step]

    @property
    def name(self) -> str:
        """The message's name."""
        return _NAMES.get(self.msgid, str(self.msgid))

    def report(self) -> dict:
        """JSON-ready: ``hz`` (settled rate or None), ``result``, ``requests``, ``refused``."""
        return {
            "hz": self.rate_hz if self.result == "accepted" else None,
            "result": self.result or "pending",
            "requests": self.sends,
            "refused": list(self.refusals),
        }


class StreamNegotiation:
    """Every vehicle's stream requests; the link feeds it ACKs, it sends.

    Its timeouts run on ``clock`` (monotonic wall time: a round trip on the link, whatever
    clock the advisor keeps). After an answer to a request that had been sent more than once,
    the next request waits ``ACK_TIMEOUT_S``, and answers meanwhile are ignored: the late
    answers to the repeats cannot be taken for answers to the next request.

    :param send: ``send(sysid, msg)`` puts a message on the vehicle's link.
    :param wanted: (message id, first rate in Hz) for each stream, in the order asked.
    :param events: where what was settled or given up is said (the link's event list).
    :param clock: monotonic time, s.
    """

    def __init__(
        self,
        send: Callable[[int, object], None],
        wanted: list[tuple[int, float]],
        events: list[str],
        clock: Callable[[], float] = time.monotonic,
    ):
        self.send = send
        self.wanted = wanted
        self.events = events
        self.clock = clock
        self.queues: dict[int, list[StreamRequest]] = {}
        self.hold_until: dict[int, float] = {}

    def start(self, sysid: int) -> None:
        """Begin a vehicle's negotiation (once; later calls do nothing).

        :param sysid: the vehicle.
        """
        if sysid in self.queues:
            return
        self.queues[sysid] = [StreamRequest(sysid, mid, ladder(hz)) for mid, hz in self.wanted]
        self.hold_until[sysid] = -math.inf
        self._service(sysid, self.clock())

    def _open(self, sysid: int) -> StreamRequest | None:
        return next((r for r in self.queues.get(sysid, []) if r.result is None), None)

    def _send(self, req: StreamRequest, now: float) -> None:
        req.sends += 1
        req.unanswered += 1
        req.sent_at = now
        self.send(
            req.sysid,
            mavlink.MAVLink_command_long_message(
                req.sysid,
                1,
                mavlink.MAV_CMD_SET_MESSAGE_INTERVAL,
                0,
                req.msgid,
                round(1e6 / req.rate_hz),
                0,
                0,
                0,
                0,
                0,
            ),
        )

    def on_ack(self, sysid: int, result: int) -> None:
        """A COMMAND_ACK of MAV_CMD_SET_MESSAGE_INTERVAL addressed to the advisor.

        :param sysid: the vehicle it came from.
        :param result: its MAV_RESULT.
        """
        req = self._open(sysid)
        if req is None or req.unanswered == 0:
            return  # not ours (another client's request), or a late answer to a repeat
        now = self.clock()
        repeated = req.unanswered > 1
        req.unanswered = 0
        if result == mavlink.MAV_RESULT_IN_PROGRESS:
            req.sent_at = now
            return
        self.hold_until[sysid] = now + ACK_TIMEOUT_S if repeated else now
        if result == mavlink.MAV_RESULT_ACCEPTED:
            req.result = "accepted"
            why = f" ({'; '.join(req.refusals)} refused)" if req.refusals else ""
            self.events.append(f"vehicle {sysid}: {req.name} at {req.rate_hz:g} Hz{why}")
        else:
            req.refusals.append(f"{req.rate_hz:g} Hz: {_RESULTS.get(result, str(result))}")
            if req.step + 1 < len(req.rates_hz):
                req.step += 1
            else:
                req.result = "refused"
                self.events.append(
                    f"vehicle {sysid}: {req.name} refused at every rate ({'; '.join(req.refusals)})"
                )
        self._service(sysid, now)

    def _service(self, sysid: int, now: float) -> None:
        req = self._open(sysid)
        if req is None:
            return
        if req.unanswered == 0:
            if now >= self.hold_until[sysid]:
                self._send(req, now)
            return
        if now - req.sent_at < ACK_TIMEOUT_S:
            return
        if req.unanswered < MAX_SENDS:
            self._send(req, now)
            return
        req.result = "unanswered"
        self.events.append(
            f"vehicle {sysid}: {req.name} at {req.rate_hz:g} Hz not acknowledged "
            f"after {req.unanswered} requests"
        )
        self.hold_until[sysid] = now + ACK_TIMEOUT_S  # its answers may still come
        self._service(sysid, now)

    def busy(self) -> bool:
        """True while a vehicle's negotiation has begun and not finished."""
        return any(self._open(s) is not None for s in self.queues)

    def service(self) -> None:
        """Send what is due: a request whose turn has come, a repeat of one unanswered for
        ``ACK_TIMEOUT_S``; give a message up after ``MAX_SENDS`` unanswered sends."""
        now = self.clock()
        for sysid in self.queues:
            self._service(sysid, now)

    def report(self) -> dict:
        """JSON-ready, per vehicle (its id as text) and message name (``StreamRequest.report``)."""
        return {str(s): {r.name: r.report() for r in q} for s, q in sorted(self.queues.items())}
