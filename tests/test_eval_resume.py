"""``eval --rows FILE --resume``: a long Monte-Carlo in pieces gives the summary of one run
over the same seeds, flies no seed twice, survives a line cut short by a kill, and refuses to
mix rows flown with other settings (``pairadvisor.montecarlo.resume``)."""

from __future__ import annotations

import json
import re

import pytest

from advisor import AdvisorError
from pairadvisor.montecarlo import evaluate
from pairadvisor.montecarlo.encounters import Settings
from pairadvisor.montecarlo.resume import check_compatible, code_record, read_rows
from tests.rig import ROOT, cli

#: What depends on the wall clock or on how the run was cut, not on the encounters.
_WALL = ("encounters_per_min", "wall_s", "resumed")


def _plain(d: dict) -> dict:
    d = dict(d)
    for k in _WALL:
        d.pop(k)
    d["runs"] = [{k: v for k, v in r.items() if k != "cycle_ms_p99"} for r in d["runs"]]
    return d


def _seeds(path) -> list[int]:
    return [json.loads(x)["seed"] for x in path.read_text().splitlines() if '"seed"' in x]


@pytest.fixture(scope="module")
def whole():
    """The summary of seeds 40..43 flown in one run (the reference)."""
    return _plain(evaluate(4, seed=40, faults="2.no_turn").to_dict())


def test_two_pieces_give_the_summary_of_one_run(tmp_path, whole):
    f = tmp_path / "rows.jsonl"
    with f.open("w") as out:
        first = evaluate(2, seed=40, faults="2.no_turn", rows_out=out)
    assert first.n == 2 and _seeds(f) == [40, 41]
    done = read_rows(f)
    check_compatible(done, Settings(faults="2.no_turn"), f)
    assert sorted(done.rows) == [40, 41] and done.untimed == 0 and done.broken == 0
    assert done.wall_s > 0 and done.timed_rows == 2
    with f.open("a") as out:
        second = evaluate(4, seed=40, faults="2.no_turn", rows_out=out, done=done)
    assert _seeds(f) == [40, 41, 42, 43]  # 40 and 41 not flown again
    d = second.to_dict()
    assert d["resumed"] == 2 and d["encounters"] == 4
    assert d["wall_s"] > done.wall_s and d["encounters_per_min"] > 0
    assert _plain(d) == whole


def test_a_line_cut_short_by_a_kill_is_skipped_and_its_seed_flown(tmp_path):
    f = tmp_path / "rows.jsonl"
    with f.open("w") as out:
        evaluate(1, seed=40, faults="2.no_turn", rows_out=out)
    with f.open("a") as out:
        out.write('{"seed": 41, "scenario": "random_4')  # the kill, mid-line
    done = read_rows(f)
    assert sorted(done.rows) == [40] and done.broken == 1
    p = cli(
        "eval", "--n", "2", "--seed", "40", "--faults", "2.no_turn", "--rows", str(f),
        "--resume", "--json", cwd=ROOT, timeout=300,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "1 unreadable lines skipped" in p.stderr
    d = json.loads(p.stdout)
    assert d["resumed"] == 1 and [r["seed"] for r in d["runs"]] == [40, 41]
    assert sorted(read_rows(f).rows) == [40, 41]


def test_rows_of_other_settings_are_refused_in_one_line(tmp_path):
    f = tmp_path / "rows.jsonl"
    with f.open("w") as out:
        evaluate(1, seed=40, faults="2.no_turn", rows_out=out)
    before = f.read_text()
    with pytest.raises(AdvisorError, match=re.escape("faults '2.no_turn' there, None now")):
        check_compatible(read_rows(f), Settings(), f)
    p = cli("eval", "--n", "2", "--seed", "40", "--rows", str(f), "--resume", cwd=ROOT)
    assert p.returncode == 2 and f.read_text() == before
    assert len(p.stderr.strip().splitlines()) == 1 and "other settings" in p.stderr


def test_a_file_with_rows_is_not_overwritten_without_resume(tmp_path):
    f = tmp_path / "rows.jsonl"
    f.write_text(json.dumps({"seed": 40, "faults": None}) + "\n")
    p = cli("eval", "--n", "1", "--seed", "40", "--rows", str(f), cwd=ROOT)
    assert p.returncode == 2 and "already holds 1 encounters" in p.stderr
    assert f.read_text() == json.dumps({"seed": 40, "faults": None}) + "\n"
    p = cli("eval", "--n", "1", "--resume", cwd=ROOT)
    assert p.returncode == 2 and "--resume needs --rows" in p.stderr


def test_old_rows_without_segments_are_checked_by_their_faults():
    # rows of an eval that wrote no segment lines: each row's faults must be what this run
    # gives its seed (sim.encounter_model.draw_faults for --model-faults)
    from sim.encounter_model import draw_faults

    s = next(k for k in range(1000, 2000) if draw_faults(k))
    done = read_rows_from([{"seed": s, "faults": draw_faults(s)}])
    assert done.untimed == 1 and done.wall_s == 0.0
    check_compatible(done, Settings(model_faults=True), "f")
    with pytest.raises(AdvisorError, match=f"random_{s}"):
        check_compatible(done, Settings(), "f")


def test_wall_time_is_the_sum_of_the_pieces_from_start_to_last_clock(tmp_path):
    seg = {"settings": {"faults": None, "model_faults": False, "signed": False}, "n": 9}
    lines = [
        {"segment": {"started_unix": 1000.0, **seg}},
        {"seed": 1, "faults": None},
        {"clock": 1010.5},
        {"seed": 2, "faults": None},
        {"clock": 1012.0},
        {"segment": {"started_unix": 5000.0, **seg}},
        {"seed": 3, "faults": None},
        {"clock": 5003.0},
        {"segment": {"started_unix": 9000.0, **seg}},  # killed before its first batch
    ]
    f = tmp_path / "rows.jsonl"
    f.write_text("".join(json.dumps(x) + "\n" for x in lines))
    done = read_rows(f)
    assert done.wall_s == 12.0 + 3.0 and done.timed_rows == 3 and sorted(done.rows) == [1, 2, 3]


def read_rows_from(objs):
    """``read_rows`` of a file holding ``objs`` (JSON lines), written to a temporary file.

    :param objs: the lines' objects.
    """
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "rows.jsonl"
        p.write_text("".join(json.dumps(o) + "\n" for o in objs))
        return read_rows(p)


def test_rows_flown_by_other_code_are_refused(tmp_path):
    seg = {"settings": {"faults": None, "model_faults": False, "signed": False}, "n": 2}
    f = tmp_path / "rows.jsonl"
    other = {"digest": "0123456789abcdef", "commit": "abc1234"}
    f.write_text(json.dumps({"segment": {"started_unix": 1.0, "code": other, **seg}}) + "\n")
    here = code_record()
    assert len(here["digest"]) == 16 and here["digest"] != other["digest"]
    with pytest.raises(AdvisorError, match="flown by other code \\(commit abc1234"):
        check_compatible(read_rows(f), Settings(), f, here)
    p = cli("eval", "--n", "1", "--seed", "40", "--rows", str(f), "--resume", cwd=ROOT)
    assert p.returncode == 2 and "go on from a checkout of that commit" in p.stderr
    # a piece written before the code was recorded, or by this very code: no objection
    f.write_text(json.dumps({"segment": {"started_unix": 1.0, **seg}}) + "\n")
    check_compatible(read_rows(f), Settings(), f, here)
    f.write_text(json.dumps({"segment": {"started_unix": 1.0, "code": here, **seg}}) + "\n")
    check_compatible(read_rows(f), Settings(), f, here)
