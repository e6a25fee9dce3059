"""A receipt-timed state is never younger than it is: the advisor's TIMESYNC round trip to each
vehicle bounds the delay on the way (``link.timesync``). Before, a vehicle whose clock was not
believed (here 10 s behind) behind a link of 1.2 s latency gave states that looked fresh, and
the advisor commanded from 1.2 s old data (crossing_90 flew RL at 68.6 m, limit 1 s)."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from advisor.physical.advisory import Advisor, AlertState
from advisor.physical.freshness import stale_reason, stale_sysids
from link.telemetry import LinkVehicle, vehicle_state
from link.timesync import (
    FORGET_AFTER_S,
    NO_TIMESYNC,
    PROBE_PERIOD_S,
    ROUND_TRIP_WINDOW_S,
    SILENT_AFTER_S,
    RoundTrips,
)
from pairadvisor import runs
from sim.scenarios import get
from tests.test_time import HOST0, _feed

import scene
from rig import needs_mavproxy, run_through_mavproxy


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


def test_asked_and_not_yet_answered_a_receipt_timed_state_is_of_unknown_age():
    v = LinkVehicle(1)
    now = _feed(v, 0.0, 10.0, clock_error_s=-10.0, latency_s=1.2)
    assert v.clock_source == "receipt"
    assert vehicle_state(v, now).age_known  # never asked (lockstep): receipt timing
    ts1 = v.round_trips.due(now)
    st = vehicle_state(v, now)
    assert not st.age_known and st.age_s(now) == math.inf
    assert stale_sysids([st], now, 1.0) == (1,)
    assert "vehicle 1 telemetry of unknown age" in stale_reason([st], (1,), now, 1.0)
    assert not v.round_trips.newly_silent(now + SILENT_AFTER_S - 0.1)
    assert v.round_trips.newly_silent(now + SILENT_AFTER_S)
    assert not v.round_trips.newly_silent(now + SILENT_AFTER_S + 1.0)  # said once
    v.round_trips.answer(ts1, now + 1.2)
    assert vehicle_state(v, now + 1.2).age_known
    v = LinkVehicle(2)  # a believed clock times its states whatever the round trips
    now = _feed(v, 0.0, 10.0, clock_error_s=0.0, latency_s=0.3)
    v.round_trips.due(now)
    assert v.clock_source == "system_time" and vehicle_state(v, now).age_known


def test_a_vehicle_at_rest_of_unknown_age_could_be_anywhere():
    """Speed × an infinite age is NaN for a vehicle at rest, and a NaN blind distance ruled
    every conflict out: 2 km away, hovering, of unknown age, is a possible conflict."""
    cfg = scene.config()
    far = scene.vehicle(cfg, 3, 2000.0, 0.0, 0.0, 0.0)
    own = scene.vehicle(cfg, 1, 0.0, 0.0, 90.0, 18.0)
    states = [own.state(0.0), dataclasses.replace(far.state(0.0), age_known=False)]
    adv = Advisor(cfg).update(states, 0.0)
    assert adv.stale == (3,) and adv.state is AlertState.TRAFFIC, adv.reason
    assert "of unknown age" in adv.reason and 3 not in adv.commands


def test_a_vehicle_that_never_answers_timesync_is_never_commanded_and_said_so():
    """Real time, vehicle 2 answering no TIMESYNC (``no_timesync``) and its clock 10 s off:
    every cycle with its state is stale (an unknown age), the link's events say why once,
    and vehicle 1, whose round trip is measured, is advised alone."""
    r = runs.simulate(
        "crossing_90",
        fast=False,
        faults="latency=0.3,clock=-10,2.no_timesync",
        duration=8.0,
        record=False,
    )
    vehicles = r.link["vehicles"]
    assert vehicles["2"]["round_trip_s"] is None
    assert vehicles["1"]["round_trip_s"] == pytest.approx(0.3, abs=0.15)
    waiting = r.cycle_ms_by_state.get("waiting", {}).get("cycles", 0)
    assert r.stale_cycles["2"] == r.cycles - waiting
    assert r.stale["unknown_age"] >= r.cycles - waiting - 15  # SYSTEM_TIME's first 0.1 s, ...
    assert [e for e in r.link["events"] if "TIMESYNC" in e] == [f"vehicle 2: {NO_TIMESYNC}"]
    assert "clear" not in r.states


@needs_mavproxy
def test_through_mavproxy_the_round_trip_is_the_vehicles(tmp_path):
    """Real time, sim → MAVProxy → run: MAVProxy forwards the advisor's TIMESYNC requests to
    the vehicles and their answers back (it does not answer them itself), so the round trip
    measured is the vehicle's, its 0.6 s downlink latency included."""
    af = tmp_path / "airframes.toml"
    af.write_text(get("crossing_90").airframe_toml())
    run, _ = run_through_mavproxy(
        tmp_path,
        "crossing_90",
        af,
        tmp_path / "mavproxy.tlog",
        sim_args=("--duration", "10", "--faults", "latency=0.6,clock=-10"),
        run_args=("--duration", "8"),
        fast=False,
    )
    assert run.returncode == 0, run.stderr
    for v in json.loads(run.stdout)["link"]["vehicles"].values():
        assert v["clock"] == "receipt"
        assert v["round_trip_s"] == pytest.approx(0.6, abs=0.15)
