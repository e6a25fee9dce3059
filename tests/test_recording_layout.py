"""A demo's recording read back with rerun's own reader (issue 13): compact (MB per minute of
flight, log calls per cycle), the headline at ``summary``, the advisory in words, the named
state, the default layout that opens at the engagement with the encounter in view; and the
synthesis diagram drawn off the cycle (issue 14). The figures compared with come from the
run's own JSON summary (the loop's and the simulator's), not from the recorder."""

from __future__ import annotations

import json
import math
import threading

import pytest
import rerun.chunk as rc
from test_recording import _col, read_rrd

from advisor.physical.advisory import Advisory, AlertState
from advisor.physical.encounter import Nondimensional
from pairadvisor.loop import AdvisoryLoop
from pairadvisor.recorder import Recorder
from sim.scenarios import get

from rig import cli, link_port, start_sim

MB_PER_MIN = 1.5  # issue 13's bound


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """``pairadvisor demo --fast --scenario head_on --save`` (a subprocess: the user's path):
    the summary and the recording's rows."""
    tmp = tmp_path_factory.mktemp("demo")
    rrd = tmp / "head_on.rrd"
    r = cli("demo", "--fast", "--scenario", "head_on", "--save", str(rrd), "--json", cwd=tmp)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), rrd, read_rrd(rrd)


def _blueprints(rrd) -> list[dict[str, list[dict]]]:
    """Every blueprint in the file (the first and each one sent later), as rows by entity."""
    out = []
    reader = rc.RrdReader(rrd)
    for store in reader.blueprints():
        rows: dict[str, list[dict]] = {}
        for ch in reader.stream(store=store).to_chunks():
            rb = ch.to_record_batch()
            keep = [n for n in rb.schema.names if ":" in n]  # components, not the index columns
            row = {n: rb.column(n).to_pylist()[-1] for n in keep}
            rows.setdefault(str(ch.entity_path), []).append(row)
        out.append(rows)
    return out


def test_a_demo_recording_is_compact(demo):
    """Before: 5.0 MB for head_on's 90 s of flight (3.3 MB a minute) in 2,380 chunks."""
    d, rrd, _ = demo
    minutes = d["details"]["sim"]["duration_s"] / 60.0
    size = rrd.stat().st_size / 1e6
    assert size / minutes <= MB_PER_MIN, (size, minutes)
    chunks = sum(1 for _ in rc.RrdReader(rrd).stream().to_chunks())
    assert chunks / minutes < 400, chunks  # before: 1,590 a minute, mostly 10-row chunks


def test_the_headline_tells_the_encounter(demo):
    d, _, rows = demo
    doc = [r for r in rows["/summary"] if r.get("cycle") is None]  # the final one, static
    (text,) = _col(doc[0], "TextDocument:text")
    assert _col(doc[0], "TextDocument:media_type") == ["text/markdown"]
    assert d["strategy"] == "LL" and "LL: both turn LEFT" in text
    assert f"predicted {d['predicted_miss_m']:.0f} m" in text
    assert f"engaged t = {d['engage_time_s']:.1f} s" in text
    assert f"released t = {d['details']['release_time_s']:.1f} s" in text
    # achieved: the advisor's own least range, against the simulator's truth within 2 m
    achieved = float(text.split("achieved ")[1].split(" m")[0])
    assert abs(achieved - d["min_separation_m"]) <= 2.0, (achieved, d["min_separation_m"])


def test_the_advisory_in_words_and_the_named_state(demo):
    d, _, rows = demo
    words = [_col(r, "TextLog:text")[0] for r in rows["/advisory/words"]]
    assert words == ["clear", "traffic", "resolution: LL (both turn LEFT)",
                     "clear of conflict", "clear"]  # fmt: skip
    named = [_col(r, "StateChange:state")[0] for r in rows["/advisory/state_name"]]
    assert named == [s.replace("_", " ") for s in d["details"]["states"]]
    assert {"flight_time", "engagement"} <= set(rows["/advisory/state_name"][-1])


def test_the_layout_opens_at_the_engagement_with_the_encounter_in_view(demo):
    d, rrd, rows = demo
    engaged, released = d["engage_time_s"], d["details"]["release_time_s"]
    final = [
        bp
        for bp in _blueprints(rrd)
        if any(r.get("TimePanelBlueprint:timeline") == ["engagement"] for r in bp["/time_panel"])
        and any(
            (r.get("TimePanelBlueprint:time_selection") or [{}])[0].get("max")
            == pytest.approx((released - engaged + 5.0) * 1e9, abs=2e8)
            for r in bp["/time_panel"]
        )
    ]
    assert final, "no blueprint opens on the engagement timeline with the encounter selected"
    bp = final[-1]
    views = {
        (_col(r, "class_identifier")[0], _col(r, "space_origin")[0])
        for k, v in bp.items()
        if k.count("/") == 2 and k.startswith("/view/")
        for r in v
        if "ViewBlueprint:class_identifier" in r
    }
    for want in [("TextDocument", "summary"), ("2D", "world"), ("Map", "geo"), ("2D", "relative"),
                 ("StateTimeline", "advisory/state_name"), ("TextLog", "events")]:  # fmt: skip
        assert want in views, (want, views)
    # the engagement timeline starts at the engagement: the viewer's cursor opens there
    eng = [r["engagement"] for r in rows["/advisory/range"] if r.get("engagement") is not None]
    assert min(eng) == 0
    at = next(r for r in rows["/world/vehicle1"] if r.get("engagement") == 0)
    x, y, _ = _col(at, "Transform3D:translation")[0]
    (bounds,) = [
        v[0]["VisualBounds2D:range"][0] for k, v in bp.items() if k.endswith("/VisualBounds2D")
    ]
    (x0, x1), (y0, y1) = bounds["x_range"], bounds["y_range"]
    assert x0 < x < x1 and y0 < y < y1  # vehicle 1 at the engagement is in view...
    assert x1 - x0 < 900.0  # ...zoomed: the pair start 1.4 km apart, auto-fit showed it all


def _nondimensional_advisory(t: float) -> Advisory:
    """A traffic advisory at ``t`` whose pair sits on the paper's plane (θ = 2π/3, ω = 1)."""
    pair = Nondimensional(1, 2, 0.5, 3.0, 2 * math.pi / 3, 1.0, 1.0, 50.0, 5.0, 0.2)
    return Advisory(t, AlertState.TRAFFIC, nondimensional=pair)


def test_the_diagram_is_drawn_off_the_cycle(tmp_path):
    """The cycle hands the diagram to the recorder's worker and returns: while the worker is
    held the cycles go on (nothing drawn yet); the diagram arrives later in the recording, at
    the time of the cycle that asked for it. Before, ``cycle`` computed it inline (~9 ms at
    ν = 1, 20-30 ms at ν ≠ 1)."""
    rrd = tmp_path / "d.rrd"
    rec = Recorder(rrd)
    worker = rec.diagrams
    returned = threading.Event()
    with worker.busy:  # the worker cannot draw while the test holds it
        for k in range(3):
            rec.cycle(1.7e9 + k * 0.1, k, _nondimensional_advisory(1.7e9 + k * 0.1), [], 50.0, 0.2)
        returned.set()
        assert worker.drawn == 0
    rec.close()
    assert returned.is_set() and worker.drawn == 1
    rows = read_rrd(rrd)
    (regions,) = rows["/relative/regions"]
    assert regions["cycle"] == 0  # logged at the requesting cycle's time
    assert len(rows["/relative/pair"]) == 3


def test_few_log_calls_per_cycle(tmp_path):
    """A lockstep flight of head_on counted at rerun's ``log``: ≤ 12 calls a cycle (before:
    ~30, each a row and, with the flushes every advisor second, a chunk of its own)."""
    rec = Recorder(tmp_path / "calls.rrd")
    calls = [0]
    log = rec.rec.log

    def counted(*a, **k):
        calls[0] += 1
        return log(*a, **k)

    rec.rec.log = counted
    loop = AdvisoryLoop(get("head_on").config(), ["udpin:127.0.0.1:0"], fast=True, recorder=rec)
    sim = start_sim("head_on", f"udpout:127.0.0.1:{link_port(loop)}", duration=45.0)
    try:
        s = loop.run(idle_timeout_s=30.0, stop=lambda: sim.poll() is not None)
    finally:
        rec.close()
        sim.wait(timeout=30)
    assert s.engagements == 1
    assert calls[0] / s.cycles <= 12.0, calls[0] / s.cycles


def _xvfb() -> bool:
    import shutil

    return shutil.which("xvfb-run") is not None


@pytest.mark.slow
@pytest.mark.skipif(not _xvfb(), reason="needs xvfb-run (apt-get install xvfb mesa-vulkan-drivers)")
def test_the_viewer_opens_the_demo_at_the_engagement(demo, tmp_path):
    """The real viewer under Xvfb on the demo's recording: the screenshot shows the encounter
    (the chosen LL paths' blue and both vehicles' colours on screen, zoomed: thick enough to
    count), not two dots 1.4 km apart."""
    import os
    import subprocess
    import tempfile

    import numpy as np
    from PIL import Image

    from rig import EXE

    _, rrd, _ = demo
    shot = tmp_path / "demo.png"
    env = dict(os.environ, XDG_RUNTIME_DIR=tempfile.mkdtemp(), HOME=str(tmp_path))
    subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", str(EXE.parent / "rerun"), str(rrd),
         "--bind", "127.0.0.1", "--port", "0", "--screenshot-to", str(shot),
         "--window-size", "1600x1000"],
        env=env, capture_output=True, timeout=240, check=True,
    )  # fmt: skip
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    h, w, _ = img.shape
    top = img[int(0.12 * h) : int(0.5 * h), : int(0.37 * w)].reshape(-1, 3)  # the local map

    def share(rgb, tol=40):
        return float(np.mean(np.all(np.abs(top - np.array(rgb)) < tol, axis=1)))

    assert img.std() > 20.0
    assert share((31, 119, 180)) > 0.002  # LL, the chosen strategy's paths
    assert share((66, 135, 245)) + share((245, 130, 48)) > 0.0005  # the vehicles
