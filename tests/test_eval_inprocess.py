"""The in-process path of ``eval`` (``link.memory``, ``sim.stepped``, ``pairadvisor.inprocess``):
the same bytes, the same loop, the same simulator as over UDP, and so the same encounter."""

from __future__ import annotations

import pytest

from link.errors import EndpointError
from link.mavlink import mavlink, open_endpoint, receive
from link.memory import connect
from pairadvisor.inprocess import simulate_inprocess
from pairadvisor.runs import RunError, simulate


def test_memory_pair_carries_datagrams_as_udp_does():
    a = open_endpoint("mem:t1", 1, 1)
    b = open_endpoint("mem:t1", 250, 191)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    hb = mavlink.MAVLink_heartbeat_message(1, 3, 0, 0, 4, 3).pack(mav)
    a.write(hb)
    a.write(b"\xfd\x30garbage")  # a malformed datagram: counted once, cannot eat the next
    a.write(hb)
    msgs, bad = receive(b)
    assert [m.get_type() for m in msgs] == ["HEARTBEAT", "HEARTBEAT"] and bad == 1
    assert receive(b) == ([], 0)
    with pytest.raises(EndpointError, match="both ends"):
        connect("t1")
    a.close()
    b.close()
    c = connect("t1")  # free again once both ends are closed
    c.close()


#: What a run reports that depends on the wall clock, not on the encounter: the cycle's cost,
#: and the link's and the simulator's message counts (over UDP the simulator repeats an
#: instant's telemetry after 1 s of waiting on the wall: lost stream answers, a loaded host).
_WALL = {"cycle_ms_p50", "cycle_ms_p99", "cycle_ms_by_state", "link", "sim", "recording", "tlog"}


@pytest.mark.parametrize(("seed", "faults"), [(11, None), (12, "loss=0.05,latency=0.2,2.no_turn")])
def test_same_encounter_in_process_and_over_udp(seed, faults):
    from dataclasses import asdict

    a = asdict(simulate_inprocess(f"random_{seed}", seed=seed, faults=faults))
    b = asdict(simulate(f"random_{seed}", fast=True, seed=seed, faults=faults, record=False))
    assert a["engagements"] >= 1 and a["cycles"] > 800  # a real encounter, resolved
    assert {k: v for k, v in a.items() if k not in _WALL} == {
        k: v for k, v in b.items() if k not in _WALL
    }
    assert a["sim"]["faults"] == b["sim"]["faults"]  # the same seeded downlink


def test_bad_scenario_and_faults_are_one_line_errors():
    with pytest.raises(RunError, match="unknown scenario"):
        simulate_inprocess("nowhere")
    with pytest.raises(RunError, match="simulator failed"):
        simulate_inprocess("random_1", faults="loss=2")


def _textbook_rk4(model, y, s, h, rate):
    """Classical RK4 on ``model._derivative``, as the simulator integrated before its stages
    were written out (the reference the fast one must match bit for bit)."""
    f = model._derivative
    k1 = f(y, s, rate)
    k2 = f(tuple(a + 0.5 * h * b for a, b in zip(y, k1, strict=True)), s + 0.5 * h, rate)
    k3 = f(tuple(a + 0.5 * h * b for a, b in zip(y, k2, strict=True)), s + 0.5 * h, rate)
    k4 = f(tuple(a + h * b for a, b in zip(y, k3, strict=True)), s + h, rate)
    return tuple(
        a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)
    )


@pytest.mark.parametrize("name", ["head_on", "trainer_quad"])
def test_the_simulators_written_out_rk4_is_the_textbook_one_bit_for_bit(name):
    import numpy as np

    from sim.scenarios import get

    rng = np.random.default_rng(5)
    for v in get(name).vehicles():
        m = v.model
        for _ in range(300):
            m.target = float(rng.uniform(-0.6, 0.6))
            if not m.spec.is_fixed_wing:
                m.vel_target = tuple(rng.uniform(-15, 15, 2))
                m.accel_ff = tuple(rng.uniform(-2, 2, 2))
            n = 4 if m.spec.is_fixed_wing else 6
            y = tuple(float(x) for x in rng.uniform(-1, 1, n) * [500, 500, 3, 0.5, 15, 15][:n])
            lag = m.spec.control_rate_limit is None  # the lag, else a rate limit's rate
            rate = None if lag else float(rng.choice([0.0, rng.uniform(-1, 1)]))
            s, h = float(rng.uniform(0, 0.01)), float(rng.uniform(1e-4, 0.002))
            assert m._rk4(y, s, h, rate) == _textbook_rk4(m, y, s, h, rate)


def test_an_encounter_that_ends_engaged_is_given_back_without_waiting(monkeypatch):
    """random_1000004 ends with both vehicles still in GUIDED: they are asked back to AUTO (10)
    as always, but the simulator has ended and nothing is left to answer, so the give-back
    reads the link no more. Before: it polled a dead link until ``GIVE_BACK_WAIT_S`` (3 s of
    wall per such encounter, over 500 000 polls in process, three times the encounter itself)."""
    from link.pair import PairLink
    from pairadvisor.loop import AdvisoryLoop

    polls = {"in_give_back": 0}
    inside = {"on": False}
    poll, give_back = PairLink.poll, AdvisoryLoop._give_back

    def counted_poll(self, timeout_s):
        polls["in_give_back"] += inside["on"]
        return poll(self, timeout_s)

    def watched_give_back(self):
        inside["on"] = True
        try:
            return give_back(self)
        finally:
            inside["on"] = False

    monkeypatch.setattr(PairLink, "poll", counted_poll)
    monkeypatch.setattr(AdvisoryLoop, "_give_back", watched_give_back)
    r = simulate_inprocess("random_1000004")
    assert r.given_back == {"1": 10, "2": 10}
    assert polls["in_give_back"] == 0
