"""The generalised predictions against the DEM over realisations: size distributions and mixtures.

For every heating row of a summary that carries the generalised prediction (a sample with a
``size_distribution``: eq. T8; with ``species``: eq. T28 of docs/theory.md; the column
``difference_generalised_percent`` of ``runner.summary``), :func:`generalised_groups` gathers the
realisations of one sample (``match.base_name``: ``w3_1``, ``w3_2``, ... share the group
``w3``) at one (p_T target, ΔT, mode) and gives the mean and standard deviation of the DEM's dp and of both
differences (dp_pred - dp_DEM) / dp_DEM: eq. (14) (a mixture: with its mean values, T26) and the
generalised prediction, as Tables 5-6 measure them. ``thermodem table`` writes them into
tables.md (:func:`generalised_table`) and ``generalised.csv`` (:func:`generalised_csv`).
"""

from __future__ import annotations

import csv
import io
from typing import Any

from thermodem.report.match import base_name
from thermodem.report.rows import mean_sd
from thermodem.report.tables import PlainTable

BAND = 7.0  # |difference| the paper's monodisperse packings keep eq. (14) within (issue 24)


def generalised_groups(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One record per (card, group, p_T target, ΔT, mode) with a generalised prediction."""
    keyed: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        if r.get("stage") != "heat" or r.get("difference_generalised_percent") is None:
            continue
        if r.get("difference_percent") is None:
            continue
        k = (r.get("card"), base_name(str(r.get("sample"))), r.get("p_T_target_kPa"), r["dT_K"],
             r.get("mode"))  # fmt: skip
        keyed.setdefault(k, []).append(r)
    out = []
    for (card, group, p_T, dT, mode), rs in keyed.items():
        dp = mean_sd([r["dp_kPa"] for r in rs])
        eq = mean_sd([r["difference_percent"] for r in rs])
        gen = mean_sd([r["difference_generalised_percent"] for r in rs])
        out.append(
            {
                "card": card,
                "group": group,
                "n": len(rs),
                "p_T_target_kPa": p_T,
                "dT_K": dT,
                "mode": mode,
                "dp_kPa": dp[0],
                "dp_sd_kPa": dp[1],
                "difference_eq14_percent": eq[0],
                "difference_eq14_sd": eq[1],
                "difference_generalised_percent": gen[0],
                "difference_generalised_sd": gen[1],
            }
        )
    order = {"fix": 0, "release": 1}
    out.sort(key=lambda g: (str(g["card"]), g["group"], order.get(g["mode"], 2),
                            g["p_T_target_kPa"] or 0.0, g["dT_K"]))  # fmt: skip
    return out


def _pm(mean: float, sd: float | None, digits: int = 2, unit: str = " %") -> str:
    return (
        f"{mean:+.{digits}f}{unit}" if sd is None else f"{mean:+.{digits}f} ± {sd:.{digits}f}{unit}"
    )


def generalised_table(rows: list[dict[str, Any]]) -> PlainTable | None:
    """The groups as a plain table (None without any)."""
    gs = generalised_groups(rows)
    if not gs:
        return None
    cols = ("card", "sample", "n", "p_T [kPa]", "ΔT [K]", "mode", "Δp DEM [kPa]", "eq. (14)",
            "generalised", "within ±7 %")  # fmt: skip
    body = []
    for g in gs:
        inside = abs(g["difference_generalised_percent"]) <= BAND  # a Fix criterion
        body.append(
            (
                str(g["card"]),
                g["group"],
                str(g["n"]),
                f"{g['p_T_target_kPa']:g}",
                f"{g['dT_K']:g}",
                str(g["mode"]),
                f"{g['dp_kPa']:.4g}",
                _pm(g["difference_eq14_percent"], g["difference_eq14_sd"]),
                _pm(g["difference_generalised_percent"], g["difference_generalised_sd"]),
                ("yes" if inside else "no") if g["mode"] == "fix" else "—",
            )
        )
    note = (
        "difference = (Δp_pred − Δp_DEM)/Δp_DEM, mean ± sd over the realisations (n); eq. (14): "
        "the material's, a mixture's with its solid-volume means (T26); generalised: T8 for a "
        "size distribution, T28 for a mixture (docs/theory.md). The generalisation is a Fix "
        f"prediction; its Release rows are for comparison. within ±{BAND:g} %: the band eq. (14) "
        "keeps on the paper's monodisperse packings (Fix), for the mean."
    )
    return PlainTable("Size distributions and mixtures: eq. (14) and its generalisation", cols,
                      body, note=note)  # fmt: skip


def generalised_csv(rows: list[dict[str, Any]]) -> str | None:
    """The groups as CSV (floats as repr), or None."""
    gs = generalised_groups(rows)
    if not gs:
        return None
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(gs[0]))
    for g in gs:
        w.writerow(
            ["" if v is None else repr(v) if isinstance(v, float) else v for v in g.values()]
        )
    return buf.getvalue()
