"""rerun recordings read back with rerun's own reader, tlog replay against a live run routed by
MAVProxy, the diagram command, and the real viewer rendering a recording under Xvfb."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import tempfile
from collections import defaultdict

import numpy as np
import pytest
import rerun.chunk as rc

from advisor import solve_batch, triple_point
from pairadvisor.loop import AdvisoryLoop
from pairadvisor.recorder import Recorder
from sim.scenarios import get

from rig import EXE, link_port, needs_mavproxy, run_through_mavproxy, start_sim


def read_rrd(path) -> dict[str, list[dict]]:
    """Every row of every chunk, by entity path: {"cycle", "telemetry", component: value}."""
    import pyarrow as pa

    rows: dict[str, list[dict]] = defaultdict(list)
    for ch in rc.RrdReader(path).stream().to_chunks():
        rb = ch.to_record_batch()
        cols = [
            c.cast(pa.int64())
            if pa.types.is_timestamp(c.type) or pa.types.is_duration(c.type)
            else c
            for c in rb.columns
        ]
        batch = {name: col.to_pylist() for name, col in zip(rb.schema.names, cols, strict=True)}
        n = len(next(iter(batch.values()))) if batch else 0
        for i in range(n):
            rows[str(ch.entity_path)].append({k: v[i] for k, v in batch.items()})
    for v in rows.values():
        v.sort(key=lambda r: (r.get("cycle") is None, r.get("cycle") or 0))
    return rows


def _col(row: dict, suffix: str):
    for k, v in row.items():
        if k.endswith(suffix):
            return v
    raise KeyError(suffix)


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """The tie-break scenario in lockstep with a recorder, keeping every advisory."""
    tmp = tmp_path_factory.mktemp("rec")
    scenario = get("tie_break")
    rrd = tmp / "live.rrd"
    rec = Recorder(rrd)
    loop = AdvisoryLoop(scenario.config(), ["udpin:127.0.0.1:0"], fast=True, recorder=rec)
    loop.keep_advisories = True
    sim = start_sim("tie_break", f"udpout:127.0.0.1:{link_port(loop)}", duration=20.0)
    try:
        loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
    finally:
        rec.close()
        sim.wait(timeout=30)
    return loop.advisories, read_rrd(rrd)


EXPECTED = [
    "/summary",
    "/world/vehicle1",
    "/world/vehicle2",
    "/world/vehicle1/dot",
    "/world/vehicle1/required_miss",
    "/world/tracks/vehicle1/0",
    "/world/predicted/RR",
    "/world/predicted/LL",
    "/world/predicted/RL",
    "/world/predicted/LR",
    "/world/predicted/names",
    "/geo/vehicles",
    "/geo/tracks/vehicle1/3",
    "/relative/regions",
    "/relative/pair",
    "/relative/zero_range_rate",
    "/relative/curves/rr-ll",
    "/relative/curves/rl-ll",
    "/relative/curves/rl-rr",
    "/relative/triple",
    "/advisory/miss/strategies",
    "/advisory/miss/advised",
    "/advisory/range",
    "/advisory/time",
    "/advisory/state",
    "/advisory/state_name",
    "/advisory/words",
    "/commands",
    "/link/vehicles",
    "/link/counts",
    "/events",
]


def _scalars(rows, path: str) -> list[list[float]]:
    """The Scalars of every temporal row of ``path`` (the static style rows left out)."""
    out = []
    for r in rows[path]:
        try:
            v = _col(r, "Scalars:scalars")
        except KeyError:
            continue
        if v is not None:
            out.append(v)
    return out


def _same(a: float | None, b: float) -> bool:
    """A recorded series value ``b`` is the advisor's ``a`` (None is a gap: NaN)."""
    return math.isnan(b) if a is None else a == b


def test_recording_holds_the_entities(live):
    _, rows = live
    missing = [e for e in EXPECTED if e not in rows]
    assert not missing, missing
    assert {"cycle", "telemetry", "flight_time"} <= set(rows["/advisory/range"][0])


def test_recorded_values_are_the_advisors(live):
    advisories, rows = live
    advised = _scalars(rows, "/advisory/miss/advised")
    chosen = [v[0] for v in advised if not math.isnan(v[0])]
    want = [a.predicted_miss_m for a in advisories if a.predicted_miss_m is not None]
    assert chosen == want and chosen  # bit for bit, cycle for cycle
    strategies = _scalars(rows, "/advisory/miss/strategies")
    with_outcomes = [a for a in advisories if a.outcomes]
    assert len(strategies) == len(with_outcomes)
    for k, s in enumerate(("RR", "LL", "RL", "LR")):  # the series' order, named in the style
        for a, v in zip(with_outcomes, strategies, strict=True):
            assert _same(a.outcomes[s].predicted_miss_m, v[k]), s
            assert _same(a.outcomes[s].ideal_miss_m, v[4 + k]), s
    states = [v[0] for v in _scalars(rows, "/advisory/state")]
    code = {"clear": 0, "traffic": 1, "resolution": 2, "clear_of_conflict": 3}
    assert states == [code[a.state.value] for a in advisories]
    named = [_col(r, "StateChange:state")[0] for r in rows["/advisory/state_name"]]
    changes = [a.state.value.replace("_", " ") for i, a in enumerate(advisories)
               if i == 0 or a.state is not advisories[i - 1].state]  # fmt: skip
    assert named == changes
    # positions: (east, -north) of the tracks the advisor used, at the same telemetry time
    pos = [r for r in rows["/world/vehicle1"] if r.get("cycle") is not None]
    for a, r in zip(advisories, pos, strict=True):
        tr = next(t for t in a.tracks if t.sysid == 1)
        x, y, _ = _col(r, "Transform3D:translation")[0]
        assert x == pytest.approx(tr.east_m, abs=1e-3) and -y == pytest.approx(tr.north_m, abs=1e-3)
        assert _col(r, "telemetry") == pytest.approx(a.time_s * 1e9, abs=2)  # ns
    pair = rows["/relative/pair"]
    with_nd = [a for a in advisories if a.nondimensional is not None]
    for a, r in zip(with_nd, pair, strict=True):
        x, y = _col(r, "Points2D:positions")[0]
        assert x == pytest.approx(a.nondimensional.x, abs=1e-5)
        assert -y == pytest.approx(a.nondimensional.y, abs=1e-5)
    cmd = [v[0] for v in _scalars(rows, "/commands") if not math.isnan(v[0])]
    exp = [math.degrees(a.commands[1].value) for a in advisories if 1 in a.commands]
    assert cmd == pytest.approx(exp)
    texts = " ".join(" ".join(_col(r, "TextLog:text")) for r in rows["/events"])
    assert "engage" in texts and "tie-break" in texts and "release" in texts


def test_diagram_command_records_the_synthesis(tmp_path):
    out = tmp_path / "d.rrd"
    p = subprocess.run(
        [str(EXE), "diagram", "--theta", "5pi/6", "--omega", "4", "--n", "41", "--save", str(out)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    rows = read_rrd(out)
    reg = rows["/relative/regions"][0]
    xy = np.array(_col(reg, "Points2D:positions"))
    ids = np.array(_col(reg, "Points2D:class_ids"))
    sol = solve_batch(xy[:, 0], -xy[:, 1], 5 * math.pi / 6, 4.0)
    assert np.array_equal(np.where(sol.code >= 0, sol.code, 4), ids)
    tp = triple_point(5 * math.pi / 6, 4.0)
    x, y = _col(rows["/relative/triple"][0], "Points2D:positions")[0]
    assert (x, -y) == pytest.approx((tp.x, tp.y), abs=1e-5)
    assert any(k.startswith("/relative/trajectories/") for k in rows)
    assert any(k.startswith("/relative/terminal_zero_range_rate/") for k in rows)
    # axes labelled, and each trajectory drawn over a dark outline (not lost in its region)
    axes = " ".join(_col(rows["/relative/axes/ends"][0], "Points2D:labels"))
    assert "R1 (right)" in axes and "R1 (ahead)" in axes
    trajectories = [
        k for k in rows if k.startswith("/relative/trajectories/") and k.count("/") == 3
    ]
    outlined = [
        k for k in rows if k.startswith("/relative/trajectories/") and k.endswith("/outline")
    ]
    assert trajectories and len(outlined) == len(trajectories), (trajectories, outlined)
    assert "/summary" not in rows  # no flight, no headline
    bad = subprocess.run(
        [str(EXE), "diagram", "--theta", "0", "--omega", "1"], capture_output=True, text=True
    )
    assert bad.returncode != 0 and "equal headings" in bad.stderr


@needs_mavproxy
def test_replay_of_a_mavproxy_tlog_reproduces_the_live_run(tmp_path):
    scenario = get("crossing_120")
    af = tmp_path / "airframes.toml"
    af.write_text(scenario.airframe_toml())
    run, _ = run_through_mavproxy(
        tmp_path,
        "crossing_120",
        af,
        tmp_path / "flight.tlog",
        sim_args=("--duration", "50"),
        run_args=("--save", str(tmp_path / "live.rrd")),
        timeout_s=300,
    )
    assert run.returncode == 0, run.stderr
    live = json.loads(run.stdout)
    rp = subprocess.run(
        [
            str(EXE),
            "replay",
            str(tmp_path / "flight.tlog"),
            "--airframes",
            str(af),
            "--save",
            str(tmp_path / "replay.rrd"),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert rp.returncode == 0, rp.stderr
    r = json.loads(rp.stdout)
    assert r["clock"] == "lockstep ticks"
    for k in ("strategy", "tie_break", "engage_time_s", "predicted_miss_m", "ideal_miss_m"):
        assert r[k] == live[k], k
    assert r["commands"] == live["commands_sent"] == r["live"]["commands"]
    assert r["states"] == live["states"]
    # the two recordings agree on what the advisor said
    lv = [v[0] for v in _scalars(read_rrd(tmp_path / "live.rrd"), "/advisory/miss/advised")]
    rv = [v[0] for v in _scalars(read_rrd(tmp_path / "replay.rrd"), "/advisory/miss/advised")]
    lv, rv = [v for v in lv if not math.isnan(v)], [v for v in rv if not math.isnan(v)]
    assert lv == rv and lv


def test_replay_without_airframes_and_without_ticks(tmp_path):
    """A real-time tlog (the demo's own, no lockstep ticks), generic airframes from HEARTBEAT."""
    from pairadvisor import runs

    res = runs.simulate("head_on", fast=False, duration=12.0, logs=tmp_path)
    runs.airframes_beside(res.tlog).unlink()  # the run's own airframe file: not used here
    p = subprocess.run(
        [str(EXE), "replay", res.tlog, "--save", str(tmp_path / "r.rrd"), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["clock"].startswith("every") and d["vehicles"] == [1, 2] and d["cycles"] > 50
    assert "traffic" in d["states"] or "clear" in d["states"]
    assert "replay [" in p.stderr
    bad = subprocess.run(
        [str(EXE), "replay", str(tmp_path / "nope.tlog")], capture_output=True, text=True
    )
    assert bad.returncode != 0 and "no such file" in bad.stderr


def _viewer_available() -> bool:
    return shutil.which("xvfb-run") is not None


@pytest.mark.skipif(
    not _viewer_available() and not os.environ.get("PAIRADVISOR_REQUIRE_VIEWER"),
    reason="needs Debian's xvfb and mesa-vulkan-drivers (.ci/run installs them)",
)
def test_the_real_viewer_renders_a_recording(live, tmp_path):
    from PIL import Image

    rrd = tmp_path / "shot.rrd"
    p = subprocess.run(
        [
            str(EXE),
            "diagram",
            "--theta",
            "2pi/3",
            "--omega",
            "0.5",
            "--n",
            "81",
            "--save",
            str(rrd),
        ],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    shot = tmp_path / "shot.png"
    env = dict(os.environ, XDG_RUNTIME_DIR=tempfile.mkdtemp(), HOME=str(tmp_path))
    subprocess.run(
        [
            "xvfb-run",
            "-a",
            "-s",
            "-screen 0 1280x800x24",
            str(EXE.parent / "rerun"),
            str(rrd),
            "--bind",
            "127.0.0.1",
            "--port",
            "0",
            "--screenshot-to",
            str(shot),
            "--window-size",
            "1280x800",
        ],
        env=env,
        capture_output=True,
        timeout=240,
        check=True,
    )
    img = np.asarray(Image.open(shot).convert("RGB")).astype(float)
    assert img.shape[0] >= 600 and img.shape[1] >= 1000
    assert img.std() > 20.0  # not blank
    # the strategies' colours are on screen (RR red, LL blue, RL green regions)
    flat = img.reshape(-1, 3)
    red = np.mean((flat[:, 0] > 150) & (flat[:, 1] < 90) & (flat[:, 2] < 90))
    blue = np.mean((flat[:, 2] > 120) & (flat[:, 0] < 90))
    assert red > 0.01 and blue > 0.01, (red, blue)


def _lockstep_recording(tmp, duration_s: float):
    """head_on in lockstep for ``duration_s`` simulated seconds, recorded: (bytes, rows, cycles)."""
    scenario = get("head_on")
    rrd = tmp / f"run_{duration_s:g}.rrd"
    rec = Recorder(rrd)
    loop = AdvisoryLoop(scenario.config(), ["udpin:127.0.0.1:0"], fast=True, recorder=rec)
    sim = start_sim("head_on", f"udpout:127.0.0.1:{link_port(loop)}", duration=duration_s)
    try:
        s = loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
    finally:
        rec.close()
        sim.wait(timeout=30)
    return rrd.stat().st_size, read_rrd(rrd), s.cycles


def _track_points(rows, sysid: int) -> int:
    """Every point logged on vehicle ``sysid``'s track, over all its segments and re-logs (the
    approach, drawn once more at the engagement, left out)."""
    n = 0
    for path, entries in rows.items():
        if path.startswith(f"/world/tracks/vehicle{sysid}/") and not path.endswith("approach"):
            for r in entries:
                strips = _col(r, "LineStrips2D:strips")
                n += sum(len(s) for s in strips or [])
    return n


def test_recordings_grow_linearly(tmp_path):
    """Each track point is logged once (plus one shared point per segment), so the bytes per
    minute of a long run stay those of a short one. Before, the whole track was re-logged every
    10 cycles: 2,400 cycles logged ~290,000 points per vehicle (103 MB after 20 min, 467 MB
    after 40 of lockstep flight: quadratic)."""
    short_b, short_rows, short_n = _lockstep_recording(tmp_path, 60.0)
    long_b, long_rows, long_n = _lockstep_recording(tmp_path, 240.0)
    assert long_n >= 4 * short_n - 10
    for sysid in (1, 2):
        for rows, n in ((short_rows, short_n), (long_rows, long_n)):
            assert _track_points(rows, sysid) <= n + n // 10 + 2, (sysid, n)
    # after the encounter (in the first minute) the pair fly on clear: the later minutes cost
    # no more than the first one did, encounter included
    per_min_late = (long_b - short_b) / 3.0
    assert per_min_late <= short_b * 1.1, (short_b, long_b)
