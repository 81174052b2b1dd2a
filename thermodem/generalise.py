"""Which generalisation of eq. (14) a card's sample takes, and its prediction for one heating.

A random sample with a ``size_distribution`` takes eq. T8 (:mod:`thermodem.theory_poly`: one
material, uniform contact strain, contacts shared as n_i n_j (R_i + R_j)^2); one with ``species``
(a mixture) eq. T28 (:mod:`thermodem.theory_mix`: equal contact forces, the closure the DEM
mixtures follow, docs/theory.md); other samples none. Used by the run summaries
(``runner.summary``), their terminal table (``report.sizes``) and ``predict --card``:
:func:`distributions` once per card, then :func:`columns` (or :func:`predict`) per heating. Light:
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


def predict(dist: Any, material: Mapping[str, Any], p_T: float, dT: float, P: float) -> Any:
    """The generalised prediction (``theory.HeatedStress``) of one heating of a sample whose
    entry of :func:`distributions` is ``dist``: T8 for a size distribution (with the card's
    ``material`` mapping), T28 (theory_mix, equal contact forces) for a mixture."""
    from thermodem import theory, theory_mix, theory_poly
    from thermodem.species import Mixture

    if isinstance(dist, Mixture):  # equal contact forces (T28): what the DEM mixtures show
        return theory_mix.predict_mix(p_T, dT, P, dist.components(), overlap=MIXTURE_OVERLAP)
    M = float(theory.material_variable(material["G_GPa"] * 1e9, material["nu"]))
    return theory_poly.predict_poly(p_T, dT, M, P, float(material["alpha_per_K"]), *dist.nodes())


def columns(
    dist: Any, material: Mapping[str, Any], p_T: float, dT: float, P: float, dp_kPa: Any
) -> dict[str, Any]:
    """A heating row's generalised columns: ``dp_generalised_kPa`` and its difference from the
    DEM's ``dp_kPa``, ``difference_generalised_percent`` (None where dp_DEM is 0 or missing)."""
    dp_gen = float(predict(dist, material, p_T, dT, P).dp_Pa) / 1e3
    diff = None if not dp_kPa else (dp_gen - dp_kPa) / dp_kPa * 100.0
    return {"dp_generalised_kPa": dp_gen, "difference_generalised_percent": diff}
