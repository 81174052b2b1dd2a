"""Temperature paths: thermal cycles and sequences of heating and cooling from a p_T state.

The paper heats once, from p_T, with the cell fixed. A *path* is a sequence of temperatures
T_1, T_2, ... relative to T_0 (the temperature of the compressed p_T state): segment k takes the
packing from T_{k-1} to T_k (T_0 = 0), starting from the state segment k-1 left. Every radius is
``R_T (1 + alpha T_k)`` from the reference radius, never compounded, so a return to T = 0 restores
the radii exactly.

- ``temperatures_K``: the explicit list, e.g. ``[30, 0, 30, 0]``;
- ``cycles``: ``n`` cycles of ``amplitude_K``, each T_0 -> T_0 + A -> T_0 (``start: heat``) or
  T_0 -> T_0 - A -> T_0 (``start: cool``): 2n segments.

``application``: ``step`` (the radii jump to the new temperature, then the stage relaxes) or
``ramp`` (the radii follow the temperature at ``ramp_rate_K_per_s`` every time step while the
particles move, then the stage relaxes). ``boundary``: ``fixed_cell`` (constant volume, as the
paper: the stress changes; Release dynamics in every segment) or ``constant_stress`` (the servo
holds the isotropic stress at p_T: the volume changes).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from thermodem.card._base import NAME_PATTERN, SafeName, _Card, _FieldError
from thermodem.card.stages import MAX_DT_K

MAX_SEGMENTS = 10_000  # segments of one path (5000 cycles)


class CyclesCard(_Card):
    """``n`` thermal cycles of one amplitude, each out from T_0 and back to it."""

    n: int = Field(ge=1, le=MAX_SEGMENTS // 2, description="Number of cycles [-], 1 to 5000.")
    amplitude_K: float = Field(
        gt=0, le=MAX_DT_K, description="Amplitude A [K], in (0, 1e4]: each cycle goes to T_0 +- A."
    )
    start: Literal["heat", "cool"] = Field(
        "heat",
        description="'heat': each cycle is T_0 -> T_0 + A -> T_0; 'cool': T_0 -> T_0 - A -> T_0.",
    )


class PathCard(_Card):
    """A temperature path applied to every p_T state of every sample of the card."""

    name: SafeName = Field(
        pattern=NAME_PATTERN,
        description="Path name (letters, digits, '_', '.', '-'), unique in the card.",
    )
    temperatures_K: list[float] | None = Field(
        None,
        min_length=1,
        max_length=MAX_SEGMENTS,
        description="Temperatures T_k - T_0 [K] the path visits in order, |T| <= 1e4, each "
        "different from the one before (T_0 = 0 before the first); at most 10000. Give this or "
        "cycles.",
    )
    cycles: CyclesCard | None = Field(
        None, description="Thermal cycles; give this or temperatures_K."
    )
    application: Literal["step", "ramp"] = Field(
        "step",
        description="'step': the radii jump to each new temperature, then the particles relax; "
        "'ramp': the radii follow the temperature at ramp_rate_K_per_s every time step while "
        "the particles move, then they relax.",
    )
    ramp_rate_K_per_s: float | None = Field(
        None,
        gt=0,
        le=1e9,
        description="Heating/cooling rate of a ramp [K/s of simulated time]; default: the rate "
        "at which alpha x rate equals compression.max_strain_rate_per_s (the servo's own "
        "quasi-static cap).",
    )
    boundary: Literal["fixed_cell", "constant_stress"] = Field(
        "fixed_cell",
        description="'fixed_cell': constant volume (as the paper), the stress changes; "
        "'constant_stress': the servo holds the isotropic stress at p_T, the volume changes "
        "(volumetric strain eps_v reported).",
    )

    @model_validator(mode="after")
    def _one_description(self) -> PathCard:
        if (self.temperatures_K is None) == (self.cycles is None):
            both = "both" if self.cycles is not None else "neither"
            raise _FieldError(
                ("temperatures_K",), f"give exactly one of temperatures_K and cycles ({both} given)"
            )
        previous = 0.0
        for i, t in enumerate(self.temperatures_K or []):
            if not abs(t) <= MAX_DT_K:
                raise _FieldError(
                    ("temperatures_K", i),
                    f"temperatures_K[{i}] = {t:g}: |T - T_0| must be <= {MAX_DT_K:g} K",
                )
            if t == previous:
                raise _FieldError(
                    ("temperatures_K", i),
                    f"temperatures_K[{i}] = {t:g} equals the temperature before it: the segment "
                    "would change nothing",
                )
            previous = t
        return self

    def temperatures(self) -> list[float]:
        """T_k - T_0 [K] of every segment, in order (cycles expanded)."""
        if self.temperatures_K is not None:
            return list(self.temperatures_K)
        assert self.cycles is not None
        a = self.cycles.amplitude_K if self.cycles.start == "heat" else -self.cycles.amplitude_K
        return [a, 0.0] * self.cycles.n

    def ramp_rate(self, alpha_per_K: float, max_strain_rate_per_s: float) -> float:
        """The ramp's rate [K/s]: the card's, or the one at which alpha x rate is the servo cap."""
        if self.ramp_rate_K_per_s is not None:
            return self.ramp_rate_K_per_s
        if alpha_per_K == 0:
            raise ValueError("a ramp needs alpha != 0 (nothing expands)")
        return max_strain_rate_per_s / abs(alpha_per_K)
