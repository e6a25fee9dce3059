"""Time on real systems: a state's age comes from its receipt unless the vehicle's clock agrees.

The messages are pymavlink's own, packed and parsed (``MAVLink(None)``); the vehicle's boot
clock and SYSTEM_TIME are set as ArduPlane SITL's were (≈3 s behind its host), as MAVProxy's
logs show them (≈1e5 s off), exact (lockstep), rebooting and leaping.
"""

from __future__ import annotations

import math
import random

import pytest

from link.mavlink import mavlink
from link.telemetry import (
    ACCEPT_AFTER_S,
    CLOCK_LAG_TOL_S,
    LinkVehicle,
    decode,
    vehicle_state,
)
from sim.faults import parse_faults

HOST0 = 1_765_000_000.0  # the host's unix time when the feed starts
BOOT0 = 37.0  # the vehicle's time since boot then, s
#: somewhere real: a position at exactly (0, 0) is ArduPilot's "no fix", not a position
LAT_E7, LON_E7 = -353632610, 1491652300

_mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
_mav.robust_parsing = True


def _wire(msg):
    """``msg`` packed by pymavlink and parsed back, as the link receives it."""
    buf = msg.pack(_mav)
    parser = mavlink.MAVLink(None)
    (out,) = parser.parse_buffer(buf)
    return out


def _feed(v, t0, t1, *, clock_error_s=0.0, latency_s=0.02, jitter_s=0.0, boot0=BOOT0, rng=None):
    """The vehicle's telemetry from host time ``t0`` to ``t1`` (s since HOST0): position and
    attitude at 20 Hz, SYSTEM_TIME at 1 Hz off by ``clock_error_s``, each received
    ``latency_s`` (+ up to ``jitter_s``) after it was sent. Returns the receipt time of the
    last position (advisor clock, s)."""
    rng = rng or random.Random(1)
    last = None
    for k in range(round(t0 * 20), round(t1 * 20)):
        t = k / 20
        boot_ms = round((boot0 + t) * 1000)
        recv = HOST0 + t + latency_s + rng.uniform(0, jitter_s)
        msgs = [
            mavlink.MAVLink_global_position_int_message(
                boot_ms, 520000000, -40000000, 100000, 0, 2000, 0, 0, 0
            ),
            mavlink.MAVLink_attitude_message(boot_ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        ]
        if k % 20 == 0:
            unix_us = round((HOST0 + t + clock_error_s) * 1e6)
            msgs.append(mavlink.MAVLink_system_time_message(unix_us, boot_ms))
        for m in msgs:
            decode(v, _wire(m), recv)
        last = recv
    return last


def _age(v, now):
    return now - vehicle_state(v).time_s


def test_a_clock_3_s_behind_does_not_make_fresh_data_stale():
    """ArduPlane SITL's SYSTEM_TIME ran 2.7-3.4 s behind its host: every state was 3 s old on
    arrival. Timed by its receipt it is as old as the link's latency."""
    v = LinkVehicle(1)
    now = _feed(v, 0.0, 10.0, clock_error_s=-3.0, latency_s=0.02, jitter_s=0.03)
    assert v.clock_source == "receipt"
    assert abs(v.clock_offset_error_s - (-3.02)) < 0.01
    assert 0.0 <= _age(v, now) <= 0.03 + 1e-6
    assert v.events == ["vehicle 1: its clock is 3.0 s behind the host's; using receive time"]


def test_a_clock_ahead_does_not_stamp_states_in_the_future():
    v = LinkVehicle(2)
    now = _feed(v, 0.0, 10.0, clock_error_s=+2.0)
    assert v.clock_source == "receipt"
    assert 0.0 <= _age(v, now) < 0.05
    assert len(v.events) == 1 and "2.0 s ahead of the host's" in v.events[0]


def test_a_clock_that_agrees_is_used_with_the_latency_it_shows():
    """SYSTEM_TIME within the tolerance: the vehicle's own stamp is believed, so the state is
    as old as it really is (its 0.3 s of latency included)."""
    v = LinkVehicle(1)
    now = _feed(v, 0.0, 10.0, clock_error_s=0.0, latency_s=0.3)
    assert v.clock_source == "system_time" and not v.events
    assert abs(_age(v, now) - 0.3) < 1e-3
    assert abs(v.clock_offset_error_s + 0.3) < 1e-3 < CLOCK_LAG_TOL_S


def test_a_log_clock_1e5_s_off_is_not_believed():
    """As in MAVProxy's logs of real multi-vehicle SITL: SYSTEM_TIME ~1e5 s off receipt."""
    v = LinkVehicle(3)
    now = _feed(v, 0.0, 5.0, clock_error_s=-1.1e5)
    assert v.clock_source == "receipt" and 0.0 <= _age(v, now) < 0.05
    assert "110000.0 s behind" in v.events[0]


def test_a_reboot_re_anchors_the_mapping():
    """The vehicle reboots (time_boot_ms back to ~0) and its clock comes up 3 s behind: the
    states after the reboot are fresh, not 30 s in the past nor in the future."""
    v = LinkVehicle(1)
    _feed(v, 0.0, 30.0)
    assert v.clock_source == "system_time"
    now = _feed(v, 31.0, 40.0, boot0=-30.0, clock_error_s=-3.0)  # boot 1 s at host 31 s
    assert 0.0 <= _age(v, now) < 0.05
    assert v.clock_source == "receipt"


def test_a_leap_of_the_boot_clock_never_makes_stale_data_fresh():
    """time_boot_ms leaps 100 s forward (no SYSTEM_TIME) and stays there. A boot clock cannot
    do that (one forged stamp used to drag the receipt offset a day back and make every true
    state after it stale): the leaped messages are dropped, counted, and taken once they have
    lasted ``ACCEPT_AFTER_S``; the state is never rejuvenated, and ages by at most that."""
    v = LinkVehicle(1)
    for k in range(100):
        t = k / 20
        boot = BOOT0 + t + (100.0 if k >= 50 else 0.0)
        msg = mavlink.MAVLink_global_position_int_message(
            round(boot * 1000), LAT_E7, LON_E7, 0, 0, 0, 0, 0, 0
        )
        decode(v, _wire(msg), HOST0 + t + 0.01)
        age = _age(v, HOST0 + t + 0.01)
        assert -1e-6 < age < ACCEPT_AFTER_S + 0.06
        if k >= 50 + ACCEPT_AFTER_S * 20 + 1:
            assert abs(age) < 1e-6  # taken: the receipt offset follows the new clock
    assert v.clock_source == "receipt"
    assert v.implausible["clock_jump"] == round(ACCEPT_AFTER_S * 20)
    assert any("jumped" in e and "ignored" in e for e in v.events)
    assert any("accepted" in e for e in v.events)


def test_one_forged_boot_time_changes_nothing():
    """The issue's forgery: a GLOBAL_POSITION_INT with time_boot_ms 0xFFFFFFFF and the true
    position every 2 s, among true messages: dropped and counted, every true state stays
    fresh (before: the receipt offset followed the forged stamp and every state after it
    was a day old, stale, no engagement)."""
    v = LinkVehicle(1)
    for k in range(200):
        t = k / 20
        boot_ms = 0xFFFFFFFF if k % 40 == 20 else round((BOOT0 + t) * 1000)
        msg = mavlink.MAVLink_global_position_int_message(boot_ms, LAT_E7, LON_E7, 0, 0, 0, 0, 0, 0)
        decode(v, _wire(msg), HOST0 + t + 0.01)
        age = _age(v, HOST0 + t + 0.01)
        # the true state of the message before stands at the forged one's instant
        assert age < 1e-6 if k % 40 != 20 else abs(age - 0.05) < 1e-6
    assert v.implausible["clock_jump"] == 5


def test_a_position_jump_beyond_the_speed_is_dropped_and_a_lasting_one_taken():
    """A vehicle at 20 m/s reported 5 km away for one message: dropped; the next true one is
    taken. Moved 5 km for good (an EKF reset): taken after ``ACCEPT_AFTER_S``."""
    v = LinkVehicle(1)
    dlat = round(5000.0 / 111_195.0 * 1e7)  # 5 km north, in degE7
    for k in range(120):
        t = k / 20
        far = k == 30 or k >= 60
        msg = mavlink.MAVLink_global_position_int_message(
            round((BOOT0 + t) * 1000), LAT_E7 + (dlat if far else 0), LON_E7, 0, 0, 2000, 0, 0, 0
        )
        decode(v, _wire(msg), HOST0 + t + 0.01)
        lat = vehicle_state(v).lat_rad
        moved = abs(lat - math.radians(LAT_E7 * 1e-7)) * 6_371_000.0
        if k < 60 + ACCEPT_AFTER_S * 20:
            assert moved < 1.0, k
        else:
            assert moved == pytest.approx(5000.0, rel=1e-3), k
    assert v.implausible["position_jump"] == 1 + round(ACCEPT_AFTER_S * 20)


def test_ages_are_never_negative_under_jitter():
    v = LinkVehicle(1)
    rng = random.Random(7)
    for second in range(20):
        now = _feed(
            v, second, second + 1, clock_error_s=-2.5, latency_s=0.01, jitter_s=0.2, rng=rng
        )
        assert _age(v, now) >= 0.0


def test_lockstep_stamps_keep_the_exact_system_time_mapping():
    """Lockstep: telemetry of tick t is stamped with the previous tick (t - 0.1 s); SYSTEM_TIME
    is the tick clock exactly, so it is trusted and a state's time is its tick's."""
    v = LinkVehicle(1)
    for k in range(1, 100):
        t = k * 0.1
        boot_ms = round((BOOT0 + t) * 1000)
        stamp = HOST0 + t - 0.1
        decode(
            v, _wire(mavlink.MAVLink_system_time_message(round((HOST0 + t) * 1e6), boot_ms)), stamp
        )
        msg = mavlink.MAVLink_global_position_int_message(boot_ms, LAT_E7, LON_E7, 0, 0, 0, 0, 0, 0)
        decode(v, _wire(msg), stamp)
        assert abs(vehicle_state(v).time_s - (HOST0 + t)) < 1e-6
    assert v.clock_source == "system_time" and not v.events


def test_the_simulator_takes_clock_mode_and_disarmed_faults():
    specs = parse_faults("1.clock=-3,2.clock=+2.5,2.mode=manual,1.disarmed=1", [1, 2])
    assert specs[1].clock_s == -3.0 and specs[2].clock_s == 2.5
    assert specs[2].mode == "MANUAL" and specs[1].mode is None
    assert specs[1].disarmed and not specs[2].disarmed
