"""Process rigs shared by the integration tests, each in one place: the ``pairadvisor``
executable (``cli``), the simulator process (``start_sim``, built by the product's own
``runs.sim_command``), the port a process chose for ``udpin:127.0.0.1:0`` (``listening_port``:
no test picks a "free" port by binding and closing it), and the sim → MAVProxy →
``pairadvisor run`` chain over real sockets."""

from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pairadvisor.runs import SIM_CWD, sim_command

ROOT = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).with_name("pairadvisor")
#: Let the OS choose the port; the process says which (``listening_port``).
ANY_PORT = "udpin:127.0.0.1:0"

needs_mavproxy = pytest.mark.skipif(
    shutil.which("mavproxy.py", path=str(EXE.parent)) is None, reason="MAVProxy is a test extra"
)

_LISTENING = re.compile(r"listening on udpin:[^:\s]+:(\d+)")


def cli(
    *args: str,
    stdin: str | None = None,
    timeout: float = 120.0,
    cwd: Path | None = None,
    env: dict[str, str] | None = None,
) -> subprocess.CompletedProcess[str]:
    """Run the installed ``pairadvisor`` executable with ``args`` (text in and out): ``stdin``
    fed in, killed after ``timeout`` s, in ``cwd``, with ``env`` (default: this process's)."""
    return subprocess.run(
        [str(EXE), *args],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env=env,
    )


def env_without_logs_setting() -> dict[str, str]:
    """This process's environment without ``PAIRADVISOR_LOGS`` (which conftest sets for the
    session): a ``pairadvisor`` started with it records under ``logs/`` of its own cwd."""
    return {k: v for k, v in os.environ.items() if k != "PAIRADVISOR_LOGS"}


def cli_process(
    *args: str, cwd: Path | None = None, own_group: bool = False
) -> subprocess.Popen[str]:
    """Start the ``pairadvisor`` executable with ``args`` in the background (pipes for the
    three streams, text); ``own_group``: in a session and process group of its own (as a
    terminal's foreground job: ``os.killpg`` reaches it and its children, as Ctrl-C does)."""
    return subprocess.Popen(
        [str(EXE), *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
        start_new_session=own_group,
    )


def start_sim(
    scenario: str,
    out: str,
    *extra: str,
    fast: bool = True,
    duration: float | None = None,
    faults: str | None = None,
) -> subprocess.Popen[str]:
    """The simulated pair in its own process (the product's ``runs.sim_command``), ``scenario``
    on the endpoint ``out`` with ``extra`` options; stdout (its truth, JSON) and stderr piped."""
    cmd = sim_command(scenario, out, fast=fast, duration=duration, faults=faults)
    return subprocess.Popen(
        [*cmd, *extra],
        cwd=SIM_CWD,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def link_port(loop) -> int:
    """The port an in-process ``AdvisoryLoop`` on ``ANY_PORT`` listens on (its link says)."""
    return int(loop.link.listening()[0].rsplit(":", 1)[1])


def listening_port(proc: subprocess.Popen[str], timeout_s: float = 60.0) -> int:
    """The UDP port ``proc`` (the simulator or ``pairadvisor run``, started on ``ANY_PORT``)
    says it listens on, read from its stderr; the rest of stderr is left to the caller."""
    lines: queue.Queue[str] = queue.Queue()

    def read() -> None:
        for line in iter(proc.stderr.readline, ""):
            lines.put(line)
            if _LISTENING.search(line):
                return
        lines.put("")

    threading.Thread(target=read, daemon=True).start()
    deadline = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < deadline:
        try:
            line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            break
        m = _LISTENING.search(line)
        if m:
            return int(m.group(1))
        if line == "":
            break
        seen.append(line)
    raise AssertionError(f"no 'listening on' line from {proc.args[:4]}: {''.join(seen)!r}")


def run_through_mavproxy(
    tmp_path: Path,
    scenario: str,
    airframes: Path,
    tlog: Path,
    *,
    sim_args: tuple[str, ...] = (),
    run_args: tuple[str, ...] = (),
    timeout_s: float = 180.0,
    fast: bool = True,
) -> tuple[subprocess.CompletedProcess[str], str]:
    """The simulator (lockstep; in real time when not ``fast``) → MAVProxy (headless router,
    writing ``tlog``) → ``pairadvisor run --fast --json`` (without ``--fast`` in real time);
    returns the run and the simulator's stdout.

    Both ends listen on ports the OS chose and say which; MAVProxy sends to both (its
    heartbeats tell the simulator where MAVProxy is)."""
    run = cli_process(
        "run",
        *("--airframes", str(airframes), *(("--fast",) if fast else ()), "--json"),
        *("--mavlink", ANY_PORT, *run_args),
        cwd=tmp_path,
    )
    sim = start_sim(scenario, ANY_PORT, *sim_args, fast=fast)
    mp = None
    try:
        run_port, sim_port = listening_port(run), listening_port(sim)
        mp = subprocess.Popen(
            [
                str(EXE.parent / "mavproxy.py"),
                f"--master=udpout:127.0.0.1:{sim_port}",
                f"--out=udpout:127.0.0.1:{run_port}",
                "--daemon",
                f"--state-basedir={tmp_path}",
                f"--logfile={tlog}",
                "--streamrate=-1",
                "--default-modules=",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            cwd=tmp_path,
        )
        out, err = run.communicate(timeout=timeout_s)
        sim_out, _ = sim.communicate(timeout=60)
    finally:
        for p in (run, sim, mp):
            if p is not None and p.poll() is None:
                p.terminate()
                p.wait(timeout=10)
    done = subprocess.CompletedProcess(run.args, run.returncode, out, err)
    return done, sim_out
