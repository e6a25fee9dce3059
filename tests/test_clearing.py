"""Leaving ``traffic``: persistence and hysteresis (``advisor.physical.clearing``).

The pair is placed by hand, head-on at 18 m/s each with a chosen lateral offset, so the
straight-line miss *is* that offset and the closest approach is (720 - 36 t) / 36 s ahead: the
misses the advisor sees are known from the construction, not from the code. Updates come every
0.125 s (exact in binary, so the times compared with the 2 s persistence carry no rounding).
"""

from __future__ import annotations

import itertools
import tomllib

import pytest

from advisor.errors import ConfigError
from advisor.formats.airframe_file import parse_config
from advisor.physical.advisory import Advisor
from advisor.physical.advisory import AlertState as S
from advisor.physical.clearing import clearly_apart, traffic_hold
from advisor.physical.detection import Detection

import scene

DT = 0.125
#: The misses seen on ArduPilot SITL before engaging (47, 36, 2, 45, 50 m against 50 m), with
#: the fixes just above 50 m in between that made the state flip, then 51 m for 2.5 s: (miss m,
#: cycles).
JITTER = [(47, 6), (52, 6), (36, 6), (55, 6), (2, 6), (53, 6), (45, 6), (58, 6), (51, 20)]


def _head_on(cfg, t, miss_m, alt2=500.0):
    """Both vehicles at time ``t`` (s): 1 heading north from the origin, 2 heading south
    ``miss_m`` east of its track, the closest approach at t = 20 s."""
    v1 = scene.vehicle(cfg, 1, 18.0 * t, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 720.0 - 18.0 * t, miss_m, 180.0, 18.0, alt=alt2)
    return [v1.state(t), v2.state(t)]


def _fly(cfg, misses, **kw):
    adv = Advisor(cfg)
    out = []
    for k, m in enumerate(misses):
        out.append(adv.update(_head_on(cfg, k * DT, m, **kw), k * DT))
    return out


def _expand(segments):
    return [m for m, n in segments for _ in range(n)]


def test_jitter_near_the_required_miss_holds_traffic_until_clearly_clear():
    cfg = scene.config()
    misses = _expand([*JITTER, (65, 30)])
    advs = _fly(cfg, misses)
    conflict = [m < 50 for m in misses]
    # the input really flips: without a hold, the state would leave traffic four times
    assert sum(1 for a, b in itertools.pairwise(conflict) if a and not b) == 4
    k_last = max(k for k, c in enumerate(conflict) if c)  # the last conflict seen
    k_clear = next(
        k for k in range(k_last, len(misses)) if (k - k_last) * DT >= 2.0 and misses[k] >= 60
    )
    for k, a in enumerate(advs):
        assert a.state is (S.TRAFFIC if k < k_clear else S.CLEAR), (k, a.reason)
        assert not a.commands and a.error is None
    events = [e for a in advs for e in a.events]
    assert events.count("traffic") == 1 and events.count("clear") == 1
    assert advs[0].events == ("traffic",) and advs[k_clear].events == ("clear",)
    assert advs[k_clear].unresolved_miss_m == pytest.approx(65.0, abs=1e-6)
    # three cycles (0.375 s) after the last 47 m fix the pair shows 52 m: held, and said
    held = advs[8]
    assert held.unresolved_miss_m == pytest.approx(52.0, abs=1e-6)
    assert held.reason == "holding traffic: conflict cleared 0.4 s ago, clears after 2 s"
    assert held.to_dict()["state"] == "traffic"
    assert held.to_dict()["reason"].startswith("holding traffic")
    # more than 2 s after the last conflict, 51 m is still inside the hysteresis band
    band = next(a for k, a in enumerate(advs) if misses[k] == 51 and (k - k_last) * DT > 2.0)
    assert band.reason.startswith("holding traffic: straight-line miss 51 m, clears at 60 m")


def test_persistence_alone_holds_a_clearly_clear_pair_for_its_time():
    cfg = scene.config()
    advs = _fly(cfg, _expand([(40, 4), (80, 24)]))
    first_clear = next(k for k, a in enumerate(advs) if a.state is S.CLEAR)
    assert (first_clear - 3) * DT == pytest.approx(2.0)  # 2 s after the last conflict (k = 3)
    assert advs[first_clear - 1].reason.endswith("cleared 1.9 s ago, clears after 2 s")


def test_settings_change_the_hold():
    cfg = scene.config(clear_persistence_s=0.5, clear_hysteresis_m=0.0)
    advs = _fly(cfg, _expand([(40, 4), (51, 8)]))
    states = [a.state for a in advs]
    # 0.5 s after the last conflict (k = 3) and 51 m >= 50 + 0: clear at k = 7
    assert states == [S.TRAFFIC] * 7 + [S.CLEAR] * 5


def test_vertical_separation_clears_after_the_persistence():
    cfg = scene.config()
    adv = Advisor(cfg)
    seq = [(10.0, 500.0)] * 4 + [(10.0, 540.0)] * 20
    advs = [
        adv.update(_head_on(cfg, k * DT, m, alt2=alt), k * DT) for k, (m, alt) in enumerate(seq)
    ]
    first_clear = next(k for k, a in enumerate(advs) if a.state is S.CLEAR)
    assert (first_clear - 3) * DT == pytest.approx(2.0)
    assert advs[first_clear].reason == "vertically separated"


def test_entering_traffic_is_never_delayed():
    cfg = scene.config(clear_persistence_s=600.0, clear_hysteresis_m=1000.0)
    advs = _fly(cfg, _expand([(80, 3), (49, 1)]))
    assert [a.state for a in advs] == [S.CLEAR] * 3 + [S.TRAFFIC]
    assert advs[3].events == ("traffic",)


def _seen(time_to_cpa_s, miss_m, separated=False):
    return Detection(
        range_m=miss_m,
        time_to_cpa_s=time_to_cpa_s,
        unresolved_miss_m=miss_m,
        vertically_separated=separated,
        conflict=False,
    )


def test_clearly_apart_by_hand():
    s = scene.config().alerting  # 50 m required, 10 m hysteresis
    assert not clearly_apart(_seen(10.0, 59.9), s)
    assert clearly_apart(_seen(10.0, 60.0), s)
    assert clearly_apart(_seen(0.0, 55.0), s)  # the range is opening: no approach ahead
    assert clearly_apart(_seen(-3.0, 51.0), s)
    assert clearly_apart(_seen(10.0, 5.0, separated=True), s)
    assert traffic_hold(_seen(10.0, 70.0), 2.0, s) == ""
    assert traffic_hold(_seen(10.0, 70.0), 1.9, s).endswith("cleared 1.9 s ago, clears after 2 s")


def test_the_new_keys_default_and_are_validated():
    data = tomllib.loads(scene.CONFIG_TEXT)
    for k in ("clear_persistence_s", "clear_hysteresis_m"):
        data["alerting"].pop(k, None)
    s = parse_config(data, "old.toml").alerting  # an airframe file written before the keys
    assert (s.clear_persistence_s, s.clear_hysteresis_m) == (2.0, 10.0)
    for key, bad, fragment in [
        ("clear_persistence_s", -1.0, "clear_persistence_s must be in [0, 600], got -1.0"),
        ("clear_hysteresis_m", "ten", "clear_hysteresis_m must be a number, got 'ten'"),
        ("clear_hysteresis_m", 2e4, "clear_hysteresis_m must be in [0, 10000], got 20000.0"),
    ]:
        d = tomllib.loads(scene.CONFIG_TEXT)
        d["alerting"][key] = bad
        with pytest.raises(ConfigError) as e:
            parse_config(d, "bad.toml")
        assert str(e.value) == f"bad.toml: [alerting]: {fragment}"
