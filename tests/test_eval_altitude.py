"""Altitude offsets in the encounter model (``random3d_SEED``, ``eval --altitude-offsets``):
the documented distribution, the same horizontal encounter as ``random_SEED``, the logic's own
vertical rule flown (a pair 30 m or more apart vertically is no conflict), and an NMAC that
needs the vertical separation under 5 m too."""

from __future__ import annotations

import json

import numpy as np
import pytest

from advisor import AdvisorError
from pairadvisor.inprocess import simulate_inprocess
from pairadvisor.montecarlo.encounters import Settings, row, run_seed
from pairadvisor.montecarlo.resume import check_compatible, read_rows
from pairadvisor.montecarlo.safety import NMAC_M, NMAC_VERT_M
from sim.encounter_model import ALT_OFFSET_MAX_M, draw_altitude_offset
from sim.scenarios import get
from tests.rig import ROOT, cli


def test_the_offsets_are_uniform_in_plus_minus_60_m():
    dz = np.array([draw_altitude_offset(s) for s in range(4000)])
    assert ALT_OFFSET_MAX_M == 60.0 and np.all(np.abs(dz) <= 60.0)
    # uniform in [-60, 60]: mean 0 (σ/√n = 34.6/63 = 0.55 m), half beyond 30 m, 1 in 12 under 5
    assert abs(dz.mean()) < 4 * 0.55
    for frac, p in ((np.mean(np.abs(dz) >= 30.0), 0.5), (np.mean(np.abs(dz) < 5.0), 1 / 12)):
        assert abs(frac - p) < 4 * np.sqrt(p * (1 - p) / dz.size)


@pytest.mark.parametrize("seed", [5, 26, 1000003])
def test_random3d_is_random_with_vehicle_2_raised(seed):
    flat, raised = get(f"random_{seed}"), get(f"random3d_{seed}")
    assert raised.name == f"random3d_{seed}"
    assert raised.starts[0] == flat.starts[0]
    a, b = flat.starts[1], raised.starts[1]
    assert (a.north_m, a.east_m, a.course_deg, a.speed_mps) == (
        b.north_m,
        b.east_m,
        b.course_deg,
        b.speed_mps,
    )
    assert b.alt_m - a.alt_m == pytest.approx(draw_altitude_offset(seed), abs=1e-9)


def test_vertically_separated_is_no_conflict_and_no_nmac():
    # seed 5: 31.5 m below, 8.4 m apart horizontally flying straight: the logic's vertical
    # separation is 30 m, so it does not alert, and 31.5 m is no NMAC however close
    assert draw_altitude_offset(5) < -30.0
    r = simulate_inprocess("random3d_5", seed=5)
    assert r.engagements == 0 and set(r.states) == {"clear"}
    got = row(5, r, None, altitudes=True)
    assert got["min_separation_m"] < NMAC_M and not got["nmac"] and not got["nmac_unequipped"]
    assert got["scenario"] == "random3d_5" and got["alt_offset_m"] < -30.0
    # the truth's height difference at the closest approach: the offset, both flying level
    assert r.vertical_at_min_m == pytest.approx(-got["alt_offset_m"], abs=0.01)


def test_within_5_m_vertically_it_resolves_and_counts_the_unequipped_nmac():
    # seed 26: 0.3 m apart vertically, 3.7 m horizontally flying straight: an NMAC unequipped
    assert abs(draw_altitude_offset(26)) < NMAC_VERT_M
    got = run_seed(26, Settings(altitudes=True))
    assert got["engaged"] and got["nmac_unequipped"] and not got["nmac"]
    assert got["min_separation_m"] >= got["required_miss_m"]


def test_eval_with_altitude_offsets(tmp_path):
    f = tmp_path / "rows.jsonl"
    p = cli(
        "eval", "--n", "2", "--seed", "25", "--altitude-offsets", "--json", "--rows", str(f),
        cwd=ROOT, timeout=300,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["altitudes"] is True and [r["scenario"] for r in d["runs"]] == [
        "random3d_25",
        "random3d_26",
    ]
    assert all("--scenario random3d_" in w["replay"] for w in d["worst"])
    # the rows are not those of a co-altitude run: --resume refuses to mix them
    with pytest.raises(AdvisorError, match="altitudes True there, False now"):
        check_compatible(read_rows(f), Settings(), f)
