"""Issue 11 in closed loop: partners that do not comply, a vehicle that may not be commanded,
and more than two vehicles, each a lockstep run over real UDP against the simulator (its own
truth: ``achieved_miss_m`` and every pair's ``pair_min_separation_m`` come from its physics).

Against the numbers before (issue 11's measurements on ``tie_break``: vehicle 1 refusing GUIDED
passed 39.4 m with no re-plan and no trace but a summary line; a partner that does not turn
went unnoticed; with three vehicles only the pair (1, 2) was advised): each fault is now named
with its reason within about a second of the command, the compliant vehicle re-plans alone,
and the miss achieved is at least the best one-sided miss available at that moment (the
re-plan's worse case over the partner holding its turn or flying straight)."""

from __future__ import annotations

import pytest

from pairadvisor.runs import simulate

REQUIRED_M = 50.0


@pytest.mark.parametrize(
    ("faults", "who", "kind", "within_s"),
    [
        ("1.refuse_guided", 1, "refused", 0.5),  # COMMAND_ACK DENIED: at the first cycle
        # the turn checks compare telemetry with the prediction for when it was measured
        # (late data is not a refusal), so a verdict waits for telemetry measured PERSIST_S
        # into the check: up to one telemetry period (0.04 s) and one cycle (0.1 s) more
        # than the 1.2 s these took when the latest state was taken as measured now
        ("2.no_turn", 2, "not_flown", 1.35),  # accepts GUIDED, flies straight on
        ("2.wrong_way", 2, "wrong_way", 1.35),  # flies the mirror of its command
    ],
)
def test_a_partner_that_does_not_comply_is_named_and_the_other_replans(faults, who, kind, within_s):
    r = simulate("tie_break", fast=True, faults=faults, record=False)
    assert r.noncompliant, f"{faults}: nothing noticed"
    v = r.noncompliant[0]
    assert v["sysid"] == who and v["kind"] == kind, v
    assert v["after_s"] <= within_s, v
    other = 3 - who
    assert v["one_sided"].startswith(f"V{other} ")
    # what it achieves against the best it could still do alone when it found out
    assert r.achieved_miss_m >= 0.97 * v["best_available_m"], (r.achieved_miss_m, v)
    assert "PA" not in v["reason"]


def test_a_late_downlink_is_not_a_partner_that_does_not_comply():
    """0.8 s of downlink latency (fresh enough to act on: the limit is 1 s) delays every
    HEARTBEAT and roll the advisor sees. Before, the monitor compared the late roll with the
    prediction for now and the HEARTBEAT sent before the mode change with GUIDED: crossing_90
    had three false verdicts (not_flown, not_guided), three engagements, 103.6 m achieved
    instead of 116.4 m."""
    r = simulate("crossing_90", fast=True, faults="latency=0.8", record=False)
    assert r.noncompliant == [], r.noncompliant
    assert r.engagements == 1 and r.strategy == "RL"


@pytest.mark.parametrize(
    ("fault", "kind"), [("2.no_turn", "not_flown"), ("2.wrong_way", "wrong_way")]
)
def test_a_partner_that_does_not_comply_behind_a_late_downlink_is_still_named(fault, kind):
    """The same 0.8 s of latency with a partner that really does not turn: it is named (later:
    its telemetry is 0.8 s old) and the pair still passes beyond the required miss. Before:
    a false verdict at once, then none when it mattered: 25.1 m (no_turn), 34.4 m (wrong_way),
    both under the 50 m required."""
    r = simulate("crossing_90", fast=True, faults=f"{fault},latency=0.8", record=False)
    assert r.noncompliant and r.noncompliant[0]["sysid"] == 2, r.noncompliant
    assert r.noncompliant[0]["kind"] == kind
    assert r.achieved_miss_m >= REQUIRED_M


def test_no_fault_no_verdict():
    r = simulate("tie_break", fast=True, record=False)
    assert r.noncompliant == [] and r.strategy == "LL"


def test_a_second_engagement_out_of_a_turn_the_other_way_is_no_verdict():
    """random_7, no fault: released at 39.5 s, vehicle 1 back in AUTO turns left at 17 deg/s
    when RL engages again at 43.3 s; it rolls right sooner than the model's latency says.
    Before: "vehicle 1 does not fly its turn (+4.2 deg/s for -9.5)" 0.5 s later (the
    prediction still turning left was checked) and vehicle 2 sent on alone."""
    r = simulate("random_7", fast=True, record=False)
    assert r.engagements == 2 and r.noncompliant == [], r.noncompliant
    assert r.achieved_miss_m >= REQUIRED_M


def test_a_vehicle_not_controlled_is_never_commanded():
    """``intruder``: head_on with vehicle 2 ``controlled = false``: vehicle 1 turns alone,
    vehicle 2 stays in AUTO (10) throughout, and the pair passes beyond the required miss."""
    r = simulate("intruder", fast=True, record=False)
    assert r.strategy.startswith("V1 ") and r.strategy.endswith(" alone")
    assert r.link["vehicles"]["2"]["mode"] == 10
    assert r.pairs["1-2"]["strategy"] == r.strategy
    assert r.achieved_miss_m >= REQUIRED_M


@pytest.mark.parametrize("name", ["three_way", "third_party", "four_way"])
def test_more_than_two_vehicles_keep_every_pair_apart(name):
    """Every pair is checked; the most urgent resolves cooperatively, a vehicle already
    resolving is an intruder to the others, and no plan is taken whose paths run into a third
    vehicle. Flying straight each scenario has a pair below 12 m; the whole run's smallest
    separation over all pairs is above the required miss."""
    r = simulate(name, fast=True, record=False)
    n = {"three_way": 3, "third_party": 3, "four_way": 4}[name]
    assert r.vehicles == list(range(1, n + 1))
    assert len(r.pair_min_separation_m) == n * (n - 1) // 2
    assert r.min_separation_m == min(r.pair_min_separation_m.values())
    assert r.min_separation_m >= REQUIRED_M, r.pair_min_separation_m
    assert r.pairs, "nothing engaged"
    # every simulated vehicle flies its commands: no verdict (four_way once had one, rightly:
    # a one-sided pair's release sent the quad another pair was turning back to AUTO)
    assert r.noncompliant == []
