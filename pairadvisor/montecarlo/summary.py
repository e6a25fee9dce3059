"""The rows of a Monte-Carlo merged into its ``EvalResult``: sorted by seed first, so the
summary is the same whatever order (or worker) the encounters came from."""

from __future__ import annotations

import math

import numpy as np

from ..results import EvalResult, RatioQuantiles
from .safety import NMAC_M, NMAC_VERT_M, risk_ratio

#: How many of the worst encounters the summary lists.
WORST = 10
#: Up to this many encounters, the summary lists each one (``runs``).
RUNS_LISTED = 1000


def _quantiles(values) -> RatioQuantiles:
    """min, p5, p50, p95, max of ``values`` (Nones when empty)."""
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        return RatioQuantiles(None, None, None, None, None)
    q = np.percentile(a, [0, 5, 50, 95, 100])
    return RatioQuantiles(*(float(x) for x in q))


def replay_command(r: dict) -> str:
    """The command that flies encounter ``r`` again as a demo.

    :param r: an encounter's row.
    """
    faults = f' --faults "{r["faults"]}"' if r["faults"] else ""
    name = r.get("scenario", f"random_{r['seed']}")
    return f"pairadvisor demo --scenario {name} --fast --seed {r['seed']}{faults}"


def _worst(rows: list[dict]) -> list[dict]:
    """The ``worst`` list's entries of ``rows`` (the closest encounters), each with its replay
    command.

    :param rows: the encounters' rows, closest first.
    """
    keys = ("seed", "min_separation_m", "unequipped_miss_m", "strategy", "faults", "nmac")
    return [{k: r[k] for k in keys} | {"replay": replay_command(r)} for r in rows]


def summarize(
    rows: list[dict],
    *,
    faults: str | None,
    wall_s: float,
    model_faults: bool = False,
    altitudes: bool = False,
    robust_engagement: bool = False,
    timed: int | None = None,
    resumed: int = 0,
) -> EvalResult:
    """The summary of ``rows`` (``encounters.row``), flown with ``faults`` (the option's text)
    and, if ``model_faults``, each seed's own, in ``wall_s`` seconds of wall time.

    :param rows: one per encounter, any order (those with an ``error`` are left out of the
        figures and listed in ``failed``).
    :param faults: ``--faults`` as given, or None.
    :param wall_s: the run's wall time, s (``encounters_per_min``).
    :param model_faults: ``--model-faults`` was given.
    :param altitudes: the encounters had altitude offsets (``random3d_SEED``).
    :param robust_engagement: the advisor engaged robustly (``eval --robust-engagement``).
    :param timed: how many of the rows were flown within ``wall_s`` (None: all of them);
        ``encounters_per_min`` is theirs.
    :param resumed: how many of the rows came from earlier pieces of the run (``resume``).
    """
    rows = sorted(rows, key=lambda r: r["seed"])
    failed = [{"seed": r["seed"], "error": r["error"]} for r in rows if "error" in r]
    rows = [r for r in rows if "error" not in r]
    n = len(rows)
    coop = [r for r in rows if r["ideal_miss_m"]]
    judged = [r for r in rows if r["noncompliant"] and r["best_available_m"]]
    req = rows[0]["required_miss_m"] if rows else math.nan
    ratio, ci = risk_ratio([r["nmac"] for r in rows], [r["nmac_unequipped"] for r in rows])
    worst = sorted(rows, key=lambda r: (r["min_separation_m"], r["seed"]))[:WORST]
    return EvalResult(
        n=n,
        faults=faults,
        engaged=sum(1 for r in rows if r["engaged"]),
        one_sided=sum(1 for r in rows if r["engaged"] and not r["ideal_miss_m"]),
        below_required=sum(1 for r in rows if r["achieved_miss_m"] < req),
        required_miss_m=req,
        achieved_over_optimal=_quantiles([r["achieved_miss_m"] / r["ideal_miss_m"] for r in coop]),
        stale_commands=sum(r["stale_commands"] for r in rows),
        switches=sum(r["switches"] for r in rows),
        runs=rows if n <= RUNS_LISTED else [],
        rows=rows,
        failed=failed,
        noncompliant=len(judged),
        achieved_over_best_available=_quantiles(
            [r["achieved_miss_m"] / r["best_available_m"] for r in judged]
        ),
        encounters=n,
        model_faults=model_faults,
        nmac_m=NMAC_M,
        nmac_vert_m=NMAC_VERT_M,
        nmac=sum(1 for r in rows if r["nmac"]),
        nmac_unequipped=sum(1 for r in rows if r["nmac_unequipped"]),
        risk_ratio=ratio,
        risk_ratio_ci95=ci,
        encounters_per_min=(n if timed is None else timed) / wall_s * 60.0 if wall_s > 0 else None,
        resumed=resumed,
        altitudes=altitudes,
        robust_engagement=robust_engagement,
        wall_s=wall_s,
        achieved_miss_m=_quantiles([r["achieved_miss_m"] for r in rows]),
        unequipped_miss_m=_quantiles([r["unequipped_miss_m"] for r in rows]),
        min_separation_m=_quantiles([r["min_separation_m"] for r in rows]),
        alerts=sum(1 for r in rows if r["alerted"]),
        late_engagements=sum(1 for r in rows if r["late"]),
        worst=_worst(worst),
    )


def main(argv: list[str]) -> int:
    """``python -m pairadvisor.montecarlo.summary ROWS.jsonl [--json]``: the summary of the rows
    an ``eval --rows`` wrote (a run still going, or stopped, included); the exit status.

    :param argv: the rows file, and ``--json`` for the JSON summary instead of the table.
    """
    import sys

    from ..cli.evaluation import print_eval
    from ..cli.output import dump_json

    files = [a for a in argv if a != "--json"]
    if len(files) != 1:
        sys.stderr.write("usage: python -m pairadvisor.montecarlo.summary ROWS.jsonl [--json]\n")
        return 2
    from advisor import AdvisorError

    from .resume import read_rows

    try:
        got = read_rows(files[0])  # a line being written is skipped
    except AdvisorError as e:
        sys.stderr.write(f"{e}\n")
        return 2
    model = any(s.settings.get("model_faults") for s in got.segments)
    alts = any(s.settings.get("altitudes") for s in got.segments)
    robust = any(s.settings.get("robust_engagement") for s in got.segments)
    r = summarize(
        list(got.rows.values()),
        faults=None,
        wall_s=got.wall_s,
        model_faults=model,
        altitudes=alts,
        robust_engagement=robust,
        timed=got.timed_rows,
    )
    if "--json" in argv:
        dump_json(r.to_dict(), sys.stdout)
    else:
        print_eval(r, sys.stdout)
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main(sys.argv[1:]))
