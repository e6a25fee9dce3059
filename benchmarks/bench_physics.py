"""The simulator's physics and telemetry per encounter, before and after issue 14's changes,
measured in the same run.

    .venv/bin/python benchmarks/bench_physics.py [--seeds 3] [--first 100]

For each of ``--seeds`` encounters ``random_SEED``, a ``SimServer`` (lockstep, on a ``mem:``
endpoint, no advisor: the vehicles fly their missions) and, interleaved so a load on the shared
machine falls on both alike:

- ``_step`` ×9,000 (90 s at 0.01 s: both vehicles' ``control`` and physics, the truth), its
  emission switched off, with the pure-Python physics of before (``tests/dynamics_reference``,
  the oracle of ``tests/test_dynamics_kernel.py``) and with the compiled one; and the physics
  alone (``VehicleModel.step`` of both vehicles ×9,000);
- ``_emit`` ×9,000 with GLOBAL_POSITION_INT and ATTITUDE at 50 Hz (the others at their
  defaults), with the message objects and pymavlink's packing of before (``_message_before``
  below, the code of commit b7f9ae1) and with ``sim.frames``.

Prints the median seconds per encounter of each. Not a timed test: the machine is shared.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import statistics
import sys
import time
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import dynamics_reference  # noqa: E402

from link.mavlink import mavlink  # noqa: E402
from sim.scenarios import get  # noqa: E402
from sim.server import PHYSICS_DT, SimServer  # noqa: E402

STEPS = 9000
_names = itertools.count()


def _message_before(self, name: str, now_s: float) -> bytes:
    """``SimVehicle._message`` as it was before ``sim.frames`` (b7f9ae1), for ``self``, the
    vehicle, of the message ``name`` at ``now_s`` (s)."""
    m = self.model
    if name == "HEARTBEAT":
        kind = mavlink.MAV_TYPE_FIXED_WING if self.fixed_wing else mavlink.MAV_TYPE_QUADROTOR
        msg = mavlink.MAVLink_heartbeat_message(
            kind,
            mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
            217 if self.armed else 217 & ~mavlink.MAV_MODE_FLAG_SAFETY_ARMED,
            self.mode,
            mavlink.MAV_STATE_ACTIVE,
            3,
        )
    elif name == "GLOBAL_POSITION_INT":
        lat, lon = self._position()
        vn, ve = m.velocity()
        msg = mavlink.MAVLink_global_position_int_message(
            self.boot_ms(now_s),
            round(math.degrees(lat) * 1e7),
            round(math.degrees(lon) * 1e7),
            round(m.alt_m * 1000),
            round((m.alt_m - self.home[2]) * 1000),
            round(vn * 100),
            round(ve * 100),
            round(-m.climb_mps * 100),
            round(math.degrees(m.heading) * 100) % 36000,
        )
    elif name == "ATTITUDE":
        roll = m.control if self.fixed_wing else 0.0
        yaw = (m.heading + math.pi) % (2 * math.pi) - math.pi
        msg = mavlink.MAVLink_attitude_message(
            self.boot_ms(now_s), roll, 0.0, yaw, 0.0, 0.0, m.turn_rate
        )
    elif name == "VFR_HUD":
        msg = mavlink.MAVLink_vfr_hud_message(
            m.speed_mps, m.speed_mps, round(math.degrees(m.heading)) % 360, 50, m.alt_m, m.climb_mps
        )
    elif name == "SYSTEM_TIME":
        msg = mavlink.MAVLink_system_time_message(
            round((self.epoch_s + now_s + self.clock_error_s) * 1e6), self.boot_ms(now_s)
        )
    elif name == "EXTENDED_SYS_STATE":
        msg = mavlink.MAVLink_extended_sys_state_message(
            mavlink.MAV_VTOL_STATE_UNDEFINED, mavlink.MAV_LANDED_STATE_IN_AIR
        )
    elif name == "SYS_STATUS":
        sensors = 0b1111111
        msg = mavlink.MAVLink_sys_status_message(
            sensors, sensors, sensors, 200, 16_200, 1500, 80, 0, 0, 0, 0, 0, 0
        )
    else:
        raise KeyError(name)
    return self.identity.pack(msg)


def _server(seed: int) -> SimServer:
    s = SimServer(get(f"random_{seed}"), [f"mem:bench-physics-{next(_names)}"], fast=True)
    for v in s.vehicles:
        v.intervals["GLOBAL_POSITION_INT"] = v.intervals["ATTITUDE"] = 0.02
    return s


def _old_models(s: SimServer) -> None:
    for v in s.vehicles:
        fields = {f.name: getattr(v.model, f.name) for f in dataclasses.fields(v.model)}
        v.model = dynamics_reference.VehicleModel(**fields)


def steps(seed: int, old: bool) -> float:
    """Seconds of 9,000 ``_step`` (emission off) of ``random_SEED`` (``seed``), with the
    physics of before when ``old``."""
    s = _server(seed)
    if old:
        _old_models(s)
    s._emit = lambda: None
    t0 = time.perf_counter()
    for _ in range(STEPS):
        s._step()
    return time.perf_counter() - t0


def physics(seed: int, old: bool) -> float:
    """Seconds of 9,000 ``VehicleModel.step`` of both vehicles of ``random_SEED`` (``seed``),
    targets as set once by ``control``, with the physics of before when ``old``."""
    s = _server(seed)
    if old:
        _old_models(s)
    for v in s.vehicles:
        v.control(0.0)
    models = [v.model for v in s.vehicles]
    t0 = time.perf_counter()
    for _ in range(STEPS):
        for m in models:
            m.step(PHYSICS_DT)
    return time.perf_counter() - t0


def emission(seed: int, old: bool) -> float:
    """Seconds of 9,000 ``_emit`` of ``random_SEED`` (``seed``) at successive instants, with
    the packing of before when ``old``."""
    s = _server(seed)
    if old:
        for v in s.vehicles:
            v._message = types.MethodType(_message_before, v)
    t0 = time.perf_counter()
    for k in range(STEPS):
        s.t = round((k + 1) * PHYSICS_DT, 9)
        s._emit()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--first", type=int, default=100)
    a = ap.parse_args()
    for fn in (steps, physics, emission):  # imports, numba's cache, first calls
        fn(a.first, False)
    rows = {
        "_step x9000, emission off": steps,
        "  VehicleModel.step x2 x9000": physics,
        "_emit x9000": emission,
    }
    got: dict[str, dict[bool, list[float]]] = {k: {True: [], False: []} for k in rows}
    for seed in range(a.first, a.first + a.seeds):
        for name, fn in rows.items():
            for old in (True, False):
                got[name][old].append(fn(seed, old))
    print(f"{a.seeds} encounters (random_{a.first}..), median seconds per encounter:")
    print(f"  {'':<30} {'before':>8} {'after':>8}  ratio")
    for name in rows:
        before, after = (statistics.median(got[name][o]) for o in (True, False))
        print(f"  {name:<30} {before:8.3f} {after:8.3f}  x{before / after:5.1f}")


if __name__ == "__main__":
    main()
