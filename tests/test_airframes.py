"""The airframe file: the shipped example, unit conversions, and every invalid field."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import pytest

from advisor.errors import ConfigError
from advisor.formats.airframe_file import load_config, parse_config
from advisor.physical.airframes import G, Recovery

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "airframes.toml"

MINIMAL = """
[airframes.trainer]
kind = "fixed_wing"
max_bank_deg = 35.0
roll_rate_dps = 60.0
command = "bank"

[airframes.quad]
kind = "multirotor"
max_yaw_rate_dps = 45.0
yaw_accel_dps2 = 180.0
command = "yaw_rate"

[vehicles]
1 = "trainer"
2 = "quad"

[alerting]
required_miss_m = 50.0
vertical_separation_m = 30.0
look_ahead_s = 30.0
"""


def test_issue_minimal_file_and_conversions():
    c = parse_config(tomllib.loads(MINIMAL), "min.toml")
    t = c.airframe_of(1)
    assert t.max_bank == pytest.approx(math.radians(35.0))
    assert t.response.rate_limit == pytest.approx(math.radians(60.0))
    # g tan(35°) / 20 m/s, by hand: 9.80665 * 0.7002075382 = 6.8666902; / 20 = 0.3433345 rad/s
    assert t.max_turn_rate(20.0) == pytest.approx(0.3433345, abs=1e-7)
    assert t.max_turn_rate(20.0) == pytest.approx(G * math.tan(math.radians(35)) / 20.0)
    q = c.airframe_of(2)
    assert q.max_turn_rate(7.0) == pytest.approx(math.radians(45.0))
    assert q.response.rate_limit == pytest.approx(math.radians(180.0))
    assert c.alerting.required_miss_m == 50.0 and c.alerting.recovery is Recovery.PREVIOUS_MODE
    assert c.alerting.max_state_age_s == 1.0  # default from the issue


def test_shipped_example_is_valid_and_realistic():
    c = load_config(EXAMPLE)
    assert {a.kind for a in c.airframes.values()} == {"fixed_wing", "multirotor"}
    fixed = [a for a in c.airframes.values() if a.is_fixed_wing]
    assert len(fixed) >= 2
    for a in c.airframes.values():
        radius = a.cruise_speed_mps / a.max_turn_rate(a.cruise_speed_mps)
        assert 5.0 < radius < 500.0, (a.name, radius)


_ACC = "[airframes.quad]: max_accel_mps2 must be in"


def test_multirotor_path_turn_is_limited_by_its_acceleration():
    """max_accel_mps2 = 2.5 with a 45°/s yaw-rate limit: by hand, the path's turn is
    min(0.785398 rad/s, 2.5 / V): at 2 m/s 1.25 > 0.785398, so the yaw rate's; at 10 m/s
    0.25 rad/s; at 15.5 m/s 0.161290 rad/s (9.24°/s). Without the key: the yaw rate's."""
    text = _broken("yaw_accel_dps2 = 180.0", "yaw_accel_dps2 = 180.0\nmax_accel_mps2 = 2.5")
    q = parse_config(tomllib.loads(text), "acc.toml").airframe_of(2)
    assert q.max_accel_mps2 == 2.5
    assert q.max_turn_rate(2.0) == pytest.approx(0.785398, abs=1e-6)
    assert q.max_turn_rate(10.0) == pytest.approx(0.25, abs=1e-12)
    assert q.max_turn_rate(15.5) == pytest.approx(0.161290, abs=1e-6)
    plain = parse_config(tomllib.loads(MINIMAL), "min.toml").airframe_of(2)
    assert plain.max_accel_mps2 is None
    assert plain.max_turn_rate(15.5) == pytest.approx(0.785398, abs=1e-6)


def _broken(replace: str, by: str) -> str:
    assert replace in MINIMAL
    return MINIMAL.replace(replace, by)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (_broken('kind = "fixed_wing"', 'kind = "glider"'), "[airframes.trainer]: kind must be"),
        (_broken("max_bank_deg = 35.0", "max_bank_deg = 95.0"), "max_bank_deg must be in"),
        (_broken("max_bank_deg = 35.0", 'max_bank_deg = "35"'), "max_bank_deg must be a number"),
        (_broken("max_bank_deg = 35.0\n", ""), "max_bank_deg is required"),
        (
            _broken("roll_rate_dps = 60.0", "roll_time_constant_s = 0.5\nroll_rate_dps = 60.0"),
            "exactly one of roll_rate_dps",
        ),
        (_broken("roll_rate_dps = 60.0\n", ""), "exactly one of roll_rate_dps"),
        (_broken('command = "bank"', 'command = "yaw_rate"'), 'command must be "bank"'),
        (_broken('command = "yaw_rate"', 'command = "bank"'), 'command must be "yaw_rate"'),
        (_broken("yaw_accel_dps2 = 180.0", "yaw_accel_dps2 = -5.0"), "yaw_accel_dps2 must be in"),
        (
            _broken("max_yaw_rate_dps = 45.0", "max_yaw_rate_dp = 45.0"),
            "unknown key 'max_yaw_rate_dp'",
        ),
        (_broken('2 = "quad"', '2 = "hexa"'), "[vehicles]: 2 = 'hexa' names no airframe"),
        (_broken('2 = "quad"', '300 = "quad"'), "system id 300 is outside"),
        (_broken('2 = "quad"', 'two = "quad"'), "'two' is not a MAVLink system id"),
        (_broken("required_miss_m = 50.0\n", ""), "required_miss_m is required"),
        (_broken("look_ahead_s = 30.0", "look_ahead_s = nan"), "look_ahead_s must be in"),
        (
            _broken("look_ahead_s = 30.0", 'look_ahead_s = 30.0\nrecovery = "land"'),
            "recovery must be one of",
        ),
        (
            _broken("look_ahead_s = 30.0", "look_ahead_s = 30.0\nswitch_margin = 3.0"),
            "unknown key 'switch_margin'",
        ),
        (MINIMAL.split("[vehicles]")[0], "[vehicles]: required"),
        (_broken("yaw_accel_dps2 = 180.0", "yaw_accel_dps2 = 180.0\nmax_accel_mps2 = 0"), _ACC),
        (_broken("yaw_accel_dps2 = 180.0", "yaw_accel_dps2 = 180.0\nmax_accel_mps2 = -2.5"), _ACC),
        (
            _broken("yaw_accel_dps2 = 180.0", 'yaw_accel_dps2 = 180.0\nmax_accel_mps2 = "2.5"'),
            "max_accel_mps2 must be a number",
        ),
        (
            _broken("yaw_accel_dps2 = 180.0", "yaw_accel_dps2 = 180.0\nmax_accel_mps2 = true"),
            "max_accel_mps2 must be a number",
        ),
        (
            _broken("roll_rate_dps = 60.0", "roll_rate_dps = 60.0\nmax_accel_mps2 = 2.5"),
            "unknown key 'max_accel_mps2'",  # a fixed wing turns by its bank
        ),
    ],
)
def test_invalid_fields_are_named_with_the_file(tmp_path, text, fragment):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ConfigError) as e:
        load_config(f)
    msg = str(e.value)
    assert msg.startswith(str(f)) and fragment in msg, msg


def test_unreadable_and_not_toml(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "missing.toml")
    f = tmp_path / "x.toml"
    f.write_text("[airframes\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(f)


def test_unknown_system_id_is_an_error():
    c = parse_config(tomllib.loads(MINIMAL), "min.toml")
    with pytest.raises(ConfigError, match="no airframe for system id 7"):
        c.airframe_of(7)
