"""``eval --plot FILE.png``: the miss distributions and where the failures sit, as an image
(matplotlib, if installed: it is not a dependency).

Left: the achieved miss (the truth's, while the advisory held the pair) and the unequipped
miss (straight flight) of every encounter, histograms, with the required miss and the NMAC
distance marked. Right: each encounter in the encounter model's plane — its crossing angle
(vehicle 2's course minus vehicle 1's) against its unequipped miss offset — coloured by the
minimum separation flown; encounters below the required miss are crossed, NMACs circled.
Third: each engaged encounter in the paper's plane at engagement (``plane``: vehicle 2 in
vehicle 1's body frame, in R1), coloured by the heading difference θ, failures crossed.

Also a script, for the rows of a run (``eval --rows``):

    python -m pairadvisor.montecarlo.plots rows.jsonl out.png
"""

from __future__ import annotations

import sys

from advisor import AdvisorError

from .safety import NMAC_M


def plot(rows: list[dict], path: str) -> None:
    """Draw ``rows`` (``encounters.row``) into the image file ``path``.

    :param rows: the encounters' rows.
    :param path: the image to write (its suffix picks the format: .png, .svg, .pdf).
    :raises AdvisorError: without matplotlib, or when the file cannot be written.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise AdvisorError("--plot needs matplotlib: pip install matplotlib") from None
    from sim.encounter_model import draw

    req = rows[0]["required_miss_m"] if rows else 50.0
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(18, 5.2))
    achieved = [r["achieved_miss_m"] for r in rows]
    unequipped = [r["unequipped_miss_m"] for r in rows]
    top = max([*achieved, *unequipped, req]) * 1.05
    bins = [top * k / 60 for k in range(61)]
    a.hist(unequipped, bins=bins, alpha=0.6, label="unequipped (straight flight)")
    a.hist(achieved, bins=bins, alpha=0.6, label="achieved (with the logic)")
    a.axvline(req, color="k", ls="--", lw=1, label=f"required {req:g} m")
    a.axvline(NMAC_M, color="r", ls=":", lw=1, label=f"NMAC {NMAC_M:g} m")
    a.set_xlabel("horizontal miss (m)")
    a.set_ylabel("encounters")
    a.set_title(f"miss distributions, {len(rows)} encounters")
    a.legend(fontsize=8)
    crossing = [draw(r["seed"]).crossing_deg for r in rows]
    offset = [draw(r["seed"]).miss_m for r in rows]
    sc = b.scatter(crossing, offset, c=[r["min_separation_m"] for r in rows], s=8, cmap="viridis")
    fig.colorbar(sc, ax=b, label="minimum separation flown (m)")
    bad = [
        (c, o) for c, o, r in zip(crossing, offset, rows, strict=True) if r["achieved_miss_m"] < req
    ]
    if bad:
        b.scatter(*zip(*bad, strict=True), marker="x", color="r", s=30, label="below required")
    nm = [(c, o) for c, o, r in zip(crossing, offset, rows, strict=True) if r["nmac"]]
    if nm:
        b.scatter(
            *zip(*nm, strict=True),
            marker="o",
            facecolors="none",
            edgecolors="m",
            s=60,
            label="NMAC",
        )
    b.set_xlabel("crossing angle (deg)")
    b.set_ylabel("miss offset flying straight (m)")
    b.set_title("where the failures sit (encounter model's plane)")
    if bad or nm:
        b.legend(fontsize=8)
    _paper_plane(c, rows, req, fig)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=110)
    except OSError as e:
        raise AdvisorError(f"--plot {path}: {e.strerror or e}") from None
    finally:
        plt.close(fig)


def _paper_plane(ax, rows: list[dict], req: float, fig) -> None:
    """Each engaged encounter where it sat in the paper's plane at engagement (``plane``):
    vehicle 2 in vehicle 1's body frame in R1, coloured by θ; below the required miss crossed.

    :param ax: the axes.
    :param rows: the encounters' rows.
    :param req: the required miss, m.
    :param fig: the figure (for the colour bar).
    """
    got = [r for r in rows if r.get("plane_x") is not None]
    if got:
        sc = ax.scatter(
            [r["plane_x"] for r in got],
            [r["plane_y"] for r in got],
            c=[r["plane_theta_deg"] for r in got],
            s=8,
            cmap="twilight",
            vmin=0.0,
            vmax=360.0,
        )
        fig.colorbar(sc, ax=ax, label="θ at engagement (deg)")
        bad = [r for r in got if r["achieved_miss_m"] < req]
        if bad:
            ax.scatter(
                [r["plane_x"] for r in bad],
                [r["plane_y"] for r in bad],
                marker="x",
                color="r",
                s=30,
                label="below required",
            )
            ax.legend(fontsize=8)
    ax.plot([0.0], [0.0], marker="^", color="k")  # vehicle 1, heading up the page
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (R1, right of vehicle 1)")
    ax.set_ylabel("y (R1, ahead of vehicle 1)")
    ax.set_title(f"the paper's plane at engagement, {len(got)} engaged")


def main(argv: list[str]) -> int:
    """``python -m pairadvisor.montecarlo.plots ROWS.jsonl OUT.png``; the exit status.

    :param argv: the two paths.
    """
    if len(argv) != 2:
        sys.stderr.write("usage: python -m pairadvisor.montecarlo.plots ROWS.jsonl OUT.png\n")
        return 2
    from .resume import read_rows

    try:
        plot(list(read_rows(argv[0]).rows.values()), argv[1])
    except AdvisorError as e:
        sys.stderr.write(f"plots: error: {e}\n")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
