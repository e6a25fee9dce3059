"""The four constant max-rate turn strategies of the synthesis.

A strategy fixes both normalised controls for the whole maneuver: sigma1 for vehicle 1 (the
reference, first letter) and sigma2 for vehicle 2 (second letter); +1 is a right turn at the
maximum rate, -1 a left one (paper, Section III, after (8)).
"""

from __future__ import annotations

from enum import StrEnum


class Strategy(StrEnum):
    """Constant max-rate turn pair. The first letter is vehicle 1's turn, the second vehicle 2's."""

    RR = "RR"
    LL = "LL"
    RL = "RL"
    LR = "LR"

    @property
    def sigma1(self) -> int:
        """Normalised control of vehicle 1: +1 right, -1 left."""
        return 1 if self.value[0] == "R" else -1

    @property
    def sigma2(self) -> int:
        """Normalised control of vehicle 2: +1 right, -1 left."""
        return 1 if self.value[1] == "R" else -1

    @property
    def code(self) -> int:
        """Index used in arrays: RR 0, LL 1, RL 2, LR 3 (also the deterministic order)."""
        return _ORDER.index(self)

    def mirrored(self) -> Strategy:
        """Image under the mirror symmetry (x, θ) → (-x, 2π - θ): R and L swap for both."""
        swap = {"R": "L", "L": "R"}
        return Strategy(swap[self.value[0]] + swap[self.value[1]])

    def relabeled(self) -> Strategy:
        """The same maneuver named with vehicle 2 as the reference: the letters swap places."""
        return Strategy(self.value[::-1])


_ORDER: tuple[Strategy, ...] = (Strategy.RR, Strategy.LL, Strategy.RL, Strategy.LR)

#: All strategies in their array order (RR, LL, RL, LR).
STRATEGIES: tuple[Strategy, ...] = _ORDER
