"""``thermodem predict --card CARD.yaml``: the material (and sizes) of an experiment card.

The card's ``material`` (with its temperature_dependence table: eq. 14 generalised, T15 of
docs/theory.md), or, when a sample of the card is a mixture of materials (``packing.species``),
that mixture (the first such sample; T28, :mod:`thermodem.predict_mix`). When a sample has a
``size_distribution`` (and none is a mixture), :func:`sized_output` prints what ``--sizes``
prints for that distribution: eq. (14) beside T8 and T11 (:mod:`thermodem.predict_sizes`). The
material options (``--material``, ``--G``, ``--nu``, ``--alpha``) clash with it: the card's
material is the whole.
"""

from __future__ import annotations

from typing import Any


def table_note(t: Any) -> str:
    """The line under the title for a temperature table: what changes, and the source."""
    given = [n for n, v in (("G", t.G_GPa), ("nu", t.nu), ("alpha", t.alpha_per_K)) if v]
    src = f"; source: {t.source}" if t.source else ""
    return (
        f" at T_0; {', '.join(given)} from its table over dT {t.dT_K[0]:g} to {t.dT_K[-1]:g} K "
        f"(eq. 14 generalised, docs/theory.md T15){src}"
    )


def card_material(path: Any, clash: dict[str, Any]) -> Any:
    """``--card``: the material of an experiment card (its temperature_dependence included);
    ``clash``: the material options also given (an error: the card's material is the whole)."""
    given = [k for k, v in clash.items() if v is not None]
    if given:
        raise ValueError(f"--card gives the material: drop {', '.join(given)}")
    from thermodem.card import CardError, load_card

    try:
        card = load_card(path)
    except CardError as exc:
        raise ValueError(str(exc)) from None
    mixed = [s for s in card.samples if getattr(s.packing, "mixture", None) is not None]
    if mixed:  # the first sample of several materials
        from thermodem.predict_mix import card_spec

        return card_spec(mixed[0], path)
    m = card.material
    from thermodem.predict import MaterialSpec

    sized = [x for x in card.samples if getattr(x.packing, "sizes", None) is not None]
    return MaterialSpec(
        name=f"{m.label} (from {path})", G_GPa=m.G_GPa, nu=m.nu, alpha_per_K=m.alpha_per_K,
        card=m, sizes=sized[0].packing.sizes if sized else None,
        sizes_name=f"{m.label} (from {path}, sample {sized[0].name})" if sized else None,
    )  # fmt: skip


def sized_output(
    mat: Any,
    p_T_kPa: list[float],
    dT_K: list[float] | None,
    packs: list[Any],
    *,
    forward: bool,
    digits: int | None,
    as_json: bool,
) -> Any:
    """``predict --card`` on a card whose first sized sample has a size_distribution (``mat``,
    from :func:`card_material`, carries it): the ``--sizes`` table for it."""
    if not forward:
        raise ValueError("--card with a size distribution prints dp [kPa] forward: give --dT")
    if mat.table is not None:
        raise ValueError(
            "--card: a size distribution with a temperature_dependence table is not supported "
            "yet (give one of the two)"
        )
    import dataclasses

    from thermodem import predict_sizes

    plain = dataclasses.replace(mat, name=mat.sizes_name, card=None, sizes=None, sizes_name=None)
    return predict_sizes.command(
        mat.sizes, p_T_kPa, dT_K, plain, packs, digits=digits, as_json=as_json
    )
