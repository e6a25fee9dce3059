"""``pairadvisor advise SNAPSHOT.json --airframes FILE.toml``: the JSON contract and bad input."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import pytest

import scene
from rig import cli

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "airframes.toml"


def _snapshot(cfg, gap_m=150.0):
    from advisor.formats.snapshot_json import vehicle_to_dict

    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 17.0)
    v2 = scene.vehicle(cfg, 2, gap_m, 15.0, 180.0, 16.0)
    return {
        "time_s": 0.0,
        "vehicles": [vehicle_to_dict(v1.state(0.0)), vehicle_to_dict(v2.state(0.0))],
    }


def _run(tmp_path, snap, airframes=scene.CONFIG_TEXT, *extra):
    s = tmp_path / "snap.json"
    s.write_text(json.dumps(snap))
    a = tmp_path / "af.toml"
    a.write_text(airframes)
    return cli("advise", str(s), "--airframes", str(a), *extra)


def test_json_contract(tmp_path):
    cfg = scene.config()
    p = _run(tmp_path, _snapshot(cfg), scene.CONFIG_TEXT, "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    for key in ("state", "strategy", "tie_break", "predicted_miss_m", "ideal_miss_m",
                "unresolved_miss_m", "time_to_cpa_s", "maneuver_time_s", "last_moment_s",
                "commands", "nondimensional"):  # fmt: skip
        assert key in d
    assert d["state"] == "resolution" and d["strategy"] in {"RR", "LL", "RL", "LR"}
    assert set(d["commands"]) == {"1", "2"}
    assert d["commands"]["1"]["kind"] == "bank" and abs(d["commands"]["1"]["bank_deg"]) == 45.0
    assert abs(d["commands"]["2"]["bank_deg"]) == pytest.approx(30.0)
    nd = d["nondimensional"]
    assert set(nd) >= {"reference_sysid", "x", "y", "theta", "omega", "speed_ratio"}
    assert nd["reference_sysid"] == 1 and nd["speed_ratio"] == pytest.approx(16.0 / 17.0, rel=1e-9)
    assert nd["equal_speed_synthesis"] is False and "equal speeds" in d["note"]
    assert d["predicted_miss_m"] <= d["ideal_miss_m"] + 1e-9


def test_table_output(tmp_path):
    p = _run(tmp_path, _snapshot(scene.config()))
    assert p.returncode == 0, p.stderr
    assert "state       resolution" in p.stdout and "command     vehicle 1: bank" in p.stdout


def _bad(snap, i, **kw):
    s = copy.deepcopy(snap)
    s["vehicles"][i].update(kw)
    return s


@pytest.mark.parametrize(
    ("mutate", "fragment"),
    [
        (lambda s: _bad(s, 0, lat_deg=float("nan")), "lat_deg must be finite"),
        (lambda s: _bad(s, 1, lat_deg=97.0), "latitude 97 deg is outside"),
        (lambda s: _bad(s, 1, lon_deg=-190.0), "longitude"),
        (lambda s: _bad(s, 1, sysid=42), "no airframe for system id 42"),
        (lambda s: _bad(s, 1, sysid=1), "both vehicles have system id 1"),
        (lambda s: _bad(s, 0, vn_mps=0.0, ve_mps=0.0), "ground speed 0 m/s is below"),
        (lambda s: _bad(s, 0, vn_mps="fast"), "vn_mps must be a number"),
        (lambda s: {"time_s": 0.0, "vehicles": s["vehicles"][:1]}, "exactly two"),
    ],
)
def test_bad_snapshot_exits_nonzero_with_one_line(tmp_path, mutate, fragment):
    p = _run(tmp_path, mutate(_snapshot(scene.config())))
    assert p.returncode != 0
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], p.stderr


def test_unknown_airframe_in_the_file(tmp_path):
    text = scene.CONFIG_TEXT.replace('2 = "surveyor"', '2 = "glider"')
    p = _run(tmp_path, _snapshot(scene.config()), text)
    assert p.returncode != 0 and "names no airframe" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_the_shipped_example_file_works(tmp_path):
    p = _run(tmp_path, _snapshot(scene.config()), EXAMPLE.read_text(), "--json")
    # vehicles 1 and 2 of the example are the trainer and the quad
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["commands"]["2"]["kind"] == "yaw_rate"
    # the quad's path limit at its 16 m/s, by hand: min(45°/s, 2.5 m/s² / 16 m/s) = 0.15625
    # rad/s = 8.9525°/s (the example's max_accel_mps2 = 2.5)
    assert abs(d["commands"]["2"]["yaw_rate_dps"]) == pytest.approx(8.9525, abs=1e-4)
    assert math.isfinite(d["predicted_miss_m"])
