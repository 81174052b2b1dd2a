"""``thermodem predict --from`` on a mixture: the generalised eq. (14) beside the four-step budget.

For a packing of several materials (an H5MD snapshot with species), after the four steps of
:mod:`thermodem.budget` (step 1: eq. 14 with the solid-volume means of M and alpha, eq. T26;
step 4: the DEM Fix), this adds the mixture's generalised prediction from the packing's own p_T,
e, Z (docs/theory.md):

- ``pair rule`` -- :func:`thermodem.theory_mix.predict_mix` with contacts shared among
  (species, size) classes as the pair rule T16 says, each species' sizes its particles' radii;
- ``its contacts`` -- eq. T27 (:func:`thermodem.theory_mix.predict_contacts`): over the
  packing's actual contacts at T (which species meet, at which radii);

each with the overlaps at T of equal contact forces (T28, what the run summaries use for a
mixture) and of a uniform contact strain (T20-T21): the differences from step 4 separate the
sharing rule (X1) from the overlaps (X4).

Each with its difference from step 4, as Table 5 measures. Also ``predict --card`` on a card
with a mixture (:func:`card_spec`): T28 over the usual grid. Light: numpy, rich.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from thermodem import theory, theory_mix
from thermodem.predict_sizes import from_radii


def components(state: Any) -> list[theory_mix.Component]:
    """The packing's species as theory_mix components: each species' radii (merged into at most
    ``sizes.NODES`` sizes) and its number fraction."""
    out = []
    n = state.n
    for k, m in enumerate(state.materials):
        r = state.radius[state.species == k]
        if r.size == 0:
            continue
        radii, number = from_radii(r).nodes()
        out.append(theory_mix.Component(radii, number, r.size / n, m.G, m.nu, m.alpha))
    return out


def _contacts(state: Any) -> tuple[np.ndarray, np.ndarray]:
    """The packing's contacts at T: pair ends (i, j)."""
    from thermodem.budget import near_pairs

    r = np.asarray(state.radius, dtype=np.float64)
    pairs = near_pairs(state.x, r, state.box)
    c = pairs.dist < r[pairs.i] + r[pairs.j]
    return pairs.i[c], pairs.j[c]


def budget_lines(b: Any, state: Any) -> list[dict[str, Any]]:
    """Per dT of the budget ``b``: dp [kPa] of the pair rule and of the packing's own contacts,
    and their differences from step 4 (the DEM Fix) [%]."""
    pk = b.packing
    if pk.n_contacts == 0 or pk.e <= 0.0:
        return []
    P = float(theory.packing_variable(pk.e, pk.Z))
    comps = components(state)
    i, j = _contacts(state)
    mats = state.materials
    G = np.array([m.G for m in mats])
    nu = np.array([m.nu for m in mats])
    a = np.array([m.alpha for m in mats])
    si, sj = state.species[i], state.species[j]
    r = state.radius
    out = []
    for row in b.rows:
        t = row.dT_K
        dp = {}
        for ov in ("force", "strain"):
            dp[f"pair_rule_{ov}"] = float(
                theory_mix.predict_mix(pk.p_T_Pa, t, P, comps, overlap=ov).dp_Pa
            )
            dp[f"contacts_{ov}"] = float(
                theory_mix.predict_contacts(
                    pk.p_T_Pa, t, r[i], r[j], G[si], nu[si], a[si], G[sj], nu[sj], a[sj],
                    volume=pk.volume_m3, overlap=ov,
                ).dp_Pa
            )  # fmt: skip
        ref = row.dp_Pa["exact_branches"]
        out.append(
            {
                "dT_K": t,
                "dp_kPa": {k: v / 1e3 for k, v in dp.items()},
                "dp_diff_vs_step4_percent": {
                    k: None if not ref else 100.0 * (v - ref) / ref for k, v in dp.items()
                },
            }
        )
    return out


def render_budget(gen: list[dict[str, Any]], digits: int) -> Any:
    """The mixture rows of ``predict --from``: dp [kPa] and the difference from step 4."""
    from rich.table import Table
    from rich.text import Text

    t = Table(
        title="generalised eq. (14) for a mixture, docs/theory.md: equal contact forces (T28) "
        "and a uniform contact strain (T20-T21), contacts shared by the pair rule (T16) and as "
        "this packing's own (T27)"
    )
    t.add_column(Text("dT [K]"), justify="right")
    keys = ("pair_rule_force", "contacts_force", "pair_rule_strain", "contacts_strain")
    for name in ("forces", "vs 4", "forces, its contacts", "vs 4", "strain", "vs 4",
                 "strain, its contacts", "vs 4"):  # fmt: skip
        t.add_column(Text(name), justify="right")
    for g in gen:
        cells = []
        for k in keys:
            d = g["dp_diff_vs_step4_percent"][k]
            cells += [f"{g['dp_kPa'][k]:.{digits}f}", "—" if d is None else f"{d:+.3f}%"]
        t.add_row(f"{g['dT_K']:g}", *cells)
    return t


def card_spec(sample: Any, path: Any) -> Any:
    """``predict --card`` on a card with a mixture: its (first) mixed sample, quoted by the
    solid-volume means of M and alpha (T26; G holds M, nu 0) and predicted by T28 (equal forces)."""
    from thermodem.predict import MaterialSpec

    mix = sample.packing.mixture
    M, a = theory_mix.mean_values(mix.components())
    return MaterialSpec(
        name=f"mixture of sample {sample.name} (from {path}); solid-volume means",
        G_GPa=M / 1e9,
        nu=0.0,
        alpha_per_K=a,
        mixture=mix,
    )


def species_json(mix: Any) -> list[dict[str, Any]]:
    phi = mix.volume_fractions()
    return [
        {
            "name": z.name,
            "number_fraction": z.fraction,
            "volume_fraction": float(f),
            "G_GPa": z.G / 1e9,
            "nu": z.nu,
            "alpha_per_K": z.alpha,
        }
        for z, f in zip(mix.species, phi, strict=True)
    ]


def mixture_note(mix: Any) -> str:
    """The heading's lines for a mixture: its species, and which prediction is printed."""
    lines = [
        f"\n  {q['name']}: volume fraction {q['volume_fraction']:.4g}, G = {q['G_GPa']:g} GPa, "
        f"nu = {q['nu']:g}, alpha = {q['alpha_per_K']:g} 1/K"
        for q in species_json(mix)
    ]
    return "".join(lines) + (
        "\n(p from eq. 14 generalised to mixtures with equal contact forces, docs/theory.md "
        "T28; eq. 14 with the means above is T26)"
    )
