"""``thermodem predict --sizes / --grading``: eq. (14) beside its polydisperse generalisation.

The size distribution comes as the card states it (``--sizes uniform:0.25,0.75``, radii in mm,
see :func:`thermodem.sizes.parse`) or as a grading-curve CSV (``--grading FILE``: rows of sieve
size [mm], percent passing by mass; a header line and ``#`` comments are skipped). For each
(p_T, dT, packing) it prints dp of eq. (14) (one size: the radius cancels, so "with the mean
radius" is eq. 14 itself), dp of the generalised prediction under a uniform contact strain
(eq. T8, the default of :mod:`thermodem.theory_poly`) and under equal overlaps (eq. T11), both
with contacts shared as n_i n_j (R_i + R_j)^2, and their difference from eq. (14).
:func:`budget_lines` adds the generalised value to ``predict --from`` for a polydisperse packing.

Light: numpy, rich; e_T, Z_T as in ``predict`` (Table 4's are the paper's monodisperse packings).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from thermodem import predict as pr
from thermodem import sizes as sz
from thermodem import theory_poly


def read_grading(path: str | os.PathLike[str]) -> sz.Sizes:
    """A grading-curve CSV: ``size_mm, percent_passing`` per line (header and # lines skipped)."""
    p = os.fspath(path)
    try:
        with open(p, encoding="utf-8") as fh:
            lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"--grading {p}: cannot read ({exc.__class__.__name__}: {exc})") from None
    d, q = [], []
    header = True  # the first line with text may be a header
    for i, line in enumerate(lines, 1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        cells = [c.strip() for c in text.replace(";", ",").split(",")]
        try:
            a, b = (float(c) for c in cells)
        except ValueError:
            if header:
                header = False
                continue
            raise ValueError(
                f"--grading {p}:{i}: expected 'size_mm, percent_passing', got {line.strip()!r}"
            ) from None
        header = False
        d.append(a * 1e-3)
        q.append(b)
    try:
        return sz.grading(d, q)
    except ValueError as exc:
        raise ValueError(f"--grading {p}: {exc}") from None


def load(spec: str | None, grading_path: Any) -> sz.Sizes | None:
    """The distribution of ``--sizes`` or ``--grading`` (not both); None if neither."""
    if spec is not None and grading_path is not None:
        raise ValueError("give --sizes or --grading, not both")
    if grading_path is not None:
        return read_grading(grading_path)
    if spec is None:
        return None
    try:
        return sz.parse(spec)
    except ValueError as exc:
        raise ValueError(f"--sizes {spec!r}: {exc}") from None


def _pct(a: float, ref: float) -> float | None:
    return None if ref == 0.0 else 100.0 * (a - ref) / ref


def rows(
    sizes: sz.Sizes,
    mat: pr.MaterialSpec,
    packs: list[pr.PackingSpec],
    p_T: list[float],
    dTs: list[float],
) -> list[dict[str, Any]]:
    """eq. (14)'s records of ``predict.forward`` with the generalised dp added (kPa)."""
    out = pr.forward(mat, packs, p_T, dTs)
    r, n = sizes.nodes()
    for row in out:
        P = float(pr.theory.packing_variable(row["e_T"], row["Z_T"]))
        args = (row["p_T_kPa"] * 1e3, row["dT_K"], mat.M_Pa, P, mat.alpha_per_K, r, n)
        for ov in theory_poly.OVERLAPS:
            dp = float(theory_poly.predict_poly(*args, overlap=ov).dp_Pa) / 1e3
            row[f"dp_{ov}_kPa"] = dp
            row[f"diff_{ov}_percent"] = _pct(dp, row["dp_kPa"])
    return out


def describe(sizes: sz.Sizes) -> dict[str, Any]:
    r, n = sizes.nodes()
    return {
        "kind": sizes.kind,
        "by": sizes.by,
        "radius_min_mm": sizes.r_min * 1e3,
        "radius_max_mm": sizes.r_max * 1e3,
        "radius_mean_mm": sizes.mean * 1e3,
        "width": sizes.width,
        "kappa": theory_poly.size_factor(r, n),
    }


def command(
    sizes: sz.Sizes,
    p_T_kPa: list[float],
    dT_K: list[float] | None,
    mat: pr.MaterialSpec,
    packs: list[pr.PackingSpec],
    *,
    digits: int | None,
    as_json: bool,
) -> pr.Output:
    """The side-by-side table (or JSON) of eq. (14) and the generalised prediction."""
    dTs = pr.DEFAULT_DT_K if dT_K is None else dT_K
    recs = rows(sizes, mat, packs, p_T_kPa, dTs)
    warnings = pr.hertz_warnings(mat, recs)
    info = describe(sizes)
    if as_json:
        payload = pr.as_json_payload(mat, recs, False)
        payload["model"] += "; generalised to a size distribution (docs/theory.md)"
        payload["sizes"] = info
        return pr.Output(pr._json_text(payload), warnings)
    return pr.Output(_table(info, mat, recs, 3 if digits is None else digits, warnings))


def _table(info, mat, recs, digits, warnings) -> Any:
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    head = Text(
        "dp = p_{T+dT} - p_T [kPa], centres fixed: eq. (14) and its polydisperse generalisation\n"
        f"sizes: {info['kind']} by {info['by']}, R = {info['radius_min_mm']:.4g}-"
        f"{info['radius_max_mm']:.4g} mm (mean {info['radius_mean_mm']:.4g} mm, width "
        f"{info['width']:.3g}), size factor kappa = {info['kappa']:.5f}\n"
        f"{mat.name}: G = {mat.G_GPa:g} GPa, nu = {mat.nu:g}, alpha = {mat.alpha_per_K:g} 1/K"
    )
    t = Table()
    for name in (
        "p_T [kPa]",
        "dT [K]",
        "packing",
        "eq. (14)",
        "strain",
        "vs (14)",
        "equal",
        "vs (14)",
    ):
        t.add_column(Text(name), justify="left" if name == "packing" else "right")

    def pct(v: float | None) -> str:
        return "—" if v is None else f"{v:+.2f}%"

    for r in recs:
        t.add_row(
            f"{r['p_T_kPa']:g}",
            f"{r['dT_K']:g}",
            r["packing"],
            f"{r['dp_kPa']:.{digits}f}",
            f"{r['dp_strain_kPa']:.{digits}f}",
            pct(r["diff_strain_percent"]),
            f"{r['dp_equal_kPa']:.{digits}f}",
            pct(r["diff_equal_percent"]),
        )
    legend = Text(
        "eq. (14): one size (the radius cancels: eq. 14 with the mean radius); strain: uniform "
        "contact strain, eq. (14) with kappa P (eq. T8); equal: one overlap for every contact "
        "(eq. T11); contacts shared as n_i n_j (R_i + R_j)^2 (eq. T3); e_T, Z_T of the packing"
    )
    return Group(head, t, legend, *(Text(f"warning: {w}") for w in warnings))


def from_radii(radii: np.ndarray, bins: int = sz.NODES) -> sz.Sizes:
    """The number distribution of a packing's radii, merged into at most ``bins`` sizes."""
    r = np.sort(np.asarray(radii, dtype=np.float64))
    groups = np.array_split(np.arange(r.size), min(bins, r.size))
    rr = np.array([r[g].mean() for g in groups])
    w = np.array([g.size for g in groups], dtype=np.float64)
    return sz.Sizes(kind="packing", by="number", radii=rr, number=w / w.sum())


def contact_kappa(state: Any) -> float | None:
    """kappa of eq. (T7) with the packing's own contacts for the pair weights:
    mean_c[sqrt(R*_c) S_c^(5/2)] / (4 E[R^3]); None without contacts."""
    from thermodem.budget import near_pairs

    r = np.asarray(state.radius, dtype=np.float64)
    pairs = near_pairs(state.x, r, state.box)
    ri, rj = r[pairs.i], r[pairs.j]
    s = ri + rj
    c = pairs.dist < s
    if not np.any(c):
        return None
    g = np.sqrt(ri[c] * rj[c] / s[c]) * s[c] ** 2.5
    return float(np.mean(g)) / (4.0 * float(np.mean(r**3)))


def budget_lines(b: Any, state: Any) -> list[dict[str, Any]]:
    """The generalised prediction from the packing's own p_T, e, Z and radii, per dT of the
    budget ``b``: uniform strain with contacts shared as assumed (eq. T3, ``strain``) and as the
    packing shares them (its contacts' kappa, ``strain_contacts``), and equal overlaps
    (``equal``); each with its difference from step 4 (the DEM Fix), in percent."""
    pk, m = b.packing, b.material
    kc = contact_kappa(state)
    if pk.n_contacts == 0 or pk.e <= 0.0 or kc is None:
        return []
    r, n = from_radii(state.radius).nodes()
    P = float(pr.theory.packing_variable(pk.e, pk.Z))
    M = m.G / (1.0 - m.nu)
    kappa = theory_poly.size_factor(r, n)
    out = []
    for row in b.rows:
        args = (pk.p_T_Pa, row.dT_K, M, P, m.alpha)
        dp = {
            "strain": theory_poly.predict_poly(*args, r, n).dp_Pa,
            "strain_contacts": pr.theory.predict(pk.p_T_Pa, row.dT_K, M, kc * P, m.alpha).dp_Pa,
            "equal": theory_poly.predict_poly(*args, r, n, overlap="equal").dp_Pa,
        }
        ref = row.dp_Pa["exact_branches"]
        out.append(
            {
                "dT_K": row.dT_K,
                "kappa": kappa,
                "kappa_contacts": kc,
                "dp_kPa": {k: float(v) / 1e3 for k, v in dp.items()},
                "dp_diff_vs_step4_percent": {
                    k: None if not ref else 100.0 * (float(v) - ref) / ref for k, v in dp.items()
                },
            }
        )
    return out


def render_budget(gen: list[dict[str, Any]], digits: int) -> Any:
    """The generalised rows of ``predict --from``: dp [kPa] and the difference from step 4."""
    from rich.table import Table
    from rich.text import Text

    g0 = gen[0]
    t = Table(
        title=f"generalised eq. (14), docs/theory.md: kappa = {g0['kappa']:.5f} (eq. T3), "
        f"{g0['kappa_contacts']:.5f} (this packing's contacts)"
    )
    t.add_column(Text("dT [K]"), justify="right")
    for name in ("strain", "vs 4", "strain, contacts", "vs 4", "equal", "vs 4"):
        t.add_column(Text(name), justify="right")
    for g in gen:
        cells = []
        for k in ("strain", "strain_contacts", "equal"):
            d = g["dp_diff_vs_step4_percent"][k]
            cells += [f"{g['dp_kPa'][k]:.{digits}f}", "—" if d is None else f"{d:+.3f}%"]
        t.add_row(f"{g['dT_K']:g}", *cells)
    return t
