"""The polydisperse and mixed samples' heating table: the DEM, eq. (14) and its generalisation.

For every heating row of a sample whose card gives a ``size_distribution``, :func:`poly_table`
adds the generalised prediction of :mod:`thermodem.theory_poly` (uniform contact strain, contacts
shared as n_i n_j (R_i + R_j)^2: eq. T8 of docs/theory.md); for a sample of ``species`` (a
mixture), that of :mod:`thermodem.theory_mix` with equal contact forces (eq. T28). Both from the same measured p_T,
e_T, Z_T as the eq. (14) column, with both differences (dp_pred - dp_DEM) / dp_DEM as in
Tables 5-6.
``run_summary`` prints it after the heating table; the rows are ``runner.summary`` rows.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def generalised_rows(card: Mapping[str, Any], rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The heating rows of polydisperse samples, with ``dp_generalised_kPa`` and
    ``difference_generalised_percent`` added (rows without a measured e_T, Z_T are skipped)."""
    from thermodem import theory
    from thermodem.generalise import columns, distributions

    dists = distributions(card)
    if not dists:
        return []
    out = []
    for r in rows:
        if r.get("stage") != "heat" or r.get("sample") not in dists or r.get("e_T") is None:
            continue
        P = float(theory.packing_variable(r["e_T"], r["Z_T"]))
        args = (dists[r["sample"]], card.get("material", {}), r["p_T_Pa"], r["dT_K"], P)
        out.append({**r, **columns(*args, r.get("dp_kPa"))})
    return out


def poly_table(card: Mapping[str, Any] | None, rows: list[dict[str, Any]]) -> Any | None:
    """The rich table, or None when no sample of the card has a size distribution."""
    from rich.table import Table
    from rich.text import Text

    gen = generalised_rows(card or {}, rows)
    if not gen:
        return None
    t = Table(
        title=Text(
            f"{(card or {}).get('name', '')}: size distributions and mixtures. Δp [kPa] of the "
            "DEM, eq. (14) (a mixture: with mean values, T26) and the generalised prediction "
            "(docs/theory.md: T8; a mixture T28) from the measured p_T, e_T, Z_T; diff = "
            "(Δp_pred − Δp_DEM)/Δp_DEM"
        ),
        title_justify="left",
    )
    for c in (
        "sample",
        "p_T [kPa]",
        "ΔT [K]",
        "mode",
        "Δp DEM",
        "Δp eq14",
        "diff",
        "Δp gen",
        "diff",
    ):
        t.add_column(Text(c), justify="left" if c in ("sample", "mode") else "right")

    def f(v: Any, d: int, unit: str = "") -> str:
        return "—" if v is None else f"{v:.{d}f}{unit}"

    for r in gen:
        t.add_row(
            Text(r["sample"]),
            f(r.get("p_T_kPa"), 3),
            f"{r['dT_K']:g}",
            Text(str(r.get("mode"))),
            f(r.get("dp_kPa"), 4),
            f(r.get("dp_analytical_kPa"), 4),
            f(r.get("difference_percent"), 2, "%"),
            f(r["dp_generalised_kPa"], 4),
            f(r["difference_generalised_percent"], 2, "%"),
        )
    return t
