"""Stale is visible, never ``clear``: the advisory on data too old to act on (scene harness).

Vehicle 2's last state is frozen (its telemetry stopped) while the advisor's clock and vehicle
1 go on; dead-reckoned to now, the pair's last known states decide whether a conflict is
possible. The conflict test's numbers are checked against straight-line geometry computed
here, not by the advisor.
"""

from __future__ import annotations

import pytest

from advisor.physical.advisory import Advisor
from advisor.physical.advisory import AlertState as S

import scene


def _freeze_2(cfg, v1, v2, t_freeze, t_end, rate_hz=10.0):
    """Vehicle 1 reported fresh every cycle; vehicle 2's state frozen at ``t_freeze`` (both fly
    straight: nobody is commanded here). Returns the advisories from ``t_freeze`` on."""
    adv = Advisor(cfg)
    out = []
    frozen = v2.state(t_freeze)
    n = round((t_end - t_freeze) * rate_hz)
    for k in range(n + 1):
        t = t_freeze + k / rate_hz
        s1 = v1.state(t)
        s2 = frozen if k else v2.state(t)
        out.append(adv.update([s1, s2], t))
        v1.step(1 / rate_hz)
        v2.step(1 / rate_hz)
    return out


def test_a_conflict_seen_on_stale_data_is_traffic_not_clear():
    """Head-on, 2000 m apart at 18 m/s each, 10 m offset: clear at first (closest approach
    55.6 s ahead, beyond the 30 s look-ahead). Vehicle 2 goes silent at once; dead-reckoned,
    the pair enters the look-ahead at t = 25.6 s: from then on at least traffic, the reason
    naming the stale vehicle and its age, never clear with no error; at the last moment the
    fresh vehicle 1 is engaged alone (issue 11: it used to get no command at all), vehicle 2
    never commanded."""
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 2000.0, 10.0, 180.0, 18.0)
    advs = _freeze_2(cfg, v1, v2, 0.0, 56.0)
    assert advs[0].state is S.CLEAR and not advs[0].stale
    t_in = (2000.0 / 36.0) - 30.0  # straight-line closest approach enters the look-ahead
    engaged = next(a for a in advs if "engage" in a.events)
    assert t_in < engaged.time_s < 2000.0 / 36.0
    assert engaged.alone is not None and engaged.alone.sysid == 1 and engaged.alone.sense != 0
    for a in advs[12:]:  # 1.2 s on: vehicle 2 is stale
        assert a.stale == (2,)
        assert 2 not in a.commands
        if t_in + 0.05 < a.time_s < engaged.time_s:
            assert a.state is S.TRAFFIC, (a.time_s, a.reason)
            assert not a.commands
        if a.time_s > t_in + 0.05:
            assert a.state in (S.TRAFFIC, S.RESOLUTION), (a.time_s, a.reason)
            assert f"stale data: vehicle 2 telemetry {a.time_s:.1f} s old" in a.reason
        if a.time_s >= engaged.time_s and a.state is S.RESOLUTION:
            assert set(a.commands) <= {1}
        assert a.state is not S.CLEAR or a.time_s < t_in + 0.05
    events = [e for a in advs for e in a.events]
    assert events.count("stale") == 1  # once per onset, not per cycle
    assert events.count("traffic") == 1
    assert events.count("engage") == 1


def test_data_too_old_to_rule_a_conflict_out_is_traffic():
    """Parallel tracks 400 m apart (dead-reckoned: no conflict ever); vehicle 2 silent. While
    it has flown less than 400 - 50 m unseen (19.4 s at 18 m/s) a conflict is ruled out and the
    state is held clear, shown stale; after that it cannot be, and the state is traffic."""
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 0.0, 400.0, 0.0, 18.0)
    advs = _freeze_2(cfg, v1, v2, 0.0, 25.0)
    t_blind = (400.0 - 50.0) / 18.0
    for a in advs[12:]:
        assert a.stale == (2,) and a.range_m == pytest.approx(400.0, abs=1.0)
        if a.time_s < t_blind - 0.05:
            assert a.state is S.CLEAR and "holding clear" in a.reason
        elif a.time_s > t_blind + 0.05:
            assert a.state is S.TRAFFIC and "conflict is possible" in a.reason


def test_stale_then_fresh_again_says_stale_once_per_onset():
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 0.0, 2000.0, 0.0, 18.0)  # far apart, parallel
    adv = Advisor(cfg)
    events = []
    for k in range(60):
        t = k * 0.1
        t2 = t if not (10 <= k < 30 or 40 <= k < 55) else min(t, 1.0 if k < 30 else 4.0)
        a = adv.update([v1.state(t), v2.state(t2)], t)
        events += a.events
        assert a.state is S.CLEAR  # nothing near: held clear, but said
        assert bool(a.stale) == (t - t2 > 1.0)
    assert events.count("stale") == 2
