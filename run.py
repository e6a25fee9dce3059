#!/usr/bin/env python3
"""One entry point for a fresh machine that has only Python 3.11+ and pip.

    python3 run.py demo [ARGS...]    the main job (``pairadvisor demo``)
    python3 run.py view [--print] [FILE.rrd]
                                      open the latest recording under logs/ (or FILE) in the
                                      rerun viewer of .venv (--print: only say the command)
    python3 run.py test [--slow] [PYTEST ARGS...]
                                      ruff, then the test suite (--slow adds the long checks)
    python3 run.py bench              the benchmarks in benchmarks/
    python3 run.py study              the numerical studies in studies/ (printed tables)
    python3 run.py pairadvisor ARGS   any pairadvisor command inside the project environment

The first call creates ``.venv`` beside this file and installs the project into it (editable):
``demo``, ``view`` and ``pairadvisor`` install only what pairadvisor needs to run; ``test``,
``bench`` and ``study`` add the test tools (the ``[test]`` extra: pytest, ruff, MAVProxy,
MAVSDK, ...) once. Later calls reuse it, and reinstall only when ``pyproject.toml`` changes.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parent
VENV = ROOT / ".venv"
STAMP = VENV / ".pairadvisor-installed"
BIN = VENV / ("Scripts" if os.name == "nt" else "bin")
PY = BIN / ("python.exe" if os.name == "nt" else "python")
RERUN = BIN / ("rerun.exe" if os.name == "nt" else "rerun")

#: The project's extras each task needs on top of its runtime dependencies.
EXTRAS = {
    "demo": (),
    "view": (),
    "pairadvisor": (),
    "test": ("test",),
    "bench": ("test",),
    "study": ("test",),
}


def _say(msg: str) -> None:
    print(f"[run.py] {msg}", file=sys.stderr, flush=True)


def _digest() -> str:
    """What the installed environment depends on: ``pyproject.toml`` and where this checkout
    is (the install is editable: a ``.venv`` copied or linked from another checkout points
    at that one's code, and is installed again)."""
    h = hashlib.sha256((ROOT / "pyproject.toml").read_bytes())
    h.update(str(ROOT.resolve()).encode())
    return h.hexdigest()


def stamp_text(digest: str, extras: list[str]) -> str:
    """What the stamp in ``.venv`` records: the ``digest`` of the ``pyproject.toml`` installed
    and the ``extras`` installed with it."""
    return json.dumps({"pyproject_sha256": digest, "extras": sorted(extras)})


def plan(needed: tuple[str, ...], stamp: str | None, digest: str) -> list[str] | None:
    """The extras to install so that a task that ``needed`` these extras can run, given the
    ``stamp`` in ``.venv`` (its text, None when absent) and the ``digest`` of the current
    ``pyproject.toml``; None when the environment already has them. The extras already there
    are kept (a ``demo`` after ``test`` installs nothing; a changed ``pyproject.toml``
    reinstalls every extra the stamp names)."""
    if stamp is None:
        return sorted(set(needed))
    try:
        recorded = json.loads(stamp)
        have_digest, have = recorded["pyproject_sha256"], set(recorded["extras"])
    except (ValueError, KeyError, TypeError):
        # the stamp of an earlier run.py: the bare digest, always with the test extras
        have_digest, have = stamp.strip(), {"test"}
    if have_digest == digest and set(needed) <= have:
        return None
    return sorted(have | set(needed))


def ensure_env(needed: tuple[str, ...] = ()) -> None:
    """Create ``.venv`` when absent and install the project (editable) with the ``needed``
    extras unless the stamp says they are there for this ``pyproject.toml``."""
    if sys.version_info < (3, 11):  # noqa: UP036 (run.py runs under any python3 first)
        sys.exit(f"[run.py] Python 3.11 or newer is needed, this is {sys.version.split()[0]}")
    if not PY.exists():
        _say(f"creating {VENV.relative_to(ROOT)}")
        venv.EnvBuilder(with_pip=True).create(VENV)
    digest = _digest()
    extras = plan(needed, STAMP.read_text() if STAMP.exists() else None, digest)
    if extras is None:
        return
    what = "pairadvisor" + (" and its test tools" if "test" in extras else "")
    _say(f"installing {what} into .venv (once)")
    pip = [str(PY), "-m", "pip", "--disable-pip-version-check", "install", "--quiet"]
    subprocess.run([*pip, "--upgrade", "pip"], check=True)
    target = f"{ROOT}[{','.join(extras)}]" if extras else str(ROOT)
    subprocess.run([*pip, "-e", target], check=True, cwd=ROOT)
    STAMP.write_text(stamp_text(digest, extras))


def logs_dir() -> Path:
    """Where the recordings are: ``$PAIRADVISOR_LOGS`` when set (as pairadvisor reads it),
    else ``logs/`` beside this file (``pairadvisor`` runs here)."""
    env = os.environ.get("PAIRADVISOR_LOGS")
    return (ROOT / env) if env else ROOT / "logs"


def recording_to_view(arg: str | None, logs: Path) -> Path:
    """The recording ``view`` opens: the file ``arg`` when given, else the newest ``.rrd``
    under ``logs`` (its subfolders too). Raises ``ValueError`` with a one-line message when
    there is none."""
    if arg is not None:
        path = Path(arg)
        if not path.is_file():
            raise ValueError(f"no such recording: {arg}")
        return path.resolve()
    found = sorted(logs.rglob("*.rrd"), key=lambda p: p.stat().st_mtime) if logs.is_dir() else []
    if not found:
        raise ValueError(f"no recording under {logs}: make one with 'python3 run.py demo'")
    return found[-1]


def has_display() -> bool:
    """Whether a window can open here: always on Windows and macOS, else with an X11 or
    Wayland display."""
    if os.name == "nt" or sys.platform == "darwin":
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def view(rest: list[str]) -> int:
    """``run.py view [--print] [FILE]`` with the arguments ``rest``: the newest recording (or
    FILE) in the rerun viewer of ``.venv``; exit status 2 without a display or a recording."""
    dry = "--print" in rest
    files = [a for a in rest if a != "--print"]
    try:
        if len(files) > 1:
            raise ValueError("view takes at most one recording")
        rrd = recording_to_view(files[0] if files else None, logs_dir())
    except ValueError as e:
        _say(str(e))
        return 2
    cmd = [str(RERUN), str(rrd)]
    if dry:
        print(" ".join(cmd))
        return 0
    if not has_display():
        _say("no display here (DISPLAY and WAYLAND_DISPLAY are unset); where there is one, run:")
        print(" ".join(cmd))
        return 2
    ensure_env(EXTRAS["view"])
    return _exec(cmd)


def _exec(cmd: list[str]) -> int:
    return subprocess.call(cmd, cwd=ROOT)


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(__doc__)
        return 0
    task, rest = argv[0], argv[1:]
    if task not in EXTRAS:
        print(f"unknown task {task!r}\n{__doc__}", file=sys.stderr)
        return 2
    if task == "view":
        return view(rest)
    ensure_env(EXTRAS[task])
    if task == "demo":
        return _exec([str(BIN / "pairadvisor"), "demo", *rest])
    if task == "pairadvisor":
        return _exec([str(BIN / "pairadvisor"), *rest])
    if task == "test":
        marker = []
        if "--slow" in rest:
            rest = [a for a in rest if a != "--slow"]
            marker = ["-m", "slow or not slow"]
        for check in (["ruff", "check", "."], ["ruff", "format", "--check", "."]):
            rc = _exec([str(BIN / "ruff"), *check[1:]])
            if rc:
                _say(f"'{' '.join(check)}' failed")
                return rc
        return _exec([str(PY), "-m", "pytest", *marker, *rest])
    rc = 0
    folder, pattern = ("benchmarks", "bench_*.py") if task == "bench" else ("studies", "*.py")
    for script in sorted((ROOT / folder).glob(pattern)):
        _say(f"running {script.relative_to(ROOT)}")
        rc |= _exec([str(PY), str(script), *rest])
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
