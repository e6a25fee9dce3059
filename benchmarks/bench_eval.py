"""Encounters per minute of ``eval`` on its paths, measured in the same run (issue 14).

    .venv/bin/python benchmarks/bench_eval.py [--seeds 4] [--first 100] [--profile]
        [--baseline REV [--repeats 3] [--now-n N --workers W]]

For each of ``--seeds`` encounters ``random_SEED`` (from ``--first``), interleaved so a load
on the shared machine falls on every path alike: in process (``pairadvisor.inprocess``, the
new default), over UDP with the simulator in its own process unrecorded (``eval --udp``), and
over UDP recorded as ``eval`` did before (a .rrd and a .tlog per encounter, under a temporary
``PAIRADVISOR_LOGS``). Prints the median seconds per encounter of each path, encounters per
minute, and the ratios to the in-process path; CPU seconds too (the UDP paths use two
processes). ``--profile``: cProfile's top entries of one in-process encounter.
``--baseline REV``: also the whole command ``pairadvisor eval --n SEEDS`` of the checkout at git
revision REV (a temporary worktree; e.g. 6344922, the eval of when issue 14 was filed: each
encounter a UDP run with its simulator process, recorded) against today's, each a fresh
process, interleaved ``--repeats`` times: wall seconds per encounter, imports included. ``--now-n N
--workers W``: today's command as a large run is made (N encounters from the same first seed
on a Dask LocalCluster of W workers) against the baseline's ``--seeds``.
Not a timed test: the machine is shared.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("PAIRADVISOR_LOGS", tempfile.mkdtemp(prefix="bench-eval-"))

from pairadvisor.inprocess import simulate_inprocess  # noqa: E402
from pairadvisor.runs import simulate  # noqa: E402


def _children_cpu() -> float:
    r = os.times()
    return r.children_user + r.children_system


def timed(fn) -> tuple[float, float, object]:
    """(wall s, CPU s of this process and its children, result) of ``fn()``."""
    w0, c0, k0 = time.perf_counter(), time.process_time(), _children_cpu()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0 + _children_cpu() - k0, out


def whole_commands(
    rev: str, n: int, first: int, repeats: int, now_n: int | None = None, workers: int = 0
) -> None:
    """``eval --n n --seed first`` of revision ``rev`` and of this checkout, each a fresh
    process, interleaved ``repeats`` times; prints the median wall s per encounter and the
    ratio.

    :param rev: the baseline's git revision.
    :param n: encounters per command.
    :param first: their first seed.
    :param repeats: how many times each command runs.
    :param now_n: this checkout's encounters per command (None: ``n``; from the same first
        seed, so the baseline's are among them).
    :param workers: this checkout's ``--workers`` (a Dask LocalCluster, the default of large
        runs; 0: serial).
    """
    import subprocess

    tree = Path(tempfile.mkdtemp(prefix="bench-eval-base-"))
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), rev],
        check=True,
        capture_output=True,
    )
    try:
        now = "eval now" + (f" --workers {workers}" if workers else "")
        extra = ("--workers", str(workers)) if workers else ()
        trees = {f"eval at {rev}": (tree, n, ()), now: (ROOT, now_n or n, extra)}
        wall: dict[str, list[float]] = {k: [] for k in trees}
        for _ in range(repeats):
            for name, (t, k, extra) in trees.items():
                env = dict(os.environ, PYTHONPATH=str(t))
                cmd = [sys.executable, "-m", "pairadvisor", "eval", "--n", str(k), *extra]
                cmd += ["--seed", str(first), "--json"]
                w0 = time.perf_counter()
                subprocess.run(cmd, cwd=t, env=env, check=True, capture_output=True)
                wall[name].append((time.perf_counter() - w0) / k)
        base = statistics.median(wall[f"eval at {rev}"])
        print(f"pairadvisor eval --seed {first}, {repeats} runs each, per encounter:")
        for name, ws in wall.items():
            m, k = statistics.median(ws), trees[name][1]
            print(
                f"  {name + f' --n {k}':<38} {m:6.2f} s wall  {60.0 / m:7.1f} enc/min  "
                f"x{base / m:6.2f} of the baseline's rate"
            )
    finally:
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
            capture_output=True,
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--first", type=int, default=100)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--baseline", metavar="REV")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--now-n", type=int, help="with --baseline: today's eval --n (a large run)")
    ap.add_argument("--workers", type=int, default=0, help="with --baseline: today's --workers")
    a = ap.parse_args()
    if a.baseline:
        whole_commands(a.baseline, a.seeds, a.first, a.repeats, a.now_n, a.workers)
        return
    paths = {
        "in process": lambda s: simulate_inprocess(f"random_{s}", seed=s),
        "UDP": lambda s: simulate(f"random_{s}", fast=True, seed=s, record=False),
        "UDP recorded (old eval)": lambda s: simulate(f"random_{s}", fast=True, seed=s),
    }
    simulate_inprocess(f"random_{a.first}", seed=a.first)  # imports and numba caches warm
    wall: dict[str, list[float]] = {k: [] for k in paths}
    cpu: dict[str, list[float]] = {k: [] for k in paths}
    for s in range(a.first, a.first + a.seeds):
        misses = set()
        for name, fn in paths.items():
            w, c, r = timed(lambda fn=fn, s=s: fn(s))
            wall[name].append(w)
            cpu[name].append(c)
            misses.add(round(r.achieved_miss_m, 6))
        assert len(misses) == 1, f"random_{s}: the paths disagree: {misses}"
    base = statistics.median(wall["in process"])
    print(f"{a.seeds} encounters (random_{a.first}..), median per encounter:")
    for name in paths:
        m, c = statistics.median(wall[name]), statistics.median(cpu[name])
        print(
            f"  {name:<24} {m:6.2f} s wall ({c:5.2f} s CPU)  {60.0 / m:6.1f} enc/min  "
            f"x{m / base:5.2f} of in process"
        )
    if a.profile:
        pr = cProfile.Profile()
        pr.enable()
        simulate_inprocess(f"random_{a.first}", seed=a.first)
        pr.disable()
        st = pstats.Stats(pr)
        st.sort_stats("cumulative").print_stats(25)


if __name__ == "__main__":
    main()
