"""What the miss-maximising cooperative controls look like at unequal speeds AND turn rates.

Model: the paper's non-dimensional encounter (docs/conventions.md) with vehicle 2 flying at
ν = V2/V1 and turning at up to ω = ω2max/ω1max; lengths in R1, times in 1/ω1max. A control is
scored by the range at the *first* t > 0 with ṙ = 0 (the closest approach, (2)-(3)).

For every state this study compares two things, neither of which uses ``advisor``:

1. **The family** (what issue 10 proposes to solve): the four max-rate direction pairs RR, LL,
   RL, LR, each flown as is, or with vehicle 1, or vehicle 2, switching to straight flight
   (σ = 0) at a time t_s optimised by a fine 1-D search (a grid of ``TS_GRID`` points over
   [0, T_no-switch], then bounded Brent around the best local maxima). Arcs are exact
   (closed form), the first ṙ = 0 is found on a ``DT`` grid of r ṙ and refined with brentq.
2. **The brute force**: piecewise-constant controls (σ1_k, σ2_k) ∈ [-1, 1]² on ``SEGMENTS``
   segments with free switch times (the parameterisation of ``tests/reference_ocp.py``, with
   σ = clip(z) so that ±1 and 0 are exactly reachable), maximised by Nelder-Mead from several
   starts: the family's best member, the four constant max-rate corners, and random starts,
   then restarted from the best. The search evaluates with this module's early-exit scan;
   every final optimum is re-scored by ``reference_ocp.miss_of_controls`` (independent code)
   and on a 20x finer grid, and the fine-grid value is the one reported.

The brute force is seeded with the family's best member, so it can only show where the family
falls short (it cannot "lose" to it); the random and corner starts are what lets it find other
structures. Its optimum is then read: each segment's levels snapped to {-1, 0, 1} (a partial
rate is reported when snapping, even after re-optimising the switch times, loses more than
``PARTIAL_TOL`` relative), redundant switches removed greedily, and the switches and straight
arcs of each vehicle counted up to the closest approach.

States: ``tests/helpers.conflict_states`` (1-6 R1 apart, straight-line miss < 1 R1) for every ν
in ``RATIOS`` and ω in ``OMEGAS``, ``PER_CELL`` per cell, seeded per cell.

Run (whole sample, one process): ``python studies/unequal_speed_controls.py``; shards:
``--shard 0/2 --save a.json`` ... then ``--merge a.json b.json``. Cost, measured on the shared
2-core machine under ``nice``: 2-3 s of CPU a state, 954 s for the 315 states of the default
sample (``PER_CELL`` = 9; issue 10 asks for >= 2000 later). Two follow-up checks read the saved
rows: ``--reference-check a.json b.json [--shard i/n --save r.json]`` (``reference_check``:
``reference_ocp.best_piecewise_control`` as shipped, unseeded, about 12 s a state, 712 s for
60 states) and ``--two-switch a.json b.json`` (``two_switch_check``: schedules with two
switches, reversals, straight starts, both vehicles straight; 241 s for 96 states). Results
and their reading: ``docs/unequal_speeds.md``.
"""

from __future__ import annotations

import argparse
import cmath
import itertools
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, minimize, minimize_scalar

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import reference_ocp
from helpers import conflict_states

RATIOS = (0.25, 0.5, 0.8, 0.9, 1.25, 2.0, 4.0)
OMEGAS = (0.125, 0.5, 1.0, 2.0, 8.0)
BANDS_DEG = (0.0, 20.0, 60.0, 120.0, 180.0)
PER_CELL = 9
SEED = 2012
DT = 2e-3  # sampling step of r ṙ (as reference_ocp.GRID)
FINE_DT = 1e-4
HORIZON = 60.0  # time searched for a closest approach after the last switch
CHUNK = 2.0  # the scan stops at the first root: it samples CHUNK time units at a time
TS_GRID = 240
SEGMENTS = 6
RANDOM_STARTS = 3
MAXFEV = 1000
RESTARTS = 2
PARTIAL_TOL = 1e-4
LEVEL_TOL = 0.02
PAIRS = {"RR": (1.0, 1.0), "LL": (-1.0, -1.0), "RL": (1.0, -1.0), "LR": (-1.0, 1.0)}


# ---------------------------------------------------------------- exact arcs, first ṙ = 0


def _rel(p, psi1, psi2, r1, r2, nu, t):
    """Relative position and velocity (vehicle 2 minus vehicle 1, complex y + i x, inertial)
    after time t (scalar or array) on one arc with turn rates r1, r2 (ω1max units); exact."""
    e1 = np.exp(1j * (psi1 + r1 * t))
    e2 = np.exp(1j * (psi2 + r2 * t))
    return p + nu * _chord(psi2, r2, e2, t) - _chord(psi1, r1, e1, t), nu * e2 - e1


def _chord(psi, rate, e, t):
    """∫_0^t e^{i(ψ + rate s)} ds given e = e^{i(ψ + rate t)} (series for a tiny rate)."""
    if abs(rate) > 1e-4:
        return (e - cmath.exp(1j * psi)) / (1j * rate)
    return cmath.exp(1j * psi) * (t + 0.5j * rate * t**2 - rate**2 * t**3 / 6.0)


def _first_root(p, psi1, psi2, r1, r2, nu, span, dt):
    """First t in [0, span] with r ṙ ≥ 0 on one arc (None if there is none); 0.0 if it starts
    there."""
    t0 = 0.0
    while t0 < span:
        n = max(2, math.ceil(min(CHUNK, span - t0) / dt))
        t = np.minimum(t0 + dt * np.arange(n + 1), span)
        d, v = _rel(p, psi1, psi2, r1, r2, nu, t)
        g = (d * np.conj(v)).real
        hit = np.flatnonzero(g >= 0.0)
        if hit.size:
            j = hit[0]
            if j == 0:
                return t[0]

            def gf(tt):
                dd, vv = _rel(p, psi1, psi2, r1, r2, nu, tt)
                return (dd * vv.conjugate()).real

            a, b = float(t[j - 1]), float(t[j])
            if gf(a) >= 0.0:  # rounding: the vector and the scalar disagree at a hair from 0
                return a
            if gf(b) < 0.0:
                return b
            return brentq(gf, a, b, xtol=1e-14, rtol=1e-14)
        t0 = t[-1]
    return None


def piecewise_cpa(x, y, theta, nu, rates1, rates2, durations, dt=DT, horizon=HORIZON):
    """(miss, T) of piecewise-constant turn rates (ω1max units); the last segment lasts
    ``horizon``. A start with ṙ(0) ≥ 0 gives (r0, 0); no closest approach gives (0, inf)."""
    p, psi1, psi2, t_abs = complex(y, x), 0.0, float(theta), 0.0
    n = len(rates1)
    if ((p * np.conj(nu * np.exp(1j * psi2) - 1.0)).real) >= 0.0:
        return abs(p), 0.0
    for k in range(n):
        span = horizon if k == n - 1 else float(durations[k])
        if span <= 0.0:
            continue
        r1, r2 = float(rates1[k]), float(rates2[k])
        tr = _first_root(p, psi1, psi2, r1, r2, nu, span, dt)
        if tr is not None:
            d, _ = _rel(p, psi1, psi2, r1, r2, nu, tr)
            return float(abs(d)), t_abs + float(tr)
        p, _ = _rel(p, psi1, psi2, r1, r2, nu, span)
        psi1, psi2, t_abs = psi1 + r1 * span, psi2 + r2 * span, t_abs + span
    return 0.0, math.inf


# ---------------------------------------------------------------- the family


def family_member(x, y, theta, omega, nu, pair, vehicle, ts, dt=DT):
    """(miss, T) of direction pair ``pair`` with ``vehicle`` (0: none, 1 or 2) going straight
    at ``ts``."""
    s1, s2 = PAIRS[pair]
    if vehicle == 0:
        return piecewise_cpa(x, y, theta, nu, [s1], [omega * s2], [], dt)
    a1, a2 = (0.0, omega * s2) if vehicle == 1 else (s1, 0.0)
    return piecewise_cpa(x, y, theta, nu, [s1, a1], [omega * s2, a2], [ts], dt)


def family(x, y, theta, omega, nu):
    """Every member's best: a list of dicts (pair, vehicle, ts, miss, T), no switch first."""
    out = []
    for pair in PAIRS:
        m0, t0 = family_member(x, y, theta, omega, nu, pair, 0, 0.0)
        out.append(dict(pair=pair, vehicle=0, ts=None, miss=m0, T=t0))
        top = t0 if math.isfinite(t0) else HORIZON
        grid = np.linspace(0.0, top, TS_GRID + 1)
        for vehicle in (1, 2):
            vals = np.array(
                [family_member(x, y, theta, omega, nu, pair, vehicle, s)[0] for s in grid]
            )
            best_ts, best_m = float(grid[-1]), float(vals[-1])
            peaks = [i for i in range(len(grid)) if vals[i] >= vals[max(i - 1, 0)]]
            peaks = sorted(peaks, key=lambda i: -vals[i])[:3]
            for i in peaks:
                lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
                res = minimize_scalar(
                    lambda s, v=vehicle, pp=pair: (
                        -family_member(x, y, theta, omega, nu, pp, v, s)[0]
                    ),
                    bounds=(lo, hi),
                    method="bounded",
                    options={"xatol": 1e-10},
                )
                for s, m in ((float(res.x), -float(res.fun)), (float(grid[i]), float(vals[i]))):
                    if m > best_m:
                        best_ts, best_m = s, m
            m, t = family_member(x, y, theta, omega, nu, pair, vehicle, best_ts)
            out.append(dict(pair=pair, vehicle=vehicle, ts=best_ts, miss=m, T=t))
    return out


def best_of(members):
    """Largest miss; among misses within 1e-9 the shortest time, then no switch first."""
    top = max(m["miss"] for m in members)
    tied = [m for m in members if m["miss"] >= top - 1e-9]
    return min(tied, key=lambda m: (m["T"], m["vehicle"]))


# ---------------------------------------------------------------- the brute force


def _decode(z, t_scale):
    u = np.clip(z[: 2 * SEGMENTS], -1.0, 1.0).reshape(SEGMENTS, 2)
    return u, t_scale * (1.0 + np.tanh(z[2 * SEGMENTS :]))


def _encode_member(mem, omega, t_scale):
    """z of the 6-segment control that flies a family member (switch on a breakpoint)."""
    s1, s2 = PAIRS[mem["pair"]]
    T = mem["T"] if math.isfinite(mem["T"]) else 5.0
    bps = list(np.linspace(0.0, T, SEGMENTS)[1:])
    if mem["vehicle"]:
        k = int(np.argmin([abs(b - mem["ts"]) for b in bps]))
        bps[k] = mem["ts"]
        bps = sorted(bps)
    edges = [0.0, *bps]
    durs = np.diff(edges)
    durs = np.clip(durs, 1e-6 * t_scale, 1.999 * t_scale)
    u = []
    for k in range(SEGMENTS):
        after = mem["vehicle"] and edges[k] >= mem["ts"] - 1e-12
        u += [0.0 if after and mem["vehicle"] == 1 else s1 * 1.05]
        u += [0.0 if after and mem["vehicle"] == 2 else s2 * 1.05]
    return np.concatenate([u, np.arctanh(durs / t_scale - 1.0)])


def _simplex(z0, step=0.3):
    pts = [z0]
    for i in range(z0.size):
        z = z0.copy()
        z[i] += -step if (i < 2 * SEGMENTS and z0[i] >= 1.0) else step
        pts.append(z)
    return np.array(pts)


def controls_miss(x, y, theta, omega, nu, u, durs, dt=DT):
    """(miss, T) of the segments' (σ1, σ2) levels ``u`` and the first SEGMENTS-1 durations."""
    return piecewise_cpa(x, y, theta, nu, u[:, 0], omega * u[:, 1], durs, dt)


def brute_force(x, y, theta, omega, nu, seed_member, seed):
    """Best piecewise-constant control found: dict(miss, u, durs, t_scale, evals, start)."""
    rng = np.random.default_rng(seed)
    T = seed_member["T"] if math.isfinite(seed_member["T"]) else 5.0
    t_scale = max(0.5, 0.4 * T)
    evals = 0

    def f(z):
        nonlocal evals
        evals += 1
        u, d = _decode(z, t_scale)
        return -controls_miss(x, y, theta, omega, nu, u, d)[0]

    starts = [("family", _encode_member(seed_member, omega, t_scale))]
    for name, (s1, s2) in PAIRS.items():
        starts.append((name, np.concatenate([np.tile([s1, s2], SEGMENTS), np.zeros(SEGMENTS - 1)])))
    for k in range(RANDOM_STARTS):
        z = np.concatenate([rng.normal(0, 1.2, 2 * SEGMENTS), rng.normal(0, 0.8, SEGMENTS - 1)])
        starts.append((f"random{k}", z))
    results = []
    for name, z0 in starts:
        res = minimize(
            f,
            z0,
            method="Nelder-Mead",
            options={
                "maxfev": MAXFEV,
                "xatol": 1e-9,
                "fatol": 1e-13,
                "initial_simplex": _simplex(z0),
            },
        )
        results.append((float(res.fun), name, res.x))
    fun, name, z = min(results, key=lambda r: r[0])
    unseeded = -min(r[0] for r in results if r[1] != "family")
    for _ in range(RESTARTS):
        res = minimize(
            f,
            z,
            method="Nelder-Mead",
            options={
                "maxfev": MAXFEV,
                "xatol": 1e-10,
                "fatol": 1e-14,
                "initial_simplex": _simplex(z, 0.1),
            },
        )
        if res.fun < fun:
            fun, z = float(res.fun), res.x
    u, d = _decode(z, t_scale)
    return dict(miss=-fun, u=u, durs=d, evals=evals, start=name, unseeded=unseeded)


# ---------------------------------------------------------------- reading the optimum


def _runs(levels, edges, T):
    """Per-vehicle runs [(level, start, end)] up to T, equal neighbouring levels merged."""
    runs = []
    for k, lev in enumerate(levels):
        a, b = edges[k], min(edges[k + 1], T)
        if b <= a:
            continue
        if runs and abs(runs[-1][0] - lev) < LEVEL_TOL:
            runs[-1] = (runs[-1][0], runs[-1][1], b)
        else:
            runs.append((float(lev), a, b))
    return runs


def _to_segments(runs1, runs2, T):
    """Common segments (levels u (K x 2), durations) from two vehicles' runs."""
    cuts = sorted({0.0, T, *(r[1] for r in runs1 + runs2), *(r[2] for r in runs1 + runs2)})
    cuts = [c for c in cuts if c <= T]

    def level(runs, t):
        return next((r[0] for r in runs if r[1] <= t < r[2]), runs[-1][0])

    mids = [(a + b) / 2 for a, b in itertools.pairwise(cuts)]
    u = np.array([[level(runs1, m), level(runs2, m)] for m in mids])
    return u, np.diff(cuts)[:-1] if len(cuts) > 2 else np.array([])


def read_structure(x, y, theta, omega, nu, bf):
    """Snap, simplify and count: dict(partial, loss, switches, straight, runs1, runs2)."""
    u, durs = bf["u"], bf["durs"]
    miss, T = controls_miss(x, y, theta, omega, nu, u, durs)
    edges = np.concatenate([[0.0], np.cumsum(durs), [np.inf]])
    partial_seen = [
        (vv + 1, float(u[k, vv]), float(min(edges[k + 1], T) - edges[k]))
        for k in range(SEGMENTS)
        for vv in (0, 1)
        if edges[k] < T and LEVEL_TOL < abs(u[k, vv]) < 1 - LEVEL_TOL
    ]
    snapped = np.round(u)
    ms, Ts = controls_miss(x, y, theta, omega, nu, snapped, durs)
    if ms < miss * (1 - PARTIAL_TOL):  # try the switch times again with snapped levels
        res = minimize(
            lambda zz: -controls_miss(x, y, theta, omega, nu, snapped, np.abs(zz))[0],
            durs,
            method="Nelder-Mead",
            options={"maxfev": 600},
        )
        if -res.fun > ms:
            durs = np.abs(res.x)
            edges = np.concatenate([[0.0], np.cumsum(durs), [np.inf]])
            ms, Ts = controls_miss(x, y, theta, omega, nu, snapped, durs)
    loss = (miss - ms) / miss
    runs = [_runs(snapped[:, vv], edges, Ts) for vv in (0, 1)]
    changed = True
    while changed:  # drop a run (take a neighbour's level) where that costs nothing
        changed = False
        for vv in (0, 1):
            for j in range(len(runs[vv])):
                for nb in (j - 1, j + 1):
                    if not 0 <= nb < len(runs[vv]) or changed:
                        continue
                    trial = [list(r) for r in runs[vv]]
                    trial[j][0] = trial[nb][0]
                    trial = _runs([r[0] for r in trial], [r[1] for r in trial] + [Ts], Ts)
                    pair = (trial, runs[1]) if vv == 0 else (runs[0], trial)
                    uu, dd = _to_segments(*pair, Ts)
                    m2, T2 = controls_miss(x, y, theta, omega, nu, uu, dd)
                    if m2 >= ms - 1e-9 * max(ms, 1.0):
                        runs[vv] = trial
                        ms, Ts, changed = max(ms, m2), T2, True
    straight = [sum(r[2] - r[1] for r in runs[vv] if r[0] == 0.0) for vv in (0, 1)]
    return dict(
        partial=partial_seen if loss > PARTIAL_TOL else [],
        partial_raw=len(partial_seen),
        loss=loss,
        switches=[len(runs[0]) - 1, len(runs[1]) - 1],
        straight=straight,
        runs=runs,
        T=Ts,
    )


# ---------------------------------------------------------------- one state, the sample


def study_state(x, y, theta, omega, nu, seed):
    """Everything the tables need for one state (a JSON-able dict)."""
    members = family(x, y, theta, omega, nu)
    fb = best_of(members)
    ns = best_of([m for m in members if m["vehicle"] == 0])
    bf = brute_force(x, y, theta, omega, nu, fb, seed)
    fine_bf, _ = controls_miss(x, y, theta, omega, nu, bf["u"], bf["durs"], FINE_DT)
    fine_fam, _ = family_member(
        x, y, theta, omega, nu, fb["pair"], fb["vehicle"], fb["ts"] or 0.0, FINE_DT
    )
    saved = reference_ocp.HORIZON
    reference_ocp.HORIZON = HORIZON
    try:
        ref_bf = reference_ocp.miss_of_controls(
            x, y, theta, omega, [tuple(r) for r in bf["u"]], list(bf["durs"]), nu
        )
    finally:
        reference_ocp.HORIZON = saved
    st = read_structure(x, y, theta, omega, nu, bf)
    return dict(
        x=x, y=y, theta=theta, omega=omega, nu=nu,
        fam=fb, no_switch=ns, fam_fine=fine_fam,
        bf=bf["miss"], bf_fine=fine_bf, bf_ref=ref_bf, bf_unseeded=bf["unseeded"],
        bf_start=bf["start"], evals=bf["evals"],
        gap=(fine_bf - fine_fam) / fine_fam,
        u=bf["u"].tolist(), durs=list(map(float, bf["durs"])),
        **st,
    )  # fmt: skip


def sample(per_cell=PER_CELL, seed=SEED, omegas=OMEGAS):
    """[(x, y, θ, ω, ν, seed)] over the RATIOS x ``omegas`` grid, seeded per cell."""
    out = []
    for i, nu in enumerate(RATIOS):
        for j, w in enumerate(omegas):
            rng = np.random.default_rng(seed + 100 * i + j)
            for k, (x, y, th, _) in enumerate(conflict_states(rng, per_cell, nu)):
                out.append((float(x), float(y), float(th), w, nu, seed + 1000 * (10 * i + j) + k))
    return out


# ---------------------------------------------------------------- tables


def _band(theta):
    a = abs(math.degrees(math.remainder(theta, 2 * math.pi)))
    for lo, hi in itertools.pairwise(BANDS_DEG):
        if lo <= a < hi or (hi == BANDS_DEG[-1] and a == hi):
            return f"[{lo:.0f},{hi:.0f})"
    raise AssertionError(a)


def _who(row, vehicle):
    """('slower'|'faster', 'lower-rate'|'higher-rate'|'equal-rate', 'smaller-radius'|...) of
    vehicle 1 or 2 (turn radii: R1 = 1, R2 = ν/ω)."""
    nu, w = row["nu"], row["omega"]

    def rel(a, b, lo, hi, eq):
        return eq if math.isclose(a, b) else (lo if a < b else hi)

    mine, other = ((1.0, nu), (nu, 1.0))[vehicle - 1]
    rates = ((1.0, w), (w, 1.0))[vehicle - 1]
    radii = ((1.0, nu / w), (nu / w, 1.0))[vehicle - 1]
    return (
        rel(mine, other, "slower", "faster", "equal-speed"),
        rel(*rates, "lower-rate", "higher-rate", "equal-rate"),
        rel(*radii, "smaller-radius", "larger-radius", "equal-radius"),
    )


def _tally(rows, vehicle_of):
    tally = {}
    for r in rows:
        v = vehicle_of(r)
        if v:
            k = "+".join(_who(r, v))
            tally[k] = tally.get(k, 0) + 1
    return ", ".join(f"{k}: {n}" for k, n in sorted(tally.items()))


def report(rows, seconds=None):
    """Print the tables of the study from its rows."""
    print(f"{len(rows)} states; gap = (brute force - family) / family, fine-grid misses")
    bands = [f"[{lo:.0f},{hi:.0f})" for lo, hi in itertools.pairwise(BANDS_DEG)]
    print("\nlargest / median relative gap (n) by ν and |θ| band (degrees)")
    print(f"{'ν':>5}  " + "  ".join(f"{b:>24}" for b in bands) + f"  {'all':>24}")
    for nu in RATIOS:
        cells = []
        for b in [*bands, None]:
            g = [r["gap"] for r in rows if r["nu"] == nu and (b is None or _band(r["theta"]) == b)]
            cells.append(
                f"{max(g):9.1e} / {np.median(g):8.1e} ({len(g):2d})" if g else f"{'-':>24}"
            )
        print(f"{nu:5.2f}  " + "  ".join(cells))
    g = np.array([r["gap"] for r in rows])
    print(
        f"all: largest {g.max():.2e}, median {np.median(g):.2e}; > 1e-3: {(g > 1e-3).sum()}, "
        f"> 1e-6: {(g > 1e-6).sum()}, < -1e-6 (brute force below family): {(g < -1e-6).sum()}"
    )
    print(
        "by ω: "
        + ", ".join(
            f"{w:g}: max {max(r['gap'] for r in rows if r['omega'] == w):.1e}"
            for w in sorted({r["omega"] for r in rows})
        )
    )
    print("\nfamily's best member: who goes straight (by ν, ω) — none / vehicle 1 / vehicle 2")
    omegas = sorted({r["omega"] for r in rows})
    print(f"{'ν':>5}  " + "  ".join(f"{'ω=' + format(w, 'g'):>12}" for w in omegas))
    for nu in RATIOS:
        cells = []
        for w in omegas:
            sub = [r for r in rows if r["nu"] == nu and r["omega"] == w]
            c = [sum(r["fam"]["vehicle"] == v for r in sub) for v in (0, 1, 2)]
            cells.append(f"{c[0]:>4}/{c[1]:>2}/{c[2]:>2}")
        print(f"{nu:5.2f}  " + "  ".join(f"{c:>12}" for c in cells))
    print("family switcher: " + _tally(rows, lambda r: r["fam"]["vehicle"]))
    print("  and the other vehicle: " + _tally(rows, lambda r: (0, 2, 1)[r["fam"]["vehicle"]]))
    cls = {}
    for r in rows:
        slow = 2 if r["nu"] < 1 else 1
        k = _who(r, slow)[2]
        n_sw, n = cls.get(k, (0, 0))
        cls[k] = (n_sw + bool(r["fam"]["vehicle"]), n + 1)
    print(
        "states with a switch / states, by the slower vehicle's turn radius vs the faster's: "
        + ", ".join(f"{k}: {a}/{b}" for k, (a, b) in sorted(cls.items()))
    )
    gain = [
        (r["fam"]["miss"] - r["no_switch"]["miss"]) / r["no_switch"]["miss"]
        for r in rows
        if r["fam"]["vehicle"]
    ]
    if gain:
        print(
            f"gain of the switch over the best no-switch pair: median {np.median(gain):.2e}, "
            f"largest {max(gain):.2e}"
        )
        frac = [r["fam"]["ts"] / r["fam"]["T"] for r in rows if r["fam"]["vehicle"]]
        print(f"switch time / maneuver time: {min(frac):.2f} to {max(frac):.2f}")
        for r in sorted(rows, key=lambda r: r["no_switch"]["miss"] - r["fam"]["miss"])[:3]:
            f, n = r["fam"], r["no_switch"]
            print(
                f"  ν={r['nu']} ω={r['omega']} x={r['x']!r} y={r['y']!r} θ={r['theta']!r}: "
                f"{f['pair']} with vehicle {f['vehicle']} straight from t_s={f['ts']:.6f}: "
                f"{f['miss']:.6f} (T {f['T']:.4f}) vs {n['pair']} {n['miss']:.6f}"
            )
    print("\nbrute force's optimum, snapped and simplified (up to the closest approach)")
    sw = {}
    straight = {}
    both = 0
    for r in rows:
        k = tuple(r["switches"])
        sw[k] = sw.get(k, 0) + 1
        s1, s2 = (d > 1e-2 for d in r["straight"])
        both += s1 and s2
        for v, s in ((1, s1), (2, s2)):
            if s:
                key = "+".join(_who(r, v))
                straight[key] = straight.get(key, 0) + 1
    print(
        "switch counts (vehicle 1, vehicle 2): "
        + ", ".join(f"{k}: {n}" for k, n in sorted(sw.items()))
    )
    print(
        "straight arcs (> 0.01) flown by: "
        + ", ".join(f"{k}: {n}" for k, n in sorted(straight.items()))
        + f"; both vehicles straight somewhere: {both}"
    )
    part = [r for r in rows if r["partial"]]
    raw = sum(r["partial_raw"] > 0 for r in rows)
    print(
        f"partial rates: in {raw} raw optima, essential "
        f"(snapping loses > {PARTIAL_TOL:g}) in {len(part)}"
    )
    for r in part[:5]:
        print(
            f"  ν={r['nu']} ω={r['omega']} x={r['x']!r} y={r['y']!r} θ={r['theta']!r}: "
            f"loss {r['loss']:.2e}, segments {r['partial']}"
        )
    ref = max(abs(r["bf_ref"] - r["bf"]) for r in rows)
    fine = max(abs(r["bf_fine"] - r["bf"]) for r in rows)
    reach = [r["bf_unseeded"] >= r["fam_fine"] * (1 - 1e-6) for r in rows]
    uns = sum(reach)
    sw_reach = sum(ok for ok, r in zip(reach, rows, strict=True) if r["fam"]["vehicle"])
    n_sw = sum(bool(r["fam"]["vehicle"]) for r in rows)
    print(
        f"\nchecks: |reference_ocp - search| ≤ {ref:.1e}, |fine grid - search| ≤ {fine:.1e}; "
        f"unseeded starts alone reached the family's best in {uns}/{len(rows)} "
        f"({sw_reach}/{n_sw} where the best member switches); "
        f"best from: "
        + ", ".join(
            f"{k} {sum(r['bf_start'] == k for r in rows)}"
            for k in sorted({r["bf_start"] for r in rows})
        )
    )
    worst = sorted(rows, key=lambda r: -r["gap"])[:5]
    print("largest gaps:")
    for r in worst:
        f = r["fam"]
        print(
            f"  gap {r['gap']:.2e} ν={r['nu']} ω={r['omega']} x={r['x']!r} y={r['y']!r} "
            f"θ={r['theta']!r}: family {f['pair']} v{f['vehicle']} ts={f['ts']} "
            f"{r['fam_fine']:.6f}, brute {r['bf_fine']:.6f}, runs {r['runs']}"
        )
    if seconds is not None:
        print(f"\n{seconds:.0f} s CPU for {len(rows)} states ({seconds / len(rows):.2f} s each)")


def runs_cpa(x, y, theta, omega, nu, runs1, runs2, dt=DT):
    """(miss, T) of per-vehicle schedules [(start time, σ level), ...] (first start 0)."""
    cuts = sorted({t for t, _ in runs1} | {t for t, _ in runs2})

    def level(runs, t):
        return [lev for start, lev in runs if start <= t][-1]

    l1 = [level(runs1, c) for c in cuts]
    l2 = [omega * level(runs2, c) for c in cuts]
    return piecewise_cpa(x, y, theta, nu, l1, l2, np.diff(cuts), dt)


def _schedules(s1, s2, ta, tb):
    """Two-switch schedules beyond the family, by name: (runs1, runs2), for ta ≤ tb."""
    out = {}
    for v, s in ((1, s1), (2, s2)):
        other = [(0.0, s2)] if v == 1 else [(0.0, s1)]
        for name, runs in (
            ("turn-straight-turn", [(0.0, s), (ta, 0.0), (tb, s)]),
            ("turn-straight-reverse", [(0.0, s), (ta, 0.0), (tb, -s)]),
            ("turn-reverse", [(0.0, s), (ta, -s)]),
            ("straight-turn", [(0.0, 0.0), (ta, s)]),
            ("turn-reverse-straight", [(0.0, s), (ta, -s), (tb, 0.0)]),
        ):
            out[f"v{v} {name}"] = (runs, other) if v == 1 else (other, runs)
    out["v1 straight at ta, v2 at tb"] = ([(0.0, s1), (ta, 0.0)], [(0.0, s2), (tb, 0.0)])
    out["v2 straight at ta, v1 at tb"] = ([(0.0, s1), (tb, 0.0)], [(0.0, s2), (ta, 0.0)])
    return out


def two_switch_check(rows, grid=16):
    """Every state whose family best switches, and as many others: the best two-switch
    schedule of ``_schedules`` (a grid over 0 ≤ ta ≤ tb ≤ 1.5 T_family, the best cell
    refined by Nelder-Mead) against the family's best."""
    sw = [r for r in rows if r["fam"]["vehicle"]]
    plain = [r for r in rows if not r["fam"]["vehicle"]]
    chosen = sw + plain[:: max(1, len(plain) // len(sw))][: len(sw)]
    out = []
    for r in chosen:
        x, y, th, w, nu = r["x"], r["y"], r["theta"], r["omega"], r["nu"]
        top = 1.5 * r["fam"]["T"]
        ts = np.linspace(0.0, top, grid + 1)
        best = (-1.0, None)
        for pair, (s1, s2) in PAIRS.items():
            for ta, tb in itertools.combinations_with_replacement(ts, 2):
                for name, (a, b) in _schedules(s1, s2, ta, tb).items():
                    m = runs_cpa(x, y, th, w, nu, a, b)[0]
                    if m > best[0]:
                        best = (m, (pair, name, ta, tb))
        pair, name, ta, tb = best[1]
        s1, s2 = PAIRS[pair]

        def f(z, s1=s1, s2=s2, name=name, x=x, y=y, th=th, w=w, nu=nu):
            a, b = sorted(np.abs(z))
            return -runs_cpa(x, y, th, w, nu, *_schedules(s1, s2, a, b)[name])[0]

        res = minimize(f, [ta, tb + 1e-3], method="Nelder-Mead", options={"maxfev": 400})
        m2 = max(best[0], -float(res.fun))
        out.append(
            dict(
                x=x,
                y=y,
                theta=th,
                omega=w,
                nu=nu,
                switch=r["fam"]["vehicle"],
                fam=r["fam"]["miss"],
                two=m2,
                pair=pair,
                schedule=name,
                gap=(m2 - r["fam"]["miss"]) / r["fam"]["miss"],
            )
        )
    return out


def reference_check(rows, shard="0/1", n_plain=12, starts=16):
    """``reference_ocp.best_piecewise_control`` as shipped (6 segments, tanh controls, its own
    evaluator and starts: the constant corners, perturbed, and random; NOT seeded with the
    family) on every state whose family best switches and on ``n_plain`` others."""
    sw = [r for r in rows if r["fam"]["vehicle"]]
    plain = [r for r in rows if not r["fam"]["vehicle"]]
    chosen = sw + plain[:: max(1, len(plain) // n_plain)][:n_plain]
    i, n = map(int, shard.split("/"))
    out = []
    for k, r in enumerate(chosen[i::n]):
        res = reference_ocp.best_piecewise_control(
            r["x"], r["y"], r["theta"], r["omega"], segments=SEGMENTS, starts=starts,
            seed=k, nu=r["nu"],
        )  # fmt: skip
        out.append(
            dict(
                x=r["x"],
                y=r["y"],
                theta=r["theta"],
                omega=r["omega"],
                nu=r["nu"],
                switch=r["fam"]["vehicle"],
                fam=r["fam_fine"],
                ref=res.miss,
                no_switch=r["no_switch"]["miss"],
                evals=res.evaluations,
                gap=(res.miss - r["fam_fine"]) / r["fam_fine"],
                controls=res.controls,
                durations=res.durations,
            )
        )
    return out


def reference_report(rows, seconds):
    """Print the reference_check rows."""
    print(f"reference_ocp.best_piecewise_control (6 segments, unseeded) on {len(rows)} states")
    for label, sub in (
        ("family best switches", [r for r in rows if r["switch"]]),
        ("family best is a constant pair", [r for r in rows if not r["switch"]]),
    ):
        g = np.array([r["gap"] for r in sub])
        beat_ns = sum(r["ref"] > r["no_switch"] * (1 + 1e-6) for r in sub)
        print(
            f"  {label} ({len(sub)}): largest gap {g.max():.2e}, above 1e-6: "
            f"{(g > 1e-6).sum()}; reached the family within 1e-6: {(g > -1e-6).sum()}, "
            f"within 1e-3: {(g > -1e-3).sum()}; median {np.median(g):.2e}; "
            f"beat the best constant pair: {beat_ns}"
        )
    for r in sorted(rows, key=lambda r: -r["gap"])[:3]:
        print(
            f"  gap {r['gap']:.2e} ν={r['nu']} ω={r['omega']} x={r['x']!r} y={r['y']!r} "
            f"θ={r['theta']!r}: family {r['fam']:.6f}, reference {r['ref']:.6f}"
        )
    print(f"{seconds:.0f} s CPU ({seconds / len(rows):.1f} s a state)")


def _jsonable(row):
    return json.loads(
        json.dumps(row, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-cell", type=int, default=PER_CELL)
    ap.add_argument("--seed", type=int, default=SEED)
    ap.add_argument("--omegas", type=float, nargs="+", default=list(OMEGAS))
    ap.add_argument("--shard", default="0/1", help="i/n: every n-th state from the i-th")
    ap.add_argument("--save", help="write the rows as JSON")
    ap.add_argument("--merge", nargs="+", help="print the tables of saved rows")
    ap.add_argument("--reference-check", nargs="+", help="run reference_check on saved rows")
    ap.add_argument("--reference-merge", nargs="+", help="print saved reference_check rows")
    ap.add_argument("--two-switch", nargs="+", help="run two_switch_check on saved rows")
    a = ap.parse_args(argv)
    if a.two_switch:
        rows = [r for f in a.two_switch for r in json.loads(Path(f).read_text())["rows"]]
        rows.sort(key=lambda r: (r["nu"], r["omega"], r["x"]))
        t0 = time.process_time()
        out = two_switch_check(rows)
        g = np.array([r["gap"] for r in out])
        print(
            f"two-switch schedules on {len(out)} states: largest gain over the family "
            f"{g.max():.2e}, above 1e-9: {(g > 1e-9).sum()}, above 1e-6: {(g > 1e-6).sum()}"
        )
        for r in sorted(out, key=lambda r: -r["gap"])[:3]:
            print(f"  {r['gap']:.2e} ν={r['nu']} ω={r['omega']} {r['pair']} {r['schedule']}")
        print(f"{time.process_time() - t0:.0f} s CPU")
        return
    if a.reference_merge:
        data = [json.loads(Path(f).read_text()) for f in a.reference_merge]
        reference_report([r for d in data for r in d["rows"]], sum(d["cpu_s"] for d in data))
        return
    if a.reference_check:
        rows = [r for f in a.reference_check for r in json.loads(Path(f).read_text())["rows"]]
        rows.sort(key=lambda r: (r["nu"], r["omega"], r["x"]))
        t0 = time.process_time()
        out = [_jsonable(r) for r in reference_check(rows, a.shard)]
        secs = time.process_time() - t0
        if a.save:
            Path(a.save).write_text(json.dumps({"rows": out, "cpu_s": secs}))
        reference_report(out, secs)
        return
    if a.merge:
        rows, secs = [], 0.0
        for f in a.merge:
            data = json.loads(Path(f).read_text())
            rows += data["rows"]
            secs += data["cpu_s"]
        report(rows, secs)
        return
    i, n = map(int, a.shard.split("/"))
    states = sample(a.per_cell, a.seed, tuple(a.omegas))[i::n]
    t0 = time.process_time()
    rows = []
    for k, (x, y, th, w, nu, seed) in enumerate(states):
        rows.append(_jsonable(study_state(x, y, th, w, nu, seed)))
        if (k + 1) % 20 == 0:
            print(
                f"  {k + 1}/{len(states)} states, {time.process_time() - t0:.0f} s", file=sys.stderr
            )
    secs = time.process_time() - t0
    if a.save:
        Path(a.save).write_text(json.dumps({"rows": rows, "cpu_s": secs}))
    report(rows, secs)


if __name__ == "__main__":
    main()
