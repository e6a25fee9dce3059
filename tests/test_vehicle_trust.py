"""The closed loop against vehicles that do what real ones do: a clock that lags or leads the
host's (as ArduPlane SITL's did, ~3 s behind), a telemetry dropout long enough to go stale, a
vehicle its pilot flies (MANUAL) or that is disarmed. Real UDP between real processes, in
lockstep (the simulator's SYSTEM_TIME then disagrees with the tick clock as SITL's did with
the host's); what was sent is read back from the tlog."""

from __future__ import annotations

import tomllib

import pytest

from advisor.errors import ConfigError
from advisor.formats.airframe_file import parse_config
from link.mavlink import mavlink, mavutil
from link.telemetry import decode
from pairadvisor import runs
from pairadvisor.loop import AdvisoryLoop
from sim.scenarios import get


def _sent_to(tlog: str) -> dict[int, dict[str, int]]:
    """Per target system: the commands and mode changes the advisor (system 250) sent."""
    m = mavutil.mavlink_connection(tlog)
    out: dict[int, dict[str, int]] = {}
    while (msg := m.recv_match()) is not None:
        if msg.get_srcSystem() != 250:
            continue
        kind = msg.get_type()
        if kind in ("SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_LOCAL_NED"):
            key = "targets"
        elif kind == "COMMAND_LONG" and msg.command == mavlink.MAV_CMD_DO_SET_MODE:
            key = "mode_changes"
        else:
            continue
        d = out.setdefault(msg.target_system, {"targets": 0, "mode_changes": 0})
        d[key] += 1
    return out


def _clock_events(r) -> list[str]:
    """The link's events about vehicle clocks (the stream negotiation has its own)."""
    return [e for e in r.link["events"] if "clock" in e]


def test_vehicle_clocks_3_s_behind_and_2_s_ahead_still_resolve(tmp_path):
    """With SYSTEM_TIME 3 s behind on vehicle 1 and 2 s ahead on vehicle 2, the code that
    trusted SYSTEM_TIME saw every state stale and stayed clear (the pair passed 12 m apart).
    In lockstep the simulator's SYSTEM_TIME is the advisor's own clock, so a SYSTEM_TIME that
    lags its receipts is taken for a late downlink (one-way data cannot tell a slow clock from
    a slow link; ``loop.AdvisoryLoop._state``): vehicle 1's states keep a 3 s age, stale,
    never commanded, and vehicle 2 resolves the encounter alone. A clock ahead is no latency:
    vehicle 2 is timed by receipt. (In real time both are timed by receipt: next test.)"""
    r = runs.simulate("head_on", fast=True, faults="1.clock=-3,2.clock=+2", logs=tmp_path)
    assert "resolution" in r.states and r.commands_sent > 0
    assert r.achieved_miss_m >= r.required_miss_m
    assert r.stale_commands == 0
    # the first tick's telemetry arrives before the lockstep clock exists: SYSTEM_TIME is used,
    # not yet judged, for that one cycle (in real time: until the receipts span 0.1 s)
    assert r.stale_cycles["2"] == 1
    assert r.stale_cycles["1"] >= 0.99 * r.cycles
    assert r.pairs["1-2"]["strategy"].startswith("V2 ") and "alone" in r.pairs["1-2"]["strategy"]
    v = r.link["vehicles"]
    assert v["1"]["clock"] == v["2"]["clock"] == "receipt"
    assert -3.2 < v["1"]["clock_offset_error_s"] < -2.8
    assert 1.8 < v["2"]["clock_offset_error_s"] < 2.2
    assert _clock_events(r) == [
        "vehicle 1: its clock is 3.0 s behind the host's; using receive time",
        "vehicle 2: its clock is 2.0 s ahead of the host's; using receive time",
    ]
    sent = _sent_to(r.tlog)
    assert 1 not in sent or sent[1]["targets"] == 0
    assert sent[2]["targets"] > 0


def test_in_real_time_too(tmp_path):
    """The same clocks in real time (the host's clock is the wall): the tie-break encounter,
    which starts at its last moment, is still resolved by the paper's rule; only the first
    cycle (SYSTEM_TIME not yet judged, 0.1 s) is stale."""
    r = runs.simulate(
        "tie_break", fast=False, faults="1.clock=-3,2.clock=+2", duration=10.0, logs=tmp_path
    )
    # real time on a shared host: should this fail, say what each vehicle's telemetry was
    # (a TIMESYNC answer held up by the load leaves a state of unknown age, hence stale)
    why = (r.strategy, r.stale_cycles, r.link.get("events"))
    assert r.strategy == "LL" and r.tie_break is True and r.commands_sent > 0, why
    assert r.achieved_miss_m >= r.required_miss_m
    assert all(n <= 2 for n in r.stale_cycles.values()), why
    assert r.link["vehicles"]["1"]["clock"] == "receipt"
    assert len(_clock_events(r)) == 2


def test_an_agreeing_clock_is_trusted_and_the_summary_counts_stale_cycles(tmp_path):
    """No clock fault: SYSTEM_TIME agrees with the lockstep clock and is used. Vehicle 2 silent
    for 3 s before the encounter: the summary counts its stale cycles (3 s less the 1 s age
    limit, at 10 cycles/s) and the states never show clear while it is stale."""
    r = runs.simulate("head_on", fast=True, faults="2.dropout=20:3", logs=tmp_path)
    v = r.link["vehicles"]
    assert v["1"]["clock"] == v["2"]["clock"] == "system_time"
    assert not _clock_events(r)
    assert not [e for e in r.link["events"] if "not commanded" in e]
    assert set(r.stale_cycles) == {"2"} and 18 <= r.stale_cycles["2"] <= 22
    assert "resolution" in r.states and r.achieved_miss_m >= r.required_miss_m


def test_a_vehicle_in_manual_is_never_commanded(tmp_path):
    """Vehicle 2 flown by its pilot (MANUAL): no GUIDED and no target goes to it, the reason is
    in the events once; vehicle 1 still gets its half of the strategy."""
    r = runs.simulate("head_on", fast=True, faults="2.mode=MANUAL", logs=tmp_path)
    assert "resolution" in r.states
    sent = _sent_to(r.tlog)
    assert 2 not in sent
    assert sent[1]["targets"] > 0 and sent[1]["mode_changes"] > 0
    assert r.link["events"].count("vehicle 2 is in MANUAL: the pilot owns it, not commanded") == 1
    assert r.link["vehicles"]["2"]["withheld_commands"] > 0
    assert r.link["vehicles"]["2"]["mode"] == 0  # still MANUAL at the end


def test_a_disarmed_vehicle_is_never_commanded(tmp_path):
    r = runs.simulate("crossing_90", fast=True, faults="1.disarmed=1", logs=tmp_path)
    sent = _sent_to(r.tlog)
    assert 1 not in sent and sent[2]["targets"] > 0
    assert "vehicle 1 is disarmed, not commanded" in r.link["events"]


def _loop_after(messages, **alerting):
    """An advisory loop (on a real UDP socket) whose link has decoded ``messages`` of system 2
    (pymavlink's own, packed and parsed), with ``alerting`` keys in its airframe file."""
    data = tomllib.loads(get("fixed_wing_quad").airframe_toml())
    data["alerting"].update(alerting)
    loop = AdvisoryLoop(parse_config(data, "t.toml"), ["udpin:127.0.0.1:0"], fast=True)
    mav = mavlink.MAVLink(None, srcSystem=2, srcComponent=1)
    for msg in messages:
        (wire,) = mavlink.MAVLink(None).parse_buffer(msg.pack(mav))
        decode(loop.link.vehicles[2], wire, 0.0)
    return loop


def _heartbeat(base_mode: int, custom_mode: int):
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_QUADROTOR,
        mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode,
        custom_mode,
        4,
        3,
    )


def test_who_is_not_commanded_and_the_key_that_allows_pilot_modes():
    """Vehicle 2 of fixed_wing_quad is a copter: ALT_HOLD (2) is its pilot's, AUTO (3) not;
    disarmed (base_mode without 128) or landed (EXTENDED_SYS_STATE) is never commanded."""
    alt_hold = _heartbeat(217, 2)
    loop = _loop_after([alt_hold])
    assert loop._refusal(2) == "is in ALT_HOLD: the pilot owns it"
    assert loop._refusal(2) == "is in ALT_HOLD: the pilot owns it"
    assert loop.link.events == ["vehicle 2 is in ALT_HOLD: the pilot owns it, not commanded"]
    loop.link.close()
    loop = _loop_after([alt_hold], command_pilot_modes=True)
    assert loop._refusal(2) is None
    loop.link.close()
    loop = _loop_after([_heartbeat(217, 3)])
    assert loop._refusal(2) is None
    loop.link.close()
    loop = _loop_after([_heartbeat(217 & ~128, 3)])
    assert loop._refusal(2) == "is disarmed"
    loop.link.close()
    on_ground = mavlink.MAVLink_extended_sys_state_message(0, mavlink.MAV_LANDED_STATE_ON_GROUND)
    loop = _loop_after([_heartbeat(217, 3), on_ground], command_pilot_modes=True)
    assert loop._refusal(2) == "is landed"
    loop.link.close()


def test_the_airframe_file_key_is_a_boolean():
    data = tomllib.loads(get("head_on").airframe_toml())
    assert parse_config(data).alerting.command_pilot_modes is False
    data["alerting"]["command_pilot_modes"] = "yes"
    with pytest.raises(ConfigError, match="command_pilot_modes must be true or false"):
        parse_config(data)
