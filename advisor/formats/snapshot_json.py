"""The two-vehicle snapshot JSON of ``pairadvisor advise`` (what the link layer produces).

    {"time_s": t, "vehicles": [{"sysid": 1, "lat_deg": …, "lon_deg": …, "alt_m": …,
      "vn_mps": …, "ve_mps": …, "vd_mps": …, "heading_deg": …, "time_s": …,
      "roll_deg": …, "yaw_rate_dps": …}, {…}]}

``roll_deg`` and ``yaw_rate_dps`` are optional (the current turn, for roll-in). Degrees become
radians here, at the edge.

Checked where it is read: every number finite and of a plausible size (``VehicleState``'s
checks), no state stamped more than ``FUTURE_TOL_S`` after the snapshot's time (a state
cannot come from the future), and the two vehicles not overlapping (closer than
``vehicle_state.COLLISION_RANGE_M`` horizontally and vertically: a collision already, refused,
never "clear"). A file that is not UTF-8 JSON, nests too deeply or holds a number no float
can hold is refused in one line.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from ..errors import AdvisorError
from ..physical.vehicle_state import VehicleState, overlap_reason

#: A vehicle's state may be stamped at most this far after the snapshot's time (s): clocks
#: that disagree a little; a state from farther in the future is wrong data.
FUTURE_TOL_S = 1.0
#: A snapshot is under 1 kB; a larger file is refused unread (e.g. /dev/zero, which hung).
MAX_FILE_BYTES = 1 << 20

REQUIRED = ("sysid", "lat_deg", "lon_deg", "alt_m", "vn_mps", "ve_mps", "vd_mps", "time_s")
OPTIONAL = ("heading_deg", "roll_deg", "yaw_rate_dps")


def _num(where: str, key: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise AdvisorError(f"{where}: {key} must be a number, got {v!r}")
    try:
        f = float(v)
    except OverflowError:  # an integer of hundreds of digits
        raise AdvisorError(f"{where}: {key} is too large ({len(str(abs(v)))} digits)") from None
    if not math.isfinite(f):
        raise AdvisorError(f"{where}: {key} must be finite, got {v!r}")
    return f


def vehicle_from_dict(d: Any, where: str) -> VehicleState:
    """One vehicle's state from its JSON object ``d`` (degrees, metres, m/s, seconds), in
    radians. ``where`` names it in errors. Raises ``AdvisorError`` (one line) on a missing,
    unknown or non-numeric key."""
    if not isinstance(d, dict):
        raise AdvisorError(f"{where}: must be an object")
    missing = [k for k in REQUIRED if k not in d]
    if missing:
        raise AdvisorError(f"{where}: missing {', '.join(missing)}")
    extra = sorted(set(d) - set(REQUIRED) - set(OPTIONAL))
    if extra:
        raise AdvisorError(f"{where}: unknown key {extra[0]!r}")
    sysid = d["sysid"]
    if isinstance(sysid, bool) or not isinstance(sysid, int):
        raise AdvisorError(f"{where}: sysid must be an integer, got {sysid!r}")
    if not 1 <= sysid <= 255:
        shown = sysid if abs(sysid) < 10**6 else f"of {len(str(abs(sysid)))} digits"
        raise AdvisorError(f"{where}: sysid {shown} is outside 1..255")
    opt = {k: (None if d.get(k) is None else _num(where, k, d[k])) for k in OPTIONAL}
    return VehicleState(
        sysid=sysid,
        time_s=_num(where, "time_s", d["time_s"]),
        lat_rad=math.radians(_num(where, "lat_deg", d["lat_deg"])),
        lon_rad=math.radians(_num(where, "lon_deg", d["lon_deg"])),
        alt_m=_num(where, "alt_m", d["alt_m"]),
        vn_mps=_num(where, "vn_mps", d["vn_mps"]),
        ve_mps=_num(where, "ve_mps", d["ve_mps"]),
        vd_mps=_num(where, "vd_mps", d["vd_mps"]),
        heading_rad=None if opt["heading_deg"] is None else math.radians(opt["heading_deg"]),
        roll_rad=None if opt["roll_deg"] is None else math.radians(opt["roll_deg"]),
        yaw_rate_rps=None if opt["yaw_rate_dps"] is None else math.radians(opt["yaw_rate_dps"]),
    )


def vehicle_to_dict(v: VehicleState) -> dict[str, Any]:
    """The JSON object of one vehicle's state ``v`` (radians back to degrees); the optional
    keys only when ``v`` has them."""
    d: dict[str, Any] = {
        "sysid": v.sysid,
        "lat_deg": math.degrees(v.lat_rad),
        "lon_deg": math.degrees(v.lon_rad),
        "alt_m": v.alt_m,
        "vn_mps": v.vn_mps,
        "ve_mps": v.ve_mps,
        "vd_mps": v.vd_mps,
        "time_s": v.time_s,
    }
    if v.heading_rad is not None:
        d["heading_deg"] = math.degrees(v.heading_rad)
    if v.roll_rad is not None:
        d["roll_deg"] = math.degrees(v.roll_rad)
    if v.yaw_rate_rps is not None:
        d["yaw_rate_dps"] = math.degrees(v.yaw_rate_rps)
    return d


def parse(data: Any, source: str = "<snapshot>") -> tuple[float, list[VehicleState]]:
    """A decoded snapshot ``data`` (``source`` names it in errors). Returns the snapshot's time
    (s) and its two vehicles' states. Raises ``AdvisorError`` unless it holds exactly two
    vehicles with different system ids."""
    if not isinstance(data, dict) or "vehicles" not in data or "time_s" not in data:
        raise AdvisorError(f'{source}: expected {{"time_s": t, "vehicles": [...]}}')
    now = _num(source, "time_s", data["time_s"])
    vs = data["vehicles"]
    if not isinstance(vs, list) or len(vs) != 2:
        raise AdvisorError(f"{source}: vehicles must be a list of exactly two states")
    states = [vehicle_from_dict(v, f"{source}: vehicles[{i}]") for i, v in enumerate(vs)]
    if states[0].sysid == states[1].sysid:
        raise AdvisorError(f"{source}: both vehicles have system id {states[0].sysid}")
    for i, st in enumerate(states):
        try:
            st.validate()
        except AdvisorError as e:
            raise AdvisorError(f"{source}: vehicles[{i}]: {e}") from None
        if st.time_s > now + FUTURE_TOL_S:
            raise AdvisorError(
                f"{source}: vehicles[{i}]: time_s {st.time_s:g} is {st.time_s - now:.4g} s after "
                f"the snapshot's time_s {now:g} (a state from the future)"
            )
    overlap = overlap_reason(*states)
    if overlap:
        raise AdvisorError(f"{source}: {overlap}")
    return now, states


def load(path: str | Path) -> tuple[float, list[VehicleState]]:
    """The snapshot file at ``path``: its time (s) and two vehicles' states. Raises
    ``AdvisorError`` (one line) when it cannot be read or is not a valid snapshot."""
    p = Path(path)
    try:
        with p.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)  # /dev/zero never ends
    except OSError as e:
        raise AdvisorError(f"{p}: cannot read: {e.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise AdvisorError(f"{p}: larger than {MAX_FILE_BYTES} bytes: not a snapshot")
    try:
        data = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise AdvisorError(f"{p}: not UTF-8 text (byte {e.start}), JSON is UTF-8") from None
    except json.JSONDecodeError as e:
        raise AdvisorError(f"{p}: not valid JSON: {e}") from None
    except RecursionError:  # json recurses once per nesting level
        raise AdvisorError(f"{p}: not valid JSON: nested too deeply") from None
    except ValueError as e:  # an integer beyond Python's digit limit
        raise AdvisorError(f"{p}: not valid JSON: {' '.join(str(e).split())}") from None
    return parse(data, str(p))
