#!/usr/bin/env python3
"""One entry point for a fresh machine that has only Python 3.11+ and pip.

    python3 run.py demo [ARGS...]    the main job (``pairadvisor demo``)
    python3 run.py test [--slow] [PYTEST ARGS...]
                                      ruff, then the test suite (--slow adds the long checks)
    python3 run.py bench              the benchmarks in benchmarks/
    python3 run.py study              the numerical studies in studies/ (printed tables)
    python3 run.py pairadvisor ARGS   any pairadvisor command inside the project environment

The first call creates ``.venv`` beside this file and installs the project into it (editable,
with its test extras); later calls reuse it, and reinstall only when ``pyproject.toml`` changes.
"""

from __future__ import annotations

import hashlib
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


def _say(msg: str) -> None:
    print(f"[run.py] {msg}", file=sys.stderr, flush=True)


def _digest() -> str:
    return hashlib.sha256((ROOT / "pyproject.toml").read_bytes()).hexdigest()


def ensure_env() -> None:
    if sys.version_info < (3, 11):  # noqa: UP036 (run.py runs under any python3 first)
        sys.exit(f"[run.py] Python 3.11 or newer is needed, this is {sys.version.split()[0]}")
    if not PY.exists():
        _say(f"creating {VENV.relative_to(ROOT)}")
        venv.EnvBuilder(with_pip=True).create(VENV)
    if STAMP.exists() and STAMP.read_text() == _digest():
        return
    _say("installing pairadvisor and its test tools into .venv (once)")
    pip = [str(PY), "-m", "pip", "--disable-pip-version-check", "install", "--quiet"]
    subprocess.run([*pip, "--upgrade", "pip"], check=True)
    subprocess.run([*pip, "-e", f"{ROOT}[test]"], check=True, cwd=ROOT)
    STAMP.write_text(_digest())


def _exec(cmd: list[str]) -> int:
    return subprocess.call(cmd, cwd=ROOT)


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(__doc__)
        return 0
    task, rest = argv[0], argv[1:]
    ensure_env()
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
    if task in ("bench", "study"):
        rc = 0
        folder, pattern = ("benchmarks", "bench_*.py") if task == "bench" else ("studies", "*.py")
        for script in sorted((ROOT / folder).glob(pattern)):
            _say(f"running {script.relative_to(ROOT)}")
            rc |= _exec([str(PY), str(script), *rest])
        return rc
    print(f"unknown task {task!r}\n{__doc__}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
