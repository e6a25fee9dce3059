"""``demo --sitl``: real ArduPilot SITL vehicles resolved by the advisor, and the parts that
measure them.

The encounters need an ArduPilot tree built for SITL, named by ``PAIRADVISOR_SITL_DIR``
(nothing of ArduPilot is in this project), and a network namespace (root, or unprivileged
user namespaces): without them they are skipped, saying why. Each takes 2-3 minutes of real
time. The measuring parts (closest approach, roll tracking, geometry, the airframe file,
isolation) are checked against hand-computed geometry and run everywhere.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from advisor.formats.airframe_file import parse_config
from advisor.physical.geodesy import TangentPlane
from pairadvisor.sitl import airframes, truth
from pairadvisor.sitl.launch import ENV, SitlNotFoundError, find_tree
from pairadvisor.sitl.scenarios import HOME_LAT_DEG, HOME_LON_DEG, SCENARIOS

from rig import ROOT, cli


def _sitl_missing() -> str | None:
    try:
        find_tree(None, ("plane", "copter"))
    except SitlNotFoundError as e:
        return str(e)
    probe = subprocess.run(
        [sys.executable, "-c", "from pairadvisor.sitl.isolation import isolate; isolate()"],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    return None if probe.returncode == 0 else f"no network namespace: {probe.stderr.strip()}"


SITL_MISSING = _sitl_missing()
needs_sitl = pytest.mark.skipif(
    SITL_MISSING is not None, reason=f"ArduPilot SITL not available ({SITL_MISSING})"
)


def _fly(scenario: str) -> dict:
    r = cli("demo", "--sitl", "--scenario", scenario, "--json", timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout)


def _modes(d: dict, sysid: str) -> list[str]:
    return [m for m, _ in d["sitl"]["vehicles"][sysid]["modes"]]


def _check_resolved(d: dict) -> None:
    """The issue's bar: resolved, achieved ≥ 90 % of the prediction at engagement and ≥ the
    required miss (50 m), GUIDED entered by both and AUTO restored after it."""
    assert d["strategy"] in ("RR", "LL", "RL", "LR")
    assert d["unresolved_miss_m"] < 50.0
    assert d["achieved_miss_m"] >= 0.9 * d["predicted_miss_m"], d
    assert d["achieved_miss_m"] >= 50.0
    assert d["stale_commands"] == 0
    for sysid in ("1", "2"):
        modes = _modes(d, sysid)
        assert "GUIDED" in modes, modes
        assert modes.index("AUTO", modes.index("GUIDED")) > modes.index("GUIDED")
        assert d["sitl"]["vehicles"][sysid]["commands"] > 0


def _check_roll(v: dict) -> None:
    """ArduPlane flew the commanded bank as the airframe file models it: 90 % of the command
    at 0.2 s + 0.9·|bank| / 90°/s (0.85 s for 65°), within 0.25 s; overshoot under 10°."""
    tr = v["roll_tracking"]
    model_t90 = airframes.LATENCY_S + 0.9 * abs(tr["commanded_deg"]) / airframes.ROLL_RATE_DPS
    assert tr["t90_s"] is not None and abs(tr["t90_s"] - model_t90) <= 0.25, tr
    assert tr["overshoot_deg"] < 10.0, tr


@needs_sitl
def test_sitl_plane_plane_head_on_resolved():
    d = _fly("head_on")
    _check_resolved(d)
    for sysid in ("1", "2"):
        _check_roll(d["sitl"]["vehicles"][sysid])


@needs_sitl
def test_sitl_plane_plane_crossing_resolved():
    d = _fly("crossing_90")
    _check_resolved(d)
    for sysid in ("1", "2"):
        _check_roll(d["sitl"]["vehicles"][sysid])


@needs_sitl
def test_sitl_plane_copter_resolved_and_the_copter_path_turns():
    """ArduPlane with ArduCopter head-on: resolved, and the copter's ground track turns at
    the commanded path rate (before the velocity target turned with the command, ArduCopter's
    nose yawed while its track stayed put): same sign, at least 70 % of it."""
    d = _fly("plane_copter")
    _check_resolved(d)
    _check_roll(d["sitl"]["vehicles"]["1"])
    turn = d["sitl"]["vehicles"]["2"]["turn_tracking"]
    commanded, flown = turn["commanded_dps"], turn["flown_course_rate_dps"]
    assert flown is not None and flown * commanded > 0, turn
    assert abs(flown) >= 0.7 * abs(commanded), turn


def test_demo_sitl_without_a_tree_says_what_to_do(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != ENV}
    r = subprocess.run(
        [sys.executable, "-m", "pairadvisor", "demo", "--sitl"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=60,
    )
    assert r.returncode == 2
    assert ENV in r.stderr and "ardupilot.org" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run(
        [sys.executable, "-m", "pairadvisor", "demo", "--sitl", "--sitl-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
    )
    assert r.returncode == 2 and "arduplane is missing" in r.stderr


def test_isolation_leaves_loopback_alone():
    code = (
        "from pairadvisor.sitl.isolation import isolate, interfaces\n"
        "import socket\n"
        "isolate(); print(interfaces())\n"
        "s = socket.socket(); s.bind(('127.0.0.1', 0)); s.listen()\n"
        "socket.create_connection(s.getsockname()).close(); print('lo up')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0 and "cannot isolate" in r.stderr:
        pytest.skip(f"no network namespace here: {r.stderr.strip()[-300:]}")
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[:2] == ["['lo']", "lo up"]


def test_scenario_legs_are_where_they_are_said_to_be():
    """Head-on legs 10 m apart, anti-parallel; the crossing legs meet at 90° equally far from
    both homes (hand geometry, the project's WGS-84 tangent plane; 1 cm: a point of the
    plane 6 km out lies 2.8 m above the ellipsoid, which moves it a few mm sideways when
    read back at height 0)."""
    origin = TangentPlane(math.radians(HOME_LAT_DEG), math.radians(HOME_LON_DEG), 0.0)

    def ne(lat, lon):
        n, e, _ = origin.to_ned(math.radians(lat), math.radians(lon), 0.0)
        return n, e

    s = SCENARIOS["head_on"]
    (e1, e2) = (ne(*(lambda it: (it.lat_deg, it.lon_deg))(s.mission(v)[-1])) for v in s.vehicles)
    assert e1 == pytest.approx((6000.0, -5.0), abs=0.01)
    assert e2 == pytest.approx((-3000.0, 5.0), abs=0.01)
    c = SCENARIOS["crossing_90"]
    v1, v2 = c.vehicles
    assert ne(*c.geodetic(v1.home_ne_m)) == pytest.approx((0.0, 0.0), abs=1e-6)
    end2 = c.mission(v2)[-1]
    assert ne(end2.lat_deg, end2.lon_deg) == pytest.approx((1800.0, -3200.0), abs=0.01)
    assert c.home(v2).endswith(",270")


def test_closest_approach_of_two_straight_tracks():
    """Two tracks passing 30 m apart head-on at 20 m/s each, sampled at 25 Hz with the
    second offset by half a sample: the minimum of the interpolated separation is 30 m within
    the interpolation's error (v·Δt)²/(8·miss) ≈ 1e-3 m, at t = 50 s."""
    t = np.arange(0.0, 100.0, 0.04)
    a = np.column_stack([t, 20.0 * t - 1000.0, np.zeros_like(t)])
    t2 = t + 0.02
    b = np.column_stack([t2, 1000.0 - 20.0 * t2, np.full_like(t2, 30.0)])
    c = truth.closest(a, b)
    assert c.miss_m == pytest.approx(30.0, abs=2e-3)
    assert c.time_s == pytest.approx(50.0, abs=0.05)
    assert truth.closest(a, b, 60.0, 70.0).miss_m > 300.0
    assert truth.closest(a, b, 200.0, 300.0) is None


def test_roll_tracking_of_a_rate_limited_response():
    """A roll that waits 0.2 s then rolls at 90°/s to 60°: 10 % at 0.2 + 6/90 s, 90 % at
    0.2 + 54/90 s, no overshoot, steady error 0."""
    cmd = [(10.0 + 0.1 * k, math.radians(60.0)) for k in range(40)]
    ts = np.arange(9.0, 15.0, 0.01)
    roll = [
        (t, math.radians(min(60.0, max(0.0, 90.0 * (t - 10.2))))) for t in ts
    ]  # fmt: skip
    tr = truth.roll_tracking(cmd, roll)
    assert tr.t10_s == pytest.approx(0.2 + 6 / 90, abs=0.011)
    assert tr.t90_s == pytest.approx(0.2 + 54 / 90, abs=0.011)
    assert tr.overshoot_deg == pytest.approx(0.0, abs=1e-9)
    assert tr.rms_error_deg == pytest.approx(0.0, abs=1e-9)
    assert tr.commands == 40
    # a second engagement later (the autopilot flew its mission in between) is not counted
    later = [(30.0 + 0.1 * k, math.radians(-60.0)) for k in range(10)]
    assert truth.roll_tracking(cmd + later, roll) == tr


def test_course_rate_of_a_circle():
    t = np.arange(0.0, 10.0, 0.1)
    r = math.radians(12.0)
    vel = [(x, 15.0 * math.cos(r * x), 15.0 * math.sin(r * x)) for x in t]
    assert math.degrees(truth.course_rate(vel, 2.0, 8.0)) == pytest.approx(12.0, rel=1e-9)


def test_airframe_file_from_parameters_is_valid_and_says_what_was_read():
    text = airframes.airframe_file(
        {
            1: ("plane", {"ROLL_LIMIT_DEG": 65.0, "AIRSPEED_CRUISE": 16.0}),
            2: (
                "copter",
                {
                    "ATC_RATE_Y_MAX": 0.0,
                    "ATC_ACCEL_Y_MAX": 27000.0,
                    "WPNAV_ACCEL": 500.0,
                    "WPNAV_SPEED": 1500.0,
                },
            ),
        }
    )
    data = tomllib.loads(text)
    cfg = parse_config(data, "sitl airframes")
    plane = data["airframes"]["sitl_plane_1"]
    assert plane["max_bank_deg"] == 65.0 and plane["cruise_speed_mps"] == 16.0
    quad = data["airframes"]["sitl_copter_2"]
    # path turn limited by a/V = 5 m/s² / 15 m/s (ATC_RATE_Y_MAX 0: no yaw limit)
    assert quad["max_yaw_rate_dps"] == pytest.approx(math.degrees(5.0 / 15.0), rel=1e-6)
    assert quad["yaw_accel_dps2"] == 270.0
    assert quad["max_accel_mps2"] == 5.0
    assert cfg.airframes["sitl_copter_2"].max_turn_rate(15.0) == pytest.approx(5.0 / 15.0)
    assert data["alerting"]["latency_s"] == airframes.LATENCY_S
    assert sorted(cfg.vehicles) == [1, 2]
