"""A partner that complies again gets the cooperative plan back (issue 11), once, with a reason.

Closed loop on the simulator's dynamics (``sim.dynamics``, fixed wings only: ``scene.fly``
gives multirotors yaw rates, not paths). Vehicle 2 (the surveyor, 30 deg bank) and vehicle 1
(the trainer, 45 deg) meet head-on or crossing at 90 deg. Vehicle 1's autopilot refuses
GUIDED (COMMAND_ACK DENIED) at the engagement and flies straight on; ``BACK_S`` later its
HEARTBEAT shows GUIDED after all (a ground station put it there) and it flies what it is told.
The surveyor alone cannot do what both do together: flown alone to the end the pair passes
~74 m apart, cooperating from the start ~114-123 m (both measured here, on the truth).
"""

from __future__ import annotations

import math

import pytest

from advisor.physical.advisory import Advisor, AlertState
from advisor.physical.compliance import Conduct
from advisor.physical.one_sided_steps import RETURN_HOLD_S

from scene import config, meeting

BACK_S = 0.3  # after the engagement, vehicle 1 shows GUIDED and flies its commands
DENIED = "COMMAND_ACK DENIED"


def _fly(crossing_deg: float, guided, duration_s: float = 45.0, dt: float = 0.01):
    """Vehicle 2 heads north, vehicle 1 meets it at ``crossing_deg``; ``guided(t_since)``: is
    vehicle 1 in GUIDED (and flying its commands) ``t_since`` s after the engagement (None:
    never engaged yet). Returns the advisories and the truth's smallest separation (m)."""
    cfg = config()
    own, partner = meeting(cfg, 2, 1, crossing_deg, 18.0, 17.0, t_meet=40.0, miss_m=10.0)
    advisor = Advisor(cfg)
    engaged_at = None
    advisories, closest = [], math.inf
    t, k = 0.0, 0
    while t < duration_s:
        if k % 10 == 0:
            ok = engaged_at is not None and guided(t - engaged_at)
            conduct = {1: Conduct(guided=ok, refused=DENIED)} if engaged_at is not None else {}
            adv = advisor.update([own.state(t), partner.state(t)], t, conduct=conduct)
            if engaged_at is None and adv.state is AlertState.RESOLUTION:
                engaged_at = t
            advisories.append(adv)
            for v, obeys in ((own, True), (partner, ok)):
                c = adv.commands.get(v.sysid)
                if c is not None and obeys:
                    v.command(c.value)
                elif adv.state is not AlertState.RESOLUTION or not obeys:
                    v.command(0.0)  # wings level: the mission's straight leg
        closest = min(
            closest, math.hypot(own.north_m - partner.north_m, own.east_m - partner.east_m)
        )
        own.step(dt)
        partner.step(dt)
        t = round(t + dt, 9)
        k += 1
    return advisories, closest


@pytest.mark.parametrize("crossing_deg", [180.0, 90.0])
def test_the_cooperative_plan_returns_when_the_partner_complies_again(crossing_deg):
    required = config().alerting.required_miss_m
    _, alone = _fly(crossing_deg, lambda s: False)  # vehicle 1 never in GUIDED
    _, together = _fly(crossing_deg, lambda s: True)  # GUIDED at once: never judged
    advisories, miss = _fly(crossing_deg, lambda s: s >= BACK_S)

    judged = [a for a in advisories if "non_compliant" in a.events]
    back = [a for a in advisories if "cooperative" in a.events]
    assert len(judged) == 1 and judged[0].noncompliant[0].kind == "refused"
    assert len(back) == 1, [a.reason for a in back]
    ret = back[0]
    engaged = next(a for a in advisories if a.state is AlertState.RESOLUTION).time_s
    # the HEARTBEAT showed GUIDED from engagement + BACK_S; the return waits RETURN_HOLD_S more
    assert ret.time_s >= engaged + BACK_S + RETURN_HOLD_S - 1e-6
    assert ret.time_s <= engaged + BACK_S + RETURN_HOLD_S + 0.2
    assert "complies again" in ret.reason and "refused lifted" in ret.reason
    assert ret.strategy is not None and ret.alone is None
    assert set(ret.commands) == {1, 2}  # both commanded again
    # a real gain on the truth: far better than alone, not better than cooperating throughout
    assert alone >= required
    assert miss >= alone + 20.0, (alone, miss, together)
    assert miss <= together + 1.0


def test_a_partner_judged_again_after_the_return_keeps_the_one_sided_plan():
    """No flip-flop: GUIDED from 0.3 s, out of it from 1.5 s (refused again), back from 2.5 s:
    the plan returns once, goes one-sided again at the second verdict, and stays so."""
    advisories, miss = _fly(180.0, lambda s: 0.3 <= s < 1.5 or s >= 2.5)
    back = [a for a in advisories if "cooperative" in a.events]
    judged = [a for a in advisories if "non_compliant" in a.events]
    assert len(back) == 1
    assert len(judged) == 2 and judged[1].time_s > back[0].time_s
    after = [
        a for a in advisories if a.time_s > judged[1].time_s and a.state is AlertState.RESOLUTION
    ]
    assert after and all(a.alone is not None for a in after)
    assert miss >= config().alerting.required_miss_m
