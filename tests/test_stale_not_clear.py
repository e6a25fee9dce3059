"""Stale is not clear, over real UDP in lockstep: a downlink uniformly 1.2 s late (the
simulator's ``latency=1.2``, its SYSTEM_TIME on the advisor's clock) is 1.2 s old data, more
than ``max_state_age_s`` (1 s): the advisor never commands from it, and while the pair is in
conflict it says ``traffic`` with the reason, never ``clear``; the summary counts it. 0.8 s
late is fresh enough: dead-reckoned by its true age, it resolves the conflict.

Before: the 1.2 s old states were timed by their receipt (the link sets aside a SYSTEM_TIME
that lags its receipts), so they looked fresh and were flown on as if current: no stale cycle
after the first 5 s, its positions 24 m behind; at 0.8 s the achieved miss was 85.8 m for a
predicted 108.8 m."""

from __future__ import annotations

import pytest

from advisor.physical.advisory import AlertState
from pairadvisor.loop import AdvisoryLoop
from sim.scenarios import get

from rig import link_port, start_sim


def _run(faults: str, duration_s: float):
    scenario = get("crossing_90")
    loop = AdvisoryLoop(scenario.config(), ["udpin:127.0.0.1:0"], fast=True)
    loop.keep_advisories = True
    sim = start_sim(
        "crossing_90", f"udpout:127.0.0.1:{link_port(loop)}", duration=duration_s, faults=faults
    )
    try:
        summary = loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
    finally:
        sim.wait(timeout=30)
    return loop.advisories, summary.to_dict()


def test_uniformly_late_data_is_stale_not_clear():
    # the pair, flown straight, pass 8.5 m apart at t = 39.7 s (50 m required)
    advisories, d = _run("latency=1.2", 45.0)
    assert d["commands_sent"] == 0 and d["engagements"] == 0  # never from stale data
    first = next(i for i, a in enumerate(advisories) if a.state is AlertState.TRAFFIC)
    later = advisories[first:]
    assert all(a.state is AlertState.TRAFFIC for a in later)
    near = [a for a in later if a.range_m is not None and a.range_m < 200.0]
    assert near and all(a.stale == (1, 2) for a in near)
    assert all("vehicle 2 telemetry 1.2 s old" in a.reason for a in near[5:])
    s = d["stale"]
    assert s["in_conflict"] >= len(later) - 1 and s["cycles"] >= s["in_conflict"]
    assert 1.15 <= s["max_age_s"] <= 1.3, s
    assert "telemetry 1.2 s old" in s["reason"] and "no command" in s["reason"]
    assert d["stale_cycles"]["2"] == s["cycles"]


@pytest.mark.parametrize("latency", [0.8])
def test_late_but_fresh_enough_data_is_resolved(latency):
    _, d = _run(f"latency={latency}", 45.0)
    assert d["engagements"] >= 1 and d["commands_sent"] > 0
    assert not d["stale"] and not d["stale_cycles"]
    assert AlertState.RESOLUTION.value in d["states"]
