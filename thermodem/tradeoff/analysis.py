"""From realisations to biases: each rung against the reference, and the rung a target selects.

:func:`analyse` takes the ladder's rungs (each a dict with its ``realisations``, as
:func:`thermodem.tradeoff.ladder.realisations` reads them, and its ``failed`` seeds) and adds to
each complete rung its ``wall`` (mean, sd per realisation), ``speedup`` (reference mean wall /
its own) and, per quantity of :data:`QUANTITIES`, its ``stats``: the rung's mean and sd and the
bias against the reference with its 95 % interval (:mod:`.stats`), in percent of the reference
mean for e_T, Z_T and the dp's, in percentage points for the eq. (14) differences (Tables 5 and
6). The numerics ladder pairs realisations by seed (``design="paired"``), the sample-size ladder
compares independent samples (``"welch"``); docs/tradeoff.md says why.

:func:`select` is ``--target-error``: the fastest rung whose every interval lies inside
[-X, +X]; :func:`fragment` the card text that selects a rung.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from thermodem.tradeoff import stats
from thermodem.tradeoff.ladder import TOLERANCES, Rung


@dataclass(frozen=True)
class Quantity:
    key: str  # in each realisation
    label: str  # table and figure
    relative: bool  # bias in % of the reference mean (else in percentage points)

    @property
    def unit(self) -> str:
        return "%" if self.relative else "pp"


QUANTITIES = (
    Quantity("e", "e_T", True),
    Quantity("Z", "Z_T", True),
    Quantity("dp_fix_kPa", "Fix Δp", True),
    Quantity("dp_release_kPa", "Release Δp", True),
    Quantity("difference_fix_percent", "Fix difference (Table 5)", False),
    Quantity("difference_release_percent", "Release difference (Table 6)", False),
)


class TradeoffError(Exception):
    """The comparison cannot be made (the reference did not complete): the message says why."""


def _complete(rung: dict[str, Any]) -> bool:
    return not rung.get("failed") and all(r["complete"] for r in rung["realisations"])


def quantity_stats(
    q: Quantity, rung: list[dict[str, Any]], ref: list[dict[str, Any]], design: str
) -> dict[str, Any]:
    """One quantity of a rung against the reference: mean, sd, bias interval (in % or pp)."""
    x = [r[q.key] for r in rung]
    y = [r[q.key] for r in ref]
    mean, sd = stats.mean_sd(x)
    ref_mean, _ = stats.mean_sd(y)
    iv = stats.paired(x, y) if design == "paired" else stats.welch(x, y)
    scale = 100.0 / abs(ref_mean) if q.relative else 1.0
    if q.relative:
        iv = stats.relative(iv, ref_mean)
    corr = None
    if design == "paired" and np.std(x) > 0 and np.std(y) > 0:
        corr = float(np.corrcoef(x, y)[0, 1])  # var(d) = var x + var y - 2 r sd x sd y
    return {
        "mean": mean,
        "correlation": corr,
        "sd": sd,
        "sd_scaled": sd * scale,  # in the bias's unit
        "reference_mean": ref_mean,
        "unit": q.unit,
        "interval": iv.as_dict(),
    }


def wall_stats(reals: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean and sd of the wall time per realisation over those without a kernel load (all of
    them if every one had one), and how many were used."""
    clean = [r["wall_s"] for r in reals if not r.get("kernel_load")]
    used = clean or [r["wall_s"] for r in reals]
    mean, sd = stats.mean_sd(used)
    return {"mean_s": mean, "sd_s": sd, "n": len(used)}


def cost_stats(reals: list[dict[str, Any]]) -> dict[str, Any]:
    """Mean and sd of the particle-steps (time steps x N) per realisation: the cost no host load
    changes (None: realisations recorded before steps were)."""
    used = [r["particle_steps"] for r in reals if r.get("particle_steps")]
    if len(used) != len(reals):
        return {"mean": None, "sd": None}
    mean, sd = stats.mean_sd([float(u) for u in used])
    return {"mean": mean, "sd": sd}


def analyse(rungs: list[dict[str, Any]], reference: int, design: str) -> list[dict[str, Any]]:
    """Adds ``wall``, ``speedup`` and ``stats`` to every complete rung (see the module docstring);
    ``reference``: the index of the reference rung. Raises TradeoffError if it is incomplete."""
    ref = rungs[reference]
    if not _complete(ref):
        why = "; ".join(f"{s}: {m}" for s, m in (ref.get("failed") or {}).items())
        raise TradeoffError(
            f"the reference ({ref['label']}) did not complete every realisation, so no bias can "
            f"be measured{': ' + why if why else ''}"
        )
    ref_wall = wall_stats(ref["realisations"])["mean_s"]
    ref_cost = cost_stats(ref["realisations"])["mean"]
    for rung in rungs:
        if not _complete(rung):
            continue
        reals = rung["realisations"]
        if design == "paired" and [r["seed"] for r in reals] != [
            r["seed"] for r in ref["realisations"]
        ]:
            raise TradeoffError(f"{rung['label']}: its seeds differ from the reference's")
        rung["wall"] = wall_stats(reals)
        mean = rung["wall"]["mean_s"]
        rung["speedup"] = ref_wall / mean if mean > 0 else None
        rung["cost"] = cost_stats(reals)
        c = rung["cost"]["mean"]
        rung["cost_ratio"] = ref_cost / c if ref_cost and c else None  # x fewer particle-steps
        rung["stats"] = {
            q.key: quantity_stats(q, reals, ref["realisations"], design) for q in QUANTITIES
        }
        # the largest |bound| over every quantity: the smallest target this rung meets
        rung["worst"] = max(
            max(abs(s["interval"]["lo"]), abs(s["interval"]["hi"])) for s in rung["stats"].values()
        )
    return rungs


@dataclass(frozen=True)
class Selection:
    """What ``--target-error`` found: the chosen rung (None: none qualifies) and the smallest
    target any rung but the reference meets, with that rung."""

    chosen: dict[str, Any] | None
    best_worst: float | None
    best_label: str | None


def select(rungs: list[dict[str, Any]], target: float, reference: int = 0) -> Selection:
    """The cheapest rung other than the reference whose interval of every quantity lies inside
    [-target, +target] (% or pp): fewest particle-steps per realisation (deterministic), or the
    shortest mean wall time when a rung has no step count (older records)."""
    cands = [r for i, r in enumerate(rungs) if i != reference and "stats" in r]
    passing = [r for r in cands if r["worst"] <= target]
    by_cost = all((r.get("cost") or {}).get("mean") for r in passing)

    def cost(r: dict[str, Any]) -> float:
        return r["cost"]["mean"] if by_cost else r["wall"]["mean_s"]

    chosen = min(passing, key=cost) if passing else None
    best = min(cands, key=lambda r: r["worst"]) if cands else None
    return Selection(
        chosen,
        best["worst"] if best else None,
        best["label"] if best else None,
    )


def _yaml_value(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def fragment(rung: Rung | dict[str, Any], compression: dict[str, float]) -> str:
    """The card lines that select a rung: ``numerics: {...}`` (its overrides of the card's
    numerics) and, when it scales the tolerances, ``compression: {...}`` with their values
    (``compression``: the card's own tolerances)."""
    num = rung.numerics if isinstance(rung, Rung) else rung["numerics"]
    mult = rung.tolerance_multiplier if isinstance(rung, Rung) else rung["tolerance_multiplier"]
    items = ", ".join(f"{k}: {_yaml_value(v)}" for k, v in num.items())
    lines = [f"numerics: {{{items}}}"]
    if mult != 1.0:
        tol = ", ".join(f"{k}: {_yaml_value(min(compression[k] * mult, 0.1))}" for k in TOLERANCES)
        lines.append(f"compression: {{{tol}}}  # and the card's other compression fields")
    return "\n".join(lines)
