"""The compliance monitor on hand-made telemetry, and the advisor's one-sided re-plan.

Each verdict is checked against what the roll-in model says the vehicle should be doing: a
trainer (90 deg/s roll rate, 45 deg bank) told at t = 0 to turn right reaches half its turn
rate 0.3 s (latency) + 0.25 s later; flown as told it is never judged, flying straight or the
mirror of its command it is, within about a second."""

from __future__ import annotations

import dataclasses
import math

import pytest

from advisor.formats.airframe_file import default_file_text, parse_config
from advisor.physical.advisory import Advisor
from advisor.physical.answer import AlertState as S
from advisor.physical.compliance import ComplianceMonitor, Conduct
from advisor.physical.roll_in import profile

import scene


def _track(cfg, rate: float, t: float):
    v = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    adv = Advisor(cfg)
    tr = adv._tracks([v.state(t), scene.vehicle(cfg, 2, 900.0, 0.0, 180.0, 18.0).state(t)], t)[0]
    return dataclasses.replace(tr, turn_rate=rate)


def _run(cfg, flown, conduct=None, t_end=2.0, dt=0.1, rate0=0.0):
    """Feed the monitor 10 Hz tracks whose turn rate is ``flown(t, predicted)``, told at t = 0
    to turn right from the turn rate ``rate0`` (rad/s); the verdict."""
    mon = ComplianceMonitor(latency_s=0.3)
    start = _track(cfg, rate0, 0.0)
    mon.command(start, +1, 0.0)
    pred = profile(start.airframe, start.speed_mps, rate0, +1, 0.3)
    t = 0.0
    while t <= t_end + 1e-9:
        tr = _track(cfg, flown(t, pred.rate_at(t)), t)
        v = mon.check({1: tr}, {1: conduct or Conduct(guided=True)}, (), t)
        if v is not None:
            return v
        t = round(t + dt, 9)
    return None


def test_a_vehicle_flying_its_command_is_never_judged():
    cfg = scene.config()
    assert _run(cfg, lambda t, p: p, t_end=5.0) is None
    # 30 % off the prediction (a slower roll than modelled) is within the margin
    assert _run(cfg, lambda t, p: 0.7 * p, t_end=5.0) is None


def test_straight_flight_is_not_flown_within_a_second():
    cfg = scene.config()
    v = _run(cfg, lambda t, p: 0.0)
    assert v is not None and v.kind == "not_flown" and v.sysid == 1
    assert v.after_s <= 1.0


def test_the_mirror_of_the_command_is_the_wrong_way_within_a_second():
    cfg = scene.config()
    v = _run(cfg, lambda t, p: -p)
    assert v is not None and v.kind == "wrong_way" and "wrong way" in v.reason
    assert v.after_s <= 1.0


def test_a_refused_mode_change_is_named_at_once_and_a_missing_guided_after_the_grace():
    cfg = scene.config()
    v = _run(cfg, lambda t, p: p, Conduct(guided=False, refused="COMMAND_ACK DENIED"))
    assert v.kind == "refused" and v.after_s == 0.0 and "DENIED" in v.reason
    v = _run(cfg, lambda t, p: p, Conduct(guided=False))
    assert v.kind == "not_guided" and v.after_s == pytest.approx(1.0)


def test_a_turn_reversed_faster_than_modelled_is_not_a_verdict():
    """Told to turn right out of a full left turn, the vehicle rolls through wings level 0.4 s
    ahead of the model (its command took effect at once, not after the configured 0.3 s of
    latency: the simulator's lockstep does that, a fast link too). While the
    prediction still turns left, there is nothing yet to check in the commanded sense: before,
    the check started on the size of the predicted rate alone (random_7's second engagement:
    "does not fly its turn (+4.2 deg/s for -9.5)", a vehicle doing what it was told)."""
    cfg = scene.config()
    start = _track(cfg, 0.0, 0.0)
    left = -start.max_turn_rate
    pred = profile(start.airframe, start.speed_mps, left, +1, 0.3)
    assert _run(cfg, lambda t, p: pred.rate_at(t + 0.4), rate0=left, t_end=4.0) is None
    # flying on in its left turn is still found out, once the right turn is due
    v = _run(cfg, lambda t, p: left, rate0=left, t_end=4.0)
    assert v is not None and v.kind == "wrong_way"


def test_one_noisy_sample_is_not_a_verdict():
    """A single cycle of zero rate (a late roll message) in the middle of a good turn."""
    cfg = scene.config()
    assert _run(cfg, lambda t, p: 0.0 if abs(t - 0.8) < 0.01 else p, t_end=3.0) is None


def test_the_advisor_replans_alone_when_the_partner_does_not_turn():
    """Head-on, 4 s apart (past the last moment): both commanded; vehicle 2's telemetry then
    shows it flying straight: within about a second vehicle 1 alone, with a sense whose
    worse-case miss is the one-sided plan's, and vehicle 2 told to fly straight."""
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 150.0, 20.0, 180.0, 18.0)
    adv = Advisor(cfg)
    first = adv.update([v1.state(0.0), v2.state(0.0)], 0.0)
    assert first.state is S.RESOLUTION and set(first.commands) == {1, 2}
    bank = first.commands[1].value
    v1.command(bank)  # vehicle 1 flies its command, vehicle 2 does not
    found = None
    t = 0.0
    for _ in range(20):
        v1.step(0.1)
        v2.step(0.1)
        t = round(t + 0.1, 9)
        a = adv.update([v1.state(t), v2.state(t)], t, conduct={1: Conduct(True), 2: Conduct(True)})
        if "non_compliant" in a.events:
            found = a
            break
    assert found is not None, "vehicle 2 flying straight was never noticed"
    assert found.time_s <= 1.3
    assert found.noncompliant[0].sysid == 2 and found.noncompliant[0].kind == "not_flown"
    assert found.alone is not None and found.alone.sysid == 1
    assert found.commands[2].value == 0.0  # told to fly straight
    assert math.copysign(1, found.commands[1].value) == found.alone.sense
    assert found.predicted_miss_m == found.alone.miss_m


def test_controlled_false_is_read_and_the_other_vehicle_resolves_alone():
    text = default_file_text({1: "trainer", 2: "surveyor"}).replace(
        '2 = "surveyor"', '2 = { airframe = "surveyor", controlled = false }'
    )
    import tomllib

    cfg = parse_config(tomllib.loads(text))
    assert cfg.uncontrolled == frozenset({2}) and cfg.vehicles[2] == "surveyor"
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 18.0)
    v2 = scene.vehicle(cfg, 2, 150.0, 20.0, 180.0, 18.0)
    a = Advisor(cfg).update([v1.state(0.0), v2.state(0.0)], 0.0)
    assert a.state is S.RESOLUTION and "one_sided" in a.events
    assert set(a.commands) == {1} and a.alone.sysid == 1 and a.strategy is None
    with pytest.raises(Exception, match="controlled must be true or false"):
        parse_config(tomllib.loads(text.replace("controlled = false", 'controlled = "no"')))


def test_a_mode_verdict_is_lifted_by_guided_a_turn_verdict_never():
    """``refused`` / ``not_guided`` are lifted once the HEARTBEAT shows GUIDED (the mode it
    reports is what it flies); ``wrong_way`` stands however well it flies afterwards."""
    cfg = scene.config()
    for conduct, kind in (
        (Conduct(guided=False, refused="COMMAND_ACK DENIED"), "refused"),
        (Conduct(guided=False), "not_guided"),
    ):
        mon = ComplianceMonitor(latency_s=0.3)
        mon.command(_track(cfg, 0.0, 0.0), +1, 0.0)
        t, v = 0.0, None
        while v is None and t < 2.0:
            t = round(t + 0.1, 9)
            v = mon.check({1: _track(cfg, 0.0, t)}, {1: conduct}, (), t)
        assert v is not None and v.kind == kind
        assert mon.complied_since(1) is None
        back = dataclasses.replace(conduct, guided=True)
        assert mon.check({1: _track(cfg, 0.0, t + 0.1)}, {1: back}, (), t + 0.1) is None
        assert mon.verdicts == {} and mon.complied_since(1)[0] == pytest.approx(t + 0.1)
    mon = ComplianceMonitor(latency_s=0.3)
    mon.command(_track(cfg, 0.0, 0.0), +1, 0.0)
    t, v = 0.0, None
    while v is None and t < 2.0:
        t = round(t + 0.1, 9)
        v = mon.check({1: _track(cfg, -0.3, t)}, {1: Conduct(guided=True)}, (), t)
    assert v is not None and v.kind == "wrong_way"
    for _ in range(20):
        t = round(t + 0.1, 9)
        assert mon.check({1: _track(cfg, 0.0, t)}, {1: Conduct(guided=True)}, (), t) is None
    assert 1 in mon.verdicts and mon.complied_since(1) is None
