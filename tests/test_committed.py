"""A committed resolution is flown on when the speed ratio drifts outside the supported range
(``advisor.physical.committed``); a new one is still not engaged there.

A plane (trainer, 18 m/s) and a slow copter (quad, 5 m/s), ν = 0.278, engaged; in its bank
the plane speeds up (here to 23 m/s: ν = 5 / 23 = 0.2174, below 0.25). (On ArduPilot SITL the same
happened inside the old [0.9, 1.111] range: a plane speeding up in its bank.) The truth is the
simulator's own dynamics (``sim.dynamics``), so the miss it measures is independent of the
advisor's prediction.
"""

from __future__ import annotations

import math

import pytest

from advisor.errors import InvalidInputError
from advisor.physical.advisory import Advisor, outcomes
from advisor.physical.advisory import AlertState as S
from advisor.physical.encounter import pair_at
from advisor.synthesis.optimal import SPEED_RATIO_MESSAGE

import scene

NU_DRIFT = 5.0 / 23.0  # 0.21739...


def _fly_with_speed_change(cfg, v1, v3, duration_s, new_speed, after_s, rate_hz=10.0, dt=0.01):
    """``scene.fly`` with vehicle 1 changing speed ``after_s`` s after the engagement."""
    advisor = Advisor(cfg)
    out, min_sep, t, k, engaged = [], math.inf, 0.0, 0, None
    every = round(1.0 / (rate_hz * dt))
    while t < duration_s:
        if k % every == 0:
            adv = advisor.update([v.state(t) for v in (v1, v3)], t)
            out.append(adv)
            if engaged is None and adv.state is S.RESOLUTION:
                engaged = t
            for v in (v1, v3):
                c = adv.commands.get(v.sysid)
                v.command(c.value if c is not None else 0.0)
        if engaged is not None and t >= engaged + after_s:
            v1.speed_mps = new_speed
        min_sep = min(min_sep, math.hypot(v1.north_m - v3.north_m, v1.east_m - v3.east_m))
        v1.step(dt)
        v3.step(dt)
        t += dt
        k += 1
    return out, min_sep


def test_a_speed_ratio_drift_mid_resolution_keeps_the_commands_flowing():
    cfg = scene.config()
    v1, v3 = scene.meeting(cfg, 1, 3, 90.0, 18.0, 5.0)
    advs, min_sep = _fly_with_speed_change(cfg, v1, v3, 70.0, 23.0, after_s=0.5)
    res = [a for a in advs if a.state is S.RESOLUTION]
    engaged = res[0]
    assert "engage" in engaged.events and 0.25 < engaged.nondimensional.speed_ratio < 0.3
    drifted = [a for a in res if a.tracks[1].speed_mps / a.tracks[0].speed_mps < 0.25]
    assert len(drifted) >= 10, "the drift happened during the resolution"
    # past the maneuver's closest approach: the held turns or straight flight, both commanded
    done = [a for a in drifted if "closest approach passed" in a.reason]
    for a in done:
        assert set(a.commands) == {1, 3}
    drifted = [a for a in drifted if a not in done]
    assert len(drifted) >= 5, "cycles still turning after the drift (here 9, at 10 Hz)"
    for a in drifted:
        assert a.nondimensional.speed_ratio == pytest.approx(NU_DRIFT, rel=1e-6)
        assert set(a.commands) == {1, 3} and a.error is None  # the old code: no command
        assert a.strategy is engaged.strategy and a.switches == 0
        s = engaged.strategy.value
        assert f"speed ratio 0.2174 outside [0.25, 4]: holding the committed {s}" in a.note
        assert "optimality not guaranteed" in a.note
        assert a.reason.startswith(f"holding {s}") and "outside [0.25, 4]" in a.reason
        assert a.to_dict()["note"] == a.note
    # while still converging, the predicted miss is evaluated at the actual ratio, not refused
    converging = [a for a in drifted if a.time_to_cpa_s > 0 and a.predicted_miss_m is not None]
    assert len(converging) >= 5
    # where the old code refused (this is that situation)
    with pytest.raises(InvalidInputError, match=r"speed ratio 0\.2174 is outside"):
        outcomes(*pair_at(*drifted[0].tracks, drifted[0].time_s))
    # the pair was resolved, measured on the simulator's truth, and the prediction at the
    # drifted ratio was right (the kernel is exact at any ratio; the truth is integrated)
    assert S.CLEAR_OF_CONFLICT in [a.state for a in advs]
    assert min_sep >= 50.0
    assert min_sep == pytest.approx(converging[-1].predicted_miss_m, abs=2.0)


def test_a_new_engagement_outside_the_range_is_still_refused():
    """The same encounter with the plane at 23 m/s from the start: the conflict is reported
    (``traffic``) and at the last moment the advisor refuses with the existing message."""
    cfg = scene.config()
    v1, v3 = scene.meeting(cfg, 1, 3, 90.0, 23.0, 5.0)
    advisor = Advisor(cfg)
    advs = []
    for k in range(400):
        t = k * 0.1
        advs.append(advisor.update([v1.state(t), v3.state(t)], t))
        for _ in range(10):
            v1.step(0.01)
            v3.step(0.01)
    assert all(not a.commands for a in advs) and S.RESOLUTION not in [a.state for a in advs]
    refused = [a for a in advs if a.error]
    assert refused and all(a.state is S.TRAFFIC for a in refused)
    expected = SPEED_RATIO_MESSAGE.format(nu=NU_DRIFT)
    assert refused[0].error == expected
    assert refused[0].reason == f"conflict, cannot advise: {expected}"
