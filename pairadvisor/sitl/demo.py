"""``pairadvisor demo --sitl``: one encounter flown by two real ArduPilot SITL vehicles, resolved
by the advisor over real MAVLink (TCP, SITL's SERIAL1 of each vehicle).

The steps, in order, each with a deadline and a message when it is missed:
1. isolate this process on loopback (``isolation``: SITL listens on all interfaces);
2. start both vehicles (``launch``) at the scenario's homes and headings;
3. over a setup link of each (SERIAL0, system 245: the operator's side) ask the version, set
   the scenario's parameters, read the ones the airframe file needs, ask SIMSTATE (SITL's
   physics) and ATTITUDE at 25 Hz and GLOBAL_POSITION_INT at 10 Hz, upload the mission;
4. write the airframe file from those parameters (``airframes``) and start ``pairadvisor run``
   on both SERIAL1 ports for the scenario's duration;
5. when both pass their pre-arm checks: AUTO, then arm both in the same instant (t = 0);
6. watch until the advisor's run ends; then stop everything and measure (``truth``); what
   each vehicle showed is kept in ``vehicles.json`` and the result in ``result.json``, beside
   the advisor's recording and tlog.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import TextIO

from advisor.formats.airframe_file import load_config
from advisor.physical.geodesy import TangentPlane
from link.logread import TlogMessages
from link.mavlink import mavlink
from link.modes import auto_mode
from link.vehicle_setup import SetupError, VehicleSetup

from . import truth
from .airframes import COPTER_PARAMS, PLANE_PARAMS, airframe_file
from .isolation import isolate
from .launch import SitlProcess, find_tree, ports
from .result import SitlResult
from .scenarios import HOME_LAT_DEG, HOME_LON_DEG, SCENARIOS, SitlScenario

ADVISOR_LEAD_S = 4.0  # the advisor connects and settles its streams before the arming
_AP_KIND = {"plane": "fixed_wing", "copter": "multirotor"}


def _say(progress: TextIO | None, text: str) -> None:
    if progress is not None:
        progress.write(f"sitl: {text}\n")
        progress.flush()


def _prepare(scen: SitlScenario, links: list[VehicleSetup], progress) -> dict:
    """Steps 3: parameters, streams, missions; returns sysid → (kind, params read)."""
    for ln in links:
        ln.wait(lambda ln=ln: ln.seen.mode is not None, 90.0, "HEARTBEAT", others=links)
    read = {}
    for ln, v in zip(links, scen.vehicles, strict=True):
        ln.ask_version()
        for name, value in v.params.items():
            ln.set_param(name, value)
        names = PLANE_PARAMS if v.kind == "plane" else COPTER_PARAMS
        read[v.sysid] = (v.kind, {n: ln.get_param(n) for n in names})
        for msgid, hz in ((mavlink.MAVLINK_MSG_ID_SIMSTATE, 25), (30, 25), (33, 10), (1, 2)):
            ln.interval(msgid, hz)
        ln.upload_mission(scen.mission(v))
        _say(progress, f"vehicle {v.sysid} ({v.kind}) {ln.seen.version}: {read[v.sysid][1]}")
    return read


def _advisor(workdir: Path, airframes: Path, duration_s: float) -> subprocess.Popen:
    argv = [sys.executable, "-m", "pairadvisor", "run", "--airframes", str(airframes)]
    for i in range(2):
        argv += ["--mavlink", f"tcp:127.0.0.1:{ports(i)[1]}"]
    argv += ["--duration", f"{duration_s:g}", "--json", "--save", str(workdir / "advisor.rrd")]
    return subprocess.Popen(
        argv,
        cwd=workdir,
        stdout=subprocess.PIPE,
        stderr=(workdir / "advisor.err").open("wb"),
        text=True,
    )


def _gps_in_use(ln: VehicleSetup) -> bool:
    """Pre-arm checks pass and the EKF uses GPS (ArduPilot says "EKF3 IMU0 is using GPS";
    before it ArduCopter refuses to arm: "Need Position Estimate")."""
    return ln.seen.prearm_ok and any("is using GPS" in text for _, text in ln.seen.texts)


def _arm_all(links: list[VehicleSetup], timeout_s: float = 60.0) -> None:
    """Arm every vehicle at once, again every second for those that refused."""
    end = time.time() + timeout_s
    while not all(ln.seen.armed for ln in links):
        if time.time() > end:
            why = {ln.sysid: [t for _, t in ln.seen.texts if "Arm" in t][-1:] for ln in links}
            raise SetupError(f"arming not within {timeout_s:g} s: {why}")
        for ln in links:
            if not ln.seen.armed:
                ln.send(
                    mavlink.MAVLink_command_long_message(
                        ln.sysid, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
                    )
                )
        step = time.time() + 1.0
        while time.time() < step and not all(ln.seen.armed for ln in links):
            for ln in links:
                ln.poll()
            time.sleep(0.01)


def _launch(scen: SitlScenario, links: list[VehicleSetup], progress) -> float:
    """Step 5: pre-arm checks and GPS in use, AUTO, arming; returns the host time (s) at
    which the last vehicle armed (t = 0)."""
    for ln in links:
        ln.wait(lambda ln=ln: _gps_in_use(ln), 180.0, "pre-arm checks with GPS", others=links)
    for ln, v in zip(links, scen.vehicles, strict=True):
        result = ln.set_mode(auto_mode(_AP_KIND[v.kind]))
        if result != mavlink.MAV_RESULT_ACCEPTED:
            raise SetupError(f"vehicle {v.sysid}: AUTO refused ({result})")
    _arm_all(links)
    t_armed = [ln.seen.armed_at for ln in links]
    _say(progress, f"both armed in AUTO ({max(t_armed) - min(t_armed):.2f} s apart): t = 0")
    return max(t_armed)


def _watch(links, adv: subprocess.Popen, t0: float, limit_s: float, progress) -> None:
    """Step 6: read both setup links until the advisor ends (or ``limit_s`` after t0)."""
    origin = TangentPlane(math.radians(HOME_LAT_DEG), math.radians(HOME_LON_DEG), 0.0)
    next_say = t0 + 10.0
    while adv.poll() is None and time.time() < t0 + limit_s:
        for ln in links:
            ln.poll()
        if time.time() >= next_say and all(ln.seen.truth for ln in links):
            a, b = (truth.local_track(ln.seen.truth[-1:], origin)[0] for ln in links)
            alt = [ln.seen.position[3] if ln.seen.position else math.nan for ln in links]
            rng = math.hypot(a[1] - b[1], a[2] - b[2])
            _say(progress, f"t = {time.time() - t0:5.1f} s  range {rng:7.1f} m  alt {alt}")
            next_say += 10.0
        time.sleep(0.005)


def _commands(tlog: Path) -> dict[int, list[tuple[float, float]]]:
    """What the advisor commanded, from its tlog: sysid → [(host time s, bank rad or yaw rate
    rad/s)]."""
    out: dict[int, list[tuple[float, float]]] = {}
    for e in TlogMessages(tlog):
        if e.sysid != 250:
            continue
        if e.kind == "SET_ATTITUDE_TARGET":
            q = e.msg.q
            out.setdefault(e.msg.target_system, []).append((e.time_s, 2.0 * math.atan2(q[1], q[0])))
        elif e.kind == "SET_POSITION_TARGET_LOCAL_NED":
            out.setdefault(e.msg.target_system, []).append((e.time_s, e.msg.yaw_rate))
    return out


def fly(
    name: str,
    *,
    sitl_dir: str | None = None,
    workdir: Path,
    progress: TextIO | None = None,
) -> SitlResult:
    """Fly SITL scenario ``name`` (see ``scenarios.SCENARIOS``) with the ArduPilot tree
    ``sitl_dir`` (None: ``$PAIRADVISOR_SITL_DIR``), everything written under ``workdir``
    (created), progress on ``progress``. Returns the advisor's summary and SITL's truth.

    :raises KeyError: unknown scenario.
    :raises SitlNotFoundError: no usable SITL build.
    :raises IsolationError: no network namespace could be made.
    :raises SetupError: a setup step failed (a vehicle refused or did not answer in time).
    """
    scen = SCENARIOS[name]
    tree = find_tree(sitl_dir, tuple(sorted({v.kind for v in scen.vehicles})))
    how = isolate()
    workdir = workdir.resolve()
    _say(progress, f"isolated on loopback ({how}); ArduPilot tree {tree.root}")
    workdir.mkdir(parents=True, exist_ok=True)
    procs, links, adv = [], [], None
    try:
        for i, v in enumerate(scen.vehicles):
            wd = workdir / f"vehicle{v.sysid}"
            procs.append(SitlProcess(tree, v.kind, i, v.sysid, scen.home(v), wd))
            links.append(VehicleSetup(v.sysid, "127.0.0.1", ports(i)[0]))
        read = _prepare(scen, links, progress)
        frames = workdir / "airframes.toml"
        frames.write_text(airframe_file(read))
        load_config(frames)  # our own file must be valid before anything flies
        adv = _advisor(workdir, frames, scen.duration_s + ADVISOR_LEAD_S)
        time.sleep(ADVISOR_LEAD_S)
        t0 = _launch(scen, links, progress)
        _watch(links, adv, t0, scen.duration_s + 30.0, progress)
        out, _ = adv.communicate(timeout=30)
        summary = json.loads(out)
    finally:
        if adv is not None and adv.poll() is None:
            adv.kill()
        for ln in links:
            ln.close()
        for p in procs:
            p.stop()
    _keep(workdir / "vehicles.json", links, t0)
    result = SitlResult.measure(scen, summary, links, _commands(workdir / "advisor.tlog"), t0, how)
    (workdir / "result.json").write_text(json.dumps(result.to_dict(), default=str))
    return result


def _keep(path: Path, links: list[VehicleSetup], t0: float) -> None:
    """What each vehicle showed (SIMSTATE truth, roll, velocity, modes, texts; host times),
    kept beside the recording for a later look."""
    data = {"t0": t0}
    for ln in links:
        s = ln.seen
        data[str(ln.sysid)] = {
            "truth": s.truth,
            "roll": s.roll,
            "velocity": s.velocity,
            "modes": s.modes,
            "texts": s.texts,
        }
    path.write_text(json.dumps(data))
