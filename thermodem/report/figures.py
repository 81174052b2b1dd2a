"""Fig. 1 from any results: the difference between eq. (14) and DEM, and p_{T+dT}, against dT.

One column per p_T; one row of panels per mode (Fix, Release) with the difference in dp,
(dp_analytical - dp_DEM) / dp_DEM [%] as in the paper's Tables 5 and 6, and a last row with
p_{T+dT} (Fix solid, Release dashed). One colour per sample group (:func:`thermodem.report.rows.
group`: a paper row such as Dense, or ``<card>/<sample>``); ours are the mean over the group's
realisations with +- 1 standard deviation as error bars, the paper's values (open markers) stand
beside ours only where the experiment is the paper's (:mod:`thermodem.report.match`): differences
from Tables 5 and 6, p from Table 3 (lattices) or recovered from Tables 4-6 as
p_T + dp_analytical / (1 + difference) with eq. (14) from Table 4's e_T, Z_T (random). The legend
states each group's N and number of realisations, the title the material.

:func:`figure_data` gathers what is drawn (and raises :class:`NothingToDraw` when the results hold
no heating or cooling at the p_T asked for); :func:`figure` draws it into ``fig1.png`` and
``fig1.pdf`` (the PDF without a creation date, so the same results give the same bytes).
:func:`every_figure` draws Fig. 1 and the figure of temperature paths, whichever the results
hold (``thermodem plot`` and ``table --figure``).
matplotlib is imported only here, only when drawing.
"""

from __future__ import annotations

import contextlib
import math
import os
import secrets
import textwrap
from pathlib import Path
from typing import Any

from thermodem import theory
from thermodem.report.match import (
    LATTICE_ROWS,
    MODES,
    PAPER_ROWS,
    RANDOM_ROWS,
    glass_M_alpha,
    paper_value,
)
from thermodem.report.rows import group, index, num

# the paper's rows keep their colours whatever else is drawn; other groups take the rest in turn
PAPER_COLOURS = {"dense": "C0", "medium": "C1", "loose": "C2", "fcc": "0.25", "sc": "C5"}
OTHER_COLOURS = ("C3", "C4", "C6", "C8", "C9", "C7")
PAPER_TABLES = {
    "fix": "table5_fix_difference_percent",
    "release": "table6_release_difference_percent",
}


class NothingToDraw(ValueError):
    """The results hold no heating or cooling case (at the p_T asked for): no figure."""


def _order(label: str, paper_row: str | None) -> tuple:
    return (0, PAPER_ROWS.index(paper_row), "") if paper_row else (1, 0, label)


def _select_p_T(heats: dict[tuple, Any], p_T: float | None) -> list[float]:
    available = sorted({k[2] for k in heats})
    if not available:
        raise NothingToDraw("nothing to draw: the results hold no heating or cooling case")
    if p_T is None:
        return available
    chosen = [p for p in available if math.isclose(p, p_T, rel_tol=1e-9)]
    if not chosen:
        raise NothingToDraw(
            f"nothing to draw at p_T = {p_T:g} kPa: the results hold heating or cooling at "
            f"p_T = {', '.join(f'{p:g}' for p in available)} kPa (choose one with --pT)"
        )
    return chosen


def _paper_points(row: str, mode: str, p_T: float) -> list[dict[str, float]]:
    """The paper's (dT, p, difference) at p_T for a paper row (see the module docstring)."""
    M, alpha = glass_M_alpha()
    pts = []
    if row in LATTICE_ROWS and mode == "fix":
        for dT in (0, 1, 10, 50):
            p = paper_value("table3_dem_p_kPa", row, p_T, dT)
            if p is not None:
                pts.append({"dT": float(dT), "p": float(p), "diff": None})
    ref = paper_value("table4_random_state", row, p_T, None) if row in RANDOM_ROWS else None
    if ref is not None:
        P = float(theory.packing_variable(ref["e_T"], ref["Z_T"]))
        pts.append({"dT": 0.0, "p": float(p_T), "diff": None})
        for dT in (1, 10, 50):
            diff = paper_value(PAPER_TABLES[mode], row, p_T, dT)
            if diff is not None:
                dp_ana = float(theory.predict(p_T * 1e3, dT, M, P, alpha).dp_Pa) / 1e3
                pts.append(
                    {"dT": float(dT), "p": p_T + dp_ana / (1.0 + diff / 100.0), "diff": diff}
                )
    return pts


def figure_data(rows: list[dict[str, Any]], p_T: float | None = None) -> dict[str, Any]:
    """What the figure draws: ``p_T_kPa`` (the columns), ``modes`` (the difference rows) and
    ``groups``: label -> {paper_row, n_particles (list), n (realisations), material, series,
    paper}; ``series[(mode, p_T)]`` and ``paper[(mode, p_T)]`` are lists of points {dT, p, p_sd,
    diff, diff_sd, n} sorted by dT, ours starting with the compressed state at dT = 0."""
    idx = index(rows, by_group=True)
    heats = {k: r for k, r in idx.items() if k[1] == "heat" and None not in (k[2], k[3]) and k[4]}
    columns = _select_p_T(heats, p_T)
    modes = [m for m in MODES if any(k[4] == m and k[2] in columns for k in heats)]
    info = {group(r): r for r in rows if r.get("stage") == "heat"}
    groups: dict[str, Any] = {}
    for (label, _, pT, dT, mode), r in heats.items():
        if pT not in columns:
            continue
        g = groups.setdefault(label, _group_entry(label, info[label], rows))
        pts = g["series"].setdefault((mode, pT), [])
        if not pts:
            st = idx.get((label, "state", pT, None, None))
            if st is not None and num(st.get("p_kPa")) is not None:
                pts.append(_point(0.0, st, diff=False))
            if g["paper_row"] and (mode, pT) not in g["paper"]:
                g["paper"][(mode, pT)] = _paper_points(g["paper_row"], mode, pT)
        g["n"] = max(g["n"], int(r.get("n", 1)))
        if dT == 0 and pts and pts[0]["dT"] == 0:
            continue  # a 0 K heating leaves the compressed state: drawn once
        pts.append(_point(dT, r, diff=True))
    for g in groups.values():
        for pts in (*g["series"].values(), *g["paper"].values()):
            pts.sort(key=lambda pt: pt["dT"])
    ordered = sorted(groups.items(), key=lambda kv: _order(kv[0], kv[1]["paper_row"]))
    return {"p_T_kPa": columns, "modes": modes, "groups": dict(ordered)}


def _group_entry(label: str, r: dict[str, Any], rows: list[dict[str, Any]]) -> dict[str, Any]:
    ns = sorted({int(x["n_particles"]) for x in rows if x.get("n_particles") and group(x) == label})
    return {
        "paper_row": r.get("paper_row"),
        "n_particles": ns,
        "n": 1,
        "material": r.get("material", "material unknown"),
        "series": {},
        "paper": {},
    }


def _point(dT: float, r: dict[str, Any], diff: bool) -> dict[str, Any]:
    return {
        "dT": float(dT),
        "p": num(r.get("p_kPa")),
        "p_sd": num(r.get("p_kPa_sd")),
        "diff": num(r.get("difference_percent")) if diff else None,
        "diff_sd": num(r.get("difference_percent_sd")) if diff else None,
        "n": int(r.get("n", 1)),
    }


def _legend_label(label: str, g: dict[str, Any]) -> str:
    n = ", ".join(str(x) for x in g["n_particles"]) or "?"
    real = f", {g['n']} realisations" if g["n"] > 1 else ""
    return f"{label} (N = {n}{real})"


def _draw(ax: Any, pts: list[dict[str, Any]], col: str, colour: str, **style: Any) -> None:
    pts = [p for p in pts if p[col] is not None]
    if not pts:
        return
    x = [p["dT"] for p in pts]
    y = [p[col] for p in pts]
    err = [p.get(f"{col}_sd") or 0.0 for p in pts]
    if any(err):
        ax.errorbar(x, y, yerr=err, color=colour, capsize=2.5, elinewidth=0.8, **style)
    else:
        ax.plot(x, y, color=colour, **style)


def _panels(data: dict[str, Any]) -> tuple[Any, Any]:
    import matplotlib.pyplot as plt

    ncols, nrows = len(data["p_T_kPa"]), len(data["modes"]) + 1
    width = max(4.0 * ncols + 0.6, 9.0)  # room for the title and the legend with one column
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(width, 3.0 * nrows + 2.0), squeeze=False, layout="constrained"
    )
    for i in range(nrows - 1):  # the differences: one scale per mode
        for ax in axes[i, 1:]:
            ax.sharey(axes[i, 0])
    return fig, axes


def _plot(data: dict[str, Any]) -> Any:
    from matplotlib.lines import Line2D

    fig, axes = _panels(data)
    others = iter(OTHER_COLOURS * (1 + len(data["groups"]) // len(OTHER_COLOURS)))
    handles = []
    any_paper = False
    for label, g in data["groups"].items():
        c = PAPER_COLOURS[g["paper_row"]] if g["paper_row"] else next(others)
        handles.append(Line2D([], [], color=c, marker="o", label=_legend_label(label, g)))
        for j, pT in enumerate(data["p_T_kPa"]):
            for i, mode in enumerate(data["modes"]):
                ours = g["series"].get((mode, pT), [])
                paper = g["paper"].get((mode, pT), [])
                any_paper = any_paper or bool(paper)
                _draw(axes[i, j], ours, "diff", c, marker="o", ms=4, lw=1.2)
                _draw(axes[i, j], paper, "diff", c, marker="s", ms=6, mfc="none", ls=":", lw=0.8)
                ls, mk = ("-", "o") if mode == "fix" else ("--", "^")
                _draw(axes[-1, j], ours, "p", c, marker=mk, ms=4, lw=1.2, ls=ls)
                _draw(axes[-1, j], paper, "p", c, marker="s" if mode == "fix" else "D", ms=6,
                      mfc="none", ls="none")  # fmt: skip
    _label_axes(axes, data)
    handles += _style_handles(data, any_paper)
    width = fig.get_figwidth()
    ncol = 3 if width >= 12 else 2
    fig.legend(handles=handles, loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)
    data["legend"] = [h.get_label() for h in handles]
    data["title"] = _title(data)
    fig.suptitle(textwrap.fill(data["title"], int(width * 15)), fontsize=9)
    return fig


def _style_handles(data: dict[str, Any], any_paper: bool) -> list[Any]:
    from matplotlib.lines import Line2D

    k = {"color": "0.3", "ms": 6}
    out = [Line2D([], [], marker="o", **k, label="this work: DEM against eq. (14), mean ± sd")]
    if any_paper:
        out.append(
            Line2D(
                [],
                [],
                marker="s",
                mfc="none",
                ls=":",
                **k,
                label="paper: Tables 5, 6 (p: Table 3, or from Tables 4-6)",
            )
        )
    if "fix" in data["modes"]:
        out.append(Line2D([], [], ls="-", marker="o", **k, label="Fix (bottom row)"))
    if "release" in data["modes"]:
        out.append(Line2D([], [], ls="--", marker="^", **k, label="Release (bottom row)"))
    return out


def _label_axes(axes: Any, data: dict[str, Any]) -> None:
    pts = (pt for g in data["groups"].values() for s in g["series"].values() for pt in s)
    cooling = any(pt["dT"] < 0 for pt in pts)
    for j, pT in enumerate(data["p_T_kPa"]):
        for i, mode in enumerate(data["modes"]):
            ax = axes[i, j]
            ax.axhline(0.0, color="0.6", lw=0.6)
            ax.set_title(rf"{mode.capitalize()}, $p_T$ = {pT:g} kPa", fontsize=9)
        axes[-1, j].set_title(rf"$p_{{T+\Delta T}}$, $p_T$ = {pT:g} kPa", fontsize=9)
        axes[-1, j].set_xlabel(r"$\Delta T$ [K]" + (" (< 0: cooling)" if cooling else ""))
        for ax in axes[:, j]:
            ax.grid(alpha=0.3)
    for i, mode in enumerate(data["modes"]):
        axes[i, 0].set_ylabel(f"Differences in Δp ({mode.capitalize()}) [%]")
    axes[-1, 0].set_ylabel(r"$p_{T+\Delta T}$ [kPa]")


def _title(data: dict[str, Any]) -> str:
    materials = sorted({g["material"] for g in data["groups"].values()})
    mat = (
        materials[0]
        if len(materials) == 1
        else "; ".join(f"{label}: {g['material']}" for label, g in data["groups"].items())
    )
    return (
        "Differences in Δp between the analytical solution (eq. 14, from each sample's measured "
        "p_T, e_T, Z_T) and DEM: (Δp_analytical − Δp_DEM) / Δp_DEM;\npositive = eq. (14) "
        "predicts a larger |Δp|. Error bars: ± 1 standard deviation over the realisations "
        f"(other seeds). Material: {mat}"
    )


def figure(
    rows: list[dict[str, Any]], out: Path, p_T: float | None = None
) -> tuple[list[Path], dict]:
    """Fig. 1 of ``rows`` at every p_T (or only ``p_T`` [kPa]), written as fig1.png and fig1.pdf
    under ``out``. Returns (paths, plotted data: `figure_data` with the ``title`` and the
    ``legend`` labels drawn); raises :class:`NothingToDraw` (nothing
    written) when there is no heating or cooling case to draw."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = figure_data(rows, p_T)
    fig = _plot(data)
    paths = save_figure(fig, Path(out), "fig1")
    plt.close(fig)
    return paths, data


def save_figure(fig: Any, out: Path, stem: str) -> list[Path]:
    """``fig`` as ``<out>/<stem>.png`` and ``.pdf``, each written atomically; the PDF without a
    creation date (the same results give the same bytes)."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        target = out / f"{stem}.{ext}"
        tmp = target.with_name(f".{target.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
        try:
            meta = {"CreationDate": None} if ext == "pdf" else {}
            fig.savefig(tmp, format=ext, dpi=150, metadata=meta)
            os.replace(tmp, target)
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        paths.append(target)
    return paths


def every_figure(rows: list[dict[str, Any]], out: Path, p_T: float | None = None) -> list[Path]:
    """Every figure the rows can give: Fig. 1 (heating and cooling cases) and ``cycles``
    (temperature paths, :mod:`thermodem.report.cycles_plot`); raises :class:`NothingToDraw`
    (nothing written) when they hold neither."""
    from thermodem.report.cycles_plot import cycles_figure, cycles_figure_data

    has_paths = bool(cycles_figure_data(rows, p_T)["columns"])
    paths: list[Path] = []
    try:
        paths += figure(rows, out, p_T)[0]
    except NothingToDraw:
        if not has_paths:
            raise
    if has_paths:
        paths += cycles_figure(rows, out, p_T)[0]
    return paths
