"""A third vehicle that shows up while a resolution is committed (issue 11): the committed
strategy is screened against it every cycle, and left for one that keeps clear of it.

The pair is ``scene.meeting``'s head-on of two trainers (vehicles 1 and 4), which the advisor
resolves with LL from 34.6 s (vehicle 1 turns west). A quad (vehicle 3) flies north 152 m west
of vehicle 1's track, clear of both as long as they fly straight, and reaches the point where
LL's turn takes vehicle 1 at 45 s. Its telemetry reaches the advisor only from ``APPEAR_S``,
after the engagement (a vehicle coming into range, or its link coming up). The truth is the
simulator's (``sim.dynamics``), not the advisor's model."""

from __future__ import annotations

import itertools
import math

from advisor.physical.advisory import Advisor, AlertState
from advisor.synthesis.strategies import Strategy

from scene import config, meeting, vehicle

APPEAR_S = 35.5
QUAD = (-47.0, -152.0, 0.0, 15.5)  # north m, east m, course deg, speed m/s


def _fly(appear_s: float | None, duration_s: float = 60.0, dt: float = 0.01):
    """Closed loop at 10 Hz with the quad's state given as a third vehicle from ``appear_s``
    (None: never). Returns the advisories and each pair's smallest truth separation (m)."""
    cfg = config()
    v1, v4 = meeting(cfg, 1, 4, 180.0, 17.0, 17.0, t_meet=40.0, miss_m=10.0)
    v3 = vehicle(cfg, 3, *QUAD)
    advisor = Advisor(cfg)
    advisories, mins = [], {}
    t, k = 0.0, 0
    while t < duration_s:
        if k % 10 == 0:
            seen = appear_s is not None and t >= appear_s
            others = [v3.state(t)] if seen else []
            adv = advisor.update([v1.state(t), v4.state(t)], t, others=others)
            advisories.append(adv)
            for v in (v1, v4):
                c = adv.commands.get(v.sysid)
                if c is not None:
                    v.command(c.value)
                elif adv.state is not AlertState.RESOLUTION:
                    v.command(0.0)
        for a, b in itertools.combinations((v1, v3, v4), 2):
            d = math.hypot(a.north_m - b.north_m, a.east_m - b.east_m)
            mins[a.sysid, b.sysid] = min(mins.get((a.sysid, b.sysid), math.inf), d)
        for v in (v1, v3, v4):
            v.step(dt)
        t = round(t + dt, 9)
        k += 1
    return advisories, mins


def test_a_third_vehicle_seen_after_engagement_moves_the_committed_strategy():
    required = config().alerting.required_miss_m
    unseen, unseen_mins = _fly(None)
    engaged = next(a for a in unseen if a.state is AlertState.RESOLUTION)
    assert engaged.strategy is Strategy.LL and engaged.time_s < APPEAR_S
    assert unseen_mins[1, 3] < 5.0  # LL flown on runs vehicle 1 into the quad
    assert unseen_mins[1, 4] > required

    advisories, mins = _fly(APPEAR_S)
    first = next(a for a in advisories if a.state is AlertState.RESOLUTION)
    assert first.strategy is Strategy.LL and first.time_s == engaged.time_s
    moved = [a for a in advisories if "third_party" in a.events]
    assert moved, "the committed LL was never screened against the quad"
    switch = moved[0]
    assert "switch" in switch.events and switch.time_s == APPEAR_S
    assert switch.strategy is not Strategy.LL and "third vehicle" in switch.reason
    assert min(mins.values()) >= required, mins


def test_without_a_third_vehicle_the_committed_strategy_is_unchanged():
    """The screening costs nothing where there is nobody to screen against: the same
    advisories as before it existed (LL held to release, no switch)."""
    advisories, _ = _fly(None, duration_s=45.0)
    strategies = {a.strategy for a in advisories if a.state is AlertState.RESOLUTION}
    assert strategies == {Strategy.LL}
    assert all("switch" not in a.events for a in advisories)
