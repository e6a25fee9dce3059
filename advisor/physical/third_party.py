"""A resolution must not make a new conflict: the pair's predicted paths against third vehicles.

With more than two vehicles a strategy that resolves one pair may turn a vehicle into a third.
``third_party_miss_m`` is the smallest horizontal separation, over the look-ahead, between each
vehicle of the pair flying a strategy (its roll-in, its switch to straight flight if any, then
straight on from the predicted closest approach — the paper's end of the maneuver) and each
third vehicle dead-reckoned along its current turn (``Track.at``); vertically separated third
vehicles do not count. ``screen`` keeps the strategies whose paths stay ``required_miss_m``
clear of every third vehicle; when none does, every admissible strategy is kept and scored by
the smaller of its own predicted miss and its third-party miss (the largest smallest miss over
all vehicles), and the choice says so.

The paths are sampled every ``STEP_S`` seconds: between samples two vehicles closing at
``v`` m/s can come at most ``v · STEP_S / 2`` m closer than sampled (1.5 m at 60 m/s).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..errors import AdvisorError
from ..synthesis.strategies import Strategy
from .airframes import AlertSettings, Config
from .choice import engagement_choice
from .encounter import Track, VehicleState, pair_at, to_track
from .geodesy import TangentPlane
from .outcomes import Outcome
from .paths import _profile, fly
from .roll_in import RateProfile

#: Sampling step of the predicted paths (s).
STEP_S = 0.05


def _until(prof: RateProfile, t_end_s: float) -> RateProfile:
    """``prof`` flown until ``t_end_s`` (s), then straight flight for ever."""
    durs, rates, acc = [], [], 0.0
    for d, r in zip(prof.durations, prof.rates, strict=True):
        if acc + d >= t_end_s:
            durs.append(max(t_end_s - acc, 0.0))
            rates.append(r)
            break
        durs.append(d)
        rates.append(r)
        acc += d
    return RateProfile((*durs, math.inf), (*rates, 0.0))


def third_party_miss_m(
    ref: Track,
    other: Track,
    strategy: Strategy,
    outcome: Outcome,
    thirds: Sequence[Track],
    settings: AlertSettings,
) -> float:
    """The smallest horizontal separation (m) between the pair flying ``strategy`` (``ref``
    σ1, ``other`` σ2, from the tracks' common time, until ``outcome``'s predicted closest
    approach, then straight) and any of ``thirds`` (tracks at the same time) over
    ``settings.look_ahead_s``; ``math.inf`` without third vehicles in reach."""
    t_end = outcome.predicted_time_s
    return min(
        track_miss_m(track, _profile(track, sigma, outcome.straight, None), t_end, thirds, settings)
        for track, sigma in ((ref, strategy.sigma1), (other, strategy.sigma2))
    )


def track_miss_m(
    track: Track,
    prof: RateProfile,
    t_end_s: float | None,
    thirds: Sequence[Track],
    settings: AlertSettings,
) -> float:
    """The smallest horizontal separation (m) over ``settings.look_ahead_s`` between ``track``
    flying the rate profile ``prof`` until ``t_end_s`` (s; None: throughout), then straight,
    and the ``thirds`` dead-reckoned along their turns (all at the track's time);
    ``math.inf`` without third vehicles in reach (vertically separated ones do not count)."""
    horizon = settings.look_ahead_s
    t = np.arange(0.0, horizon + STEP_S, STEP_S)
    n, e = fly(track, _until(prof, horizon if t_end_s is None else t_end_s), t)
    best = math.inf
    for third in thirds:
        dz = abs(third.alt_m - track.alt_m)
        if dz >= settings.vertical_separation_m and third.climb_mps == track.climb_mps:
            continue
        tn, te = fly(third, RateProfile((math.inf,), (third.turn_rate,)), t)
        best = min(best, float(np.min(np.hypot(n - tn, e - te))))
    return best


def screen(
    ref: Track,
    other: Track,
    by_strategy: Mapping[Strategy, Outcome],
    thirds: Sequence[Track],
    settings: AlertSettings,
) -> tuple[dict[Strategy, Outcome], dict[Strategy, float], str]:
    """The outcomes to choose among, every admissible strategy's third-party miss (m), and a
    note for the reason ("" when nothing was set aside), for the pair ``ref`` and ``other``
    (tracks at one time) with every strategy's outcome ``by_strategy``, the ``thirds`` (tracks
    at that time) and the alerting ``settings``. Strategies whose paths come closer
    than ``required_miss_m`` to a third vehicle are made inadmissible for the choice; when
    that leaves none, each keeps as its predicted miss the smaller of its own and its
    third-party miss (module docstring)."""
    need = settings.required_miss_m
    third = {
        s: third_party_miss_m(ref, other, s, o, thirds, settings)
        for s, o in by_strategy.items()
        if o.admissible
    }
    clean = {s for s, m in third.items() if m >= need}
    if clean == set(third):
        return dict(by_strategy), third, ""
    out: dict[Strategy, Outcome] = {}
    if clean:
        for s, o in by_strategy.items():
            out[s] = o if s in clean else _inadmissible(o)
        dropped = ", ".join(f"{s.value} ({third[s]:.0f} m)" for s in third if s not in clean)
        return out, third, f"set aside for a third vehicle: {dropped}"
    for s, o in by_strategy.items():
        if s in third:
            worst = min(o.predicted_miss_m, third[s])
            out[s] = dataclasses.replace(o, predicted_miss_m=worst, ideal_miss_m=worst)
        else:
            out[s] = o
    return out, third, "no strategy keeps clear of every third vehicle: largest smallest miss"


def _inadmissible(o: Outcome) -> Outcome:
    return dataclasses.replace(o, predicted_miss_m=None, ideal_miss_m=None)


def screen_states(
    tracks: tuple[Track, Track],
    t_eff: float,
    by_strategy: Mapping[Strategy, Outcome],
    others: Sequence[VehicleState],
    plane: TangentPlane,
    config: Config,
) -> tuple[Mapping[Strategy, Outcome], str]:
    """``screen`` at the moment ``t_eff`` (s) the pair's command takes effect, the pair's
    ``tracks`` and their outcomes ``by_strategy``, the third vehicles given by their states
    (``others``; one with bad data is left out rather than withholding the advisory) put in
    the tangent ``plane`` with the airframes of ``config``: the outcomes to choose among and
    the note."""
    if not others:
        return by_strategy, ""
    thirds = thirds_at(others, plane, config, t_eff)
    out, _, note = screen(*pair_at(*tracks, t_eff), by_strategy, thirds, config.alerting)
    return out, note


def screened_choice(
    tracks: tuple[Track, Track],
    t_eff: float,
    by_strategy: Mapping[Strategy, Outcome],
    others: Sequence[VehicleState],
    plane: TangentPlane,
    config: Config,
) -> tuple[Mapping[Strategy, Outcome], str, Strategy | None, bool]:
    """The choice at engagement: ``screen_states`` of the pair's ``tracks`` and their
    outcomes ``by_strategy`` at ``t_eff`` (s) against the ``others`` in the tangent ``plane``
    (as there), then ``choice.engagement_choice`` with ``config``'s alerting settings (the
    required miss plus the engagement margin as the aim, the required miss for the
    partner-does-nothing preference). Returns the outcomes chosen among, the screen's
    note, the strategy (None when none is admissible) and whether the paper's tie-break
    decided."""
    settings = config.alerting
    choose_from, note = screen_states(tracks, t_eff, by_strategy, others, plane, config)
    strategy, tie = engagement_choice(
        choose_from,
        settings.tie_tol_m,
        settings.switch_margin_m,
        settings.required_miss_m + settings.engage_margin_m,
        required_m=settings.required_miss_m,
    )
    return choose_from, note, strategy, tie


def thirds_at(
    others: Sequence[VehicleState], plane: TangentPlane, config: Config, t_s: float
) -> list[Track]:
    """The third vehicles' states ``others`` as tracks in the tangent ``plane`` (airframes
    from ``config``), dead-reckoned to ``t_s`` (s); one with bad data is left out (it must not
    withhold the advisory)."""
    thirds = []
    for st in others:
        try:
            thirds.append(to_track(st, plane, config.airframe_of(st.sysid)).at(t_s))
        except AdvisorError:
            continue
    return thirds
