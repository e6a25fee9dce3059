"""Process rigs shared by the integration tests: free UDP ports and the
sim → MAVProxy → ``pairadvisor run`` chain over real sockets."""

from __future__ import annotations

import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).with_name("pairadvisor")

needs_mavproxy = pytest.mark.skipif(
    shutil.which("mavproxy.py", path=str(EXE.parent)) is None, reason="MAVProxy is a test extra"
)


def free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def run_through_mavproxy(
    tmp_path: Path,
    scenario: str,
    airframes: Path,
    tlog: Path,
    *,
    sim_args: tuple[str, ...] = (),
    run_args: tuple[str, ...] = (),
    timeout_s: float = 180.0,
) -> tuple[subprocess.CompletedProcess[str], str]:
    """The simulator (lockstep) → MAVProxy (headless router, writing ``tlog``) →
    ``pairadvisor run --fast --json``; returns the run and the simulator's stdout."""
    a, b = free_udp_port(), free_udp_port()
    mp = subprocess.Popen(
        [
            str(EXE.parent / "mavproxy.py"),
            f"--master=udpin:127.0.0.1:{a}",
            f"--out=udpout:127.0.0.1:{b}",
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
    try:
        time.sleep(2.0)
        sim_cmd = [sys.executable, "-m", "sim", "--scenario", scenario, "--fast", "--json"]
        sim = subprocess.Popen(
            [*sim_cmd, "--out", f"udpout:127.0.0.1:{a}", *sim_args],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            text=True,
        )
        run_cmd = [str(EXE), "run", "--airframes", str(airframes), "--fast", "--json"]
        run = subprocess.run(
            [*run_cmd, "--connect", f"udpin:127.0.0.1:{b}", *run_args],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=timeout_s,
        )
        sim_out, _ = sim.communicate(timeout=60)
    finally:
        mp.terminate()
        mp.wait(timeout=10)
    return run, sim_out
