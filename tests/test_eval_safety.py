"""The safety figures of ``eval``: the unequipped miss in closed form (checked against the
simulator flying the pair with no advisor), the risk ratio and its interval (golden values
from the binomial tables, not from the code), and the encounter model's draws."""

from __future__ import annotations

import math

import pytest

from pairadvisor.montecarlo.safety import risk_ratio
from sim.encounter_model import draw, draw_faults, straight_cpa
from sim.faults import parse_faults
from sim.scenarios import Start, random_scenario
from sim.server import SimServer


def test_straight_cpa_of_a_hand_made_head_on():
    # 1000 m apart head-on at 10 m/s each, vehicle 2 offset 30 m east: 30 m after 50 s
    a = Start(1, "trainer", 0.0, 0.0, 0.0, 10.0)
    b = Start(2, "trainer", 1000.0, 30.0, 180.0, 10.0)
    d, t = straight_cpa((a, b), 90.0)
    assert d == pytest.approx(30.0, abs=1e-9) and t == pytest.approx(50.0, abs=1e-9)
    # the run ends first (20 s): where they are then, 600 m apart
    d, t = straight_cpa((a, b), 20.0)
    assert t == 20.0 and d == pytest.approx(math.hypot(600.0, 30.0))


@pytest.mark.parametrize("seed", [0, 11, 12, 40])
def test_straight_cpa_is_what_the_simulator_flies_without_an_advisor(seed):
    sc = random_scenario(seed)
    d, t = straight_cpa(sc.starts, sc.duration_s)
    server = SimServer(sc, [f"mem:nocas-{seed}"], fast=True)
    server.truth.update(0.0, *server.vehicles)
    while server.t < sc.duration_s - 1e-9:  # physics only: nobody answers, nobody commands
        server._step()
    assert server.truth.min_separation_m == pytest.approx(d, abs=0.5)
    assert server.truth.time_of_min_s == pytest.approx(t, abs=0.2)
    for c in server.conns:
        c.close()


def test_risk_ratio_with_no_nmac_under_the_logic_is_zero_with_the_exact_upper_bound():
    # 0 NMACs in 100 with the logic, 20 unequipped: Clopper-Pearson one-sided 97.5 % upper
    # bound of 0/100 is 3.62 % (binomial tables), over 20 %
    ratio, ci = risk_ratio([False] * 100, [True] * 20 + [False] * 80)
    assert ratio == 0.0
    assert ci[0] == 0.0 and ci[1] == pytest.approx(0.0362 / 0.20, rel=2e-3)


def test_risk_ratio_and_a_paired_interval_inside_the_unpaired_one():
    # 1000 encounters: 100 unequipped NMACs, of which the logic keeps 30 (and adds 5 others)
    unequipped = [True] * 100 + [False] * 900
    logic = [True] * 30 + [False] * 70 + [True] * 5 + [False] * 895
    ratio, (lo, hi) = risk_ratio(logic, unequipped)
    assert ratio == pytest.approx(0.35)
    # Katz's log interval treats the two as independent samples (wider than paired):
    # exp(ln 0.35 ± 1.96 sqrt(1/35 - 1/1000 + 1/100 - 1/1000)) = [0.2406, 0.5092]
    assert 0.2406 < lo < 0.35 < hi < 0.5092
    assert risk_ratio(logic, unequipped) == (ratio, [lo, hi])  # seeded: it repeats
    assert risk_ratio([True], [False]) == (None, [None, None])  # no unequipped NMAC


def test_the_model_keeps_each_seeds_encounter_and_draws_faults_apart():
    d = draw(11)
    assert (d.a, d.b) == ("trainer", "surveyor") and d.alt_offset_m == 0.0
    assert 15.5 <= d.va <= 19.0 and 60.0 <= d.crossing_deg <= 300.0 and abs(d.miss_m) <= 40
    drawn = [draw_faults(s) for s in range(400)]
    assert drawn == [draw_faults(s) for s in range(400)]  # reproducible
    for f in drawn:
        if f:
            parse_faults(f, [1, 2])  # every drawn string is the simulator's syntax
    none = sum(f is None for f in drawn)
    no_turn = sum("2.no_turn" in (f or "") for f in drawn)
    assert 0.35 * 400 < none < 0.5 * 400  # 1/2 × 0.85 comply, no telemetry faults
    assert 0.03 * 400 < no_turn < 0.12 * 400  # 7 %


def test_an_encounter_that_cannot_be_flown_is_named_not_the_end_of_the_run():
    from pairadvisor.montecarlo.encounters import Settings, run_seed
    from pairadvisor.montecarlo.summary import summarize

    bad = run_seed(3, Settings(faults="loss=2"))  # the simulator refuses: a RunError
    assert bad["seed"] == 3 and "simulator failed" in bad["error"]
    s = summarize([bad], faults="loss=2", wall_s=1.0)
    assert s.n == 0 and s.failed == [{"seed": 3, "error": bad["error"]}]
    assert s.risk_ratio is None
