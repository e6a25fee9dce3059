"""A partner that does not comply: the faults ``refuse_guided``, ``no_turn`` and ``wrong_way``
(``sim.faults``) as a ``SimVehicle`` takes its mode changes and GUIDED targets.

- ``refuse_guided``: a change to GUIDED is refused (COMMAND_ACK MAV_RESULT_DENIED) and the
  mode kept (AUTO: the mission flown on); other modes are taken.
- ``no_turn``: GUIDED is taken but its targets are dropped; in GUIDED the vehicle flies
  straight on (bank 0, yaw rate 0, a multirotor's velocity held), not the loiter or stop of
  a real GUIDED without a target.
- ``wrong_way``: each target is flown mirrored. A fixed wing's roll is negated. A multirotor's
  velocity and feed-forward acceleration are reflected about the axis of its command
  sequence and its yaw rate negated: the same turn rate, the other way. The axis is the
  vehicle's ground course when the sequence started: at a target that arrives with none in
  force, or ``MIRROR_GAP_S`` or more after the previous one (the advisor's own sequence gap,
  after which it too starts again from the measured course). A fixed axis matters: the
  advisor advances its commanded course by the rate, so a mirror about the course flown at
  each command would run away (three times the rate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .dynamics import VehicleModel
from .targets import CopterTarget

#: A multirotor target this long (s) after the previous one starts a new mirrored sequence.
MIRROR_GAP_S = 1.0


@dataclass
class Compliance:
    """How far a vehicle complies: the three faults (all False: it complies), and what they
    did (``counts``: GUIDED refused, targets ignored, targets mirrored)."""

    refuse_guided: bool = False
    no_turn: bool = False
    wrong_way: bool = False
    counts: dict[str, int] = field(
        default_factory=lambda: {"refused_guided": 0, "ignored_targets": 0, "mirrored_targets": 0}
    )
    _sequence: tuple[float, float] | None = None  # wrong_way: (axis rad, last target s)

    def refuses(self, mode: int, guided: int, current: int) -> bool:
        """True if a change from ``current`` to ``mode`` is refused (``guided``: the kind's
        GUIDED number): ``refuse_guided`` and a change to GUIDED."""
        refused = self.refuse_guided and mode == guided != current
        self.counts["refused_guided"] += refused
        return refused

    def take(self, target, model: VehicleModel, in_force: bool, now_s: float):
        """The GUIDED target to keep when ``target`` arrives at ``now_s`` (s): None under
        ``no_turn``, the mirror under ``wrong_way`` (module docstring), else ``target``.
        ``target``: (roll rad, received s) or a ``CopterTarget``; ``model``: the vehicle;
        ``in_force``: whether a target was in force when it arrived."""
        if self.no_turn:
            self.counts["ignored_targets"] += 1
            return None
        if not self.wrong_way:
            return target
        self.counts["mirrored_targets"] += 1
        if model.spec.is_fixed_wing:
            return (-target[0], target[1])
        seq = self._sequence
        fresh = not in_force or seq is None or not 0.0 <= now_s - seq[1] < MIRROR_GAP_S
        axis = model.course if fresh else seq[0]
        self._sequence = (axis, now_s)
        c, s = math.cos(2.0 * axis), math.sin(2.0 * axis)
        vn, ve = c * target.vn + s * target.ve, s * target.vn - c * target.ve
        an, ae = c * target.an + s * target.ae, s * target.an - c * target.ae
        return CopterTarget(vn, ve, an, ae, -target.yaw_rate, target.time_s)

    @staticmethod
    def fly_straight(model: VehicleModel) -> None:
        """``no_turn`` in GUIDED: ``model``'s bank (or yaw rate) commanded to 0, a
        multirotor's velocity held."""
        model.command(0.0)
        if not model.spec.is_fixed_wing:
            model.command_velocity(None)
