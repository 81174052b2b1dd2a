"""The figure of temperature paths: loops of p (or ε_v) against T, and the after-cycle values.

One column per path (of each card and p_T target), two rows of panels: on top the path's
quantity (:func:`thermodem.report.cycles.main_quantity`: p [kPa] on a fixed cell, ε_v under
constant stress) at the end of every segment against the temperature T - T_0, starting from the
p_T state (p_T measured, ε_v = 0) — a thermal cycle draws a loop — with the analytical reference
beside it as crosses (eq. (14) from each segment's starting state; the similarity solution
(1 + αT)^3 − 1); below, the quantity after each full cycle against the cycle number, the mean
over the realisations with ± 1 sample standard deviation as error bars. One colour per sample
group (:func:`thermodem.report.rows.group`).

:func:`cycles_figure` writes ``cycles.png`` and ``cycles.pdf`` (the PDF without a creation date:
the same results give the same bytes) and returns what it drew; :func:`cycles_figure_data` is
that data without matplotlib. matplotlib is imported only when drawing.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Any

from thermodem.report.cycles import Series, after_cycles, main_quantity, path_series
from thermodem.report.figures import save_figure

COLOURS = ("C0", "C1", "C2", "C3", "C4", "C5", "C6", "C8", "C9", "C7")


def cycles_figure_data(rows: list[dict[str, Any]], p_T: float | None = None) -> dict[str, Any]:
    """{"columns": [(card, path, p_T target, boundary)], "groups": [labels], "series":
    {(column, group): {"loop": [(T, value)], "reference": [(T, value)], "after": [(cycle, mean,
    sd)], "n": realisations, "n_particles": [...]}}}; only p_T target ``p_T`` if given."""
    series = [
        s
        for s in path_series(rows)
        if p_T is None
        or (s.p_T_target_kPa is not None and math.isclose(s.p_T_target_kPa, p_T, rel_tol=1e-9))
    ]
    columns: list[tuple] = []
    groups: list[str] = []
    out: dict[tuple, Any] = {}
    for s in series:
        col = (s.card, s.path, s.p_T_target_kPa, s.boundary)
        if col not in columns:
            columns.append(col)
        if s.group not in groups:
            groups.append(s.group)
        out[(col, s.group)] = _drawn(s)
    return {"columns": columns, "groups": groups, "series": out}


def _drawn(s: Series) -> dict[str, Any]:
    q, _ = main_quantity(s.boundary)
    fixed = s.boundary != "constant_stress"
    start = s.p_T_kPa["mean"] if fixed else 0.0
    ref_col = "p_eq14_kPa" if fixed else "eps_v_similarity"
    loop = [(0.0, start)] + [(g.T_end_K, g.mean.get(q)) for g in s.segments]
    reference = [(g.T_end_K, g.mean.get(ref_col)) for g in s.segments]
    after = [(g.cycle_end, g.mean.get(q), g.sd.get(q)) for g in after_cycles(s)]
    return {
        "loop": [(t, v) for t, v in loop if v is not None],
        "reference": [(t, v) for t, v in reference if v is not None],
        "after": [a for a in after if a[1] is not None],
        "n": s.n,
        "n_particles": s.n_particles,
    }


def _plot(data: dict[str, Any]) -> Any:
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.ticker import MaxNLocator

    ncols = len(data["columns"])
    fig, axes = plt.subplots(
        2, ncols, figsize=(max(3.6 * ncols, 6.0), 7.0), squeeze=False, layout="constrained"
    )
    colour = {g: COLOURS[i % len(COLOURS)] for i, g in enumerate(data["groups"])}
    labels: dict[str, str] = {}  # group -> legend label (N and realisations)
    cards = sorted({c[0] for c in data["columns"]})
    for j, col in enumerate(data["columns"]):
        card, path, p_T, boundary = col
        _, label = main_quantity(boundary)
        top, bottom = axes[0, j], axes[1, j]
        for g in data["groups"]:
            d = data["series"].get((col, g))
            if d is None:
                continue
            c = colour[g]
            n = ", ".join(map(str, d["n_particles"])) or "?"
            name = g.split("/", 1)[1] if "/" in g and len(cards) == 1 else g
            labels.setdefault(g, f"{name} (N = {n}, {d['n']} realisation{'s' * (d['n'] != 1)})")
            if d["loop"]:
                bottom.axhline(d["loop"][0][1], color=c, lw=0.6, ls=":")  # the p_T state
                top.plot(*zip(*d["loop"], strict=True), color=c, marker="o", ms=3, lw=1.0)
            if d["reference"]:
                top.plot(*zip(*d["reference"], strict=True), color=c, marker="x", ms=5,
                         ls="none")  # fmt: skip
            if d["after"]:
                x, y, sd = zip(*d["after"], strict=True)
                bottom.errorbar(x, y, yerr=[v or 0.0 for v in sd], color=c, marker="o", ms=3,
                                lw=1.0, capsize=2.5, elinewidth=0.8)  # fmt: skip
        p_text = f"{p_T:g} kPa" if p_T is not None else "?"
        where = f"{card}: " if len(cards) > 1 else ""  # one card: said once, in the title
        top.set_title(f"{where}{path} ({boundary.replace('_', ' ')}), p_T = {p_text}", fontsize=8)
        top.set_xlabel("T − T_0 [K]")
        top.set_ylabel(label)
        last = max((a[0] for g in data["groups"] for a in data["series"].get((col, g), {}).get(
            "after", [])), default=1)  # fmt: skip
        bottom.set_xlim(0.5, last + 0.5)
        bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
        bottom.set_title(f"{path}: after each full cycle (mean ± sd)", fontsize=8)
        bottom.set_xlabel("cycle")
        bottom.set_ylabel(label)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    handles = [Line2D([], [], color=colour[g], marker="o", ms=3, label=text)
               for g, text in labels.items()]  # fmt: skip
    # as many columns as fit the figure's width (about 18 characters an inch at 7 pt, plus the
    # marker): four long labels in one row ran off both edges
    longest = max((len(h.get_label()) for h in handles), default=1) + 6
    fits = max(1, int(fig.get_figwidth() * 18 // longest))
    fig.legend(handles=handles, loc="outside lower center", ncol=min(fits, len(handles)) or 1,
               fontsize=7, frameon=False)  # fmt: skip
    data["legend"] = [h.get_label() for h in handles]
    title = (
        "Temperature paths: DEM (o, lines) and the analytical reference (x: eq. (14) from "
        "each segment's start; ε_v: the similarity solution (1 + αT)³ − 1). Bottom: the value "
        "after each full cycle, the p_T state's value dotted; error bars ± 1 sd over the "
        "realisations (other seeds)"
    )
    if len(cards) == 1:
        title = f"{cards[0]}. {title}"
    fig.suptitle(textwrap.fill(title, int(fig.get_figwidth() * 14)), fontsize=9)
    return fig


def cycles_figure(
    rows: list[dict[str, Any]], out: Path, p_T: float | None = None
) -> tuple[list[Path], dict[str, Any]]:
    """cycles.png and cycles.pdf of the paths in ``rows`` under ``out`` ([] and nothing
    written when the rows hold no segment of a path)."""
    data = cycles_figure_data(rows, p_T)
    if not data["columns"]:
        return [], data
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = _plot(data)
    paths = save_figure(fig, Path(out), "cycles")
    plt.close(fig)
    return paths, data
