"""Which generalisation of eq. (14) a card's sample takes, and its prediction for one heating.

A random sample with a ``size_distribution`` takes eq. T8 (:mod:`thermodem.theory_poly`: one
material, uniform contact strain, contacts shared as n_i n_j (R_i + R_j)^2); one with ``species``
(a mixture) eq. T28 (:mod:`thermodem.theory_mix`: equal contact forces, the closure the DEM
mixtures follow, docs/theory.md); other samples none. Used by the run summaries
(``runner.summary``), their terminal table (``report.sizes``) and ``predict --card``. Light:
the card models and numpy; works on a card's JSON mapping (as summaries and results folders
hold it).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

MIXTURE_OVERLAP = "force"  # the overlaps at T of a mixture's prediction (docs/theory.md, T28)


def distributions(card: Mapping[str, Any]) -> dict[str, Any]:
    """sample name -> thermodem.sizes.Sizes (a size_distribution) or thermodem.species.Mixture
    (species), for the samples with either."""
    from thermodem.card.sample import RandomPacking

    out = {}
    for s in card.get("samples", []):
        pk = s.get("packing", {})
        if isinstance(pk, Mapping) and (pk.get("size_distribution") or pk.get("species")):
            packing = RandomPacking.model_validate(dict(pk))
            out[s["name"]] = packing.sizes if packing.mixture is None else packing.mixture
    return out


def generalised(card: Mapping[str, Any], sample: str, p_T: float, dT: float, P: float) -> Any:
    """The generalised prediction (``theory.HeatedStress``) for a heating row of ``sample``:
    T8 for a size distribution, T28 (theory_mix, equal contact forces) for a mixture; None for
    other samples."""
    from thermodem import theory, theory_mix, theory_poly
    from thermodem.species import Mixture

    dist = distributions(card).get(sample)
    if dist is None:
        return None
    if isinstance(dist, Mixture):  # equal contact forces (T28): what the DEM mixtures show
        return theory_mix.predict_mix(p_T, dT, P, dist.components(), overlap=MIXTURE_OVERLAP)
    mat = card.get("material", {})
    M = float(theory.material_variable(mat["G_GPa"] * 1e9, mat["nu"]))
    return theory_poly.predict_poly(p_T, dT, M, P, float(mat["alpha_per_K"]), *dist.nodes())
