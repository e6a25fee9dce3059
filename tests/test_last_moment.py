"""The last-moment search with a hint (the previous cycle's answer, one cycle on): the same
answer within its tolerance whether the hint is right, wrong or absent, and fewer outcome
evaluations when it is right. The reference is the search without a hint, and a direct check
that the answer brackets the moment where waiting longer stops being enough."""

from __future__ import annotations

import math

import pytest

import advisor.physical.last_moment as lm
from advisor.formats.airframe_file import default_config
from advisor.physical.encounter import Track


def _pair(kind2: str, speed2: float):
    cfg = default_config({1: "trainer", 2: kind2})
    one = Track(1, 0.0, 0.0, 0.0, 500.0, 0.0, 17.0, 0.0, 0.0, cfg.airframe_of(1))
    two = Track(2, 0.0, 900.0, 30.0, 500.0, 0.0, speed2, math.pi, 0.0, cfg.airframe_of(2))
    return one, two, cfg.alerting


def _counted(monkeypatch):
    """Counts the search's evaluations (one per wait tried)."""
    calls = [0]
    real = lm._Scan.enough

    def counted(self, t_eff):
        calls[0] += 1
        return real(self, t_eff)

    monkeypatch.setattr(lm._Scan, "enough", counted)
    return calls


@pytest.mark.parametrize(("kind2", "speed2"), [("trainer", 17.0), ("quad", 10.0)])
def test_a_hint_changes_the_cost_not_the_answer(monkeypatch, kind2, speed2):
    one, two, al = _pair(kind2, speed2)
    calls = _counted(monkeypatch)
    plain = lm.last_moment(one, two, 0.0, al)
    n_plain = calls[0]
    w = plain.wait_s
    assert w > 1.0
    need = al.required_miss_m + al.engage_margin_m

    def best(wait):  # the best miss (m) when commanded after waiting ``wait`` s
        return lm.commanded_at(one, two, wait + al.latency_s)[2]

    assert best(w) >= need > best(w + lm.TOLERANCE_S)  # the answer brackets the moment
    for hint, cheaper in ((w, True), (w - 0.004, True), (w + 3.0, False), (w - 2.0, False)):
        calls[0] = 0
        got = lm.last_moment(one, two, 0.0, al, hint_s=hint)
        assert abs(got.wait_s - w) < lm.TOLERANCE_S, (hint, got.wait_s, w)
        assert best(got.wait_s) >= need
        if cheaper:
            assert calls[0] <= n_plain - 3, (calls[0], n_plain)


def test_a_hint_comes_from_a_recent_answer_only():
    assert lm.hint_from(None, 10.0) is None
    assert lm.hint_from((9.9, 20.0), 10.0) == pytest.approx(19.9)
    assert lm.hint_from((9.0, 20.0), 10.0) is None  # a second old: none
    assert lm.hint_from((10.0, 20.0), 10.0) is None  # the same instant: none
