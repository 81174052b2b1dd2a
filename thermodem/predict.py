"""What ``thermodem predict`` computes and prints: named materials and packings, grids, rendering.

Light on purpose (numpy, yaml, rich only; no numba, h5py or pydantic): ``predict`` must feel instant.
Units at this layer: kPa, K, GPa; ``thermodem.theory`` is called in SI.

``command`` (eq. 14 forward or inverse over a grid) and ``from_packing`` (``--from``: the error
budget of ``thermodem.budget``, imported only then) are the whole ``predict`` command behind the
CLI's option parsing: they return the output (JSON text, or a rich renderable for the table) and
raise ``ValueError`` with the message to print for bad input.

The module is callable (``thermodem.predict(100, 10, "dense")``, see ``_CallableModule``): the
Python API's eq. (14), :func:`thermodem.api.predict`.
"""

from __future__ import annotations

import math
import sys
import types
from dataclasses import dataclass
from typing import Any

from thermodem import theory
from thermodem.predict_card import card_material, table_note

PAPER_PACKINGS = ("fcc", "sc", "dense", "medium", "loose")
RANDOM_PACKINGS = ("dense", "medium", "loose")


@dataclass(frozen=True)
class MaterialSpec:
    name: str
    G_GPa: float
    nu: float
    alpha_per_K: float
    # the card's MaterialCard (``--card``), whose temperature_dependence table, if any, is used
    card: Any = None
    # a card's mixture (``--card`` with species: thermodem.species.Mixture), predicted by T28
    mixture: Any = None
    # a card's size distribution (``--card``: its first sized sample's thermodem.sizes.Sizes) and
    # the name its table is headed with: printed as ``--sizes`` prints it (predict_card)
    sizes: Any = None
    sizes_name: str | None = None

    @property
    def table(self) -> Any:
        """The card's material.temperature_dependence (None: constant properties)."""
        return None if self.card is None else self.card.temperature_dependence

    @property
    def M_Pa(self) -> float:
        try:
            return float(theory.material_variable(self.G_GPa * 1e9, self.nu))  # eq. (12)
        except theory.TheoryInputError as exc:
            raise _cli_error(exc) from None


@dataclass(frozen=True)
class PackingSpec:
    """A packing for eq. (14): fixed (e_T, Z_T), or Table 4 (e_T, Z_T depend on the nearest p_T)."""

    name: str
    e: float | None = None
    Z: float | None = None
    table4: dict[int, dict[str, float]] | None = None

    def state_at(self, p_T_kPa: float) -> tuple[float, float, int | None]:
        """(e_T, Z_T, p_T of the Table 4 row used or None)."""
        if self.table4 is None:
            return float(self.e), float(self.Z), None  # type: ignore[arg-type]
        row = nearest_table_p_T(p_T_kPa, list(self.table4))
        return float(self.table4[row]["e_T"]), float(self.table4[row]["Z_T"]), row


_CLI_UNITS = {"p_T": (1e3, "kPa"), "p_target": (1e3, "kPa"), "G": (1e9, "GPa")}


def _cli_error(exc: theory.TheoryInputError) -> ValueError:
    """Restate a theory error (SI) in the CLI's units: kPa for stresses, GPa for G."""
    if exc.parameter in _CLI_UNITS and isinstance(exc.value, float):
        scale, unit = _CLI_UNITS[exc.parameter]
        return ValueError(
            f"invalid {exc.parameter} = {exc.value / scale:g} {unit}: {exc.requirement}"
        )
    return exc


def nearest_table_p_T(p_T_kPa: float, rows: list[int]) -> int:
    """Nearest tabulated p_T on a log scale (the paper's levels are decades); p_T <= 0 -> lowest."""
    if p_T_kPa <= 0.0:
        return min(rows)
    return min(rows, key=lambda r: (abs(math.log(p_T_kPa / r)), r))


def material(
    name: str | None, G_GPa: float | None, nu: float | None, alpha: float | None
) -> MaterialSpec:
    """A named material of :mod:`thermodem.materials` (default ``glass`` = Table 1), with any of
    G [GPa], nu, alpha [1/K] overriding it; labelled ``quartz (modified: G)`` or ``custom``."""
    from thermodem import materials

    overrides = {"G_GPa": G_GPa, "nu": nu, "alpha_per_K": alpha}
    values, label = materials.resolve(name, overrides)
    if not theory.G_MIN_PA <= values["G_GPa"] * 1e9 <= theory.G_MAX_PA:
        raise ValueError(
            f"invalid G = {values['G_GPa']:g} GPa: must lie in [{theory.G_MIN_PA / 1e9:g}, "
            f"{theory.G_MAX_PA / 1e9:g}] GPa (1 kPa to 10 TPa)"
        )
    return MaterialSpec(name=label, **{k: values[k] for k in overrides})


def material_list(as_json: bool) -> Output:
    """``predict --material list``: the library as JSON text or a rich table with the sources."""
    from thermodem import materials

    if as_json:
        return Output(_json_text({"materials": materials.as_json()}))
    return Output(materials.list_table())


def packings(names: list[str] | None, e: float | None, Z: float | None) -> list[PackingSpec]:
    """Named packings (fcc, sc exact; dense/medium/loose from Table 4) or one explicit (e, Z)."""
    if (e is None) != (Z is None):
        raise ValueError("give both --e and --Z for an explicit packing")
    if e is not None:
        if names:
            raise ValueError("give either --packing or --e/--Z, not both")
        return [PackingSpec(name="custom", e=e, Z=Z)]
    out = []
    for n in names or PAPER_PACKINGS:
        key = n.strip().lower()
        if key in theory.LATTICES:
            lat = theory.LATTICES[key]
            out.append(PackingSpec(name=key, e=lat.e, Z=lat.Z))
        elif key in RANDOM_PACKINGS:
            from thermodem.reference import paper

            out.append(PackingSpec(name=key, table4=paper()["table4_random_state"][key]))
        else:
            raise ValueError(f"unknown packing {n!r}; known: {', '.join(PAPER_PACKINGS)}")
    return out


def forward(
    mat: MaterialSpec, packs: list[PackingSpec], p_T_kPa: list[float], dT_K: list[float]
) -> list[dict[str, Any]]:
    """One record per (p_T, dT, packing): eq. (14) with the packing's (e_T, Z_T) at that p_T."""
    rows = []
    M = mat.M_Pa
    for p_T in p_T_kPa:
        for dT in dT_K:
            for pk in packs:
                e, Z, row = pk.state_at(p_T)
                P = float(theory.packing_variable(e, Z))  # eq. (13)
                try:
                    r = _heated(mat, p_T * 1e3, dT, M, P)
                except theory.TheoryInputError as exc:
                    raise _cli_error(exc) from None
                rows.append(
                    {
                        "packing": pk.name,
                        "e_T": e,
                        "Z_T": Z,
                        "table4_p_T_kPa": row,
                        "p_T_kPa": p_T,
                        "dT_K": dT,
                        "p_kPa": r.p_kPa,
                        "dp_kPa": r.dp_kPa,
                        "contacts_open": bool(r.contacts_open),
                        "overlap_T_over_R": float(theory.mean_overlap(p_T * 1e3, M, P, 1.0)),
                        "overlap_over_R": r.overlap_over_R,
                    }
                )
    return rows


def _heated(mat: MaterialSpec, p_T: float, dT: float, M: float, P: float) -> Any:
    """Eq. (14), or with a temperature table its generalisation (docs/theory.md, T15), or for a
    mixture T28 (theory_mix, equal contact forces)."""
    if mat.mixture is not None:
        from thermodem import theory_mix
        from thermodem.generalise import MIXTURE_OVERLAP

        return theory_mix.predict_mix(p_T, dT, P, mat.mixture.components(), overlap=MIXTURE_OVERLAP)
    if mat.table is None:
        return theory.predict(p_T, dT, M, P, mat.alpha_per_K)  # eq. (14)
    t = mat.table
    if not t.covers(dT):
        raise ValueError(
            f"dT = {dT:g} K is outside the card's temperature_dependence.dT_K "
            f"[{t.dT_K[0]:g}, {t.dT_K[-1]:g}] K (the table is not extrapolated)"
        )
    return mat.card.heated_stress(p_T, dT, P)  # as the card's own summaries (T15)


def _mix() -> Any:
    from thermodem import predict_mix

    return predict_mix


def inverse(
    mat: MaterialSpec, packs: list[PackingSpec], p_T_kPa: list[float], target_kPa: list[float]
) -> list[dict[str, Any]]:
    """One record per (p_T, target, packing): the dT that takes p_T to the target (eq. 14 inverted)."""
    rows = []
    M = mat.M_Pa
    for p_T in p_T_kPa:
        for tgt in target_kPa:
            for pk in packs:
                e, Z, row = pk.state_at(p_T)
                P = float(theory.packing_variable(e, Z))
                try:
                    dT = theory.dT_for_target(tgt * 1e3, p_T * 1e3, M, P, mat.alpha_per_K)
                except theory.TheoryInputError as exc:
                    err = _cli_error(exc)
                    raise ValueError(
                        f"{pk.name}, p_T = {p_T:g} kPa, target {tgt:g} kPa: {err}"
                    ) from None
                rows.append(
                    {
                        "packing": pk.name,
                        "e_T": e,
                        "Z_T": Z,
                        "table4_p_T_kPa": row,
                        "p_T_kPa": p_T,
                        "target_kPa": tgt,
                        "dT_K": float(dT),
                    }
                )
    return rows


def as_json_payload(
    mat: MaterialSpec, rows: list[dict[str, Any]], inverse_mode: bool
) -> dict[str, Any]:
    """The JSON document of ``predict --json``: model, units, material, one record per cell."""
    return {
        "model": "Morimoto, O'Sullivan, Taborda: eq. (14), particle centres fixed",
        "mode": "inverse" if inverse_mode else "forward",
        "units": {
            "stress": "kPa",
            "temperature": "K",
            "G": "GPa",
            "alpha": "1/K",
            "overlap": "R_T",
        },
        "material": {
            "name": mat.name,
            "G_GPa": mat.G_GPa,
            "nu": mat.nu,
            "alpha_per_K": mat.alpha_per_K,
            "M_GPa": mat.M_Pa / 1e9,
        }
        | ({"temperature_dependence": mat.table.model_dump()} if mat.table is not None else {})
        | ({"species": _mix().species_json(mat.mixture)} if mat.mixture is not None else {}),
        "results": rows,
    }


def _fmt(v: float, digits: int) -> str:
    return f"{v:.{digits}f}"


def render(
    mat: MaterialSpec,
    packs: list[PackingSpec],
    rows: list[dict[str, Any]],
    *,
    inverse_mode: bool,
    delta: bool,
    digits: int,
) -> Any:
    """Heading, a rich Table (one row per (p_T, dT) or (p_T, target), one column per packing), notes."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    if inverse_mode:
        what = "dT [K] that takes p_T to the target stress (eq. 14 inverted, centres fixed)"
    elif delta:
        what = "dp = p_{T+dT} - p_T [kPa] (eq. 14, centres fixed)"
    else:
        what = "p_{T+dT} [kPa] after heating by dT (eq. 14, centres fixed)"
    props = (
        f"M = {mat.G_GPa:.5g} GPa, alpha = {mat.alpha_per_K:.4g} 1/K"
        if mat.mixture is not None
        else f"G = {mat.G_GPa:g} GPa, nu = {mat.nu:g}, alpha = {mat.alpha_per_K:g} 1/K"
    )
    heading = Text(
        f"{what}\n{mat.name}: {props}"
        + (table_note(mat.table) if mat.table is not None else "")
        + (_mix().mixture_note(mat.mixture) if mat.mixture is not None else "")
    )
    table = Table()
    table.add_column(Text("p_T [kPa]"), justify="right")
    table.add_column(Text("target [kPa]" if inverse_mode else "dT [K]"), justify="right")
    notes = []
    for pk in packs:
        states = {(r["e_T"], r["Z_T"]) for r in rows if r["packing"] == pk.name}
        if len(states) == 1:
            e, Z = states.pop()
            head = f"{pk.name}\ne {e:.4g}\nZ {Z:.4g}"
        else:
            head = f"{pk.name}\nTable 4"
            notes.append(pk.name)
        # fold, never cut: a long number wraps onto a second line rather than losing digits
        table.add_column(Text(head, justify="right"), justify="right", overflow="fold")
    key = "target_kPa" if inverse_mode else "dT_K"
    cells: dict[tuple[float, float], list[str]] = {}
    any_open = False
    for r in rows:
        if inverse_mode:
            text = _fmt(r["dT_K"], max(digits, 2))
        else:
            text = _fmt(r["dp_kPa"] if delta else r["p_kPa"], digits)
            if r["contacts_open"]:
                text += " open"
                any_open = True
        cells.setdefault((r["p_T_kPa"], r[key]), []).append(text)
    for (p_T, k), texts in cells.items():
        table.add_row(f"{p_T:g}", f"{k:g}", *texts)
    parts: list[Any] = [heading, table]
    if notes:
        parts.append(
            Text(
                f"{', '.join(notes)}: e_T, Z_T from Table 4 at the nearest tabulated p_T (--json shows them)"
            )
        )
    if any_open:
        parts.append(
            Text(
                "open: no mean overlap is left (cooling, or p_T = 0 unheated): contacts open, p = 0"
            )
        )
    return Group(*parts)


DEFAULT_DT_K = [1.0, 10.0, 50.0]
DEFAULT_P_T_KPA = [10.0, 100.0, 1000.0]
P_MAX_KPA = theory.P_MAX_PA / 1e3


@dataclass(frozen=True)
class Output:
    """What ``predict`` prints: ``body`` (JSON text, or a rich renderable that already shows the
    warnings) and, for JSON, the warnings for stderr."""

    body: Any
    warnings: tuple[str, ...] = ()


def hertz_warnings(mat: MaterialSpec, rows: list[dict[str, Any]]) -> tuple[str, ...]:
    """The worst mean overlap / R* (R* = R_T / 2) of the rows, before or after the change, if it
    leaves the Hertz small-strain range (theory.HERTZ_OVERLAP_WARN, as ``--from`` and the engine)."""
    worst, where = 0.0, ""
    M = mat.M_Pa
    for r in rows:
        s = r.get("overlap_T_over_R")
        if s is None:  # inverse: eq. (11) at p_T
            s = float(
                theory.mean_overlap(
                    r["p_T_kPa"] * 1e3, M, theory.packing_variable(r["e_T"], r["Z_T"]), 1.0
                )
            )
        for ratio, after in (
            (2.0 * s, ""),
            (2.0 * r.get("overlap_over_R", 0.0), f", dT = {r['dT_K']:g} K"),
        ):
            if ratio > worst:
                worst, where = ratio, f"{r['packing']}, p_T = {r['p_T_kPa']:g} kPa{after}"
    if worst <= theory.HERTZ_OVERLAP_WARN:
        return ()
    text = (
        f"mean overlap/R* = {worst:.3g} ({where}) exceeds the Hertz small-strain range "
        f"({theory.HERTZ_OVERLAP_WARN}); results are outside the model's validity"
    )
    return (text,)


def _json_text(payload: dict[str, Any]) -> str:
    import json

    return json.dumps(payload, indent=2) + "\n"


def one_direction(dT: object, targets: object) -> None:
    """Forward (dT) or inverse (targets), not both."""
    if targets is not None and dT is not None:
        raise ValueError("give --dT (forward) or --target (inverse), not both")


def command(
    p_T_kPa: list[float],
    dT_K: list[float] | None,
    targets_kPa: list[float] | None,
    packing_names: list[str] | None,
    e: float | None,
    Z: float | None,
    material_name: str | None,
    G_GPa: float | None,
    nu: float | None,
    alpha: float | None,
    *,
    delta: bool,
    digits: int | None,
    as_json: bool,
    card: Any = None,
) -> Output:
    """``thermodem predict`` without ``--from``: eq. (14) forward (``dT_K``) or inverse (targets);
    ``card``: a card whose material (temperature table included) replaces the named one.

    Returns the JSON text (``as_json``) or the rich table, and the Hertz-range warning if any;
    raises ValueError (bad input)."""
    one_direction(dT_K, targets_kPa)
    if card is not None:
        mat = card_material(card, {"--material": material_name, "--G": G_GPa, "--nu": nu,
                                   "--alpha": alpha})  # fmt: skip
        if mat.sizes is not None and not delta:  # a size distribution: as --sizes
            from thermodem.predict_card import sized_output

            packs = packings(packing_names, e, Z)
            return sized_output(mat, p_T_kPa, dT_K, packs, forward=targets_kPa is None,
                                digits=digits, as_json=as_json)  # fmt: skip
    for p_T in p_T_kPa:
        if p_T > P_MAX_KPA:
            raise ValueError(f"invalid p_T = {p_T:g} kPa: must be <= {P_MAX_KPA:g} kPa (10 GPa)")
    dTs = DEFAULT_DT_K if dT_K is None else dT_K
    if card is not None:
        if targets_kPa is not None and (mat.table is not None or mat.mixture is not None):
            raise ValueError("--target with a temperature-dependent material or a mixture is "
                             "not supported: give --dT")  # fmt: skip
    else:
        mat = material(material_name, G_GPa, nu, alpha)
    packs = packings(packing_names, e, Z)
    inverse_mode = targets_kPa is not None
    if targets_kPa is None:
        rows = forward(mat, packs, p_T_kPa, dTs)
    else:
        rows = inverse(mat, packs, p_T_kPa, targets_kPa)
    warnings = hertz_warnings(mat, rows)
    if as_json:
        return Output(_json_text(as_json_payload(mat, rows, inverse_mode)), warnings)
    digits = 1 if digits is None else digits
    table = render(mat, packs, rows, inverse_mode=inverse_mode, delta=delta, digits=digits)
    if not warnings:
        return Output(table)
    from rich.console import Group
    from rich.text import Text

    return Output(Group(table, *(Text(f"warning: {w}") for w in warnings)))


def from_clash(given: dict[str, object], delta: bool) -> None:
    """``--from`` takes p_T, e and Z from the packing: refuse the options that would set them."""
    clash = [name for name, v in given.items() if v is not None]
    if delta:
        clash.append("--delta")
    if clash:
        raise ValueError(
            f"--from takes p_T, e and Z from the packing and prints p and dp: drop "
            f"{', '.join(clash)}"
        )


def from_packing(
    path: Any,
    dT_K: list[float] | None,
    material_name: str | None,
    G_GPa: float | None,
    nu: float | None,
    alpha: float | None,
    *,
    digits: int | None,
    as_json: bool,
) -> Output:
    """``predict --from``: read the packing, compute the four-step budget (thermodem.budget)."""
    from thermodem import budget as bd

    dTs = DEFAULT_DT_K if dT_K is None else dT_K
    src = bd.load(path, material_name, G_GPa, nu, alpha)
    result = bd.error_budget(src.state, dTs, src.material)
    gen, lines = [], None
    if src.state.mixed:  # a mixture: its generalised eq. (14) beside the four steps
        from thermodem import predict_mix as lines
    elif not result.packing.monodisperse:  # a size distribution: T8 and T11 beside them
        from thermodem import predict_sizes as lines
    if lines is not None:
        gen = lines.budget_lines(result, src.state)
    if as_json:
        payload = bd.as_json(src, result)
        if gen:
            payload["generalised"] = gen
        return Output(_json_text(payload))
    table = bd.render(src, result, digits=3 if digits is None else digits)
    if not gen:
        return Output(table)
    from rich.console import Group

    return Output(Group(table, lines.render_budget(gen, 3 if digits is None else digits)))


class _CallableModule(types.ModuleType):
    """``thermodem.predict`` is this module (the ``predict`` command's logic) and, called, the
    API's :func:`thermodem.api.predict`: a package attribute cannot be a submodule and a function
    at once, and ``import thermodem.predict`` always makes it the submodule."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        """Eq. (14) for one (p_T [kPa], dT [K], packing): see :func:`thermodem.api.predict`."""
        from thermodem.api import predict

        return predict(*args, **kwargs)

    @property
    def __signature__(self) -> Any:  # for help() / IPython: the API function's signature
        import inspect

        from thermodem.api import predict

        return inspect.signature(predict)


sys.modules[__name__].__class__ = _CallableModule
