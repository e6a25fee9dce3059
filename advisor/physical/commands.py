"""One vehicle's half of a strategy, as the advisory gives it: a signed bank or yaw rate."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..synthesis.strategies import Strategy
from .encounter import Track


@dataclass(frozen=True)
class Command:
    """One vehicle's half of a strategy: signed bank (rad) or yaw rate (rad/s), + right."""

    sysid: int
    kind: str  # "bank" | "yaw_rate"
    value: float

    def to_dict(self) -> dict[str, Any]:
        """The command in ``advise --json``: ``bank_deg`` or ``yaw_rate_dps`` (degrees)."""
        if self.kind == "bank":
            return {"kind": "bank", "bank_deg": math.degrees(self.value)}
        return {"kind": "yaw_rate", "yaw_rate_dps": math.degrees(self.value)}


def strategy_commands(strategy: Strategy, ref: Track, other: Track) -> dict[int, Command]:
    """Both vehicles' halves of ``strategy`` (``ref`` flies σ1, ``other`` σ2), each at its
    airframe's limit, by system id: the bank limit (rad), or a multirotor's largest path turn
    rate at its speed (rad/s: its yaw-rate limit, or max_accel/V where smaller)."""
    cmds = {}
    for track, sigma in ((ref, strategy.sigma1), (other, strategy.sigma2)):
        af = track.airframe
        limit = af.max_control if af.is_fixed_wing else track.max_turn_rate
        cmds[track.sysid] = Command(track.sysid, af.command, sigma * limit)
    return cmds


def straight_commands(ref: Track, other: Track) -> dict[int, Command]:
    """Both vehicles (``ref`` and ``other``, their tracks) flying straight: bank 0 (wings
    level) or yaw rate 0, by system id — the paper's end of a maneuver (each flies on from its
    first closest approach)."""
    return {t.sysid: Command(t.sysid, t.airframe.command, 0.0) for t in (ref, other)}
