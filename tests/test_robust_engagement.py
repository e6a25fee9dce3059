"""``robust_engagement`` (``[alerting]``): engage no later than the last moment at which either
vehicle alone could still make the required miss (``last_moment.engagement_moment``).

Found by the 10⁵-encounter evaluation (docs/evaluation.md): engaged at the cooperative last
moment, a partner that turns the wrong way is seen ~1.2 s later, when the other vehicle alone
can no longer make the 50 m. random_1003821 with ``2.wrong_way``: engaged 2.0 s before the
cooperative last moment (RL predicted 114 m), defection seen 1.2 s later with 45 m left at
best alone, achieved 30.6 m. The golden is the requirement (the required miss) against the
simulator's truth, not a figure of the advisor's."""

from __future__ import annotations

import json
import tomllib

import pytest

from advisor.errors import ConfigError
from advisor.formats.airframe_file import parse_config
from pairadvisor.inprocess import simulate_inprocess

import scene
from rig import ROOT, cli

ROBUST = {"robust_engagement": True}


@pytest.mark.parametrize("seed", [1003821, 1003266])
def test_a_partner_turning_the_wrong_way_leaves_the_other_the_required_miss(seed):
    name, faults = f"random_{seed}", "2.wrong_way"
    before = simulate_inprocess(name, faults=faults, seed=seed)
    after = simulate_inprocess(name, faults=faults, seed=seed, alerting=ROBUST)
    assert before.achieved_miss_m < before.required_miss_m  # the shortfall, by default
    assert after.achieved_miss_m >= after.required_miss_m, after.achieved_miss_m
    assert after.engage_time_s < before.engage_time_s
    assert [v["kind"] for v in after.noncompliant] == ["wrong_way"]


def test_with_a_partner_that_complies_it_engages_earlier_and_still_resolves():
    seed = 1000003
    before = simulate_inprocess(f"random_{seed}", seed=seed)
    after = simulate_inprocess(f"random_{seed}", seed=seed, alerting=ROBUST)
    assert after.engage_time_s <= before.engage_time_s
    assert after.achieved_miss_m >= after.required_miss_m
    assert not after.noncompliant and after.stale_commands == 0


def test_the_airframe_file_takes_it_as_true_or_false():
    data = tomllib.loads(scene.CONFIG_TEXT)
    assert parse_config(data, "a.toml").alerting.robust_engagement is False
    data["alerting"]["robust_engagement"] = True
    assert parse_config(data, "a.toml").alerting.robust_engagement is True
    data["alerting"]["robust_engagement"] = "yes"
    with pytest.raises(ConfigError, match=r"robust_engagement must be true or false"):
        parse_config(data, "a.toml")


def test_eval_flies_it_records_it_and_will_not_mix_it(tmp_path):
    """``eval --robust-engagement``: the summary and the rows file's segment say so, the
    wrong-way encounter makes the required miss, and a rows file flown without it is not
    resumed with it (nor the other way round)."""
    f = tmp_path / "rows.jsonl"
    args = ("eval", "--n", "1", "--seed", "1003821", "--faults", "2.wrong_way", "--json")
    p = cli(*args, "--robust-engagement", "--rows", str(f), cwd=ROOT)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["robust_engagement"] is True and d["below_required"] == 0
    assert d["achieved_miss_m"]["min"] >= d["required_miss_m"]
    segment = json.loads(f.read_text().splitlines()[0])["segment"]
    assert segment["settings"]["robust_engagement"] is True
    p = cli(*args, "--rows", str(f), "--resume", cwd=ROOT)
    assert p.returncode == 2 and "robust_engagement" in p.stderr, p.stderr
    p = cli(*args, cwd=ROOT)  # without it: the shortfall the setting is for
    assert json.loads(p.stdout)["below_required"] == 1
