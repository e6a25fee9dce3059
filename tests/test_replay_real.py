"""Replay on other people's logs: real multi-vehicle ArduCopter SITL tlogs recorded by MAVProxy
(``../shared/data/real-tlogs/``, see its README), and slow or hovering multirotors.

The facts the replay is held to come from the logs themselves, read here with pymavlink's own
tlog reader (not the project's framing): the vehicles from their HEARTBEATs, the duration
from the record times, and each pair's closest approach from GLOBAL_POSITION_INT (positions
at exactly 0, 0 are ArduPilot's "no fix yet"), on a 0.1 s grid where both positions are at
most 1 s old (the advisor's ``max_state_age_s``), at the same altitude band.
"""

from __future__ import annotations

import json
import math
import subprocess
from functools import cache
from itertools import combinations
from pathlib import Path

import pytest

from advisor.formats.airframe_file import default_config
from advisor.physical.advisory import Advisor, AlertState
from advisor.physical.encounter import VehicleState

ROOT = Path(__file__).resolve().parents[1]
# ../shared beside the clone (CI); a git worktree one level deeper (…/wt/NAME) finds it too
DATA = next(
    (
        p / "shared" / "data" / "real-tlogs"
        for p in (ROOT.parent, ROOT.parent.parent)
        if (p / "shared" / "data" / "real-tlogs").is_dir()
    ),
    ROOT.parent / "shared" / "data" / "real-tlogs",
)
TWO = DATA / "ucs-e15be15-2copters.tlog"
FIVE = DATA / "ucs-d2c243c-5vehicles.tlog"
needs_logs = pytest.mark.skipif(
    not (TWO.exists() and FIVE.exists()),
    reason=f"the shared real tlogs are not at {DATA} (CI keeps /work/shared beside the clone)",
)

REQUIRED_MISS_M = 50.0  # the packaged defaults' alerting (no --airframes)
VERTICAL_M = 30.0
FRESH_S = 1.0
EARTH_M = 6371008.8


@cache
def truth(path: Path) -> dict:
    """What the log itself says: vehicles, time span, and per pair the closest approach."""
    from pymavlink import mavutil

    m = mavutil.mavlink_connection(str(path))
    vehicles, fixes, times = set(), {}, []
    while (msg := m.recv_match()) is not None:
        kind = msg.get_type()
        if kind == "BAD_DATA":  # pymavlink's resynchronisation: no message, no record time
            continue
        t, s = msg._timestamp, msg.get_srcSystem()
        times.append(t)
        if kind == "HEARTBEAT" and msg.autopilot != mavutil.mavlink.MAV_AUTOPILOT_INVALID:
            vehicles.add(s)
        elif kind == "GLOBAL_POSITION_INT" and (msg.lat, msg.lon) != (0, 0):
            fixes.setdefault(s, []).append((t, msg.lat * 1e-7, msg.lon * 1e-7, msg.alt * 1e-3))
    start, end = min(times), max(times)
    for f in fixes.values():
        f.sort()
    pairs = {}
    for a, b in combinations(sorted(vehicles), 2):
        pairs[(a, b)] = _closest(fixes.get(a, []), fixes.get(b, []), start, end)
    return {"vehicles": sorted(vehicles), "start": start, "duration": end - start, "pairs": pairs}


def _closest(fa, fb, start, end):
    """(closest horizontal distance m, its time since start s, first time within the required
    miss s) over the grid instants where both are fresh and not vertically separated."""
    best, best_t, first_in = math.inf, None, None
    ia = ib = 0
    for k in range(int((end - start) / 0.1) + 1):
        t = start + 0.1 * k
        while ia < len(fa) and fa[ia][0] <= t:
            ia += 1
        while ib < len(fb) and fb[ib][0] <= t:
            ib += 1
        if ia == 0 or ib == 0:
            continue
        pa, pb = fa[ia - 1], fb[ib - 1]
        if t - pa[0] > FRESH_S or t - pb[0] > FRESH_S or abs(pa[3] - pb[3]) >= VERTICAL_M:
            continue
        lat = math.radians(0.5 * (pa[1] + pb[1]))
        dn = math.radians(pb[1] - pa[1]) * EARTH_M
        de = math.radians(pb[2] - pa[2]) * EARTH_M * math.cos(lat)
        d = math.hypot(dn, de)
        if d < best:
            best, best_t = d, t - start
        if d < REQUIRED_MISS_M and first_in is None:
            first_in = t - start
    return best, best_t, first_in


@cache
def replayed(path: Path, sysids: str | None = None) -> dict:
    out = Path(f"/tmp/pairadvisor-test-replay-{path.stem}-{sysids}.rrd")
    args = ["replay", str(path), "--save", str(out), "--json"]
    if sysids:
        args += ["--sysids", sysids]
    from rig import EXE

    p = subprocess.run([str(EXE), *args], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


@needs_logs
@pytest.mark.parametrize("path", [TWO, FIVE], ids=["2copters", "5vehicles"])
def test_real_log_cycles_on_its_own_clock_with_its_vehicles(path):
    t, r = truth(path), replayed(path)
    assert r["clock"] == "every 0.1 s of log time"  # ArduPilot's TIMESYNC are not ticks
    assert abs(r["cycles"] - t["duration"] / 0.1) <= 2, (r["cycles"], t["duration"])
    assert r["duration_s"] == pytest.approx(t["duration"], abs=1e-3)
    assert r["vehicles_found"] == t["vehicles"]
    assert len(r["pairs"]) == len(t["vehicles"]) * (len(t["vehicles"]) - 1) // 2
    assert r["advised"] + sum(r["refused"].values()) == r["cycles"]
    assert "receipt" in r["clock_note"] and r["pair_reason"]
    assert r["start_utc"].startswith("2025-")


@needs_logs
@pytest.mark.parametrize("path", [TWO, FIVE], ids=["2copters", "5vehicles"])
def test_every_pair_that_comes_close_is_a_conflict(path):
    t, r = truth(path), replayed(path)
    by_pair = {tuple(p["sysids"]): p for p in r["pairs"]}
    close = [k for k, (d, _, _) in t["pairs"].items() if d < REQUIRED_MISS_M]
    assert close, "these logs have vehicles closer than the required miss"
    for k in close:
        d, _, first_in = t["pairs"][k]
        p = by_pair[k]
        assert p["conflict"], (k, d, p)
        assert p["first_conflict_s"] <= first_in + 0.1 + 1e-6, (k, first_in, p)
        # the closest range the advisor believed is the log's (it only advises on fresh data)
        assert abs(p["closest_range_m"] - d) < 1.0, (k, d, p["closest_range_m"])
        assert "clear" not in p["states"][p["states"].index("traffic") :], (k, p["states"])
    for k, (d, _, _) in t["pairs"].items():
        if d == math.inf:  # never both fresh: nothing can be believed, nothing is claimed
            assert by_pair[k]["closest_range_m"] is None, k
    assert {tuple(c["sysids"]) for c in r["conflicts"]} == set(close)


@needs_logs
def test_the_summary_says_which_pair_and_why():
    r = replayed(FIVE)
    assert r["pair_reason"].startswith(("the first to engage", "the first in conflict"))
    assert "of 10 pairs" in r["pair_reason"]
    chosen = replayed(FIVE, "2,4")
    assert chosen["vehicles"] == [2, 4] and chosen["pair_reason"] == "chosen with --sysids"
    assert len(chosen["pairs"]) == 1
    two = replayed(TWO)
    assert two["vehicles"] == [1, 2] and two["pair_reason"] == "the only two vehicles"
    # the hovering copter: the conflict stands, no turn is advised, and it says why
    assert two["states"] == ["traffic"] and two["strategy"] is None and two["commands"] == 0
    assert any("too slow to fly a path" in k for k in two["refused"])
    assert two["timeline"][0]["event"] == "traffic"
    first_in = truth(TWO)["pairs"][(1, 2)][2]
    assert two["timeline"][0]["t_s"] <= first_in + 0.1 + 1e-6


@needs_logs
def test_bad_sysids_exit_2_with_one_line(tmp_path):
    from rig import EXE

    for bad, fragment in (("1,9", "system id 9 is not a vehicle"), ("1", "two system ids")):
        p = subprocess.run(
            [str(EXE), "replay", str(TWO), "--sysids", bad, "--save", str(tmp_path / "x.rrd")],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert p.returncode == 2 and fragment in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1


@needs_logs
def test_no_state_is_from_the_future_of_its_cycle():
    """Timed by their receipt in the log, states are never younger than zero."""
    from link.logread import in_time_order, survey
    from link.pair import OWN_SYSID
    from pairadvisor.replay import _pairs, _Replay

    found = survey(FIVE, own_sysid=OWN_SYSID)
    config, pairs = _pairs(FIVE, found.vehicles, None, None)
    run = _Replay(config, pairs, found)
    for e in in_time_order(FIVE)[0]:
        run.feed(e)
    ages = [c.t - s.time_s for r in run.runs for c in r.cycles for s in c.states]
    assert ages and min(ages) >= 0.0


# -- slow and hovering multirotors, on the advisor itself --


def _quads():
    return default_config({1: "quad", 2: "quad"}, "two quads")


def _state(sysid, north_m, east_m, vn, ve, t=0.0, alt=10.0):
    lat0, lon0 = math.radians(-35.36), math.radians(149.16)
    return VehicleState(
        sysid=sysid,
        time_s=t,
        lat_rad=lat0 + north_m / EARTH_M,
        lon_rad=lon0 + east_m / (EARTH_M * math.cos(lat0)),
        alt_m=alt,
        vn_mps=vn,
        ve_mps=ve,
        vd_mps=0.0,
    )


def test_copters_converging_at_2_mps_are_traffic_never_clear():
    adv = Advisor(_quads())
    states = []
    for k in range(200):  # 0.1 s cycles, head-on at 2 m/s each, from 120 m apart
        t = 0.1 * k
        a = _state(1, 2.0 * t, 0.0, 2.0, 0.0, t)
        b = _state(2, 120.0 - 2.0 * t, 1.5, -2.0, 0.0, t)
        states.append(adv.update([a, b], t).state)
    assert AlertState.CLEAR not in states[states.index(AlertState.TRAFFIC) :]
    assert AlertState.TRAFFIC in states or AlertState.RESOLUTION in states


def test_hovering_pair_closer_than_the_required_miss_is_a_conflict_without_a_turn():
    a = _state(1, 0.0, 0.0, 0.02, -0.01)
    b = _state(2, 1.5, 0.5, 0.0, 0.03)
    out = Advisor(_quads()).update([a, b], 0.0)
    assert out.state is AlertState.TRAFFIC
    assert not out.commands and out.strategy is None
    assert "too slow to fly a path" in out.reason and "no turn advised" in out.reason
    assert out.range_m == pytest.approx(math.hypot(1.5, 0.5), abs=0.01)
    d = out.to_dict()
    assert d["state"] == "traffic" and d["commands"] == {} and d["error"]


def test_hovering_pair_far_apart_is_clear():
    a = _state(1, 0.0, 0.0, 0.0, 0.0)
    b = _state(2, 400.0, 0.0, 0.0, 0.0)
    out = Advisor(_quads()).update([a, b], 0.0)
    assert out.state is AlertState.CLEAR and out.error is None


@needs_logs
def test_one_log_per_vehicle_is_merged_by_time(tmp_path):
    """The 2-copter log split into one tlog per vehicle (as two sim_vehicle.py instances
    write): replayed together, the same conflict at the same time with the same range."""
    import struct

    from pymavlink import mavutil

    m = mavutil.mavlink_connection(str(TWO))
    parts: dict[int, bytearray] = {1: bytearray(), 2: bytearray()}
    while (msg := m.recv_match()) is not None:
        buf = parts.get(msg.get_srcSystem())
        if buf is not None and msg.get_type() != "BAD_DATA":
            buf += struct.pack(">Q", round(msg._timestamp * 1e6)) + msg.get_msgbuf()
    for s, buf in parts.items():
        (tmp_path / f"v{s}.tlog").write_bytes(bytes(buf))
    from rig import EXE

    p = subprocess.run(
        [
            str(EXE),
            "replay",
            *(str(tmp_path / f"v{s}.tlog") for s in (2, 1)),
            "--json",
            "--save",
            str(tmp_path / "m.rrd"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    merged, whole = json.loads(p.stdout), replayed(TWO)
    assert merged["vehicles_found"] == [1, 2] and merged["clock"] == whole["clock"]
    (a,), (b,) = merged["conflicts"], whole["conflicts"]
    # the same instant (the logs start at different records: compare UTC; the cycle grids'
    # phases differ by less than a cycle, the UTC strings are rounded to 0.1 s)
    from datetime import datetime

    ta, tb = (datetime.fromisoformat(x["first_conflict_utc"]) for x in (a, b))
    assert abs((ta - tb).total_seconds()) <= 0.1 + 0.1 + 1e-6
    # the closest range as the whole log's: the log's own (as in the test above)
    d = truth(TWO)["pairs"][(1, 2)][0]
    assert abs(a["closest_range_m"] - d) < 1.0 and abs(b["closest_range_m"] - d) < 1.0
    assert a["states"] == b["states"] and a["refused"].keys() <= b["refused"].keys()
