"""Start-up time of the command line: prints medians; not a timed test (the machine is shared).

    python3 run.py bench          (or: .venv/bin/python benchmarks/bench_startup.py [REPEAT])

Each figure is the median wall time of REPEAT (default 7) fresh processes, after one warm-up
run that fills numba's cache: ``pairadvisor --help``, a cached ``pairadvisor solve``, and
``pairadvisor advise`` of a two-vehicle snapshot with the packaged default airframes. The
baseline, measured in the same run, is a bare ``python -c pass`` of the same interpreter, and
each figure is also given as a ratio to it. (Goals of the layout issue: ``--help`` ≤ 0.5 s, a
cached ``solve`` or ``advise`` well under 1.5 s on this 2-core machine.)
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).with_name("pairadvisor")

SNAPSHOT = {
    "time_s": 100.0,
    "vehicles": [
        {"sysid": 1, "lat_deg": 47.0, "lon_deg": 8.0, "alt_m": 500, "vn_mps": 18.0,
         "ve_mps": 0.0, "vd_mps": 0.0, "heading_deg": 0.0, "time_s": 99.9, "roll_deg": 0.0},
        {"sysid": 2, "lat_deg": 47.0014, "lon_deg": 8.0002, "alt_m": 505, "vn_mps": -18.0,
         "ve_mps": 0.0, "vd_mps": 0.0, "heading_deg": 180.0, "time_s": 99.95},
    ],
}  # fmt: skip


def median_wall(cmd: list[str], repeat: int) -> float:
    """Median wall time (s) of ``repeat`` runs of ``cmd`` (each must exit 0)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(repeat: int = 7) -> None:
    """Print the start-up medians and their ratios to a bare interpreter's start."""
    from advisor.formats.airframe_file import default_file_text

    with tempfile.TemporaryDirectory() as tmp:
        snap, frames = Path(tmp) / "snap.json", Path(tmp) / "pair.toml"
        snap.write_text(json.dumps(SNAPSHOT))
        frames.write_text(default_file_text({1: "trainer", 2: "surveyor"}))
        cases = {
            "python -c pass (baseline)": [sys.executable, "-c", "pass"],
            "pairadvisor --help": [str(EXE), "--help"],
            "pairadvisor solve (cached)": [
                *(str(EXE), "solve", "--x", "-0.5", "--y", "1.2", "--theta", "2", "--omega", "1.5")
            ],
            "pairadvisor advise": [str(EXE), "advise", str(snap), "--airframes", str(frames)],
        }
        for cmd in cases.values():  # warm-up: numba's cache, the OS page cache
            subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
        base = None
        print(f"start-up, median of {repeat} fresh processes")
        for name, cmd in cases.items():
            t = median_wall(cmd, repeat)
            base = base or t
            print(f"  {name:<28} {t * 1e3:7.0f} ms   {t / base:5.1f}x baseline")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
