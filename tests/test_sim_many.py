"""More than two vehicles (issue 11), simulator side: the scenarios of ``MANY_NAMES`` give N
SimVehicles (system ids 1..N, distinct boot offsets), really in conflict flying straight;
the simulator serves them over real UDP on one endpoint or one each; the named pair
scenarios are unchanged (the same starts and boot offsets as before, so their runs repeat)."""

from __future__ import annotations

import argparse
import cmath
import io
import itertools
import math
import socket

import pytest

from link.mavlink import mavlink
from sim.errors import SimError
from sim.options import MANY_NAMES, NAMES, add_arguments
from sim.scenarios import boot_offsets, get, many_scenarios, scenarios
from sim.server import PHYSICS_DT, SimServer, main

GCS = mavlink.MAVLink(None, srcSystem=250, srcComponent=191)
SIZES = {"three_way": 3, "third_party": 3, "four_way": 4}
# each pair's straight-line closest approach (m), as built
STRAIGHT_MISS_M = {
    "three_way": {(1, 2): 11.66, (1, 3): 10.93, (2, 3): 14.0},
    "third_party": {(1, 2): 12.0, (1, 3): 130.0, (2, 3): 210.95},
    "four_way": {
        (1, 2): 11.31,
        (1, 3): 16.0,
        (1, 4): 10.88,
        (2, 3): 11.31,
        (2, 4): 16.0,
        (3, 4): 10.88,
    },
}
# (sysid, airframe, north, east, alt, course rad, speed, boot time, first waypoint n, e) of
# every vehicle of the pair scenarios as built before scenarios of more vehicles existed
BEFORE = {
    "head_on": [
        (1, "trainer", 0.0, 0.0, 684.0, 0.0, 18.0, -37.0, 6000.0, 0.0),
        (
            2,
            "surveyor",
            1440.0,
            11.999999999999911,
            684.0,
            3.141592653589793,
            18.0,
            -123.0,
            -4560.0,
            12.000000000000647,
        ),
    ],
    "crossing_90": [
        (1, "trainer", 0.0, 0.0, 684.0, 0.0, 18.0, -37.0, 6000.0, 0.0),
        (
            2,
            "surveyor",
            720.0,
            -708.0,
            684.0,
            1.5707963267948966,
            18.0,
            -123.0,
            720.0000000000003,
            5292.0,
        ),
    ],
    "crossing_120": [
        (1, "trainer", 0.0, 0.0, 684.0, 0.0, 18.0, -37.0, 6000.0, 0.0),
        (
            2,
            "surveyor",
            1080.0000000000005,
            635.5382907247956,
            684.0,
            4.1887902047863905,
            18.0,
            -123.0,
            -1920.0000000000023,
            -4560.614131981834,
        ),
    ],
    "overtaking": [
        (1, "trainer", 0.0, 0.0, 684.0, 0.0, 18.0, -37.0, 6000.0, 0.0),
        (2, "surveyor", -150.0, 8.0, 684.0, 0.0, 19.8, -123.0, 5850.0, 8.0),
    ],
    "fixed_wing_quad": [
        (1, "surveyor", 0.0, 0.0, 684.0, 0.0, 16.0, -37.0, 6000.0, 0.0),
        (
            2,
            "quad",
            747.6618701534968,
            -598.580806867569,
            684.0,
            1.7453292519943295,
            15.5,
            -123.0,
            -294.227195848085,
            5310.2657112056795,
        ),
    ],
    "trainer_quad": [
        (1, "trainer", 0.0, 0.0, 684.0, 0.0, 17.0, -37.0, 6000.0, 0.0),
        (
            2,
            "quad",
            879.9999999999999,
            -334.4101615137755,
            684.0,
            2.0943951023931953,
            10.0,
            -123.0,
            -2119.9999999999986,
            4861.742261192857,
        ),
    ],
    "fast_slow_wing": [
        (1, "trainer", 0.0, 0.0, 684.0, 0.0, 14.0, -37.0, 6000.0, 0.0),
        (
            2,
            "surveyor",
            1460.6664199358163,
            -507.9999999999999,
            684.0,
            2.6179938779914944,
            26.0,
            -123.0,
            -3735.4860027708155,
            2491.9999999999995,
        ),
    ],
    "quad_switch": [
        (1, "trainer", 0.0, 0.0, 684.0, 0.0, 17.0, -37.0, 6000.0, 0.0),
        (
            2,
            "quad",
            286.0768987951168,
            -39.45927106677213,
            684.0,
            0.17453292519943295,
            10.0,
            -123.0,
            6194.923416868365,
            1002.4297949348099,
        ),
    ],
    "tie_break": [
        (1, "trainer", -5.3999999999999995, 0.0, 684.0, 0.0, 18.0, -37.0, 5994.6, 0.0),
        (
            2,
            "surveyor",
            136.94542670951668,
            -36.017191874688294,
            684.0,
            2.6179938779914944,
            18.0,
            -123.0,
            -5059.206995997115,
            2963.9828081253113,
        ),
    ],
    "near_triple": [
        (1, "trainer", -5.3999999999999995, 0.0, 684.0, 0.0, 18.0, -37.0, 5994.6, 0.0),
        (
            2,
            "surveyor",
            135.2395671012803,
            -41.777511263098155,
            684.0,
            2.530727415391778,
            18.0,
            -123.0,
            -4779.672698632671,
            3399.6811068431775,
        ),
    ],
    "random_0": [
        (1, "surveyor", 0.0, 0.0, 684.0, 0.0, 16.444253498173545, -37.0, 6000.0, 0.0),
        (
            2,
            "quad",
            591.8709089597331,
            -344.25644263210154,
            684.0,
            1.11642834900678,
            8.89590576340704,
            -123.0,
            3225.2379398579787,
            5046.975149553321,
        ),
    ],
    "random_11": [
        (1, "trainer", 0.0, 0.0, 684.0, 0.0, 17.247472518540402, -37.0, 6000.0, 0.0),
        (
            2,
            "surveyor",
            364.3492427175439,
            -616.0658873055477,
            684.0,
            1.1673697884500338,
            18.998062652326244,
            -123.0,
            2719.781847735559,
            4902.261508130325,
        ),
    ],
}


def _straight_miss(a, b) -> tuple[float, float]:
    """Closest approach (m) of two starts flying straight from t = 0, and when (s)."""
    pa, pb = complex(a.north_m, a.east_m), complex(b.north_m, b.east_m)
    va = a.speed_mps * cmath.exp(1j * math.radians(a.course_deg))
    vb = b.speed_mps * cmath.exp(1j * math.radians(b.course_deg))
    d, v = pb - pa, vb - va
    t = max(0.0, -(d * v.conjugate()).real / abs(v) ** 2) if abs(v) > 0 else 0.0
    return abs(d + v * t), t


def _decode(datagrams):
    p = mavlink.MAVLink(None)
    out = []
    for d in datagrams:
        out += p.parse_buffer(d) or []
    return out


def test_the_pair_scenarios_are_unchanged():
    assert tuple(scenarios()) == NAMES and not set(NAMES) & set(MANY_NAMES)
    for name, rows in BEFORE.items():
        sc = get(name)
        assert len(sc.starts) == 2, name
        got = [
            (
                v.sysid,
                v.model.spec.name,
                v.model.north_m,
                v.model.east_m,
                v.model.alt_m,
                v.model.course,
                v.model.speed_mps,
                v.boot_time_s,
                v.mission[0].north_m,
                v.mission[0].east_m,
            )
            for v in sc.vehicles()
        ]
        assert [r[:2] for r in got] == [r[:2] for r in rows], name
        assert [r[7] for r in got] == [-37.0, -123.0], name  # boot offsets, exactly
        for g, r in zip(got, rows, strict=True):
            assert g[2:] == pytest.approx(r[2:], rel=1e-12, abs=1e-9), name
    # the meeting-built ones bit for bit (they depend on nothing but sim.scenarios)
    for name in NAMES[:8]:  # all but tie_break and near_triple (from the advisor's synthesis)
        v = get(name).vehicles()
        assert [(x.model.north_m, x.model.east_m, x.model.course) for x in v] == [
            (r[2], r[3], r[5]) for r in BEFORE[name]
        ], name


def test_boot_offsets_keep_the_first_two_and_are_distinct():
    assert boot_offsets(2) == (37.0, 123.0)
    assert boot_offsets(1) == (37.0,)
    for n in (3, 4, 8):
        b = boot_offsets(n)
        assert len(b) == n and len(set(b)) == n and b[:2] == (37.0, 123.0)
    with pytest.raises(ValueError):
        get("head_on").vehicles(boot_offsets_s=(1.0, 2.0, 3.0))  # one per start


@pytest.mark.parametrize("name", MANY_NAMES)
def test_many_vehicle_scenarios_give_n_vehicles_with_their_own_ids(name):
    sc = get(name)
    n = SIZES[name]
    vs = sc.vehicles(epoch_s=1_700_000_000.0)
    assert len(sc.starts) == len(vs) == n
    assert [v.sysid for v in vs] == list(range(1, n + 1))
    assert len({v.boot_time_s for v in vs}) == n and [v.boot_time_s for v in vs][:2] == [-37, -123]
    assert all(v.in_auto and v.mission for v in vs)
    cfg = sc.config()  # the advisor reads the scenario's airframe file, every vehicle in it
    for s in sc.starts:
        assert cfg.airframe_of(s.sysid).name == s.airframe
    for v in vs:  # each speaks as its own system
        (hb,) = _decode([dict(v.due(0.0))["HEARTBEAT"]])
        assert hb.get_srcSystem() == v.sysid and hb.custom_mode == v.mode


@pytest.mark.parametrize("name", MANY_NAMES)
def test_many_vehicle_scenarios_are_real_conflicts_flying_straight(name):
    sc = get(name)
    required = sc.config().alerting.required_miss_m
    misses = {}
    for a, b in itertools.combinations(sc.starts, 2):
        miss, t = _straight_miss(a, b)
        misses[(a.sysid, b.sysid)] = miss
        if miss < required:
            assert 30.0 < t < 50.0, (name, a.sysid, b.sysid, t)  # ahead, around t = 40 s
    assert misses == pytest.approx(STRAIGHT_MISS_M[name], abs=0.01)
    assert min(misses.values()) < required


def _straight_truth(name: str, seconds: float) -> dict:
    """The simulator's own truth over ``seconds`` of straight flight (AUTO on the legs)."""
    vs = get(name).vehicles()
    mins: dict = {}
    for _ in range(round(seconds / PHYSICS_DT)):
        for v in vs:
            v.control(0.0)
        for v in vs:
            v.model.step(PHYSICS_DT)
        for a, b in itertools.combinations(vs, 2):
            d = math.hypot(a.model.north_m - b.model.north_m, a.model.east_m - b.model.east_m)
            mins[(a.sysid, b.sysid)] = min(mins.get((a.sysid, b.sysid), math.inf), d)
    return mins


def test_the_simulator_flies_the_three_way_convergence_as_propagated():
    got = _straight_truth("three_way", 45.0)
    assert got == pytest.approx(STRAIGHT_MISS_M["three_way"], abs=0.05)


def _maneuver(sense: int, start_s=34.4, end_s=37.6, seconds=55.0) -> dict:
    """``third_party`` with the pair (1 and 2) told into GUIDED at ``start_s`` and both
    banked ``sense`` (+1 right, -1 left) at their limit at 10 Hz until ``end_s``, then back
    to AUTO: real COMMAND_LONG and SET_ATTITUDE_TARGET messages. Each pair's closest
    approach (m)."""
    vs = get("third_party").vehicles()
    pair = vs[:2]
    mins: dict = {}
    t = 0.0

    def send(v, msg):
        msg.pack(GCS)
        return _decode(v.handle(msg, t))

    for k in range(round(seconds / PHYSICS_DT)):
        for v in pair:
            if abs(t - start_s) < 1e-9 or abs(t - end_s) < 1e-9:
                mode = 15 if t < end_s else 10
                cmd = mavlink.MAVLink_command_long_message(
                    v.sysid, 1, mavlink.MAV_CMD_DO_SET_MODE, 0, 1, mode, 0, 0, 0, 0, 0
                )
                (ack,) = send(v, cmd)
                assert ack.result == mavlink.MAV_RESULT_ACCEPTED
            if start_s <= t < end_s and k % 10 == 0:
                r = sense * v.model.spec.max_bank_rad
                q = [math.cos(0.5 * r), math.sin(0.5 * r), 0.0, 0.0]
                send(
                    v,
                    mavlink.MAVLink_set_attitude_target_message(0, v.sysid, 1, 198, q, 0, 0, 0, 0),
                )
        for v in vs:
            v.control(t)
        for v in vs:
            v.model.step(PHYSICS_DT)
        t = round(t + PHYSICS_DT, 9)
        for a, b in itertools.combinations(vs, 2):
            d = math.hypot(a.model.north_m - b.model.north_m, a.model.east_m - b.model.east_m)
            mins[(a.sysid, b.sysid)] = min(mins.get((a.sysid, b.sysid), math.inf), d)
    return mins


def test_third_party_the_pairs_own_turn_makes_a_new_conflict():
    """The pair of ``third_party`` is ``head_on``'s, where the pair's advisory is LL from
    34.4 s for about 3.2 s: flown here, it resolves the pair but brings the trainer within
    the required miss of vehicle 3; RR, away from it, leaves every pair clear."""
    assert get("third_party").starts[:2] == get("head_on").starts
    required = get("third_party").config().alerting.required_miss_m
    ll = _maneuver(-1)
    assert ll[(1, 2)] > required and ll[(1, 3)] < required - 3.0
    rr = _maneuver(+1)
    assert min(rr.values()) > required


def _listening(n: int) -> list[socket.socket]:
    socks = []
    for _ in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.0)
        socks.append(s)
    return socks


def _drain(sock) -> list:
    data = []
    while True:
        try:
            data.append(sock.recv(65536))
        except BlockingIOError:
            return _decode(data)


@pytest.mark.parametrize("name", ["three_way", "four_way"])
def test_the_server_flies_n_vehicles_on_one_endpoint(name):
    n = SIZES[name]
    (sock,) = _listening(1)
    try:
        port = sock.getsockname()[1]
        server = SimServer(get(name), [f"udpout:127.0.0.1:{port}"], faults=f"{n}.no_turn")
        assert server.vehicles[-1].compliance.no_turn
        summary = server.run(1.0)
        got = _drain(sock)
    finally:
        sock.close()
    beats = {m.get_srcSystem() for m in got if m.get_type() == "HEARTBEAT"}
    assert beats == set(range(1, n + 1))
    assert set(summary["vehicles"]) == {str(i) for i in range(1, n + 1)}
    pairs = summary["pair_min_separation_m"]
    assert set(pairs) == {f"{a}-{b}" for a, b in itertools.combinations(range(1, n + 1), 2)}
    assert summary["min_separation_m"] == pytest.approx(min(pairs.values()))
    assert summary["min_separation_m"] > 300.0  # one second in: still far apart


def test_the_server_flies_n_vehicles_on_an_endpoint_each():
    socks = _listening(4)
    try:
        outs = [f"udpout:127.0.0.1:{s.getsockname()[1]}" for s in socks]
        SimServer(get("four_way"), outs).run(0.5)
        for i, s in enumerate(socks, start=1):
            assert {m.get_srcSystem() for m in _drain(s)} == {i}
    finally:
        for s in socks:
            s.close()
    with pytest.raises(SimError, match=r"one endpoint \(all 4 vehicles\) or 4"):
        SimServer(get("four_way"), outs[:2])


def test_the_pair_server_reports_the_one_pair():
    (sock,) = _listening(1)
    try:
        server = SimServer(get("head_on"), [f"udpout:127.0.0.1:{sock.getsockname()[1]}"])
        summary = server.run(0.3)
    finally:
        sock.close()
    assert list(summary["pair_min_separation_m"]) == ["1-2"]
    assert summary["pair_min_separation_m"]["1-2"] == summary["min_separation_m"]


def test_a_scenario_needs_two_or_more_distinct_system_ids():
    from sim.scenarios import Scenario, Start

    one = Start(1, "trainer", 0.0, 0.0, 0.0, 18.0)
    with pytest.raises(ValueError, match=r"distinct system ids, got \[1, 1\]"):
        Scenario("twins", "", (one, one))
    with pytest.raises(ValueError, match=r"got \[1\]"):
        Scenario("alone", "", (one,))


def test_list_names_every_scenario_and_get_builds_them():
    p = argparse.ArgumentParser()
    add_arguments(p)
    out = io.StringIO()
    assert main(p.parse_args(["--list"]), out) == 0
    assert out.getvalue().splitlines()[:-2] == list(NAMES + MANY_NAMES)  # then the random lines
    assert tuple(many_scenarios()) == MANY_NAMES
    with pytest.raises(KeyError, match="four_way"):
        get("five_way")
