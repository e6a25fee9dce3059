"""``demo``, ``run`` and ``eval``: the advisory loop wired to endpoints, a simulator process,
recordings under ``logs/`` and a summary."""

from __future__ import annotations

import datetime as dt
import json
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from advisor import AdvisorError
from advisor.formats.airframe_file import load_config
from advisor.physical.airframes import Config

from .loop import AdvisoryLoop
from .recorder import Recorder

LOGS = Path("logs")


class RunError(AdvisorError):
    pass


def _stamp() -> str:
    return dt.datetime.now().strftime("%Y%m%d-%H%M%S")


@dataclass(frozen=True)
class Viewer:
    """rerun's usual choices: ``save`` a file elsewhere than ``logs/``, ``spawn`` a viewer,
    ``connect`` to a running one (a URL, or "" for the default). A file is always written."""

    save: str | None = None
    spawn: bool = False
    connect: str | None = None

    def recorder(self, path: Path, name: str) -> Recorder:
        return Recorder(path, spawn=self.spawn, connect_url=self.connect, recording_name=name)


def recording_paths(
    label: str, logs: Path = LOGS, viewer: Viewer | None = None
) -> tuple[Path, Path]:
    if viewer is not None and viewer.save:
        rrd = Path(viewer.save)
        return rrd, rrd.with_suffix(".tlog")
    logs.mkdir(parents=True, exist_ok=True)
    stem = logs / f"{_stamp()}_{label}"
    n = 1
    while stem.with_suffix(".rrd").exists():
        stem = logs / f"{_stamp()}_{label}_{n}"
        n += 1
    return stem.with_suffix(".rrd"), stem.with_suffix(".tlog")


def _sim_command(
    scenario: str, port: int, fast: bool, faults: str | None, seed: int, duration: float | None
) -> list[str]:
    cmd = [
        sys.executable,
        "-m",
        "sim",
        "--scenario",
        scenario,
        "--out",
        f"udpout:127.0.0.1:{port}",
        "--json",
        "--seed",
        str(seed),
    ]
    if fast:
        cmd.append("--fast")
    if faults:
        cmd += ["--faults", faults]
    if duration is not None:
        cmd += ["--duration", str(duration)]
    return cmd


def simulate(
    scenario_name: str,
    *,
    fast: bool,
    faults: str | None = None,
    seed: int = 0,
    record: bool = True,
    logs: Path = LOGS,
    progress: TextIO | None = None,
    duration: float | None = None,
    viewer: Viewer | None = None,
) -> dict:
    """One encounter: the simulator in its own process on loopback UDP, the advisor here."""
    from sim.scenarios import get

    try:
        scenario = get(scenario_name)
    except KeyError as e:
        raise RunError(str(e.args[0])) from None
    config = scenario.config()
    rrd = tlog_path = None
    recorder = tlog = None
    if record:
        rrd, tlog_path = recording_paths(scenario.name, logs, viewer)
        recorder = (viewer or Viewer()).recorder(rrd, f"{scenario.name}: {scenario.description}")
        tlog = tlog_path.open("wb")
    loop = AdvisoryLoop(config, ["udpin:127.0.0.1:0"], fast=fast, recorder=recorder, tlog=tlog)
    port = loop.link.conns[0].port.getsockname()[1]
    if progress is not None:
        t0: list[float] = []

        def show(now: float, adv) -> None:
            t0.append(now) if not t0 else None
            progress.write(f"  t = {now - t0[0]:6.1f} s  {adv.state.value:<17} {adv.reason}\n")
            progress.flush()

        loop.on_event = show
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        _sim_command(scenario.name, port, fast, faults, seed, duration),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=str(Path(__file__).resolve().parents[1]),
    )
    sim_duration = scenario.duration_s if duration is None else duration
    try:

        def sim_ended() -> bool:
            return proc.poll() is not None

        if fast:
            summary = loop.run(idle_timeout_s=30.0, stop=sim_ended)
        else:
            # real time: stop a few seconds after the release instead of waiting for the end
            summary = loop.run(sim_duration + 5.0, stop=sim_ended, stop_after_clear_s=5.0)
            if proc.poll() is None:
                proc.terminate()  # the simulator ends its run and still prints the truth
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
        if recorder is not None:
            recorder.close()
        if tlog is not None:
            tlog.close()
    if proc.returncode != 0:
        raise RunError(
            f"simulator failed: {err.strip().splitlines()[-1] if err.strip() else proc.returncode}"
        )
    truth = json.loads(out.strip().splitlines()[-1])
    d = summary.to_dict()
    epoch = truth["epoch_s"]
    achieved = _window_min(truth, d, epoch, config.alerting.release_hold_s)
    result = {
        "scenario": scenario.name,
        "strategy": d["strategy"],
        "tie_break": d["tie_break"],
        "unresolved_miss_m": d["unresolved_miss_m"],
        "predicted_miss_m": d["predicted_miss_m"],
        "ideal_miss_m": d["ideal_miss_m"],
        "achieved_miss_m": achieved,
        "min_separation_m": truth["min_separation_m"],
        "maneuver_time_s": d["maneuver_time_s"],
        "engage_time_s": None if d["engage_time_s"] is None else d["engage_time_s"] - epoch,
        "release_time_s": None if d["release_time_s"] is None else d["release_time_s"] - epoch,
        "time_of_min_s": truth["time_of_min_s"],
        "switches": d["switches"],
        "engagements": d["engagements"],
        "stale_commands": d["stale_commands"],
        "commands_sent": d["commands_sent"],
        "cycle_ms_p50": d["cycle_ms_p50"],
        "cycle_ms_p99": d["cycle_ms_p99"],
        "cycles": d["cycles"],
        "states": d["states"],
        "expected_strategy": scenario.expect_strategy,
        "required_miss_m": config.alerting.required_miss_m,
        "recording": None if rrd is None else str(rrd),
        "tlog": None if tlog_path is None else str(tlog_path),
        "link": d["link"],
        "sim": {k: truth[k] for k in ("faults", "counts", "vehicles", "duration_s")},
        "errors": d["errors"],
    }
    return result


def _window_min(truth: dict, d: dict, epoch: float, hold_s: float) -> float:
    """The truth's closest approach while the advisory held the pair: from engagement to its
    release (plus the hold), or over the whole run when it never engaged."""
    bins = truth["separation_bins_m"]
    if d["engage_time_s"] is None:
        return truth["min_separation_m"]
    step = truth["separation_bin_s"]
    a = int((d["engage_time_s"] - epoch) / step)
    end = d["release_time_s"]
    b = len(bins) if end is None else int((end - epoch + hold_s) / step) + 1
    window = [x for x in bins[max(a, 0) : max(b, a + 1)] if math.isfinite(x)]
    return min(window) if window else truth["min_separation_m"]


def advise_only(
    config: Config,
    endpoints: list[str],
    *,
    duration: float | None,
    fast: bool,
    record: bool = True,
    logs: Path = LOGS,
    viewer: Viewer | None = None,
) -> dict:
    rrd = tlog_path = None
    recorder = tlog = None
    if record:
        rrd, tlog_path = recording_paths("run", logs, viewer)
        recorder = (viewer or Viewer()).recorder(rrd, "pairadvisor run")
        tlog = tlog_path.open("wb")
    try:
        loop = AdvisoryLoop(config, endpoints, fast=fast, recorder=recorder, tlog=tlog)
        s = loop.run(duration, idle_timeout_s=5.0 if fast else math.inf)
    finally:
        if recorder is not None:
            recorder.close()
        if tlog is not None:
            tlog.close()
    d = s.to_dict()
    keep = (
        "strategy",
        "tie_break",
        "unresolved_miss_m",
        "predicted_miss_m",
        "ideal_miss_m",
        "maneuver_time_s",
        "switches",
        "stale_commands",
        "commands_sent",
        "cycle_ms_p50",
        "cycle_ms_p99",
        "cycles",
        "states",
        "link",
        "errors",
    )
    out = {k: d[k] for k in keep}
    out["engage_time_s"] = d["engage_time_s"]
    out["min_believed_range_m"] = (
        s.min_believed_range_m if math.isfinite(s.min_believed_range_m) else None
    )
    out["recording"] = None if rrd is None else str(rrd)
    out["tlog"] = None if tlog_path is None else str(tlog_path)
    return out


def load_airframes(path: str) -> Config:
    return load_config(path)


def evaluate(
    n: int,
    *,
    faults: str | None,
    seed: int,
    progress: TextIO,
    record: bool = True,
    viewer: Viewer | None = None,
) -> dict:
    """Monte-Carlo over seeded random encounters, each a lockstep run over real UDP, each
    recorded under ``logs/`` (``--save`` names no single file here; it is ignored)."""
    rows = []
    t0 = time.monotonic()
    for i in range(n):
        r = simulate(
            f"random_{seed + i}",
            fast=True,
            faults=faults,
            seed=seed + i,
            record=record,
            viewer=None if viewer is None or viewer.save else viewer,
        )
        rows.append(r)
        done = i + 1
        bar = "#" * (30 * done // n) + "." * (30 - 30 * done // n)
        eta = (time.monotonic() - t0) / done * (n - done)
        progress.write(f"\reval [{bar}] {done}/{n}  eta {eta:4.0f} s")
        progress.flush()
    progress.write("\n")
    engaged = [r for r in rows if r["ideal_miss_m"]]
    ratio = (
        np.array([r["achieved_miss_m"] / r["ideal_miss_m"] for r in engaged])
        if engaged
        else np.array([])
    )
    req = rows[0]["required_miss_m"] if rows else math.nan
    below = sum(1 for r in rows if r["achieved_miss_m"] < req)
    pct = (lambda q: float(np.percentile(ratio, q))) if ratio.size else (lambda q: None)
    return {
        "n": n,
        "faults": faults,
        "engaged": len(engaged),
        "below_required": below,
        "required_miss_m": req,
        "achieved_over_optimal": {
            "min": pct(0),
            "p5": pct(5),
            "p50": pct(50),
            "p95": pct(95),
            "max": pct(100),
        },
        "stale_commands": sum(r["stale_commands"] for r in rows),
        "switches": sum(r["switches"] for r in rows),
        "runs": [
            {
                k: r[k]
                for k in (
                    "scenario",
                    "strategy",
                    "achieved_miss_m",
                    "ideal_miss_m",
                    "predicted_miss_m",
                    "switches",
                )
            }
            for r in rows
        ],
    }
