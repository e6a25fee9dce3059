"""Mode changes over the link: MAV_CMD_DO_SET_MODE, its COMMAND_ACK awaited and retried.

A mixin of ``link.pair.PairLink`` (which provides ``clock``, ``vehicles``, ``modes``,
``events``, ``streams`` and ``_to``); what the autopilot answered is kept as data for the
advisor (``mode_refusal``), which judges what it means.
"""

from __future__ import annotations

from dataclasses import dataclass

from .mavlink import mavlink

MODE_ACK_TIMEOUT_S = 1.0
MODE_RETRIES = 3


@dataclass
class ModeRequest:
    """A mode change awaiting its COMMAND_ACK (or a HEARTBEAT showing the mode).

    :param sysid: the vehicle.
    :param mode: the ArduPilot custom mode number asked for (see ``link.modes``).
    :param sent_at: the advisor's clock when last sent, s.
    :param tries: how many times it has been sent.
    :param done: acknowledged, or the vehicle's HEARTBEAT shows the mode.
    :param failed: given up after ``MODE_RETRIES`` unacknowledged tries.
    :param refused: the COMMAND_ACK result when the autopilot refused it (MAV_RESULT), or None.
    :param acked_at: the advisor's clock when its accepting COMMAND_ACK arrived, s (None: none).
    """

    sysid: int
    mode: int
    sent_at: float
    tries: int = 1
    done: bool = False
    failed: bool = False
    refused: int | None = None
    acked_at: float | None = None


class ModeChanges:
    """Mode requests of ``link.pair.PairLink`` (module docstring)."""

    def set_mode(self, sysid: int, mode: int) -> None:
        """Ask for a mode (COMMAND_LONG MAV_CMD_DO_SET_MODE); ACK awaited, retried.

        :param sysid: the vehicle.
        :param mode: an ArduPilot custom mode number for the vehicle's kind (``link.modes``).
        """
        self.modes[sysid] = ModeRequest(sysid, mode, self.clock())
        self._send_mode(sysid, mode)

    def mode_refusal(self, sysid: int) -> str | None:
        """Vehicle ``sysid``'s refusal of the latest mode change, in words (its COMMAND_ACK result,
        or no answer after ``MODE_RETRIES`` tries), or None: data for the advisor, which
        judges what it means."""
        req = self.modes.get(sysid)
        if req is None:
            return None
        if req.refused is not None:
            return f"COMMAND_ACK {_result_name(req.refused)}"
        if req.failed:
            return f"mode {req.mode} not acknowledged after {req.tries} tries"
        return None

    def _send_mode(self, sysid: int, mode: int) -> None:
        self._to(
            sysid,
            mavlink.MAVLink_command_long_message(
                sysid,
                1,
                mavlink.MAV_CMD_DO_SET_MODE,
                0,
                mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                mode,
                0,
                0,
                0,
                0,
                0,
            ),
        )

    def _service_modes(self) -> None:
        """Retry unacknowledged mode changes and stream requests."""
        now = self.clock()
        self.streams.service()
        for req in self.modes.values():
            if req.done or req.failed:
                continue
            v = self.vehicles[req.sysid]
            if v.custom_mode == req.mode:
                req.done = True
            elif now - req.sent_at > MODE_ACK_TIMEOUT_S:
                if req.tries >= MODE_RETRIES:
                    req.failed = True
                    self.events.append(f"vehicle {req.sysid}: mode {req.mode} not acknowledged")
                else:
                    req.tries += 1
                    req.sent_at = now
                    self._send_mode(req.sysid, req.mode)

    def _mode_ack(self, sysid: int, result: int) -> None:
        """A COMMAND_ACK for MAV_CMD_DO_SET_MODE from vehicle ``sysid`` with ``result``."""
        req = self.modes.get(sysid)
        if req is None:
            return
        if result == mavlink.MAV_RESULT_ACCEPTED:
            req.done = True
            if req.acked_at is None:
                req.acked_at = self.clock()
        elif result != mavlink.MAV_RESULT_IN_PROGRESS and not req.done:
            req.refused, req.done = result, True
            self.events.append(f"vehicle {sysid}: mode {req.mode} refused ({_result_name(result)})")


def _result_name(result: int) -> str:
    """A MAV_RESULT's name without its prefix, e.g. "DENIED"."""
    entry = mavlink.enums["MAV_RESULT"].get(result)
    return entry.name.removeprefix("MAV_RESULT_") if entry is not None else str(result)
