"""Output of the error budget: :func:`as_json` (full precision, kPa and K) and :func:`render`
(a rich table: heading, one row per dT and step, the legend and notes)."""

from __future__ import annotations

from typing import Any

import numpy as np

from thermodem.budget.source import Source
from thermodem.budget.steps import STEP_DESCRIPTIONS, STEPS, Budget


def _kPa(v: float | None) -> float | None:
    return None if v is None else v / 1e3


def _notes(src: Source, b: Budget) -> list[str]:
    notes = []
    pk = b.packing
    if not pk.monodisperse:
        notes.append(
            f"polydisperse (R {pk.radius_min_m * 1e3:.4g}-{pk.radius_max_m * 1e3:.4g} mm): eq. (14) "
            "assumes equal spheres (i); steps 2-4 use each contact's R* and R_i + R_j"
        )
    s = src.state
    if not np.array_equal(s.radius, s.radius0):
        notes.append(
            "the file's radii differ from its reference radii: dT counts from the radii as found"
        )
    rec = src.recorded.get("p_kPa")
    if isinstance(rec, float) and rec > 0:
        rel = abs(pk.p_T_Pa / 1e3 - rec) / rec
        if rel > 1e-6:
            notes.append(
                f"the file records p = {rec:.6g} kPa; the virial here gives {pk.p_T_Pa / 1e3:.6g} "
                f"kPa ({100 * rel:.3g} % apart): another material?"
            )
    if pk.n_contacts == 0:
        notes.append("no contacts at T: eq. (14) needs Z > 0 (step 1 undefined)")
    elif pk.e <= 0.0:
        notes.append(
            f"e = {pk.e:.4g} <= 0 (overlaps fill the cell): eq. (14) is undefined (step 1)"
        )
    return notes


def as_json(src: Source, b: Budget) -> dict[str, Any]:
    """Everything at full precision, kPa and K."""
    pk = b.packing
    m = b.material
    steps = [
        {"step": k + 1, "key": key, "removes": rem, "description": STEP_DESCRIPTIONS[key]}
        for k, (key, _, rem) in enumerate(STEPS)
    ]
    results = []
    for row in b.rows:
        diff = row.diff_percent()
        dp = row.dp_Pa
        results.append(
            {
                "dT_K": row.dT_K,
                "steps": [
                    {
                        "step": k + 1,
                        "key": key,
                        "p_kPa": _kPa(row.p_Pa[key]),
                        "dp_kPa": _kPa(dp[key]),
                        "dp_diff_vs_step4_percent": diff[key],
                        "contacts": row.contacts[key],
                    }
                    for k, (key, _, _) in enumerate(STEPS)
                ],
                "assumption_percent": row.assumption_percent(),
                "contacts_lost": row.contacts_lost,
                "contacts_new": row.contacts_new,
                "eq14_contacts_open": row.eq14_contacts_open,
                "max_overlap_over_Rstar": row.max_overlap_over_Rstar,
                "warnings": list(row.warnings),
            }
        )
    return {
        "model": "error budget of eq. (14) (Morimoto et al.), particle centres fixed",
        "source": {"path": src.path, "format": src.format},
        "units": {"stress": "kPa", "temperature": "K", "G": "GPa", "alpha": "1/K", "length": "m"},
        "material": {
            "name": src.material_name,
            "origin": src.material_origin,
            "G_GPa": m.G / 1e9,
            "nu": m.nu,
            "alpha_per_K": m.alpha,
            "M_GPa": m.G / (1.0 - m.nu) / 1e9,
            **({"species": _species(src.state)} if src.state.mixed else {}),
        },
        "packing": {
            "n_particles": pk.n_particles,
            "n_contacts": pk.n_contacts,
            "Z": pk.Z,
            "e": pk.e,
            "p_T_kPa": pk.p_T_Pa / 1e3,
            "volume_m3": pk.volume_m3,
            "radius_mean_m": pk.radius_mean_m,
            "radius_min_m": pk.radius_min_m,
            "radius_max_m": pk.radius_max_m,
            "monodisperse": pk.monodisperse,
            "mean_overlap_over_R": pk.mean_overlap_over_R,
            "max_overlap_over_Rstar": pk.max_overlap_over_Rstar,
            "warnings": list(pk.warnings),
        },
        "steps": steps,
        "notes": _notes(src, b),
        "results": results,
    }


def _pct(v: float | None) -> str:
    if v is None:
        return "—"
    if v == 0.0:
        return "0"
    return f"{v:+.3f}%"


def render(src: Source, b: Budget, digits: int = 3) -> Any:
    """Heading (file, material, the packing at T), one table row per (dT, step), the legend."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    pk = b.packing
    m = b.material
    fmt = "LAMMPS data, atom_style sphere" if src.format == "lammps-data" else "H5MD snapshot"
    radius = (
        f"R = {pk.radius_mean_m * 1e3:.4g} mm"
        if pk.monodisperse
        else f"R = {pk.radius_min_m * 1e3:.4g}-{pk.radius_max_m * 1e3:.4g} mm"
    )
    head = Text(
        "Error budget of eq. (14): p_{T+dT} [kPa], particle centres fixed\n"
        f"{src.path} ({fmt})\n"
        f"N = {pk.n_particles}, {pk.n_contacts} contacts, Z = {pk.Z:.4g}, e = {pk.e:.4f}, "
        f"{radius}\n"
        f"p_T = {pk.p_T_Pa / 1e3:.{digits}f} kPa (virial), mean overlap/R = "
        f"{pk.mean_overlap_over_R:.3g}\n" + _material_line(src, m)
    )
    table = Table()
    for name, just in (
        ("dT [K]", "right"),
        ("step", "left"),
        ("p [kPa]", "right"),
        ("dp [kPa]", "right"),
        ("dp vs 4", "right"),
        ("contacts", "right"),
    ):
        table.add_column(Text(name), justify=just)
    warned = []
    for row in b.rows:
        diff = row.diff_percent()
        dp = row.dp_Pa
        for k, (key, label, rem) in enumerate(STEPS):
            p = row.p_Pa[key]
            ptxt = "—" if p is None else f"{p / 1e3:.{digits}f}"
            if key == "eq14" and row.eq14_contacts_open:
                ptxt += " open"
            dtxt = "—" if dp[key] is None else f"{dp[key] / 1e3:.{digits}f}"
            c = str(row.contacts[key])
            if key == "own_overlaps" and row.contacts_lost:
                c = f"-{row.contacts_lost} {c}"
            if key == "closed_contacts" and row.contacts_new:
                c = f"+{row.contacts_new} {c}"
            table.add_row(
                f"{row.dT_K:g}" if k == 0 else "",
                f"{k + 1} {label}" + (f" -{rem}" if rem else ""),
                ptxt,
                dtxt,
                _pct(diff[key]),
                c,
                end_section=k == len(STEPS) - 1,
            )
        if row.warnings:
            warned.append(f"dT = {row.dT_K:g} K: {row.warnings[0]}")
    legend = [f"{k + 1} {STEP_DESCRIPTIONS[key]}" for k, (key, _, _) in enumerate(STEPS)]
    legend.append("dp vs 4 = (dp - dp_4)/dp_4, Table 5's measure; contacts: -opened, +closed")
    parts: list[Any] = [head, table, Text("\n".join(legend))]
    notes = (
        _notes(src, b) + [f"warning: {w}" for w in pk.warnings] + [f"warning: {w}" for w in warned]
    )
    if notes:
        parts.append(Text("\n".join(notes)))
    return Group(*parts)


def _species(state: Any) -> list[dict[str, Any]]:
    """A mixture's species: index, particles, solid-volume fraction, G, nu, alpha."""
    import numpy as np

    v = np.bincount(state.species, weights=state.radius0**3, minlength=len(state.materials))
    n = np.bincount(state.species, minlength=len(state.materials))
    return [
        {
            "species": k,
            "particles": int(n[k]),
            "volume_fraction": float(v[k] / v.sum()),
            "G_GPa": mk.G / 1e9,
            "nu": mk.nu,
            "alpha_per_K": mk.alpha,
        }
        for k, mk in enumerate(state.materials)
    ]


def _material_line(src: Any, m: Any) -> str:
    """The heading's material line; a mixture's species, one each (step 1: their means)."""
    if not src.state.mixed:
        return f"{src.material_name}: G = {m.G / 1e9:g} GPa, nu = {m.nu:g}, alpha = {m.alpha:g} 1/K"
    lines = [f"{src.material_name} (step 1: eq. 14 with solid-volume means, eq. T26):"]
    for q in _species(src.state):
        lines.append(
            f"  species {q['species']}: {q['particles']} particles, volume fraction "
            f"{q['volume_fraction']:.4f}, G = {q['G_GPa']:g} GPa, nu = {q['nu']:g}, "
            f"alpha = {q['alpha_per_K']:g} 1/K"
        )
    return "\n".join(lines)
