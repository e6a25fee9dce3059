"""``demo``, ``run`` and ``eval``: the advisory loop wired to endpoints, a simulator process
and recordings under ``logs/``; each returns a typed result (``pairadvisor.results``)."""

from __future__ import annotations

import dataclasses
import datetime as dt
import json
import math
import os
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from advisor import AdvisorError
from advisor.physical.airframes import Config

from .console import Console
from .loop import AdvisoryLoop
from .loop_summary import LoopSummary
from .recorder.files import Viewer, attach_run_files, open_run_files
from .results import EncounterResult
from .trust import Signing, Trust

if TYPE_CHECKING:
    from sim.scenarios import Scenario

#: Where recordings go by default: ``$PAIRADVISOR_LOGS`` (the tests set it), else ``logs/``.
LOGS = Path(os.environ.get("PAIRADVISOR_LOGS") or "logs")


class RunError(AdvisorError):
    """A run could not be made: unknown scenario, failed simulator, unreadable log."""


def _stamp() -> str:
    return dt.datetime.now().strftime("%Y%m%d-%H%M%S")


#: The simulator's unix time at its time 0 in lockstep (``sim.server.FAST_EPOCH``, whose
#: module is not imported here): a demo's console and summary count from it.
FAST_EPOCH = 1_700_000_000.0


def airframes_beside(tlog: Path) -> Path:
    """Where a run's airframe file is kept: ``FILE.toml`` beside its ``FILE.tlog``."""
    return Path(tlog).with_suffix(".toml")


def save_airframes(tlog: Path | None, text: str) -> Path | None:
    """Keep ``text``, the exact airframe file the advisor used, beside the run's ``tlog``
    (``airframes_beside``) so that ``replay`` of the tlog reproduces the run without
    arguments. None (nothing written) without a tlog; a file that cannot be written is one
    warning line on stderr. Returns the path written."""
    if tlog is None:
        return None
    path = airframes_beside(tlog)
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as e:
        sys.stderr.write(f"logs: cannot write {path} ({e.strerror or e})\n")
        return None
    return path


def recording_paths(
    label: str, logs: Path = LOGS, viewer: Viewer | None = None
) -> tuple[Path, Path]:
    """The recording's and the tlog's paths: ``viewer.save`` (and its .tlog) when given, else
    new ``logs/DATE_LABEL.rrd`` and ``.tlog`` named after ``label`` (``logs`` is created)."""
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


def sim_command(
    scenario: str,
    out: str,
    *,
    fast: bool = False,
    faults: str | None = None,
    seed: int = 0,
    duration: float | None = None,
    signing_key: str | None = None,
) -> list[str]:
    """The command that starts the simulated pair in its own process (``python -m sim``, run
    from the project's root): ``scenario`` on the MAVLink endpoint ``out``, in lockstep if
    ``fast``, with the ``faults`` string and its ``seed``, for ``duration`` simulated seconds
    (None: the scenario's own), signing with the key file ``signing_key`` if not None. It
    prints its truth as JSON at the end."""
    cmd = [sys.executable, "-m", "sim", "--scenario", scenario, "--mavlink", out, "--json"]
    cmd += ["--seed", str(seed)]
    if fast:
        cmd.append("--fast")
    if faults:
        cmd += ["--faults", faults]
    if duration is not None:
        cmd += ["--duration", str(duration)]
    if signing_key is not None:  # absolute: it runs in SIM_CWD
        cmd += ["--signing-key", str(Path(signing_key).resolve())]
    return cmd


#: Where ``sim_command`` must run (``python -m sim`` finds the package there).
SIM_CWD = Path(__file__).resolve().parents[1]


def scenario_of(
    scenario_name: str, signing: Signing | None, alerting: Mapping[str, object] | None = None
) -> tuple[Scenario, Config, Trust]:
    """The simulated encounter ``scenario_name`` (a named scenario or ``random_SEED``), its
    airframe configuration (its ``AlertSettings`` fields in ``alerting`` changed, e.g.
    ``{"robust_engagement": True}``) and the trust of both sides with ``signing``. Raises
    ``RunError`` for an unknown scenario."""
    from sim.scenarios import get

    try:
        scenario = get(scenario_name)
    except KeyError as e:
        raise RunError(str(e.args[0])) from None
    config = scenario.config()
    if alerting:
        changed = dataclasses.replace(config.alerting, **alerting)
        config = dataclasses.replace(config, alerting=changed)
    return scenario, config, Trust.of(config, signing)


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
    signing: Signing | None = None,
    stream_hz: float = 25.0,
    alerting: Mapping[str, object] | None = None,
) -> EncounterResult:
    """``pairadvisor demo``: one encounter, the simulator in its own process on loopback UDP,
    the advisor here, asking for telemetry at ``stream_hz`` (Hz; ``AdvisoryLoop``'s).

    ``scenario_name`` is a named scenario or ``random_SEED``; ``fast`` runs lockstep, faster
    than real time; ``faults`` and ``seed`` are the simulator's; the run is recorded under
    ``logs`` (or where ``viewer`` says) unless ``record`` is False; events are printed on
    ``progress``; ``duration`` (s) overrides the scenario's; ``signing``: both sides' key
    (``pairadvisor.trust``); ``alerting``: ``AlertSettings`` fields changed (``scenario_of``).
    Returns the advisor's account and the simulator's truth. Raises ``RunError`` for an
    unknown scenario or a failed simulator."""
    scenario, config, trust = scenario_of(scenario_name, signing, alerting)
    name = f"{scenario.name}: {scenario.description}"
    files = open_run_files(
        record,
        lambda: recording_paths(scenario.name, logs, viewer),
        lambda p: (viewer or Viewer()).recorder(p, name, lockstep=fast),
    )
    recorder, tlog = (None, None) if files is None else (files.recorder, files.tlog)
    kw = {"fast": fast, "recorder": recorder, "tlog": tlog, "stream_hz": stream_hz}
    loop = AdvisoryLoop(config, ["udpin:127.0.0.1:0"], **kw)
    trust.apply(loop.link)
    attach_run_files(loop, files)
    port = int(loop.link.listening()[0].rsplit(":", 1)[1])
    if progress is not None:  # from the simulator's time 0: in lockstep, its fixed epoch
        Console(progress, t0=FAST_EPOCH if fast else None, from_first_receipt=not fast).attach(loop)
    proc = subprocess.Popen(
        sim_command(
            scenario.name,
            f"udpout:127.0.0.1:{port}",
            fast=fast,
            faults=faults,
            seed=seed,
            duration=duration,
            signing_key=trust.key_file,
        ),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
        cwd=SIM_CWD,
    )
    sim_duration = scenario.duration_s if duration is None else duration
    ok = False
    try:
        summary, out = _run_beside(loop, proc, fast, sim_duration)
        truth = json.loads(out.strip().splitlines()[-1])
        ok = True
    finally:
        paths = (None, None) if files is None else files.finish(ok)
    save_airframes(paths[1], scenario.airframe_toml())
    return _encounter(scenario, config, summary.to_dict(), truth, paths)


def _run_beside(
    loop: AdvisoryLoop, proc: subprocess.Popen, fast: bool, sim_duration: float
) -> tuple[LoopSummary, str]:
    """Run ``loop`` while the simulator ``proc`` runs (``sim_duration`` s of it); return the
    loop's summary and the simulator's output. Raises ``RunError`` when the simulator fails."""
    try:

        def sim_ended() -> bool:
            return proc.poll() is not None

        loop.on_stop_signal = proc.terminate  # SIGTERM, SIGINT: it ends and tells its truth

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
    if proc.returncode != 0:
        raise RunError(
            f"simulator failed: {err.strip().splitlines()[-1] if err.strip() else proc.returncode}"
        )
    return summary, out


def _encounter(
    scenario: Scenario,
    config: Config,
    d: dict,
    truth: dict,
    paths: tuple[Path | None, Path | None],
) -> EncounterResult:
    """The encounter from the loop's summary ``d`` and the simulator's ``truth``, its times
    taken from the simulator's epoch; ``paths`` are the recording's and the tlog's."""
    epoch = truth["epoch_s"]
    rrd, tlog_path = paths

    def since(t: float | None) -> float | None:
        return None if t is None else t - epoch

    return EncounterResult(
        **{k: v for k, v in _loop_fields(d).items() if k not in ("pairs", "noncompliant")},
        engage_time_s=since(d["engage_time_s"]),
        release_time_s=since(d["release_time_s"]),
        refusals={
            k: r
            | {"first_s": round(since(r["first_s"]), 3), "last_s": round(since(r["last_s"]), 3)}
            for k, r in d["refusals"].items()
        },
        recording=None if rrd is None else str(rrd),
        tlog=None if tlog_path is None else str(tlog_path),
        scenario=scenario.name,
        achieved_miss_m=_window_min(truth, d, epoch, config.alerting.release_hold_s),
        min_separation_m=truth["min_separation_m"],
        time_of_min_s=truth["time_of_min_s"],
        vertical_at_min_m=truth.get("vertical_at_min_m"),
        expected_strategy=scenario.expect_strategy,
        required_miss_m=config.alerting.required_miss_m,
        sim={k: truth[k] for k in ("faults", "counts", "vehicles", "duration_s")},
        vehicles=sorted(config.vehicles),
        pair_min_separation_m=truth.get("pair_min_separation_m", {}),
        pairs={k: v | {"engage_time_s": since(v["engage_time_s"])} for k, v in d["pairs"].items()},
        noncompliant=[v | {"time_s": since(v["time_s"])} for v in d["noncompliant"]],
    )


def _loop_fields(d: dict) -> dict:
    """The fields of ``EncounterResult`` the loop's summary ``d`` gives as they are."""
    keys = (
        "strategy",
        "tie_break",
        "unresolved_miss_m",
        "predicted_miss_m",
        "ideal_miss_m",
        "maneuver_time_s",
        "switches",
        "engagements",
        "stale_commands",
        "stale_cycles",
        "stale",
        "stopped_by",
        "given_back",
        "commands_sent",
        "cycle_ms_p50",
        "cycle_ms_p99",
        "cycle_ms_by_state",
        "cycles",
        "states",
        "link",
        "errors",
        "pairs",
        "noncompliant",
    )
    return {k: d[k] for k in keys}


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


def run_advisor(
    config: Config,
    endpoints: list[str],
    *,
    duration: float | None,
    fast: bool,
    record: bool = True,
    logs: Path = LOGS,
    viewer: Viewer | None = None,
    listen: TextIO | None = None,
    gcs: str | None = None,
    signing: Signing | None = None,
    console: Console | None = None,
    airframes_text: str | None = None,
) -> EncounterResult:
    """``pairadvisor run``: the advisory loop for the airframes ``config`` against MAVLink
    ``endpoints`` (one for both vehicles, or one each) for ``duration`` seconds (None: until
    interrupted or, with ``fast``, until the lockstep clock stops for 5 s), recorded under
    ``logs`` (or where ``viewer`` says) unless ``record`` is False. Returns what the advisor
    did (times of its clock). The UDP endpoints it listens on are told on ``listen`` (e.g.
    stderr), with the port the OS chose for ``udpin:HOST:0``, and the TCP ones not up yet.
    ``gcs``: a ground station's endpoint that the announcements (STATUSTEXT, COLLISION) also
    go to, or None. ``signing``: the link's key (``pairadvisor.trust``). ``console``: the live
    console (``pairadvisor.console``) fed by the loop, or None. ``airframes_text``: the airframe
    file as read, kept beside the tlog (``save_airframes``), or None."""
    trust = Trust.of(config, signing)
    files = open_run_files(
        record,
        lambda: recording_paths("run", logs, viewer),
        lambda p: (viewer or Viewer()).recorder(p, "pairadvisor run", lockstep=fast),
    )
    recorder, tlog = (None, None) if files is None else (files.recorder, files.tlog)
    ok = False
    try:
        loop = AdvisoryLoop(config, endpoints, fast=fast, recorder=recorder, tlog=tlog, gcs=gcs)
        trust.apply(loop.link)
        attach_run_files(loop, files)
        if listen is not None:
            tcpin = [c.listening_on for c in loop.link.conns if hasattr(c, "listening_on")]
            for where in [*loop.link.listening(), *tcpin]:
                listen.write(f"pairadvisor: listening on {where}\n")
            for where in loop.link.waiting():
                listen.write(f"pairadvisor: connecting to {where} (retrying, every 0.5-2 s)\n")
            listen.flush()
        if console is not None:
            console.attach(loop)
        s = loop.run(duration, idle_timeout_s=5.0 if fast else math.inf)
        ok = True
    finally:
        rrd, tlog_path = (None, None) if files is None else files.finish(ok)
    if airframes_text is not None:
        save_airframes(tlog_path, airframes_text)
    d = s.to_dict()
    return EncounterResult(
        **_loop_fields(d),
        engage_time_s=d["engage_time_s"],
        release_time_s=d["release_time_s"],
        recording=None if rrd is None else str(rrd),
        tlog=None if tlog_path is None else str(tlog_path),
        min_believed_range_m=(
            s.min_believed_range_m if math.isfinite(s.min_believed_range_m) else None
        ),
        refusals=d["refusals"],
        vehicles=sorted(config.vehicles),
    )
