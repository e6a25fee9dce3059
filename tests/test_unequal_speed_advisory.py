"""The physical advisory at unequal speeds (issue 10): no refusal in [0.25, 4], the slower
vehicle's switch to straight flight scheduled and executed, and the miss flown by the
simulator's own dynamics (``sim.dynamics``, not the advisor's model) as predicted.

The pairs are the example file's: a 17 m/s trainer and a 10 m/s quad (ν = 0.59), as the issue
asks, and a fast and a slow fixed wing (the 22 m/s trainer against a 16 m/s one)."""

from __future__ import annotations

import json
import math

import pytest

from advisor.physical.advisory import Advisor
from advisor.physical.advisory import AlertState as S
from advisor.physical.encounter import pair_at
from advisor.physical.outcomes import outcomes

import scene
from rig import cli_process

REQUIRED_M = 50.0


@pytest.mark.parametrize(
    ("a", "b", "va", "vb", "crossing_deg"),
    [
        (1, 3, 17.0, 10.0, 180.0),  # trainer head-on with the quad
        (1, 3, 17.0, 10.0, 90.0),
        (1, 3, 17.0, 6.0, 120.0),  # ν = 0.35
        (1, 3, 18.0, 5.0, 60.0),  # ν = 0.28
        (1, 4, 22.0, 16.0, 135.0),  # a fast and a slow fixed wing
        (1, 4, 16.0, 22.0, 45.0),  # ν = 1.375: vehicle 1 is the slower
    ],
)
def test_mixed_speed_pairs_are_resolved_as_predicted(a, b, va, vb, crossing_deg):
    cfg = scene.config()
    v1, v2 = scene.meeting(cfg, a, b, crossing_deg, va, vb)
    run = scene.fly(cfg, v1, v2, 70.0)
    assert not [x.error for x in run.advisories if x.error], "no refusal in [0.25, 4]"
    assert run.states[:3] == [S.CLEAR, S.TRAFFIC, S.RESOLUTION]
    assert S.CLEAR_OF_CONFLICT in run.states
    engaged = run.first(S.RESOLUTION)
    assert abs(engaged.nondimensional.speed_ratio - vb / va) < 0.02
    assert run.min_separation_m >= REQUIRED_M
    # the prediction at engagement is what the simulator flew (roll-in and latency modelled),
    # or less: where ṙ passes within a hair of 0 before the predicted closest approach (the two
    # fixed wings here) the flown pair opens there, 135 m apart against 124 m predicted
    assert run.min_separation_m >= engaged.predicted_miss_m - 3.0
    if b == 3:
        assert run.min_separation_m == pytest.approx(engaged.predicted_miss_m, abs=3.0)


def _engaged_with_plan():
    """The trainer overtaking-crossing the quad at 10° (17 and 10 m/s, 30 m apart flying
    straight): the advisor engages LR with the quad (the slower, vehicle 3) switching to
    straight flight."""
    cfg = scene.config()
    return cfg, scene.meeting(cfg, 1, 3, 10.0, 17.0, 10.0, miss_m=30.0)


def test_the_slower_vehicles_switch_is_scheduled_executed_and_flown():
    cfg, (v1, v3) = _engaged_with_plan()
    run = scene.fly(cfg, v1, v3, 60.0)
    engaged = run.first(S.RESOLUTION)
    plan = engaged.outcomes[engaged.strategy].straight
    assert plan is not None and plan.sysid == 3 and plan.command_in_s > 0.0
    assert engaged.straight_sysid is None  # not yet: scheduled
    went = [x for x in run.advisories if "straight_flight" in x.events]
    assert len(went) == 1  # once, latched
    straight = went[0]
    assert straight.straight_sysid == 3 and straight.commands[3].value == 0.0
    assert straight.commands[1].value != 0.0  # the trainer still turns
    # within half a cycle of when the plan at engagement scheduled it (plus the latency)
    due = engaged.time_s + cfg.alerting.latency_s + plan.command_in_s
    assert abs(straight.time_s + cfg.alerting.latency_s - due) < 0.35
    later = [x for x in run.advisories if x.time_s > straight.time_s and x.state is S.RESOLUTION]
    assert later and all(x.commands[3].value == 0.0 for x in later)
    d = straight.to_dict()
    assert d["straight_sysid"] == 3 and "straight" in d["candidates"][engaged.strategy.value]
    # flown by the simulator: the miss predicted with the switch
    assert run.min_separation_m >= REQUIRED_M
    assert run.min_separation_m == pytest.approx(straight.predicted_miss_m, abs=1.0)


def test_the_switch_beats_the_constant_turns_here():
    """The same state at engagement: with the switch the predicted miss is larger than every
    constant max-rate pair's, both flown through the same roll-in model (here by 5 cm: at the
    last moment a real pair has little left to gain; the non-dimensional gains are in
    docs/unequal_speeds.md)."""
    cfg, (v1, v3) = _engaged_with_plan()
    advisor = Advisor(cfg)
    for k in range(600):
        t = k * 0.1
        adv = advisor.update([v1.state(t), v3.state(t)], t)
        if adv.state is S.RESOLUTION:
            break
        for _ in range(10):
            v1.step(0.01)
            v3.step(0.01)
    t_eff = adv.time_s + cfg.alerting.latency_s
    _, plain = outcomes(*pair_at(*adv.tracks, t_eff), family=False)
    _, fam = outcomes(*pair_at(*adv.tracks, t_eff))
    best_plain = max(o.predicted_miss_m for o in plain.values() if o.admissible)
    chosen = fam[adv.strategy]
    assert chosen.straight is not None
    assert chosen.predicted_miss_m > best_plain
    assert chosen.ideal_miss_m > max(o.ideal_miss_m for o in plain.values() if o.admissible)


def test_advise_answers_the_example_trainer_and_quad_at_their_own_speeds(tmp_path):
    """The issue's case: `pairadvisor advise` refused the example file's trainer (17 m/s) and
    quad (10 m/s), speed ratio 0.59. Head-on, 120 m apart, closing: now an advisory."""
    lat, lon = 47.0, 8.0
    dn = 120.0 / 111_195.0
    snap = {
        "time_s": 100.0,
        "vehicles": [
            {"sysid": 1, "lat_deg": lat, "lon_deg": lon, "alt_m": 500, "vn_mps": 17.0,
             "ve_mps": 0.0, "vd_mps": 0.0, "heading_deg": 0.0, "time_s": 100.0},
            {"sysid": 2, "lat_deg": lat + dn, "lon_deg": lon + 0.0001, "alt_m": 505,
             "vn_mps": -10.0, "ve_mps": 0.0, "vd_mps": 0.0, "heading_deg": 180.0,
             "time_s": 100.0},
        ],
    }  # fmt: skip
    f = tmp_path / "snap.json"
    f.write_text(json.dumps(snap))
    root = scene.__file__.rsplit("/tests/", 1)[0]
    p = cli_process("advise", str(f), "--airframes", f"{root}/examples/airframes.toml", "--json")
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    d = json.loads(out)
    assert d["state"] == "resolution" and d["error"] is None
    assert d["nondimensional"]["speed_ratio"] == pytest.approx(10.0 / 17.0, rel=1e-3)
    assert set(d["commands"]) == {"1", "2"}
    assert d["predicted_miss_m"] >= REQUIRED_M and math.isfinite(d["predicted_miss_m"])
    assert "unequal-speed family" in d["note"]


def test_the_recording_draws_the_switch_point(tmp_path):
    """The recorder fed the switch run's advisories: the chosen strategy's predicted paths carry
    the point where the slower vehicle goes straight, read back with rerun's own reader."""
    from test_recording import read_rrd

    from pairadvisor.recorder import Recorder

    cfg, (v1, v3) = _engaged_with_plan()
    advisor = Advisor(cfg)
    rrd = tmp_path / "switch.rrd"
    rec = Recorder(rrd)
    try:
        for k in range(400):
            t = k * 0.1
            states = [v1.state(t), v3.state(t)]
            adv = advisor.update(states, t)
            rec.cycle(1.7e9 + t, k, adv, states, REQUIRED_M, cfg.alerting.latency_s)
            for v in (v1, v3):
                c = adv.commands.get(v.sysid)
                v.command(c.value if c is not None else 0.0)
            for _ in range(10):
                v1.step(0.01)
                v3.step(0.01)
            if adv.state is S.CLEAR_OF_CONFLICT:
                break
    finally:
        rec.close()
    rows = read_rrd(rrd)
    points = [e for e in rows if e.endswith("/straight_from")]
    assert "/world/predicted/LR/straight_from" in points, sorted(rows)
    labels = [
        r
        for r in rows["/world/predicted/LR/straight_from"]
        if any("V3" in str(v) for v in r.values())
    ]
    assert labels, "the chosen strategy's switch point is labelled with the vehicle"


def test_the_switch_over_real_mavlink(tmp_path):
    """``quad_switch`` in lockstep over UDP with the simulator in its own process: the quad's
    straight-flight command goes out once, announced in words, and the pair stays apart (the
    simulator's truth)."""
    from pairadvisor.loop import AdvisoryLoop
    from sim.scenarios import get

    from rig import link_port, start_sim

    scenario = get("quad_switch")
    loop = AdvisoryLoop(scenario.config(), ["udpin:127.0.0.1:0"], fast=True)
    loop.keep_advisories = True
    said: list[str] = []
    announce = loop.link.announce
    loop.link.announce = lambda text, *a, **k: (said.append(text), announce(text, *a, **k))[1]
    sim = start_sim("quad_switch", f"udpout:127.0.0.1:{link_port(loop)}", duration=45.0)
    try:
        loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
    finally:
        out, _ = sim.communicate(timeout=30)
    went = [a for a in loop.advisories if "straight_flight" in a.events]
    assert len(went) == 1 and went[0].straight_sysid == 2
    assert went[0].commands[2].value == 0.0 and went[0].commands[2].kind == "yaw_rate"
    assert "PA V2 fly straight now" in said
    truth = json.loads(out)
    engaged = next(a for a in loop.advisories if "engage" in a.events)
    assert engaged.outcomes[engaged.strategy].straight is not None
    # the whole run, the mission legs after the release included (the miss of the maneuver
    # itself against its prediction: test_loop's every-scenario check, and the scene test above)
    assert truth["min_separation_m"] >= REQUIRED_M
