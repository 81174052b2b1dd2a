"""Material properties that change with temperature: a table against T - T_0.

The paper's assumption (iii) is that G, nu and alpha do not change with temperature. A card
lifts it per material::

    material:
      preset: glass
      temperature_dependence:          # against T - T_0 [K]; T_0: the p_T state's temperature
        dT_K:        [-50, 0, 50, 100]
        G_GPa:       [29.3, 29.0, 28.7, 28.3]
        alpha_per_K: [8.6e-6, 9.0e-6, 9.4e-6, 9.8e-6]
        source: "the values' reference"

Each property given is linear between the table's rows (a linear law is a table of two rows)
and is not extrapolated: every temperature of the card (each heating ΔT, each path
temperature) must lie inside ``dT_K`` (the card is refused otherwise, naming the value). A
property the table gives takes its T_0 value from it (the scalar beside it may be left out, or
must agree); one it does not give keeps its scalar at every temperature.

**Expansion.** The radius at T_0 + ΔT is R_T (1 + ε(ΔT)) with the thermal strain
ε(ΔT) = ∫_0^ΔT α(τ) dτ, exact for the piecewise-linear α (the trapezoid rule on each row
interval). This is eq. (7) with αΔT replaced by ε; it differs from the exact exp(ε) by ε²/2
(1.1e-7 at ε = 4.5e-4: 50 K of glass), the approximation eq. (7) already makes. With a
constant α a table gives ε = αΔT up to round-off, so the paper's case is the limit.

**Stiffness.** At T_0 + ΔT the contacts use G(ΔT) and ν(ΔT): the Hertz E* = G/(1 - ν) and the
Mindlin G* = G/(2(2 - ν)) of every contact. The mass does not change (heating conserves mass;
the density falls as the volume grows).
"""

from __future__ import annotations

import math
from typing import Any

from pydantic import Field, model_validator

from thermodem.card._base import _Card, _FieldError
from thermodem.theory import G_MAX_PA, G_MIN_PA

MAX_ROWS = 1000
PROPERTIES = ("G_GPa", "nu", "alpha_per_K")


class TemperatureDependence(_Card):
    """G, ν and α against T − T_0, linear between rows, not extrapolated (docs/theory.md)."""

    dT_K: list[float] = Field(
        min_length=2,
        max_length=MAX_ROWS,
        description="Temperatures T - T_0 [K] of the table's rows, increasing, at least two, "
        "|dT| <= 1000; every temperature of the card must lie between the first and the last.",
    )
    G_GPa: list[float] | None = Field(
        None,
        description="Shear modulus G [GPa] at each row (as material.G_GPa's bounds); "
        "unset: material.G_GPa at every temperature.",
    )
    nu: list[float] | None = Field(
        None,
        description="Poisson's ratio at each row, in (-1, 0.5); unset: material.nu throughout.",
    )
    alpha_per_K: list[float] | None = Field(
        None,
        description="Linear expansion coefficient alpha [1/K] at each row, |alpha| < 1e-2; the "
        "radius at dT is R_T (1 + integral of alpha from 0 to dT). Unset: material.alpha_per_K.",
    )
    source: str = Field(
        "",
        max_length=500,
        description="Where the values come from (free text, reported with the results).",
    )

    @model_validator(mode="after")
    def _check(self) -> TemperatureDependence:
        t = self.dT_K
        for i, v in enumerate(t):
            if abs(v) > 1000.0:
                raise _FieldError(("dT_K", i), f"{v:g} K: |dT| must be <= 1000 K")
            if i and not v > t[i - 1]:
                raise _FieldError(("dT_K", i), f"{v:g} K after {t[i - 1]:g} K: must increase")
        given = [p for p in PROPERTIES if getattr(self, p) is not None]
        if not given:
            raise ValueError(f"give at least one of {', '.join(PROPERTIES)} beside dT_K")
        bounds = {
            "G_GPa": (lambda v: G_MIN_PA / 1e9 <= v <= G_MAX_PA / 1e9, "in [1e-6, 1e4] GPa"),
            "nu": (lambda v: -1.0 < v < 0.5, "in (-1, 0.5)"),
            "alpha_per_K": (lambda v: abs(v) < 1e-2, "|alpha| < 1e-2 1/K"),
        }
        for p in given:
            values = getattr(self, p)
            if len(values) != len(t):
                raise _FieldError(
                    (p,), f"{len(values)} values for the {len(t)} temperatures of dT_K"
                )
            ok, why = bounds[p]
            for i, v in enumerate(values):
                if not ok(v):
                    raise _FieldError((p, i), f"{v:g}: must be {why}")
        return self

    @property
    def range_K(self) -> tuple[float, float]:
        return self.dT_K[0], self.dT_K[-1]

    def covers(self, dT: float) -> bool:
        return self.dT_K[0] <= dT <= self.dT_K[-1]

    def value(self, prop: str, dT: float) -> float | None:
        """``prop`` at T_0 + dT, linear between rows (None: the table does not give it)."""
        values = getattr(self, prop)
        if values is None:
            return None
        return _interp(self.dT_K, values, dT)

    def strain(self, dT: float) -> float | None:
        """ε(dT) = ∫_0^dT α dτ (None: the table gives no α)."""
        if self.alpha_per_K is None:
            return None
        return _integral(self.dT_K, self.alpha_per_K, 0.0, dT)


def _interp(xs: list[float], ys: list[float], x: float) -> float:
    if not xs[0] <= x <= xs[-1]:
        raise ValueError(f"dT = {x:g} K is outside the table's [{xs[0]:g}, {xs[-1]:g}] K")
    for i in range(1, len(xs)):
        if x <= xs[i]:
            w = (x - xs[i - 1]) / (xs[i] - xs[i - 1])
            return ys[i - 1] + w * (ys[i] - ys[i - 1])
    return ys[-1]  # pragma: no cover - x == xs[-1] returns in the loop


def _integral(xs: list[float], ys: list[float], a: float, b: float) -> float:
    """∫_a^b of the piecewise-linear function through (xs, ys), exactly (a, b inside xs)."""
    if b < a:
        return -_integral(xs, ys, b, a)
    total = 0.0
    for i in range(1, len(xs)):
        lo, hi = max(a, xs[i - 1]), min(b, xs[i])
        if hi > lo:
            total += 0.5 * (hi - lo) * (_interp(xs, ys, lo) + _interp(xs, ys, hi))
    return total


def fill_scalars(table: TemperatureDependence, given: dict[str, Any]) -> dict[str, float]:
    """The scalar fields the table sets (its value at dT = 0); ``given`` the card's own scalars:
    one that disagrees with the table by more than 1e-9 (relative) is an error."""
    if not table.covers(0.0):
        raise _FieldError(
            ("temperature_dependence", "dT_K"),
            f"[{table.dT_K[0]:g}, {table.dT_K[-1]:g}] K does not hold dT = 0, the temperature of "
            "the compression",
        )
    out = {}
    for p in PROPERTIES:
        v0 = table.value(p, 0.0)
        if v0 is None:
            continue
        if p in given and not math.isclose(float(given[p]), v0, rel_tol=1e-9, abs_tol=0.0):
            raise _FieldError(
                (p,),
                f"{given[p]:g} but temperature_dependence.{p} gives {v0:g} at dT = 0: leave "
                f"{p} out (the table sets it) or make them agree",
            )
        out[p] = v0
    return out
