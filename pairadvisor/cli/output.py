"""What the commands print: JSON (NaN and infinity become null) and the short text tables.

Light to import: the advisor's types are only named for the type checker.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from advisor import DispersalCurve, DispersalPoint, Solution, TriplePoint
    from advisor.physical.advisory import Advisory

    from ..results import EncounterResult, ReplayResult
    from ..sitl.result import SitlResult


def viewer_command() -> str:
    """How to open a recording from here: the ``rerun`` viewer installed beside this Python
    (``.venv/bin/rerun`` is not on PATH), relative to the working folder when inside it;
    plain ``rerun`` when there is none beside it."""
    exe = Path(sys.executable).parent / "rerun"
    if not exe.exists():
        return "rerun"
    try:
        return str(exe.relative_to(Path.cwd()))
    except ValueError:
        return str(exe)


def _json_default(o: Any) -> Any:
    if hasattr(o, "item"):
        return o.item()
    raise TypeError(type(o).__name__)


def _finite(obj: Any) -> Any:
    """JSON has no NaN or infinity: map them to null."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def dump_json(obj: Any, out: TextIO) -> None:
    """Write ``obj`` (dicts, lists, numbers, numpy scalars) as one JSON line on ``out``; a NaN
    or infinite float becomes null."""
    out.write(json.dumps(_finite(obj), default=_json_default, allow_nan=False))
    out.write("\n")


def _nu_text(nu: float) -> str:
    return "" if nu == 1.0 else f"  speed ratio={nu:g}"


def print_solution(s: Solution, out: TextIO) -> None:
    """``solve``'s table for the solution ``s`` on ``out``: the state, the optimal strategy and
    every candidate's miss and time (non-dimensional)."""
    from advisor import STRATEGIES

    out.write(
        f"state     x={s.x:g}  y={s.y:g}  theta={s.theta:g} rad ({math.degrees(s.theta):.1f} deg)"
        f"  omega={s.omega:g}"
        + ("" if s.speed_ratio == 1.0 else f"  speed ratio={s.speed_ratio:g}")
        + "\n"
    )
    out.write(f"optimal   {s.strategy.value}  miss r_T = {s.miss:.6f}  time T = {s.time:.6f}\n")
    if s.switch is not None:
        out.write(
            f"switch    vehicle {s.switch.vehicle} (the slower) flies straight from "
            f"t = {s.switch.time:.6f}\n"
        )
    if s.tie_break:
        out.write(
            f"tie-break the maneuver time decided (misses within {s.tie_tol:g}); "
            f"{s.time_advantage:.6g} shorter than the next tied strategy\n"
        )
    out.write("strategy  miss r_T    time T\n")
    for strat in STRATEGIES:
        c = s.candidates[strat]
        mark = "  <- chosen" if strat is s.strategy else ""
        if c is None:
            out.write(f"{strat.value:<9} not admissible\n")
        else:
            sw = (
                ""
                if c.switch is None
                else f"  (v{c.switch.vehicle} straight at {c.switch.time:.6f})"
            )
            out.write(f"{strat.value:<9} {c.miss:<11.6f} {c.time:.6f}{sw}{mark}\n")


def print_dispersal_point(p: DispersalPoint, out: TextIO) -> None:
    """``dispersal --miss``'s table for the point ``p`` on ``out``: the point's start and the
    tied strategies' times."""
    out.write(f"{p.curve.value} dispersal point  theta={p.theta:g}  omega={p.omega:g}\n")
    out.write(f"miss r_T = {p.miss:.6f}   start x = {p.x:.6f}  y = {p.y:.6f}\n")
    for s, t in p.times.items():
        out.write(f"  T_{s.value} = {t:.6f}\n")


def print_dispersal_curve(c: DispersalCurve, out: TextIO) -> None:
    """``dispersal``'s table for the curve ``c`` on ``out``: one line per point of the curve
    (miss, start, times)."""
    names = list(c.times)
    out.write(f"{c.curve.value} dispersal curve  theta={c.theta:g}  omega={c.omega:g}  ")
    out.write(f"{len(c)} points\n")
    out.write("miss r_T    x           y           " + "  ".join(f"T_{s.value:<9}" for s in names))
    out.write("\n")
    for p in c.points():
        out.write(f"{p.miss:<11.6f} {p.x:<11.6f} {p.y:<11.6f} ")
        out.write("  ".join(f"{p.times[s]:<11.6f}" for s in names) + "\n")


def print_triple(tp: TriplePoint, out: TextIO) -> None:
    """``triple``'s table for the triple point ``tp`` on ``out``: its miss, start and
    times."""
    out.write(f"triple point  theta={tp.theta:g}  omega={tp.omega:g}\n")
    out.write(f"miss r_T^tp = {tp.miss:.6f}   start x = {tp.x:.6f}  y = {tp.y:.6f}\n")
    for s, t in tp.times.items():
        out.write(f"  T_{s.value} = {t:.6f}\n")


def print_advisory(adv: Advisory, out: TextIO) -> None:
    """``advise``'s table for the advisory ``adv`` on ``out``: the alerting state, the misses
    (m), the strategy and the commands."""
    w = out.write
    w(f"state       {adv.state.value}   ({adv.reason})\n")
    if adv.unresolved_miss_m is not None:
        w(
            f"unresolved  miss {adv.unresolved_miss_m:.1f} m in {adv.time_to_cpa_s:.1f} s "
            f"(straight flight), range {adv.range_m:.0f} m\n"
        )
    if adv.last_moment_s is not None:
        w(f"last moment {adv.last_moment_s:.1f} s from now\n")
    if adv.strategy is not None:
        tb = "  (tie-break: shorter maneuver)" if adv.tie_break else ""
        w(f"strategy    {adv.strategy.value}{tb}\n")
        w(
            f"miss        predicted {adv.predicted_miss_m:.1f} m with roll-in, "
            f"ideal {adv.ideal_miss_m:.1f} m; closest approach in {adv.maneuver_time_s:.1f} s\n"
        )
    for sysid, c in sorted(adv.commands.items()):
        d = c.to_dict()
        value = (
            f"bank {d['bank_deg']:+.1f} deg"
            if c.kind == "bank"
            else (f"yaw rate {d['yaw_rate_dps']:+.1f} deg/s")
        )
        w(f"command     vehicle {sysid}: {value}\n")
    if adv.note:
        w(f"note        {adv.note}\n")


def print_encounter(r: EncounterResult, out: TextIO, t0: float | None = None) -> None:
    """``demo``'s and ``run``'s summary of the encounter ``r`` on ``out``: states, strategy,
    misses (m), counts, cycle times. ``t0``: the run's start on the advisor's clock (s), the
    live console's origin, that ``run``'s times are counted from (a demo's already count from
    its simulator's epoch). A run that received nothing says ``received   0`` and no strategy."""
    w = out.write
    start = 0.0 if r.simulated or t0 is None else t0
    received = r.link.get("received")
    w(f"scenario   {r.scenario if r.simulated else 'run'}\n")
    if not r.simulated:
        w(f"received   {received} messages from the vehicles\n")
    w(f"states     {' -> '.join(r.states) or 'none'}\n")
    if r.strategy is None and received == 0:
        w("strategy   none: nothing was received, so nothing was advised\n")
    elif r.strategy is None:
        w("strategy   none: no resolution was needed\n")
    else:
        tb = " (tie-break: the shorter maneuver)" if r.tie_break else ""
        w(f"strategy   {r.strategy}{tb}, engaged at t = {r.engage_time_s - start:.1f} s")
        if r.release_time_s is not None:
            w(f", released at t = {r.release_time_s - start:.1f} s")
        w("\n")
        w(f"miss       unresolved {r.unresolved_miss_m:.1f} m, ")
        w(f"predicted {r.predicted_miss_m:.1f} m")
        if r.simulated:
            w(f", achieved {r.achieved_miss_m:.1f} m (truth)")
        w("\n")
    w(
        f"switches   {r.switches}, stale commands {r.stale_commands}, "
        f"commands sent {r.commands_sent}\n"
    )
    w(f"cycle      p50 {r.cycle_ms_p50:.2f} ms, p99 {r.cycle_ms_p99:.2f} ms ")
    w(f"over {r.cycles} cycles\n")
    if r.recording:
        w(f"recording  {r.recording}   (open it with: {viewer_command()} {r.recording})\n")
    for why in r.refusals.values():
        n, hot = why["count"], why["in_conflict"]
        w(f"refused    {n} cycles ({hot} in conflict): {why['message']}\n")


def print_replay(r: ReplayResult, out: TextIO) -> None:
    """``replay``'s summary of ``r`` on ``out``: the log, the clock, the cycles and refusals,
    every pair's conflict, what the advisor would have done for the resolved pair (times since
    the start of the log, UTC beside), and what the live advisor sent."""
    w = out.write
    w(f"log        {r.log} ({r.messages} messages, {r.duration_s:.1f} s from {r.start_utc})\n")
    w(f"vehicles   {r.vehicles_found}; resolved pair {r.vehicles}: {r.pair_reason}\n")
    w(f"clock      cycles at {r.clock}; {r.clock_note}\n")
    w(f"cycles     {r.cycles}: {r.advised} advised, {sum(r.refused.values())} refused\n")
    for why, n in r.refused.items():
        w(f"  refused  {n:5d}  {why}\n")
    for p in r.conflicts:
        rng = p["closest_range_m"]
        w(
            f"conflict   {p['sysids'][0]}-{p['sysids'][1]} from t = {p['first_conflict_s']:.1f} s "
            f"({p['first_conflict_utc']}), {p['first_conflict_state']}, closest believed "
            f"{rng:.1f} m; {' -> '.join(p['states'])}\n"
        )
    w(f"states     {' -> '.join(r.states)}\n")
    if r.strategy:
        tb = " (tie-break)" if r.tie_break else ""
        w(
            f"strategy   {r.strategy}{tb} at t = {r.engage_s:.1f} s ({r.engage_utc}), predicted "
            f"{_metres(r.predicted_miss_m)}; {r.commands} commands\n"
        )
    else:
        w("strategy   none: the advisor would not have commanded a turn\n")
    for e in r.timeline:
        w(f"  {e['event']:<10} t = {e['t_s']:.1f} s ({e['utc']})\n")
    w(f"live       {r.live['commands']} commands sent by the advisor in the log\n")
    w(f"recording  {r.recording}\n")


def print_sitl(r: SitlResult, out: TextIO) -> None:
    """``demo --sitl``'s summary of ``r`` on ``out``: the advisor's decision, SITL's truth
    (m), the timeline (s from the arming) and how each vehicle flew its commands."""
    w = out.write
    w(f"scenario   {r.scenario} (ArduPilot SITL, {r.sitl.get('isolation')})\n")
    w(f"states     {' -> '.join(r.states)}\n")
    if r.strategy is None:
        w("strategy   none: the advisor did not engage\n")
    else:
        tb = " (tie-break: the shorter maneuver)" if r.tie_break else ""
        w(f"strategy   {r.strategy}{tb}, engaged at t = {r.engage_time_s:.1f} s")
        if r.release_time_s is not None:
            w(f", released at t = {r.release_time_s:.1f} s")
        w("\n")
        w(f"miss       unresolved {r.unresolved_miss_m:.1f} m, ")
        w(f"predicted {r.predicted_miss_m:.1f} m, achieved ")
        w("n/a" if r.achieved_miss_m is None else f"{r.achieved_miss_m:.1f} m")
        w(" (SITL's own positions)\n")
    if r.min_separation_m is not None:
        w(f"closest    {r.min_separation_m:.1f} m at t = {r.time_of_min_s:.1f} s (whole flight)\n")
    for sysid, v in r.sitl.get("vehicles", {}).items():
        modes = ", ".join(f"{m} {t:.1f}" for m, t in v["modes"])
        w(f"vehicle {sysid}  {v['kind']} {v['version']}: {v['commands']} commands; modes {modes}\n")
        tr = v.get("roll_tracking") or v.get("turn_tracking")
        if tr:
            w("           " + ", ".join(f"{k} {_num(x)}" for k, x in tr.items()) + "\n")
    w(f"switches   {r.switches}, stale commands {r.stale_commands}, ")
    w(f"commands sent {r.commands_sent}\n")
    w(f"cycle      p50 {r.cycle_ms_p50:.2f} ms, p99 {r.cycle_ms_p99:.2f} ms\n")
    if r.recording:
        w(f"recording  {r.recording}   (open it with: {viewer_command()} {r.recording})\n")
    for why in r.refusals.values():
        n, hot = why["count"], why["in_conflict"]
        w(f"refused    {n} cycles ({hot} in conflict): {why['message']}\n")


def _metres(x: float | None) -> str:
    """A distance ``x`` (m) to 0.1 m, "none" when there is none (a one-sided plan without a
    closest approach)."""
    return "none" if x is None else f"{x:.1f} m"


def _num(x) -> str:
    return "n/a" if x is None else f"{x:.2f}" if isinstance(x, float) else str(x)
