"""Synthesis diagram data: regions, the zero range-rate line (Property 1), terminal lines (16);
at ν ≠ 1 the regions with the slower vehicle's switch, and ``pairadvisor diagram --speed-ratio``."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest

from advisor import Curve, Strategy, solve, synthesis_diagram
from advisor.errors import InvalidInputError
from advisor.synthesis.diagram import SWITCH_CLASS, class_label
from advisor.synthesis.kinematics import range_rate


@pytest.mark.parametrize(
    ("theta", "omega"), [(5 * math.pi / 6, 1.0), (5 * math.pi / 6, 4.0), (2.0, 0.5), (1.0, 2.0)]
)
def test_regions_are_rr_ll_rl_on_the_converging_side(theta, omega):
    d = synthesis_diagram(theta, omega, n=121)
    X, Y = np.meshgrid(d.x, d.y)
    phi = np.arctan2(X, Y)
    rdot = np.cos(theta - phi) - np.cos(phi)  # (1), independent of the code
    with np.errstate(invalid="ignore"):
        assert np.all((d.region == -1) == ((rdot >= 0) | (np.hypot(X, Y) == 0)))
    # Section IV: for 0 < θ0 < π the converging half-plane holds RR, LL and RL only
    assert set(np.unique(d.region)) == {-1, 0, 1, 2}


def test_mirrored_half_has_lr_instead_of_rl():
    d = synthesis_diagram(2 * math.pi - 2.0, 0.5, n=81)
    assert set(np.unique(d.region)) == {-1, 0, 1, 3}
    assert set(d.curves) == {Curve.RR_LL, Curve.LR_RR, Curve.LR_LL}


def test_zero_range_rate_line_is_property_1():
    theta = 2.2
    d = synthesis_diagram(theta, 1.5, n=11)
    line = d.zero_range_rate
    assert math.tan(line.phi) == pytest.approx(math.tan(theta / 2))
    for s in np.linspace(0.1, 0.9, 5):
        x = s * line.x[1]
        y = s * line.y[1]
        phi = math.atan2(x, y)
        assert math.cos(theta - phi) - math.cos(phi) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("omega", [0.5, 1.0, 4.0])
def test_trajectories_end_on_the_terminal_lines(omega):
    """(16): the RR and LL paths from the reference dispersal point end on straight lines
    through the origin at bearing θ_T/2; for ω = 1 that is the zero range-rate line."""
    theta = 5 * math.pi / 6
    d = synthesis_diagram(theta, omega, n=11)
    assert d.reference is not None
    for tr in d.trajectories:
        assert math.hypot(tr.x[-1], tr.y[-1]) == pytest.approx(tr.miss, abs=1e-12)
        assert math.hypot(tr.x[0], tr.y[0]) > tr.miss
        if tr.label.startswith(("RR from the RR-LL", "LL from the RR-LL")):
            line = d.terminal_lines[tr.strategy]
            phi_end = math.atan2(tr.x[-1], tr.y[-1])
            assert math.sin(phi_end - line.phi) == pytest.approx(0.0, abs=1e-10)
            assert tr.miss == pytest.approx(d.reference.miss, abs=1e-12)
    if omega == 1.0:
        for s in (Strategy.RR, Strategy.LL):
            assert math.sin(d.terminal_lines[s].phi - d.zero_range_rate.phi) == pytest.approx(
                0.0, abs=1e-12
            )
    else:
        # the lines rotate apart (Section VI, Figures 6 and 7)
        a = d.terminal_lines[Strategy.RR].phi
        b = d.terminal_lines[Strategy.LL].phi
        assert abs(math.sin(a - b)) > 1e-3


def test_triple_point_trajectories_reach_the_same_miss():
    d = synthesis_diagram(2 * math.pi / 3, 1.0, n=11)
    ends = {tr.strategy: tr for tr in d.trajectories if "triple" in tr.label}
    assert set(ends) == {Strategy.RR, Strategy.LL, Strategy.RL}
    for tr in ends.values():
        assert tr.miss == pytest.approx(d.triple.miss, abs=1e-10)


# --- speed ratio ν ≠ 1: regions with the slower vehicle's switch (issue 10) -----------------

_NU = 0.8
_CASE = (1.7149, 3.7309)  # θ0, ω where the chosen maneuver near (-0.1228, 1.8196) switches


def test_equal_speeds_unchanged_by_the_speed_ratio_argument():
    """ν = 1 given explicitly is today's diagram: same fields, same values, nothing switching."""
    theta, omega = 5 * math.pi / 6, 4.0
    a = synthesis_diagram(theta, omega, n=41)
    b = synthesis_diagram(theta, omega, n=41, speed_ratio=1.0)
    for name in ("x", "y", "region", "miss", "tie_break", "switch", "switch_time"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    assert b.speed_ratio == 1.0 and b.note is None
    assert not np.any(b.switch) and np.all(np.isnan(b.switch_time))
    assert np.array_equal(b.classes, b.region)
    assert b.triple == a.triple and set(b.curves) == set(a.curves) and b.curves
    assert b.zero_range_rate.phi == 0.5 * theta
    assert len(b.trajectories) == len(a.trajectories) > 0
    # the default extent is still the triple point's (1.5 times its distance)
    assert b.extent == pytest.approx(min(20.0, max(2.0, 1.5 * math.hypot(b.triple.x, b.triple.y))))


def test_unequal_speed_regions_are_solve_cell_by_cell():
    theta, omega = _CASE
    d = synthesis_diagram(theta, omega, speed_ratio=_NU, n=41)
    assert d.speed_ratio == _NU and d.extent == 4.0  # 4 R1: R2 = ν/ω < 1
    rng = np.random.default_rng(10)
    X, Y = np.meshgrid(d.x, d.y)
    cells = list(zip(rng.integers(0, 41, 60), rng.integers(0, 41, 60), strict=True))
    cells += [tuple(c) for c in np.argwhere(d.switch != 0)[:20]]
    for j, i in cells:
        if d.region[j, i] < 0:
            continue
        s = solve(float(X[j, i]), float(Y[j, i]), theta, omega, speed_ratio=_NU)
        assert s.strategy.code == d.region[j, i]
        assert s.miss == d.miss[j, i]
        if s.switch is None:
            assert d.switch[j, i] == 0 and d.classes[j, i] == d.region[j, i]
        else:
            assert d.switch[j, i] == s.switch.vehicle and d.switch_time[j, i] == s.switch.time
            assert d.classes[j, i] == SWITCH_CLASS + s.strategy.code


def test_unequal_speed_switch_cells_exist_where_they_must():
    """Near (-0.1228, 1.8196) at ν = 0.8 the chosen maneuver has vehicle 2 (the slower) go
    straight; the diagram shows such cells and labels them apart from plain max-rate turns."""
    theta, omega = _CASE
    s = solve(-0.1228, 1.8196, theta, omega, speed_ratio=_NU)
    assert s.switch is not None and s.switch.vehicle == 2
    d = synthesis_diagram(theta, omega, speed_ratio=_NU, n=61, extent=2.5)
    assert set(np.unique(d.switch)) == {0, 2} and d.switching_vehicle == 2
    j = int(np.argmin(np.abs(d.y - 1.8196)))
    i = int(np.argmin(np.abs(d.x + 0.1228)))
    near = d.classes[j - 1 : j + 2, i - 1 : i + 2]
    assert np.any(near == SWITCH_CLASS + s.strategy.code)
    assert (
        class_label(SWITCH_CLASS + s.strategy.code, 2)
        == f"{s.strategy.value}, then vehicle 2 straight"
    )
    assert class_label(0) == "RR" and class_label(-1) == "diverging"


def test_unequal_speed_omits_the_equal_speed_theory_and_moves_the_zero_line():
    theta, omega, nu = 2.2, 1.5, 0.6
    d = synthesis_diagram(theta, omega, speed_ratio=nu, n=41)
    assert d.triple is None and d.reference is None and not d.curves and not d.trajectories
    assert not d.terminal_lines and d.note is not None and "equal-speed" in d.note
    line = d.zero_range_rate
    for s in np.linspace(0.1, 0.9, 5):
        x, y = s * line.x[1], s * line.y[1]
        assert range_rate(x, y, theta, nu) == pytest.approx(0.0, abs=1e-12)
    # the diverging cells are those with ṙ(0) ≥ 0 at ν
    X, Y = np.meshgrid(d.x, d.y)
    with np.errstate(invalid="ignore", divide="ignore"):
        rdot = range_rate(X, Y, theta, nu)
    clear = np.abs(rdot) > 1e-9
    assert np.array_equal((d.region == -1)[clear], (rdot >= 0)[clear])
    # the default extent: 4 times the larger turn radius (here R2 = ν/ω < R1 = 1)
    assert d.extent == 4.0
    assert synthesis_diagram(theta, 0.25, speed_ratio=2.0, n=2).extent == 20.0  # R2 = 8
    assert synthesis_diagram(theta, 1.0, speed_ratio=1.5, n=2).extent == 6.0


@pytest.mark.parametrize("nu", [0.2, 4.5, math.nan])
def test_unequal_speed_out_of_range_is_refused(nu):
    with pytest.raises(InvalidInputError):
        synthesis_diagram(2.0, 1.0, speed_ratio=nu, n=5)


def test_diagram_command_records_the_speed_ratio(tmp_path):
    """``pairadvisor diagram --speed-ratio``: the recording, read back with rerun's reader, has
    the regions of ν with their switch classes, a legend naming the switching vehicle, a title
    with θ0, ω, ν, and no dispersal curves or triple point."""
    from test_recording import _col, read_rrd

    from pairadvisor.recorder import region_class_ids

    from rig import EXE

    theta, omega = _CASE
    out = tmp_path / "nu.rrd"
    p = subprocess.run(
        [
            str(EXE),
            "diagram",
            "--theta",
            str(theta),
            "--omega",
            str(omega),
            "--speed-ratio",
            str(_NU),
            "--n",
            "41",
            "--save",
            str(out),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["speed_ratio"] == _NU
    rows = read_rrd(out)
    reg = rows["/relative/regions"][0]
    xy = np.array(_col(reg, "Points2D:positions"))
    ids = np.array(_col(reg, "Points2D:class_ids"))
    d = synthesis_diagram(theta, omega, speed_ratio=_NU, n=41)
    assert np.array_equal(region_class_ids(d).ravel(), ids)
    X, Y = np.meshgrid(d.x, d.y)
    assert np.allclose(xy[:, 0], X.ravel()) and np.allclose(-xy[:, 1], Y.ravel())
    assert np.any(ids >= 5)  # switch classes are drawn, apart from 0..4
    legend = " | ".join(_col(rows["/relative/legend"][0], "Points2D:labels"))
    assert "then vehicle 2 straight" in legend
    title = _col(rows["/relative/title"][0], "Points2D:labels")[0]
    assert "theta0 = 1.715" in title and "omega = 3.731" in title and "nu = 0.8" in title
    assert "/relative/triple" not in rows or not any(
        "Points2D:positions" in k for r in rows["/relative/triple"] for k in r
    )
    assert not any(k.startswith("/relative/trajectories/") for k in rows)
    events = " ".join(" ".join(_col(r, "TextLog:text")) for r in rows["/events"])
    assert "equal-speed theory" in events


@pytest.mark.parametrize("nu", ["0.1", "5", "nan"])
def test_diagram_command_refuses_a_speed_ratio_outside_the_range(nu):
    from rig import EXE

    p = subprocess.run(
        [str(EXE), "diagram", "--theta", "2", "--omega", "1", "--speed-ratio", nu],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode != 0
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "--speed-ratio must be in [0.25, 4]" in lines[0], p.stderr


def test_flight_recording_draws_the_plane_at_the_pairs_speed_ratio(tmp_path):
    """The recorder's relative plane uses the advisory's ``nondimensional.speed_ratio``: the
    regions logged are the diagram at that ν (with switch classes), re-drawn when ν moves."""
    from types import SimpleNamespace

    from test_recording import _col, read_rrd

    from advisor.physical.encounter import Nondimensional
    from pairadvisor.recorder import DIAGRAM_GRID_UNEQUAL, Recorder, region_class_ids
    from pairadvisor.recorder.plane import _diagram_extent

    theta, omega = _CASE
    pair = Nondimensional(1, 2, -0.1228, 1.8196, theta, omega, _NU, 50.0, 5.0, 0.2)
    out = tmp_path / "flight.rrd"
    rec = Recorder(out)
    rec._relative(SimpleNamespace(nondimensional=pair), 0.0)
    rec.close()
    rows = read_rrd(out)
    ids = np.array(_col(rows["/relative/regions"][0], "Points2D:class_ids"))
    extent = _diagram_extent(theta, omega, (pair.x, pair.y), _NU)
    assert extent == 4.0  # the ν ≠ 1 default holds the pair; no triple point is asked for
    d = synthesis_diagram(theta, omega, speed_ratio=_NU, n=DIAGRAM_GRID_UNEQUAL, extent=extent)
    assert np.array_equal(region_class_ids(d).ravel(), ids)
    title = _col(rows["/relative/title"][0], "Points2D:labels")[0]
    assert "nu = 0.8" in title


@pytest.mark.parametrize("nu", [1.0, 0.6])
def test_regions_are_solve_batch_on_the_grid_bit_for_bit(nu):
    """The diagram solves its grid in a shuffled order (threads share the work): every field
    it keeps equals ``solve_batch`` on the grid in row order, bit for bit."""
    from advisor import solve_batch

    d = synthesis_diagram(1.0, 2.0, speed_ratio=nu, n=37)
    X, Y = np.meshgrid(d.x, d.y)
    sol = solve_batch(X, Y, 1.0, 2.0, speed_ratio=nu)
    assert np.array_equal(d.region, sol.code)
    assert np.array_equal(d.miss, sol.miss, equal_nan=True)
    assert np.array_equal(d.tie_break, sol.tie_break)
    assert np.array_equal(d.switch, sol.switch_vehicle)
    assert np.array_equal(d.switch_time, sol.switch_time, equal_nan=True)
