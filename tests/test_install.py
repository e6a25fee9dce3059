"""The install and the newcomer's first commands: ``run.py`` installs only what a task needs
(the runtime dependencies for ``demo``, the ``[test]`` extra once for ``test``), ``run.py view``
finds the newest recording, ``pairadvisor --version`` reads the installed metadata, the wheel
works outside the repository, and the tests record into a temporary folder, not ``logs/``.

Golden values come from ``pyproject.toml`` (read with tomllib) and from the file system."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from rig import EXE, ROOT, cli, env_without_logs_setting

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
VERSION = PYPROJECT["project"]["version"]


def _run_py():
    spec = importlib.util.spec_from_file_location("run_py", ROOT / "run.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _names(requirements: list[str]) -> set[str]:
    return {
        r.split(">")[0].split("=")[0].split("<")[0].split("[")[0].strip().lower()
        for r in requirements
    }


# --- pairadvisor --version -------------------------------------------------------------------


@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_version_flag_prints_the_installed_version(flag):
    p = cli(flag, timeout=30)
    assert (p.returncode, p.stdout, p.stderr) == (0, f"pairadvisor {VERSION}\n", "")


def test_package_version_matches_pyproject():
    import pairadvisor

    assert pairadvisor.__version__ == VERSION


# --- run.py: a lean install, extras once -----------------------------------------------------


def test_runtime_dependencies_leave_out_the_test_tools():
    runtime = _names(PYPROJECT["project"]["dependencies"])
    test = _names(PYPROJECT["project"]["optional-dependencies"]["test"])
    heavy = {"mavproxy", "mavsdk", "pytest", "hypothesis", "ruff"}
    assert heavy <= test and not heavy & runtime
    assert {"numpy", "scipy", "numba", "pymavlink", "rerun-sdk"} <= runtime


def test_tasks_ask_for_the_test_extra_only_when_they_test():
    run = _run_py()
    assert {t: tuple(e) for t, e in run.EXTRAS.items()} == {
        "demo": (),
        "view": (),
        "pairadvisor": (),
        "test": ("test",),
        "bench": ("test",),
        "study": ("test",),
    }


def test_install_plan_adds_extras_once_and_keeps_them():
    run = _run_py()
    plan, stamp = run.plan, run.stamp_text
    d, d2 = "a" * 64, "b" * 64
    # a fresh .venv: demo gets the runtime only, test the extra
    assert plan((), None, d) == []
    assert plan(("test",), None, d) == ["test"]
    # demo installed: demo again does nothing, test adds the extra once
    assert plan((), stamp(d, []), d) is None
    assert plan(("test",), stamp(d, []), d) == ["test"]
    # test installed: neither demo nor test reinstalls
    assert plan((), stamp(d, ["test"]), d) is None
    assert plan(("test",), stamp(d, ["test"]), d) is None
    # pyproject.toml changed: reinstall, keeping the extras the environment had
    assert plan((), stamp(d, []), d2) == []
    assert plan((), stamp(d, ["test"]), d2) == ["test"]
    # the stamp of the earlier run.py (a bare digest, always installed with [test])
    assert plan((), d, d) is None and plan(("test",), d + "\n", d) is None
    assert plan((), d, d2) == ["test"]
    # a damaged stamp counts as stale
    assert plan((), "{not json", d) == ["test"]


# --- run.py view ---------------------------------------------------------------------------


def _view(*args: str, logs: Path, display: bool = True) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PAIRADVISOR_LOGS=str(logs))
    env.pop("WAYLAND_DISPLAY", None)
    if display:
        env["DISPLAY"] = ":99"
    else:
        env.pop("DISPLAY", None)
    return subprocess.run(
        [sys.executable, str(ROOT / "run.py"), "view", *args],
        capture_output=True,
        text=True,
        timeout=30,
        env=env,
    )


def test_view_without_recordings_says_so_in_one_line(tmp_path):
    p = _view(logs=tmp_path / "empty")
    assert p.returncode == 2 and p.stdout == ""
    assert len(p.stderr.splitlines()) == 1 and "no recording under" in p.stderr
    p = _view(str(tmp_path / "absent.rrd"), logs=tmp_path)
    assert p.returncode == 2 and p.stderr.splitlines() == [
        f"[run.py] no such recording: {tmp_path / 'absent.rrd'}"
    ]


def test_view_opens_the_newest_recording_with_the_venv_viewer(tmp_path):
    # the newest sorts first by name and sits in a subfolder (as demo --sitl writes)
    old, new = tmp_path / "b_head_on.rrd", tmp_path / "sitl" / "a_run.rrd"
    new.parent.mkdir()
    for f, t in ((new, 1_700_000_100), (old, 1_700_000_000)):
        f.write_bytes(b"")
        os.utime(f, (t, t))
    (tmp_path / "c.tlog").write_bytes(b"")  # newest file, but not a recording
    rerun = ROOT / ".venv" / "bin" / "rerun"
    p = _view("--print", logs=tmp_path)
    assert (p.returncode, p.stdout) == (0, f"{rerun} {new}\n")
    p = _view("--print", str(old), logs=tmp_path)
    assert (p.returncode, p.stdout) == (0, f"{rerun} {old}\n")
    # no display: one line on stderr, the command to run elsewhere on stdout, status 2
    p = _view(logs=tmp_path, display=False)
    assert (p.returncode, p.stdout) == (2, f"{rerun} {new}\n")
    assert len(p.stderr.splitlines()) == 1 and "no display" in p.stderr


# --- the tests' recordings -----------------------------------------------------------------


def test_session_records_into_a_temporary_folder():
    logs = Path(os.environ["PAIRADVISOR_LOGS"])
    assert logs.is_dir() and ROOT not in logs.parents
    from pairadvisor import runs

    assert logs == runs.LOGS


def test_a_demo_without_a_folder_records_outside_the_repository():
    repo_logs = ROOT / "logs"
    before = set(repo_logs.rglob("*")) if repo_logs.is_dir() else set()
    logs = Path(os.environ["PAIRADVISOR_LOGS"])
    p = cli("demo", "--scenario", "tie_break", "--fast", "--json", cwd=ROOT)
    assert p.returncode == 0, p.stderr
    rrd = Path(json.loads(p.stdout)["recording"])
    assert rrd.parent == logs and rrd.is_file() and rrd.with_suffix(".tlog").is_file()
    after = set(repo_logs.rglob("*")) if repo_logs.is_dir() else set()
    assert after == before


# --- the wheel, outside the repository -----------------------------------------------------


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_runs_the_demo_outside_the_repository(tmp_path):
    """What ``pipx install .`` does: build the wheel, install it (runtime dependencies only,
    from the machine's package index) into a new venv, run it from a folder that is not the
    repository."""
    wheels, env_dir, work = tmp_path / "wheels", tmp_path / "venv", tmp_path / "work"
    work.mkdir()
    # nothing of the repository on the path (PYTHONPATH would make pip see it as installed)
    env = {k: v for k, v in env_without_logs_setting().items() if k != "PYTHONPATH"}
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check"]
    # built from a copy: setuptools leaves build/ and *.egg-info in the tree it builds
    src = tmp_path / "src"
    junk = (
        ".git",
        ".venv",
        "logs",
        "build",
        "*.egg-info",
        "__pycache__",
        ".*_cache",
        ".hypothesis",
    )
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(*junk))
    subprocess.run([*pip, "wheel", "--no-deps", "-q", "-w", str(wheels), str(src)], check=True)
    (wheel,) = wheels.glob("pairadvisor-*.whl")
    subprocess.run([sys.executable, "-m", "venv", str(env_dir)], check=True, env=env)
    py = env_dir / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", str(wheel)], check=True, env=env)
    listed = subprocess.run(
        [str(py), "-m", "pip", "list", "--format=json"],
        capture_output=True,
        text=True,
        check=True,
        env=env,
    )
    installed = {d["name"].lower() for d in json.loads(listed.stdout)}
    assert "pairadvisor" in installed
    assert not {"mavproxy", "mavsdk", "pytest", "ruff"} & installed
    exe = env_dir / "bin" / EXE.name

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [str(exe), *args], capture_output=True, text=True, cwd=work, env=env, timeout=600
        )

    assert run("--version").stdout == f"pairadvisor {VERSION}\n"
    p = run("demo", "--scenario", "tie_break", "--fast", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["strategy"] in ("RR", "LL") and (work / d["recording"]).is_file()
    # the code ran is the wheel's, not the repository's
    where = subprocess.run(
        [str(py), "-c", "import advisor, sim, pairadvisor; print(pairadvisor.__file__)"],
        capture_output=True,
        text=True,
        cwd=work,
        env=env,
        check=True,
    )
    assert Path(where.stdout.strip()).is_relative_to(env_dir)
