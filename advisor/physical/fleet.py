"""Any number of vehicles: every pair checked every cycle, conflicts resolved in urgency order.

``Fleet`` holds one ``advisory.Advisor`` per pair of the configured vehicles (the smaller
system id the paper's vehicle 1). Each cycle the pairs are updated in order of urgency: first
the pairs already resolving, in the order they engaged (a resolution keeps its vehicles until it
is released), then the others by the time left to their last moment to act (from their previous
answer; pairs without a conflict last). A vehicle commanded by a more urgent pair's resolution
may not be commanded by another pair: to that pair it is an intruder that does not cooperate, and
the other vehicle resolves alone against it (``alone``). Each vehicle so gets at most one command
per cycle, from the pair that owns it. Every other vehicle's state goes to each pair as a third
party, which a new resolution's paths must keep clear of (``third_party``).

Pure: no I/O, no clock of its own. With two vehicles it is exactly the one pair's ``Advisor``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from itertools import combinations

from .advisory import Advisor
from .airframes import Config
from .answer import Advisory, AlertState
from .commands import Command
from .compliance import Conduct
from .encounter import VehicleState

PairId = tuple[int, int]

#: How severe each alerting state is, to name the fleet's state (the most severe pair's).
SEVERITY = {
    AlertState.CLEAR: 0,
    AlertState.CLEAR_OF_CONFLICT: 1,
    AlertState.TRAFFIC: 2,
    AlertState.RESOLUTION: 3,
}


@dataclass(frozen=True)
class FleetAdvisory:
    """One cycle over every pair: ``pairs`` each pair's ``Advisory`` (pairs with a vehicle
    not yet known are absent), in urgency ``order``; ``commands`` at most one per vehicle, from
    the pair that ``owners`` says commands it; ``state`` the most severe pair's state."""

    time_s: float
    state: AlertState
    pairs: Mapping[PairId, Advisory] = field(default_factory=dict)
    order: tuple[PairId, ...] = ()
    commands: Mapping[int, Command] = field(default_factory=dict)
    owners: Mapping[int, PairId] = field(default_factory=dict)

    @property
    def primary(self) -> Advisory | None:
        """The most urgent pair's advisory (the most severe state first), or None."""
        if not self.order:
            return None
        return max(
            (self.pairs[p] for p in self.order),
            key=lambda a: SEVERITY[a.state],
        )


def _as_commanded(state: VehicleState, cmd: Command | None) -> VehicleState:
    """``state`` turning as ``cmd`` says (its bank or yaw rate), or as it is without one."""
    if cmd is None:
        return state
    if cmd.kind == "bank":
        return dataclasses.replace(state, roll_rad=cmd.value)
    return dataclasses.replace(state, yaw_rate_rps=cmd.value)


class Fleet:
    """One advisor per pair of ``config``'s vehicles (module docstring)."""

    def __init__(self, config: Config):
        ids = sorted(config.vehicles)
        self.config = config
        self.advisors: dict[PairId, Advisor] = {
            (a, b): Advisor(config, reference_sysid=a) for a, b in combinations(ids, 2)
        }
        self.engaged: list[PairId] = []  # the pairs resolving, in the order they engaged
        self._urgency: dict[PairId, float] = {}  # s to the last moment, from the last answer

    def update(
        self,
        states: Mapping[int, VehicleState],
        now_s: float,
        conduct: Mapping[int, Conduct] | None = None,
    ) -> FleetAdvisory:
        """Every pair whose two vehicles are known (``states`` by system id) at ``now_s`` (s,
        the advisor's clock); ``conduct``: what the link knows of each vehicle's mode."""
        known = [p for p in self.advisors if p[0] in states and p[1] in states]
        rest = sorted(
            (p for p in known if p not in self.engaged),
            key=lambda p: (self._urgency.get(p, math.inf), p),
        )
        order = tuple(p for p in self.engaged if p in known) + tuple(rest)
        owners: dict[int, PairId] = {}
        pairs: dict[PairId, Advisory] = {}
        commands: dict[int, Command] = {}
        for p in order:
            adv = self._update_pair(p, states, now_s, conduct, owners, commands)
            pairs[p] = adv
            for sysid, cmd in adv.commands.items():
                if owners.get(sysid) == p:
                    commands[sysid] = cmd
        state = max((a.state for a in pairs.values()), key=SEVERITY.get, default=AlertState.CLEAR)
        return FleetAdvisory(now_s, state, pairs, order, commands, owners)

    def _update_pair(self, p: PairId, states, now_s, conduct, owners: dict, planned) -> Advisory:
        """One pair's advisory, the vehicles owned by a more urgent pair not commandable; its
        own resolution's vehicles then owned by it. The third vehicles go to it as their
        states, those commanded this cycle (``planned``, by system id) turning as commanded:
        a new resolution is screened against where they are being sent."""
        advisor = self.advisors[p]
        taken = frozenset(v for v in p if v in owners)
        others = [_as_commanded(s, planned.get(k)) for k, s in sorted(states.items()) if k not in p]
        adv = advisor.update(
            [states[p[0]], states[p[1]]], now_s, conduct=conduct, uncontrolled=taken, others=others
        )
        if adv.state is AlertState.RESOLUTION:
            if p not in self.engaged:
                self.engaged.append(p)
            for v in advisor.commanded:
                owners.setdefault(v, p)
        elif p in self.engaged:
            self.engaged.remove(p)
        wait = adv.last_moment_s
        if adv.state is AlertState.TRAFFIC and wait is None:
            wait = adv.time_to_cpa_s
        self._urgency[p] = math.inf if wait is None else wait
        return adv
