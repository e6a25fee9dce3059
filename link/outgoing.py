"""What the advisor says on the link: commands, announcements and its own messages.

A mixin of ``link.pair.PairLink`` (which provides ``_send``, ``_to`` and ``courses``): the
commands translated for each autopilot (``link.commands``), STATUSTEXT and COLLISION to the
vehicles and the ground station, and the advisor's own HEARTBEAT and markers
(``link.announce``).
"""

from __future__ import annotations

from advisor.physical.advisory import Command
from advisor.physical.encounter import VehicleState

from .announce import Severity, ThreatLevel, collision, statustext
from .commands import attitude_target


class Outgoing:
    """The advisor's messages out (module docstring)."""

    def send_command(self, cmd: Command, state: VehicleState, now: float) -> None:
        """One vehicle's half of the strategy, translated for its autopilot (``link.commands``).

        A bank command (fixed wing) becomes SET_ATTITUDE_TARGET with the roll only (ArduPlane's
        type-mask rule); a turn-rate command (multirotor) SET_POSITION_TARGET_LOCAL_NED whose
        velocity turns at the commanded rate from the course where the sequence of commands
        began, with its centripetal acceleration and the yaw rate (ArduCopter's velocity does
        not follow its yaw).

        :param cmd: the command (``value`` in rad for "bank", rad/s otherwise).
        :param state: the vehicle's latest state.
        :param now: the advisor's clock, s.
        """
        if cmd.kind == "bank":
            msg = attitude_target(cmd)
        else:
            msg = self.courses.velocity_target(cmd, state, now)
        self._to(cmd.sysid, msg)

    def announce(self, text: str, severity: Severity = Severity.NOTICE) -> None:
        """STATUSTEXT on the vehicles' links and to the ground station (``link.announce``).

        :param text: the text, cut to MAVLink's 50 characters, non-ASCII replaced by "?".
        :param severity: the STATUSTEXT severity.
        """
        self._send(statustext(text, severity), gcs=True)

    def collision(
        self, threat_id: int, threat: ThreatLevel, t_min: float, d_alt: float, d_horiz: float
    ) -> None:
        """COLLISION about vehicle ``threat_id`` on the vehicles' links and to the ground station.

        :param threat_id: the system id of the other vehicle.
        :param threat: the threat level.
        :param t_min: time to the minimum miss, s.
        :param d_alt: altitude difference, m.
        :param d_horiz: the horizontal miss, m.
        """
        self._send(collision(threat_id, threat, t_min, d_alt, d_horiz), gcs=True)

    def send_own(self, msg, *, gcs: bool = True) -> None:
        """One of the advisor's own messages (``link.announce``: its HEARTBEAT, the lockstep
        marker) where the vehicles are, and to the ground station if ``gcs``.

        :param msg: the message, as ``link.announce`` builds it.
        :param gcs: to the ground station too.
        """
        self._send(msg, gcs=gcs)
