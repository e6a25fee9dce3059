"""The pairadvisor command as a user runs it: the installed console script, in a subprocess."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import threading

import pytest

from advisor import dispersal_point, solve, triple_point

from rig import EXE
from rig import cli as run


def test_console_script_is_installed():
    assert EXE.exists(), "pip install -e . should have created the pairadvisor script"


def test_solve_json_contract():
    p = run("solve", "--x", "-0.5", "--y", "1.2", "--theta", "2.0", "--omega", "1.5", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    s = solve(-0.5, 1.2, 2.0, 1.5)
    assert d["strategy"] == s.strategy.value and d["miss"] == s.miss and d["time"] == s.time
    assert d["tie_break"] is False
    assert set(d["candidates"]) == {"RR", "LL", "RL", "LR"}
    assert d["candidates"]["RL"] == {
        "miss": s.candidates["RL"].miss,
        "time": s.candidates["RL"].time,
        "switch": None,
        "fragile": False,
    }
    assert d["switch"] is None and d["state"]["speed_ratio"] == 1.0
    assert d["candidates"]["RL"]["time"] == pytest.approx(0.8, abs=1e-12)  # θ0/(1 + ω)


def test_solve_at_a_speed_ratio_reports_the_switch():
    """ν = 0.8 at a crossing where the slower vehicle's switch to straight flight wins (the
    brute force of tests/test_speed_ratio.py finds the same miss): JSON and table say so."""
    args = ("--x", "-0.1228", "--y", "1.8196", "--theta", "1.7149", "--omega", "3.7309")
    p = run("solve", *args, "--speed-ratio", "0.8", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    s = solve(-0.1228, 1.8196, 1.7149, 3.7309, speed_ratio=0.8)
    assert s.switch is not None
    assert d["switch"] == {"vehicle": 2, "time": s.switch.time} and d["miss"] == s.miss
    assert d["candidates"][s.strategy.value]["switch"] == d["switch"]
    p = run("solve", *args, "--speed-ratio", "0.8")
    assert "switch    vehicle 2 (the slower) flies straight" in p.stdout
    p = run("solve", *args, "--speed-ratio", "5")
    assert p.returncode == 2 and "outside [0.25, 4]" in p.stderr


def test_batch_speed_ratio_column(tmp_path):
    f = tmp_path / "s.csv"
    f.write_text(
        "x,y,theta,omega,speed_ratio\n-0.1228,1.8196,1.7149,3.7309,0.8\n-0.5,1.2,2.0,1.5,1\n"
    )
    p = run("solve", "--batch", str(f), "--json")
    assert p.returncode == 0, p.stderr
    rows = [json.loads(line) for line in p.stdout.splitlines()]
    assert rows[0]["miss"] == solve(-0.1228, 1.8196, 1.7149, 3.7309, speed_ratio=0.8).miss
    assert rows[0]["switch"]["vehicle"] == 2
    assert rows[1]["miss"] == solve(-0.5, 1.2, 2.0, 1.5).miss and rows[1]["switch"] is None


def test_solve_table_and_pi_angles():
    p = run("solve", "--x", "-0.3", "--y", "1.1", "--theta", "5pi/6", "--omega", "4")
    assert p.returncode == 0, p.stderr
    s = solve(-0.3, 1.1, 5 * math.pi / 6, 4.0)
    assert f"optimal   {s.strategy.value}" in p.stdout
    assert "<- chosen" in p.stdout


def test_tie_break_from_the_command_line():
    q = dispersal_point("rr-ll", 5 * math.pi / 6, 4.0, 0.6)
    p = run(
        "solve", "--x", repr(q.x), "--y", repr(q.y), "--theta", "5pi/6", "--omega", "4", "--json"
    )
    d = json.loads(p.stdout)
    assert d["tie_break"] is True and d["strategy"] == "RR"


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["solve", "--x", "0.1", "--y", "1", "--theta", "2", "--omega", "0"], "omega"),
        (["solve", "--x", "nan", "--y", "1", "--theta", "2", "--omega", "1"], "finite"),
        (["solve", "--x", "0", "--y", "0", "--theta", "2", "--omega", "1"], "r = 0"),
        (["solve", "--x", "1", "--y", "-1", "--theta", "0.5", "--omega", "1"], "diverging"),
        (["solve", "--x", "abc", "--y", "1", "--theta", "2", "--omega", "1"], "not a number"),
        (["solve", "--x", "1"], "missing"),
        (["dispersal", "--curve", "xx-yy", "--theta", "2", "--omega", "1"], "unknown curve"),
        (["dispersal", "--curve", "rr-ll", "--theta", "2", "--omega", "1", "--miss", "9"], "holds"),
        (["triple", "--theta", "0", "--omega", "1"], "equal headings"),
        (["triple", "--theta", "pi", "--omega", "2"], "triple point"),
        (["nonsense"], "invalid choice"),
    ],
)
def test_bad_input_exits_nonzero_with_one_line(args, fragment):
    p = run(*args)
    assert p.returncode != 0
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("pairadvisor") and fragment in lines[0]
    assert p.stdout == ""


def test_dispersal_point_and_curve_json():
    p = run(
        "dispersal",
        "--curve",
        "rr-ll",
        "--theta",
        "5pi/6",
        "--omega",
        "4",
        "--miss",
        "0.6",
        "--json",
    )
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    q = dispersal_point("rr-ll", 5 * math.pi / 6, 4.0, 0.6)
    assert d["curve"] == "rr-ll" and d["miss"] == 0.6
    assert d["x"] == q.x and d["y"] == q.y
    assert d["times"] == {"RR": q.times["RR"], "LL": q.times["LL"]}
    p = run(
        "dispersal",
        "--curve",
        "rl-rr",
        "--theta",
        "2.0",
        "--omega",
        "0.5",
        "--points",
        "30",
        "--json",
    )
    d = json.loads(p.stdout)
    assert d["curve"] == "rl-rr" and len(d["points"]) == 30
    assert set(d["points"][0]) >= {"curve", "miss", "x", "y", "times"}
    assert set(d["points"][0]["times"]) == {"RR", "RL"}


def test_triple_json():
    p = run("triple", "--theta", "2pi/3", "--omega", "1", "--json")
    d = json.loads(p.stdout)
    tp = triple_point(2 * math.pi / 3, 1.0)
    assert d["x"] == tp.x and d["y"] == tp.y and d["miss"] == tp.miss
    assert set(d["times"]) == {"RR", "LL", "RL"}
    p = run("triple", "--theta", "2pi/3", "--omega", "1")
    assert "0.683013" in p.stdout


def test_batch_csv_rows_in_order_with_errors(tmp_path):
    f = tmp_path / "states.csv"
    f.write_text(
        "theta,omega,x,y\n"  # columns in any order
        "2.0,1.5,-0.5,1.2\n"
        "2.0,0,-0.5,1.2\n"
        "2.0,1.5,abc,1.2\n"
        "0.5,1,1,-1\n"
        "2.6,4,-0.3,1.1\n"
    )
    p = run("solve", "--batch", str(f), "--json")
    lines = [json.loads(s) for s in p.stdout.splitlines()]
    assert len(lines) == 5
    assert lines[0]["strategy"] == solve(-0.5, 1.2, 2.0, 1.5).strategy.value
    assert lines[4]["miss"] == solve(-0.3, 1.1, 2.6, 4.0).miss
    assert "omega" in lines[1]["error"]
    assert "cannot read 'abc'" in lines[2]["error"] and "line 4" in lines[2]["error"]
    assert "diverging" in lines[3]["error"]
    assert p.returncode != 0
    assert len(p.stderr.strip().splitlines()) == 1 and "3 of 5 rows" in p.stderr


def test_batch_streams():
    """The first results come out before the input ends: the batch is not held in memory."""
    proc = subprocess.Popen(
        [str(EXE), "solve", "--batch", "-", "--json"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    row = "-0.5,1.2,2.0,1.5\n"
    proc.stdin.write("x,y,theta,omega\n" + row * 5000)  # more than one chunk
    proc.stdin.flush()
    got: list[str] = []
    reader = threading.Thread(target=lambda: got.append(proc.stdout.readline()))
    reader.start()
    reader.join(timeout=60)
    assert got and json.loads(got[0])["strategy"] == "LL", "no output before end of input"
    proc.stdin.write(row * 10)
    proc.stdin.close()
    rest = proc.stdout.read().splitlines()
    assert proc.wait(timeout=60) == 0
    assert 1 + len(rest) == 5010


def _peak_rss_mib(rows: int, tmp_path) -> float:
    """Peak RSS of one ``solve --batch`` run over ``rows`` rows, read from /proc after exit."""
    import os

    f = tmp_path / f"in{rows}.csv"
    with f.open("w") as fh:
        fh.write("x,y,theta,omega\n")
        fh.writelines("-0.5,1.2,2.0,1.5\n" for _ in range(rows))
    proc = subprocess.Popen(
        [str(EXE), "solve", "--batch", str(f), "--json"], stdout=subprocess.PIPE, text=True
    )
    count = sum(1 for _ in proc.stdout)
    _, status, usage = os.wait4(proc.pid, 0)
    assert status == 0 and count == rows
    return usage.ru_maxrss / 1024


@pytest.mark.slow
def test_batch_of_a_million_rows_in_bounded_memory(tmp_path):
    """A million rows need no more memory than a hundred thousand: nothing grows per row."""
    small = _peak_rss_mib(100_000, tmp_path)
    big = _peak_rss_mib(1_000_000, tmp_path)
    assert big < 1.15 * small + 10, (small, big)


def test_demo_prints_the_papers_figures():
    p = run("demo", "--synthesis")
    assert p.returncode == 0, p.stderr
    assert "Figure 4" in p.stdout and "0.683013" in p.stdout
    assert "synthesis diagram" in p.stdout
    d = json.loads(run("demo", "--synthesis", "--json").stdout)
    rows = d["figures6_7"]["rows"]
    assert [r["chosen"] for r in rows] == [r["paper_rule"] for r in rows]


HEAVY = ("numpy", "numba", "scipy", "pymavlink", "rerun")


def test_building_the_parser_imports_nothing_heavy():
    """``pairadvisor --help`` starts fast: the parser and every subcommand's help are built
    from light modules; the advisor, the link and rerun are imported when a command runs."""
    code = (
        "import sys, pairadvisor.cli as cli\n"
        "p = cli.build_parser()\n"
        "p.format_help()\n"
        "sub = next(a for a in p._actions if a.choices and 'solve' in a.choices)\n"
        "for sp in sub.choices.values():\n"
        "    sp.format_help()\n"
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "", f"imported while building the parser: {p.stdout.strip()}"


def test_help_shows_the_tie_tolerance_solve_uses():
    from advisor import DEFAULT_TIE_TOL

    p = run("solve", "--help")
    assert p.returncode == 0 and f"(default {DEFAULT_TIE_TOL:g})" in " ".join(p.stdout.split())


def test_the_summary_names_a_viewer_that_runs():
    """The summary's "open it with: …" names the rerun viewer beside this Python (a newcomer's
    ``.venv/bin`` is not on PATH: "rerun FILE" was "command not found")."""
    import shutil
    from pathlib import Path

    from pairadvisor.cli.output import viewer_command

    cmd = viewer_command()
    assert Path(cmd).is_file() or shutil.which(cmd), cmd
