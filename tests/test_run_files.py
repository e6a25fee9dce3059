"""Every run keeps its airframe file beside its tlog (``FILE.toml`` next to ``FILE.tlog``), and
``replay FILE.tlog`` without ``--airframes`` uses it (issue 13): a demo's tlog replays to the
demo's own decision with no arguments. Before, the replay fell back to generic limits by
vehicle type and told another story (crossing_90: predicted 118.4 m, 98 commands, against the
demo's 108.8 m and 100)."""

from __future__ import annotations

import json

import pytest

from sim.scenarios import get

from rig import cli


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """``demo --fast --scenario crossing_90 --save X.rrd --json``: (its JSON, X.rrd)."""
    rrd = tmp_path_factory.mktemp("demo") / "x.rrd"
    p = cli("demo", "--fast", "--scenario", "crossing_90", "--save", str(rrd), "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), rrd


def test_the_demo_keeps_its_airframe_file_beside_its_tlog(demo):
    d, rrd = demo
    assert d["details"]["tlog"] == str(rrd.with_suffix(".tlog"))
    beside = rrd.with_suffix(".toml")
    assert beside.read_text(encoding="utf-8") == get("crossing_90").airframe_toml()


def test_replay_of_the_demo_without_arguments_reproduces_it(demo, tmp_path):
    d, rrd = demo
    p = cli("replay", str(rrd.with_suffix(".tlog")), "--save", str(tmp_path / "r.rrd"), "--json")
    assert p.returncode == 0, p.stderr
    said = [x for x in p.stderr.splitlines() if x.startswith("replay: airframes from ")]
    assert said == [
        f"replay: airframes from {rrd.with_suffix('.toml')} (the run's own; --airframes overrides)"
    ], p.stderr
    r = json.loads(p.stdout)
    assert r["strategy"] == d["strategy"] == "RL"
    assert r["predicted_miss_m"] == pytest.approx(d["predicted_miss_m"], abs=0.05)
    assert r["commands"] == d["details"]["commands_sent"] == r["live"]["commands"]
    assert r["states"] == d["details"]["states"]


def test_a_lockstep_tlog_starts_at_the_simulators_clock(demo):
    """In lockstep the advisor's clock is the simulator's tick, unknown before the first one:
    what the link heard before it was stamped 0, so the log "started" in 1970 and its replay
    said "LL at t = 1700000034.3 s". The records before the first tick now take its time."""
    from advisor.formats.tlog import TlogReader

    d, rrd = demo
    times = [r.time_s for r in TlogReader(rrd.with_suffix(".tlog").read_bytes())]
    assert len(times) > 1000
    assert min(times) >= 1.6e9 and max(times) - min(times) < 200.0
    p = cli("replay", str(rrd.with_suffix(".tlog")), "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    # the replay's times are the log's (unix s); from the log's start, the demo's engagement
    assert r["engage_time_s"] - min(times) == pytest.approx(d["engage_time_s"], abs=0.2)
