"""Synthesis diagram data: regions, the zero range-rate line (Property 1), terminal lines (16)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from advisor import Curve, Strategy, synthesis_diagram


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
