"""A long ``eval`` in pieces: ``--rows FILE`` keeps every encounter's row as it finishes, and
``--rows FILE --resume`` goes on from what FILE holds, flying only the seeds it lacks. A run of
10⁵ encounters takes hours on one machine; a stopped run (Ctrl-C, a machine shut down, a
session's end) loses at most the batches in flight, and the summary of the pieces is that of
one run over the same seeds (rows are merged by seed, ``summary``).

The file is JSON lines. Besides the rows (``encounters.row``: each has a ``seed``) it holds,
written by ``eval`` itself:

- ``{"segment": {"started_unix": T, "settings": {...}, "code": {...}, "first_seed": S,
  "n": N}}`` at the start of each piece: the settings it flew with (``settings_record``) and
  the code (``code_record``: a digest of the source, and its git commit where known), so that
  a run is not finished by other code than began it;
- ``{"clock": T}`` after each batch of rows: the wall clock (unix s) then, so that the
  pieces' wall time is known even for one that was killed (from its start to its last clock).

A line that is not JSON (the last one, cut short by a kill) is skipped and counted. Rows
written before any segment line (by an ``eval --rows`` that predates these lines) are kept and
counted as ``untimed``: their wall time is unknown.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

from advisor import AdvisorError

from .encounters import Settings, faults_of, scenario_name


def settings_record(settings: Settings) -> dict:
    """What a piece's segment line says of ``settings``: the faults, whether each seed's own
    are drawn, whether frames are signed, whether altitudes are offset, whether the advisor
    engages robustly (``robust_engagement``); not the transport
    (``udp``: both paths give the same rows, ``tests/test_eval_inprocess.py``).

    :param settings: the run's settings.
    """
    return {
        "faults": settings.faults,
        "model_faults": settings.model_faults,
        "signed": settings.signing is not None,
        "altitudes": settings.altitudes,
        "robust_engagement": settings.robust_engagement,
    }


#: The source that decides how an encounter flies: these packages' Python and data files.
_SOURCE = ("advisor", "link", "sim", "pairadvisor")
_ROOT = Path(__file__).resolve().parents[2]


def code_record() -> dict:
    """The code this process flies encounters with: ``digest``, the first 16 hex digits of a
    SHA-256 over every ``.py`` and ``.toml`` file of ``advisor``, ``link``, ``sim`` and
    ``pairadvisor`` (paths and contents, sorted), and ``commit``, the checkout's git commit
    (``-dirty`` with uncommitted changes; None outside a git checkout)."""
    h = hashlib.sha256()
    for pkg in _SOURCE:
        files = [*(_ROOT / pkg).rglob("*.py"), *(_ROOT / pkg).rglob("*.toml")]
        for f in sorted(files):
            h.update(str(f.relative_to(_ROOT)).encode())
            h.update(f.read_bytes())
    try:
        commit = subprocess.run(
            ["git", "-C", str(_ROOT), "describe", "--always", "--dirty"],
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return {"digest": h.hexdigest()[:16], "commit": commit or None}


#: What a segment line written before a setting existed meant by its absence.
_BEFORE = {"altitudes": False, "robust_engagement": False}


@dataclass
class Segment:
    """One piece of a run: started at ``started_unix`` (s) with ``settings``
    (``settings_record``), its last clock ``last_unix`` (s; None: no batch finished), and the
    ``rows`` it wrote."""

    started_unix: float
    settings: dict
    last_unix: float | None = None
    rows: int = 0
    code: dict | None = None  # ``code_record`` (None: written before it was recorded)

    @property
    def wall_s(self) -> float:
        """Its wall time, s: from its start to its last clock (0 without one)."""
        return 0.0 if self.last_unix is None else max(0.0, self.last_unix - self.started_unix)


@dataclass
class RowsFile:
    """What a rows file holds: the ``rows`` by seed (the last row of a seed wins), its
    ``segments``, how many rows came before any segment (``untimed``) and how many lines were
    not JSON (``broken``)."""

    rows: dict[int, dict] = field(default_factory=dict)
    segments: list[Segment] = field(default_factory=list)
    untimed: int = 0
    broken: int = 0

    @property
    def wall_s(self) -> float:
        """The wall time of its timed pieces, s."""
        return sum(s.wall_s for s in self.segments)

    @property
    def timed_rows(self) -> int:
        """How many of its rows were written by a timed piece."""
        return sum(s.rows for s in self.segments)


def read_rows(path: str | Path) -> RowsFile:
    """The rows file at ``path`` (module docstring); an absent file is an empty one.

    :param path: the file.
    :raises AdvisorError: when it cannot be read (one line).
    """
    out = RowsFile()
    p = Path(path)
    if not p.exists():
        return out
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise AdvisorError(f"--rows {path}: cannot read it ({e})") from None
    for line in text.splitlines():
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError:
            out.broken += 1
            continue
        if not isinstance(obj, dict):
            out.broken += 1
        elif "segment" in obj:
            seg = obj["segment"]
            code = seg.get("code")
            out.segments.append(
                Segment(float(seg["started_unix"]), dict(seg["settings"]), code=code)
            )
        elif "clock" in obj:
            if out.segments:
                out.segments[-1].last_unix = float(obj["clock"])
        elif isinstance(obj.get("seed"), int):
            out.rows[obj["seed"]] = obj
            if out.segments:
                out.segments[-1].rows += 1
            else:
                out.untimed += 1
        else:
            out.broken += 1
    return out


def check_compatible(
    done: RowsFile, settings: Settings, path: str | Path, code: dict | None = None
) -> None:
    """Refuse to go on from rows flown otherwise than ``settings`` say: a piece with other
    settings, a piece flown by other code than ``code`` (``code_record``; None: not checked;
    a piece that recorded none is not checked either), or a row whose faults are not those
    this run gives its seed (this catches files written before segment lines existed too).

    :param done: what the file holds.
    :param settings: this run's settings.
    :param path: the file (for the message).
    :param code: this process's ``code_record``, or None.
    :raises AdvisorError: naming the first difference (one line).
    """
    for seg in done.segments:
        if code is not None and seg.code is not None and seg.code["digest"] != code["digest"]:
            raise AdvisorError(
                f"--resume: {path} was flown by other code (commit {seg.code.get('commit')}, "
                f"digest {seg.code['digest']}; this is {code.get('commit')}, "
                f"{code['digest']}): go on from a checkout of that commit, or start a new file"
            )
    want = settings_record(settings)
    for seg in done.segments:
        had = {k: seg.settings.get(k, _BEFORE.get(k)) for k in want}
        if had != want:
            diff = ", ".join(
                f"{k} {had[k]!r} there, {want[k]!r} now" for k in want if had[k] != want[k]
            )
            raise AdvisorError(f"--resume: {path} was flown with other settings ({diff})")
    for seed, r in done.rows.items():
        if r.get("scenario", scenario_name(seed, settings)) != scenario_name(seed, settings):
            raise AdvisorError(
                f"--resume: {path} flew {r['scenario']}, this run flies "
                f"{scenario_name(seed, settings)}"
            )
        if r.get("faults") != faults_of(seed, settings):
            raise AdvisorError(
                f"--resume: {path} flew random_{seed} with faults {r.get('faults')!r}, "
                f"this run gives it {faults_of(seed, settings)!r}"
            )


class RowsWriter:
    """Appends a piece to a rows file: its segment line first, then each batch's rows and a
    clock line, flushed (a kill loses at most the line being written).

    :param out: the file, open for appending (text).
    :param settings: the run's settings (the segment line).
    :param first_seed: the run's first seed.
    :param n: the run's number of encounters.
    """

    def __init__(self, out: TextIO, settings: Settings, first_seed: int, n: int):
        self.out = out
        seg = {
            "started_unix": time.time(),
            "settings": settings_record(settings),
            "code": code_record(),
            "first_seed": first_seed,
            "n": n,
        }
        self._line({"segment": seg})

    def _line(self, obj: dict) -> None:
        self.out.write(json.dumps(obj) + "\n")

    def batch(self, rows: list[dict]) -> None:
        """One finished batch's ``rows``, then the clock.

        :param rows: the rows.
        """
        for r in rows:
            self._line(r)
        self._line({"clock": time.time()})
        self.out.flush()
