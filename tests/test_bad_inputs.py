"""Every bad input of issue 12 ends in exit status 2 with one line on stderr: no traceback, no
hang, no file left that looks valid. Each case here crashed, hung or answered (exit 0,
"clear") before the fix.

The commands run in-process through ``pairadvisor.cli.main`` (an exception escaping it fails
the test, as a traceback would have), a few as the installed executable (``rig.cli``).
"""

from __future__ import annotations

import copy
import io
import json
import random
import time
import tomllib
from pathlib import Path

import pytest

from advisor.errors import ConfigError
from advisor.formats.airframe_file import parse_config
from advisor.formats.tlog import STAMP, read_tlog
from pairadvisor.cli import main

import scene
from rig import cli

REAL_TLOGS = Path("/work/shared/data/real-tlogs")
FIVE = REAL_TLOGS / "ucs-d2c243c-5vehicles.tlog"


def _noise(seed: int, n: int) -> bytes:
    """``n`` seeded random bytes (binary garbage, not UTF-8)."""
    return random.Random(seed).randbytes(n)


def _pa(capsys, *argv: str) -> tuple[int, str, str]:
    """``pairadvisor ARGV`` in-process: (exit status, stdout, stderr)."""
    out = io.StringIO()
    code = main([str(a) for a in argv], out=out)
    return code, out.getvalue(), capsys.readouterr().err


def _one_line_error(code: int, err: str, fragment: str) -> None:
    lines = err.strip().splitlines()
    assert code == 2, (code, err[:500])
    assert len(lines) == 1 and "Traceback" not in err, err[:2000]
    assert lines[0].startswith("pairadvisor: error: ") and fragment in lines[0], lines[0]


def _snapshot(gap_m: float = 150.0) -> dict:
    from advisor.formats.snapshot_json import vehicle_to_dict

    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 17.0)
    v2 = scene.vehicle(cfg, 2, gap_m, 15.0, 180.0, 16.0)
    return {"time_s": 0.0, "vehicles": [vehicle_to_dict(v.state(0.0)) for v in (v1, v2)]}


@pytest.fixture
def files(tmp_path):
    """A valid airframe file and snapshot (``advise`` on them says ``resolution``)."""
    af = tmp_path / "af.toml"
    af.write_text(scene.CONFIG_TEXT)
    snap = tmp_path / "snap.json"
    snap.write_text(json.dumps(_snapshot()))
    return af, snap


def test_the_valid_pair_is_advised(capsys, files):
    af, snap = files
    code, out, err = _pa(capsys, "advise", snap, "--airframes", af, "--json")
    assert code == 0, err
    assert json.loads(out)["state"] == "resolution"


# --- the airframe file --------------------------------------------------------------------


@pytest.mark.parametrize(
    ("content", "fragment"),
    [
        # tomllib recursed per level: RecursionError, 2,995 lines of stderr
        (("x = " + "[" * 20000 + "]" * 20000).encode(), "nested too deeply"),
        (scene.CONFIG_TEXT.encode("utf-16"), "not UTF-8 text"),
        (b"\x00\xff\xfe garbage \x80\x81", "not UTF-8 text"),
        # a TOML error message quoting a newline stays on one line
        (b'[vehicles]\n1 = "a\n', "not valid TOML"),
    ],
    ids=["nested", "utf16", "binary", "toml-error"],
)
def test_bad_airframe_file(capsys, files, content, fragment):
    af, snap = files
    af.write_bytes(content)
    code, _, err = _pa(capsys, "advise", snap, "--airframes", af)
    _one_line_error(code, err, fragment)


def test_a_400_digit_airframe_number(capsys, files):
    af, snap = files
    text = scene.CONFIG_TEXT.replace("required_miss_m = 50.0", "required_miss_m = 1" + "0" * 399)
    assert text != scene.CONFIG_TEXT
    af.write_text(text)
    code, _, err = _pa(capsys, "advise", snap, "--airframes", af)
    _one_line_error(code, err, "required_miss_m must be in [1, 100000], got 400 digits")


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero here")
@pytest.mark.parametrize("which", ["airframes", "snapshot"])
def test_an_endless_file_is_refused_unread(files, which):
    """``/dev/zero`` as the airframe file or the snapshot was read until killed."""
    af, snap = files
    args = (
        ("/dev/zero", "--airframes", str(af))
        if which == "snapshot"
        else (str(snap), "--airframes", "/dev/zero")
    )
    p = cli("advise", *args, timeout=30)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "larger than 1048576 bytes" in lines[0]


def _with_vehicles(table: str) -> dict:
    text = scene.CONFIG_TEXT.rsplit("\n[vehicles]", 1)[0] + "\n" + table
    return tomllib.loads(text)


@pytest.mark.parametrize(
    ("table", "fragment"),
    [
        ('[vehicles]\n1 = "trainer"\n01 = "surveyor"\n', "are both system id 1"),
        ('[vehicles]\n01 = "trainer"\n2 = "surveyor"\n', "without leading zeros"),
        ('[vehicles]\n1 = "trainer"\n250 = "surveyor"\n', "the advisor's own"),
        ('[vehicles]\n1 = "trainer"\n0 = "surveyor"\n', "outside 1..255"),
        ('[vehicles]\n1 = "trainer"\n256 = "surveyor"\n', "outside 1..255"),
        ('[vehicles]\n1 = "trainer"\n1000000000000000000000000000000 = "surveyor"\n', "outside"),
        ('[vehicles]\n1 = "trainer"\n" 2" = "surveyor"\n', "not a MAVLink system id"),
        ('[vehicles]\n1 = "trainer"\n"1_0" = "surveyor"\n', "not a MAVLink system id"),
        ('[vehicles]\n1 = "trainer"\n"+2" = "surveyor"\n', "not a MAVLink system id"),
        ('[vehicles]\n1 = "trainer"\n-2 = "surveyor"\n', "not a MAVLink system id"),
    ],
)
def test_bad_system_ids_are_refused(table, fragment):
    with pytest.raises(ConfigError, match="vehicles") as e:
        parse_config(_with_vehicles(table), "af.toml")
    assert fragment in str(e.value)


def test_the_advisor_sysid_is_the_links():
    from advisor.physical.airframes import ADVISOR_SYSID
    from link.pair import OWN_SYSID

    assert ADVISOR_SYSID == OWN_SYSID == 250


def test_a_link_table_is_allowed():
    """Another part of issue 12 reads ``[link]`` (the signing key): not an unknown table."""
    data = _with_vehicles('[vehicles]\n1 = "trainer"\n2 = "surveyor"\n')
    data["link"] = {}
    assert parse_config(data, "af.toml").vehicles == {1: "trainer", 2: "surveyor"}


# --- the snapshot -------------------------------------------------------------------------


def _digits(n: int) -> int:
    return int("1" + "0" * (n - 1))


def _set(i: int, **kw):
    def mutate(s: dict) -> dict:
        s = copy.deepcopy(s)
        s["vehicles"][i].update(kw)
        return s

    return mutate


@pytest.mark.parametrize(
    ("raw", "fragment"),
    [
        (_noise(12, 4096), "not UTF-8 text"),
        (b"[" * 100000 + b"]" * 100000, "nested too deeply"),
        (b'{"time_s": ' + b"9" * 5000 + b', "vehicles": []}', "not valid JSON"),
    ],
    ids=["binary", "nested", "5000-digit"],
)
def test_unreadable_snapshot(capsys, files, raw, fragment):
    af, snap = files
    snap.write_bytes(raw)
    code, _, err = _pa(capsys, "advise", snap, "--airframes", af)
    _one_line_error(code, err, fragment)


@pytest.mark.parametrize(
    ("mutate", "fragment"),
    [
        (_set(0, lat_deg=_digits(400)), "lat_deg is too large (400 digits)"),
        (_set(1, alt_m=-_digits(400)), "alt_m is too large (400 digits)"),
        (_set(0, sysid=_digits(400)), "sysid of 400 digits is outside 1..255"),
        (_set(0, time_s=1e6), "s after the snapshot's time_s 0 (a state from the future)"),
        (_set(1, time_s=1.5), "a state from the future"),
        (_set(0, vd_mps=1e300), "vertical speed 1e+300 m/s is not plausible"),
        (_set(1, vd_mps=-500.0), "vertical speed -500 m/s is not plausible"),
    ],
    ids=["lat-400", "alt-400", "sysid-400", "future-1e6", "future-1.5", "vd-1e300", "vd-500"],
)
def test_implausible_snapshot_numbers(capsys, files, mutate, fragment):
    af, snap = files
    snap.write_text(json.dumps(mutate(_snapshot())))
    code, out, err = _pa(capsys, "advise", snap, "--airframes", af)
    _one_line_error(code, err, fragment)
    assert out == ""


def test_a_state_a_little_ahead_is_clock_skew_not_an_error(capsys, files):
    af, snap = files
    snap.write_text(json.dumps(_set(1, time_s=0.5)(_snapshot())))
    code, _, err = _pa(capsys, "advise", snap, "--airframes", af)
    assert code == 0, err


@pytest.mark.parametrize(
    ("north_m", "east_m", "course_deg", "up_m"),
    [(2.5, 0.0, 0.0, 0.0), (0.0, 2.5, 90.0, 0.0), (0.0, 2.0, 180.0, 3.0), (0.0, 0.0, 0.0, 0.0)],
    ids=["2.5m-behind", "2.5m-diverging", "2m-3m-below", "same-point"],
)
def test_overlapping_vehicles_are_refused_never_clear(
    capsys, files, north_m, east_m, course_deg, up_m
):
    """Two vehicles closer than their size (``COLLISION_RANGE_M``, 5 m) are colliding or
    the data is wrong: refused in one line (before: exit 0 with an advisory)."""
    from advisor.formats.snapshot_json import vehicle_to_dict

    af, snap = files
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 17.0)
    v2 = scene.vehicle(cfg, 2, north_m, east_m, course_deg, 17.0, alt=500.0 + up_m)
    s = {"time_s": 0.0, "vehicles": [vehicle_to_dict(v.state(0.0)) for v in (v1, v2)]}
    snap.write_text(json.dumps(s))
    code, out, err = _pa(capsys, "advise", snap, "--airframes", af)
    _one_line_error(code, err, "already in collision")
    assert "clear" not in out


def test_vehicles_stacked_beyond_their_size_are_advised(capsys, files):
    """Above the overlap: 2.5 m apart horizontally but 6 m vertically is not a collision."""
    from advisor.formats.snapshot_json import vehicle_to_dict

    af, snap = files
    cfg = scene.config()
    v1 = scene.vehicle(cfg, 1, 0.0, 0.0, 0.0, 17.0)
    v2 = scene.vehicle(cfg, 2, 0.0, 2.5, 90.0, 17.0, alt=506.0)
    s = {"time_s": 0.0, "vehicles": [vehicle_to_dict(v.state(0.0)) for v in (v1, v2)]}
    snap.write_text(json.dumps(s))
    code, _, err = _pa(capsys, "advise", snap, "--airframes", af)
    assert code == 0, err


def test_a_reference_that_is_neither_vehicle(capsys, files):
    """``--reference 999`` silently took vehicle 2 as the reference."""
    af, snap = files
    code, _, err = _pa(capsys, "advise", snap, "--airframes", af, "--reference", "999")
    _one_line_error(code, err, "--reference 999: the snapshot's vehicles are 1 and 2")


# --- the batch CSV ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("raw", "fragment"),
    [
        (_noise(3, 3000), "not UTF-8 text"),
        ("x,y,theta,omega\n1,5,3,1\n1,5,3\u00e9,1\n".encode("latin-1"), "not UTF-8 text"),
        (b"x,y,theta,omega\n1,5,3," + b"1" * 200_000 + b"\n", "field larger than field limit"),
    ],
    ids=["binary", "latin-1", "200kB-field"],
)
def test_bad_batch_csv(capsys, tmp_path, raw, fragment):
    f = tmp_path / "batch.csv"
    f.write_bytes(raw)
    code, _, err = _pa(capsys, "solve", "--batch", f, "--json")
    _one_line_error(code, err, fragment)


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero here")
def test_an_endless_batch_csv_is_refused():
    """``solve --batch /dev/zero`` read one endless line into memory until killed."""
    p = cli("solve", "--batch", "/dev/zero", "--json", timeout=60)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1, p.stderr[-2000:]
    assert "a line longer than 1048576 characters" in lines[0]


# --- paths --------------------------------------------------------------------------------


def test_a_directory_given_as_a_tlog(capsys, tmp_path):
    code, _, err = _pa(capsys, "replay", tmp_path, "--save", tmp_path / "r.rrd")
    _one_line_error(code, err, "not a file")


def test_a_directory_given_as_out(capsys, tmp_path):
    tlog = tmp_path / "x.tlog"
    tlog.write_bytes(b"")
    (tmp_path / "out").mkdir()
    code, _, err = _pa(capsys, "replay", tlog, "--save", tmp_path / "out")
    _one_line_error(code, err, "is a directory, expected a file name")


def test_out_under_a_regular_file(capsys, tmp_path):
    tlog = tmp_path / "x.tlog"
    tlog.write_bytes(b"")
    code, _, err = _pa(capsys, "replay", tlog, "--save", tlog / "sub" / "r.rrd")
    _one_line_error(code, err, "is a file, not a directory")


@pytest.mark.parametrize("where", ["under-a-file", "a-directory"])
def test_save_is_checked_before_anything_runs(tmp_path, where):
    """``demo --save`` under a regular file raised FileExistsError (a traceback), given a
    directory a RuntimeError from rerun; now either is refused at once, nothing written."""
    plain = tmp_path / "plain"
    plain.write_text("not a directory")
    save = plain / "x.rrd" if where == "under-a-file" else tmp_path
    before = sorted(tmp_path.rglob("*"))
    t0 = time.monotonic()
    p = cli("demo", "--fast", "--save", str(save), cwd=tmp_path, timeout=60)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and "Traceback" not in p.stderr, p.stderr[-2000:]
    assert "--save" in lines[0] and time.monotonic() - t0 < 10.0
    assert sorted(tmp_path.rglob("*")) == before  # no logs/, no recording


# --- a damaged tlog -----------------------------------------------------------------------


def test_isolated_stamp_outliers_are_dropped_runs_are_kept():
    from advisor.formats.tlog import TlogRecord, drop_misstamped

    t = [100.0, 100.1, 5000.0, 100.3, 100.4, 40.0, 41.0, 42.0, 100.8, 100.9, 3e6, 9e5, 101.2]
    t += [101.3, 7.0, 0.0]
    recs = [TlogRecord(x, b"") for x in t]
    dropped = []
    kept = [r.time_s for r in drop_misstamped(iter(recs), dropped.append)]
    # 5000 is alone among neighbours 100.1 and 100.3, and so are 3e6 and 9e5 side by side;
    # the run 40-42 (as MAVProxy reorders) stays; the last two have no context and stay
    assert [r.time_s for r in dropped] == [5000.0, 3e6, 9e5]
    assert kept == [
        100.0,
        100.1,
        100.3,
        100.4,
        40.0,
        41.0,
        42.0,
        100.8,
        100.9,
        101.2,
        101.3,
        7.0,
        0.0,
    ]
    sparse = [TlogRecord(10.0 * k, b"") for k in range(6)]  # one record every 10 s
    assert list(drop_misstamped(iter(sparse))) == sparse


def _damaged_stamps(records, seed: int, fraction: float = 0.01):
    """``records`` with one bit of the stamp flipped in ``fraction`` of them (seeded): bits 22
    to 32, 4 s to 2.4 h (the packets, under their CRC, are untouched and still decode)."""
    r = random.Random(seed)
    out = list(records)
    for i in r.sample(range(len(out)), int(len(out) * fraction)):
        us = round(out[i][0] * 1e6) ^ (1 << r.randrange(22, 33))
        out[i] = (us * 1e-6, out[i][1])
    return out


def _write(path: Path, records) -> None:
    path.write_bytes(b"".join(STAMP.pack(round(t * 1e6)) + bytes(p) for t, p in records))


@pytest.mark.skipif(not FIVE.exists(), reason=f"the real logs are absent ({FIVE})")
def test_a_corrupted_real_tlog_replays_in_bounded_time(tmp_path):
    """1 % of a real log's bytes damaged (seeded), and separately 1 % of its records with a
    flipped stamp bit: the replay ends, in bounded time, with the cycles of the clean log
    (within 5 %); before, each damaged stamp made the replay cycle every 0.1 s through the
    time it invented (this slice: 458 clean cycles, 702 with damaged stamps; a longer log
    whose damaged stamps fill hours cycled for hours)."""
    from pairadvisor.replay import replay

    recs = read_tlog(FIVE.read_bytes())[:6000]  # 45.7 s of five vehicles
    clean = tmp_path / "clean.tlog"
    _write(clean, recs)
    stamps = tmp_path / "stamps.tlog"
    _write(stamps, _damaged_stamps(recs, seed=1))
    data = bytearray(clean.read_bytes())
    r = random.Random(7)
    for i in r.sample(range(len(data)), len(data) // 100):
        data[i] = r.randrange(256)
    bytes_ = tmp_path / "bytes.tlog"
    bytes_.write_bytes(bytes(data))
    base = replay(clean, config=None, out=tmp_path / "c.rrd").cycles
    for damaged in (stamps, bytes_):
        t0 = time.monotonic()
        got = replay(damaged, config=None, out=tmp_path / "d.rrd")
        assert time.monotonic() - t0 < 20.0
        assert abs(got.cycles - base) <= 0.05 * base, (damaged.name, got.cycles, base)


def test_a_one_sided_first_engagement_is_summarised():
    """The replay of a damaged lockstep log (1 % of its bits flipped, seed 6) first engaged
    one-sided (vehicle 1's data stale: "V2 L alone", no strategy): the summary raised
    AttributeError on ``strategy.value``. It now names the one-sided plan."""
    from advisor.physical.advisory import Advisory, AlertState
    from advisor.physical.alone import Alone
    from pairadvisor.recorder import LinkStats
    from pairadvisor.replay_pairs import Cycle, PairRun

    run = PairRun((1, 2), scene.config())
    alone = Alone(2, 1, -1, 97.0, 12.0, {-1: (97.0, 12.0)})
    adv = Advisory(10.0, AlertState.RESOLUTION, events=("engage", "one_sided"), alone=alone)
    run.cycles.append(Cycle(10.0, 1010.0, adv, [], LinkStats()))
    report = run.report(1000.0)
    assert report["strategy"] == "V2 L alone" and report["engage_s"] == 10.0


@pytest.fixture
def full_disk(tmp_path):
    """A 256 KiB tmpfs (as root; skipped where it cannot be mounted)."""
    import os
    import subprocess

    mnt = tmp_path / "full"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    p = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=256k", "tmpfs", str(mnt)], capture_output=True
    )
    if p.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs: {p.stderr.decode().strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


@pytest.mark.skipif(not FIVE.exists(), reason=f"the real logs are absent ({FIVE})")
def test_a_full_disk_leaves_no_partial_recording(tmp_path, full_disk):
    """``replay --save`` on a full disk raised rerun's RuntimeError (a traceback) and left a
    valid-looking recording of the first 256 KiB; now exit 2 with the reason, nothing left."""
    tlog = tmp_path / "slice.tlog"
    _write(tlog, read_tlog(FIVE.read_bytes())[:6000])
    out = full_disk / "r.rrd"
    p = cli("replay", str(tlog), "--save", str(out), timeout=120)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr[-3000:]
    ours = [x for x in p.stderr.splitlines() if x.startswith("pairadvisor: error: ")]
    assert len(ours) == 1 and "cannot write the recording" in ours[0], p.stderr[-3000:]
    assert list(full_disk.iterdir()) == []
