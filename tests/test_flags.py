"""The one flag scheme (issue 13) through the real executable: ``--mavlink`` for a MAVLink
endpoint, ``--save`` for the one file written, ``--spawn`` / ``--viewer [URL]`` for rerun; the
old spellings still work for a release, each with one warning line, and are hidden from
``--help``; every subcommand's ``--help`` has examples and says what ``--json`` does; angles
take a unit (``150deg``); ``--list`` names ``random_SEED``."""

from __future__ import annotations

import json
import math
import re

import pytest

from pairadvisor.cli import build_parser
from pairadvisor.cli.flags import JSON_HELP

from rig import ANY_PORT, ROOT, cli

AIRFRAMES = str(ROOT / "examples" / "airframes.toml")
#: ``subcommand -> (new spellings, old spellings)`` as the scheme decides (issue 13).
SCHEME = {
    "demo": (["--save", "--spawn", "--viewer"], ["--connect"]),
    "sim": (["--mavlink"], ["--out"]),
    "run": (["--mavlink", "--save", "--spawn", "--viewer"], ["--connect", "--rerun-connect"]),
    "replay": (["--save"], ["--out"]),
    "diagram": (["--save"], ["--out"]),
}
MINE = ("demo", "sim", "run", "replay", "diagram", "solve", "dispersal", "triple", "advise")


def _warned(stderr: str, old: str, new: str) -> None:
    lines = [x for x in stderr.splitlines() if "deprecated" in x]
    assert lines == [f"pairadvisor: {old} is deprecated, use {new}"], stderr


@pytest.mark.parametrize("command", sorted(SCHEME))
def test_help_shows_only_the_new_spellings(command):
    p = cli(command, "--help")
    assert p.returncode == 0, p.stderr
    new, old = SCHEME[command]
    for flag in new:
        assert re.search(rf"^\s+{re.escape(flag)}\b", p.stdout, re.M), (flag, p.stdout)
    for flag in old:
        assert not re.search(rf"(^|\s){re.escape(flag)}\b", p.stdout), (flag, p.stdout)


@pytest.mark.parametrize("command", MINE)
def test_every_help_has_examples_and_says_what_json_does(command):
    p = cli(command, "--help")
    assert p.returncode == 0, p.stderr
    assert "examples:\n  pairadvisor " + command in p.stdout, p.stdout
    if "--json" in p.stdout:
        flat = " ".join(p.stdout.split())
        assert (JSON_HELP in flat) or ("print one JSON object on stdout" in flat), p.stdout
        assert "anything else (progress, warnings) goes to stderr" in flat


def test_run_connect_still_works_and_warns(tmp_path):
    p = cli("run", "--airframes", AIRFRAMES, "--connect", ANY_PORT, "--duration", "1",
            "--quiet", cwd=tmp_path, timeout=60)  # fmt: skip
    assert p.returncode == 3, p.stderr  # it ran, and received nothing (nobody sends)
    assert "listening on udpin:127.0.0.1:" in p.stderr
    _warned(p.stderr, "--connect", "--mavlink")
    p = cli("run", "--airframes", AIRFRAMES, "--mavlink", ANY_PORT, "--duration", "1",
            "--quiet", cwd=tmp_path, timeout=60)  # fmt: skip
    assert p.returncode == 3 and "deprecated" not in p.stderr, p.stderr
    p = cli("run", "--airframes", AIRFRAMES, cwd=tmp_path, timeout=60)
    assert p.returncode == 2 and "give --mavlink ENDPOINT" in p.stderr, p.stderr


@pytest.mark.parametrize("flag", ["--out", "--mavlink"])
def test_sim_endpoint_flag(flag):
    p = cli("sim", "--scenario", "head_on", flag, "udpout:127.0.0.1:9", "--duration", "0.2",
            "--json", timeout=60)  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["scenario"] == "head_on"
    if flag == "--out":
        _warned(p.stderr, "--out", "--mavlink")
    else:
        assert "deprecated" not in p.stderr


@pytest.mark.parametrize("flag", ["--out", "--save"])
def test_diagram_file_flag(flag, tmp_path):
    rrd = tmp_path / "d.rrd"
    p = cli("diagram", "--theta", "5pi/6", "--omega", "4", "--n", "11", flag, str(rrd))
    assert p.returncode == 0, p.stderr
    assert rrd.stat().st_size > 1000 and str(rrd) in p.stdout
    if flag == "--out":
        _warned(p.stderr, "--out", "--save")
    else:
        assert "deprecated" not in p.stderr


def test_replay_out_is_save(tmp_path):
    """``replay --out`` stores where ``--save`` does: the same check, named by the new flag."""
    tlog = tmp_path / "x.tlog"
    tlog.write_bytes(b"")
    (tmp_path / "dir").mkdir()
    p = cli("replay", str(tlog), "--out", str(tmp_path / "dir"))
    assert p.returncode == 2
    _warned(p.stderr, "--out", "--save")
    assert f"--save {tmp_path / 'dir'}: is a directory" in p.stderr


@pytest.mark.parametrize(
    ("argv", "old", "new", "dest", "value"),
    [
        (["demo", "--connect"], "--connect", "--viewer", "rerun_connect", ""),
        (["demo", "--connect", "rerun+http://h:9876/proxy"], "--connect", "--viewer",
         "rerun_connect", "rerun+http://h:9876/proxy"),
        (["run", "--airframes", "a", "--rerun-connect"], "--rerun-connect", "--viewer",
         "rerun_connect", ""),
        (["run", "--airframes", "a", "--connect", "udpin:h:1", "--connect", "udpin:h:2"],
         "--connect", "--mavlink", "mavlink", ["udpin:h:1", "udpin:h:2"]),
        (["replay", "x.tlog", "--out", "r.rrd"], "--out", "--save", "save", "r.rrd"),
        (["diagram", "--theta", "1", "--omega", "1", "--out", "d.rrd"], "--out", "--save",
         "save", "d.rrd"),
        (["sim", "--out", "udpout:h:1"], "--out", "--mavlink", "mavlink", ["udpout:h:1"]),
    ],
)  # fmt: skip
def test_each_old_spelling_stores_like_the_new(capsys, argv, old, new, dest, value):
    args = build_parser().parse_args(argv)
    assert getattr(args, dest) == value
    err = capsys.readouterr().err
    assert err.count(f"pairadvisor: {old} is deprecated, use {new}\n") == argv.count(old)


def test_viewer_new_spelling(capsys):
    args = build_parser().parse_args(["demo", "--viewer"])
    assert args.rerun_connect == "" and capsys.readouterr().err == ""
    assert build_parser().parse_args(["demo"]).rerun_connect is None


# --- angles --------------------------------------------------------------------------------


def _solve(theta: str) -> tuple[dict, str]:
    p = cli("solve", "--x", "-0.3", "--y", "1.1", "--theta", theta, "--omega", "4", "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), p.stderr


def test_angles_take_a_unit():
    """``150deg`` is 5π/6 to the last bit (150·π/180 rounds to the same double), ``2.6rad`` is
    2.6, ``-30deg`` is not taken for an option (argparse's own rule: "expected one
    argument")."""
    ref, _ = _solve("5pi/6")
    deg, err = _solve("150deg")
    assert deg == ref and err == ""
    assert deg["state"]["theta"] == 5 * math.pi / 6
    rad, _ = _solve("2.6rad")
    assert rad["state"]["theta"] == 2.6
    p = cli("dispersal", "--curve", "rr-ll", "--theta", "-30deg", "--omega", "4", "--miss", "1")
    assert "expected one argument" not in p.stderr and "--theta" not in p.stderr, p.stderr
    args = build_parser().parse_args(["triple", "--theta", "-30deg", "--omega", "2"])
    assert args.theta == pytest.approx(-math.pi / 6, abs=1e-15)
    args = build_parser().parse_args(["diagram", "--theta", "120°", "--omega", "2"])
    assert args.theta == pytest.approx(2 * math.pi / 3, abs=1e-15)


def test_a_bare_number_beyond_2pi_is_warned_and_read_as_radians():
    d, err = _solve("150")
    assert d["state"]["theta"] == 150.0
    assert err.strip().splitlines() == [
        "pairadvisor: --theta 150 is read as radians (150 rad = 8594°): did you mean 150deg?"
    ]
    _, err = _solve("3")  # inside [-2π, 2π]: surely radians, nothing said
    assert err == ""


def test_not_an_angle_is_one_line():
    p = cli("solve", "--x", "0", "--y", "2", "--theta", "150grad", "--omega", "1")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "--theta" in p.stderr and "Traceback" not in p.stderr


# --- --list --------------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["demo", "sim"])
def test_list_names_random_seed(command):
    p = cli(command, "--list")
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "head_on"
    assert lines[-2] == "random_SEED   a seeded random encounter, e.g. random_7"
    assert lines[-1].startswith("random3d_SEED ")
