"""A receipt-timed state is never younger than it is: the advisor's TIMESYNC round trip to each
vehicle bounds the delay on the way (``link.timesync``). Before, a vehicle whose clock was not
believed (here 10 s behind) behind a link of 1.2 s latency gave states that looked fresh, and
the advisor commanded from 1.2 s old data (crossing_90 flew RL at 68.6 m, limit 1 s)."""

from __future__ import annotations

import pytest

from link.telemetry import LinkVehicle, vehicle_state
from link.timesync import FORGET_AFTER_S, PROBE_PERIOD_S, ROUND_TRIP_WINDOW_S, RoundTrips
from pairadvisor import runs
from tests.test_time import HOST0, _feed


def test_requests_are_due_once_a_period_and_answers_matched_by_their_ts1():
    rt = RoundTrips()
    a = rt.due(100.0)
    assert a is not None and rt.due(100.0 + PROBE_PERIOD_S / 2) is None
    b = rt.due(100.0 + PROBE_PERIOD_S)
    assert b is not None and b != a
    assert rt.answer(12345, 101.5) is None  # nobody's request: another sender's, a forgery
    assert rt.answer(b, 101.3) == pytest.approx(0.3)
    assert rt.answer(b, 101.4) is None  # a repeat of that answer counts once
    assert rt.answer(a, 101.6) == pytest.approx(1.6)
    assert rt.bound_s(101.6) == pytest.approx(0.3) and rt.last_s == pytest.approx(1.6)


def test_the_bound_is_the_least_recent_round_trip_then_the_latest():
    rt = RoundTrips()
    for k, rtt in enumerate([0.05, 1.2, 1.3, 1.25]):
        t = 10.0 * k
        ts1 = rt.due(t)
        rt.answer(ts1, t + rtt)
    # each answer 10 s apart: only the latest is within the window
    assert rt.bound_s(30.0 + 1.25) == pytest.approx(1.25)
    assert rt.bound_s(30.0 + 1.25 + ROUND_TRIP_WINDOW_S + 1) == pytest.approx(1.25)  # latest
    rt = RoundTrips()
    ts1 = rt.due(0.0)
    assert rt.answer(ts1, FORGET_AFTER_S + 1.0) == pytest.approx(FORGET_AFTER_S + 1.0)
    late = rt.due(PROBE_PERIOD_S)
    rt.due(PROBE_PERIOD_S + FORGET_AFTER_S + 1.0)  # the earlier request is forgotten now
    assert rt.answer(late, PROBE_PERIOD_S + FORGET_AFTER_S + 2.0) is None


def test_a_receipt_timed_state_is_stamped_older_by_the_round_trip():
    v = LinkVehicle(1)
    now = _feed(v, 0.0, 10.0, clock_error_s=-10.0, latency_s=1.2)  # clock not believed
    assert v.clock_source == "receipt"
    assert now - vehicle_state(v).time_s < 0.01  # receipt timing alone: it looks fresh
    ts1 = v.round_trips.due(now - 1.2)
    v.round_trips.answer(ts1, now)  # a request answered 1.2 s later (the downlink's delay)
    assert now - vehicle_state(v, now).time_s == pytest.approx(1.2, abs=0.01)


def test_a_believed_clock_is_not_moved():
    v = LinkVehicle(1)
    now = _feed(v, 0.0, 10.0, clock_error_s=0.0, latency_s=0.3)
    assert v.clock_source == "system_time"
    ts1 = v.round_trips.due(now - 0.6)
    v.round_trips.answer(ts1, now)
    assert now - vehicle_state(v, now).time_s == pytest.approx(0.3, abs=1e-3)
    assert now > HOST0


@pytest.mark.parametrize(("latency_s", "stale"), [(1.2, True), (0.3, False)])
def test_in_real_time_a_slow_link_behind_a_wrong_clock_is_stale(latency_s, stale):
    r = runs.simulate(
        "crossing_90",
        fast=False,
        faults=f"latency={latency_s},clock=-10",
        duration=12.0,
        record=False,
    )
    vehicles = r.link["vehicles"]
    for v in vehicles.values():
        assert v["clock"] == "receipt"
        assert v["round_trip_s"] == pytest.approx(latency_s, abs=0.15)
    # SYSTEM_TIME is used for the first 0.1 s, not yet judged (link.telemetry): those cycles
    # are stale whatever the latency. Then, until the first answer, receipt timing alone: the
    # first state arrives after the latency, the first request goes then and its answer comes
    # back after the latency again, so ~2.4 s (24 cycles) + a cycle or two without a bound.
    # From the answer on, every cycle is stale on the slow link, none on the fast one.
    cycles = {int(k): n for k, n in r.stale_cycles.items()}
    if stale:
        assert min(cycles.values()) >= r.cycles - 35, (cycles, r.cycles)
        assert r.commands_sent == 0 and "clear" not in r.states[1:]
    else:
        assert max(cycles.values(), default=0) < 20, (cycles, r.cycles)
