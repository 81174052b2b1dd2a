"""The protocol sections of a card: compression, heating, release, and their damping.

One model per stage of section 3: ``CompressionCard`` (servo-controlled isotropic compression to
the approach stress, then through every p_T), ``HeatingCard`` (the temperature changes and the
Fix / Release modes), ``ReleaseCard`` (particles move after the expansion until p settles), and
``DampingCard`` shared by compression and release. Cross-field rules of one section live here
(p_T ascending and above the approach stress, unique dT); rules spanning sections live in
``thermodem.card.experiment``.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from thermodem.card._base import _Card, _FieldError
from thermodem.theory import P_MAX_PA

P_MAX_KPA = P_MAX_PA / 1e3  # 1e7 kPa
MAX_DT_K = 1e4  # a temperature change beyond 10^4 K melts or vaporises every solid
MAX_LEVELS = 1000  # p_T or dT values per card
MAX_STEPS = 10**12  # time steps of one stage


class DampingCard(_Card):
    """Damping applied to the particles during a stage."""

    model: Literal["local", "viscous", "none"] = Field(
        "local",
        description="Damping model: 'local' (Cundall non-viscous, F -= c|F|sign(v), the "
        "default: it does not resist the rearrangements by which a packing compacts), "
        "'viscous' (mass-proportional, c = fraction of critical damping of the mean contact; "
        "also stops rattlers), or 'none'.",
    )
    coefficient: float = Field(
        0.1, ge=0, lt=1, description="Damping coefficient [-], in [0, 1) (paper: gamma = 0.10)."
    )


class CompressionCard(_Card):
    """Servo-controlled isotropic compression to 1 kPa, then through every p_T (section 3.2)."""

    p_T_kPa: list[float] = Field(
        min_length=1,
        max_length=MAX_LEVELS,
        description="Isotropic stresses p_T [kPa] to reach, in (0, 1e7] (10 GPa), ascending, "
        "no duplicates; at most 1000.",
    )
    approach_kPa: float = Field(
        1.0,
        gt=0,
        le=P_MAX_KPA,
        description="Stress of the first (approach) stage [kPa] (paper: 1), < min p_T.",
    )
    approach_max_strain_rate_per_s: float = Field(
        0.01,
        gt=0,
        le=100,
        description="Strain-rate cap up to approach_kPa [1/s], at most 100 (paper: 1%/s).",
    )
    max_strain_rate_per_s: float = Field(
        0.002,
        gt=0,
        le=100,
        description="Strain-rate cap above approach_kPa [1/s], at most 100 (paper: 0.2%/s).",
    )
    approach_tolerance_factor: float = Field(
        10.0,
        ge=1,
        le=1e6,
        description="The approach stage is a waypoint: its equilibrium tolerances are the stage "
        "tolerances times this factor [-] (>= 1; 1 = as strict as the p_T stages).",
    )
    damping: DampingCard = Field(
        default_factory=DampingCard, description="Damping during compression."
    )
    approach_damping_from: Literal["reached", "start"] = Field(
        "reached",
        description="When the approach stage's damping starts: 'reached' (section 3.2 as "
        "written: the gas is compressed undamped at the approach rate cap until p first "
        "reaches approach_kPa, then damping is activated while p is held there) or 'start' "
        "(damped from the first step).",
    )
    gas_speedup_max: float = Field(
        100.0,
        ge=1,
        le=1000,
        description="Hard-sphere time rescaling of the approach [-] (1 = off): while the "
        "compressed gas is far below approach_kPa its contacts are brief binary collisions, "
        "whose outcome does not depend on the impact speed (Hertz-Mindlin with Coulomb "
        "friction is self-similar, up to ~overlap/R*, kept below 3e-3), so compressing "
        "lambda times faster with velocities lambda times larger follows the same path in "
        "strain. lambda starts at this value and falls to 1 as the gas's stress rises "
        "(gas_speedup_pressure_fraction); velocities are rescaled with it. Needs local or no "
        "damping in the approach (docs/numerics.md, 'Gas speed-up').",
    )
    gas_speedup_pressure_fraction: float = Field(
        0.1,
        gt=0,
        lt=1,
        description="The sped-up gas keeps its stress (contact + kinetic, which scales as "
        "lambda^2) below this fraction of approach_kPa [-]: lambda = min(gas_speedup_max, "
        "sqrt(fraction x approach / stress at lambda = 1)), never rising again.",
    )
    servo_gain: float = Field(
        0.3, gt=0, le=1, description="Servo gain of the strain-rate controller [-], in (0, 1]."
    )
    servo_secant_floor: float = Field(
        0.02,
        gt=0,
        le=1,
        description="Compressing from below the target, the servo divides by the stiffness the "
        "packing showed over the last interval, bounded to [floor, 1] x its contact stiffness "
        "[-]. A packing that flows under the servo is far softer than its contacts: at 0.2 the "
        "paper's Dense sample crept at ~8 % of the rate cap for 280 k steps (docs/numerics.md, 'Servo').",
    )
    stress_tolerance: float = Field(
        1e-3,
        gt=0,
        le=0.1,
        description="Relative tolerance |p - p_target| / p_target of a converged stage [-].",
    )
    unbalanced_force_tolerance: float = Field(
        1e-3,
        gt=0,
        description="Equilibrium: mean unbalanced force / mean contact force below this [-].",
    )
    kinetic_energy_ratio_tolerance: float = Field(
        1e-5,
        gt=0,
        description="Equilibrium: kinetic energy of the loaded particles (two or more "
        "contacts) / elastic energy below this [-]; also a Release criterion.",
    )
    kinetic_energy_criterion: Literal["translational", "total"] = Field(
        "translational",
        description="Which kinetic energy kinetic_energy_ratio_tolerance bounds: "
        "'translational' (the default) or 'total' (translational + rotational). Spin in the "
        "packing's floppy modes loads no contact, and local damping, which acts through the "
        "torque, hardly removes it: on the paper's Medium approach the 'total' criterion held "
        "1 kPa for 580 k more steps with e and the unbalanced force unchanged (docs/numerics.md, 'Equilibrium').",
    )
    consecutive_checks: int = Field(
        3, ge=1, le=10**6, description="Consecutive passing checks that end a stage [-]."
    )
    max_steps_per_stage: int = Field(
        5_000_000,
        gt=0,
        le=MAX_STEPS,
        description="Time steps after which a stage fails [time steps], at most 1e12.",
    )

    @field_validator("p_T_kPa")
    @classmethod
    def _p_T_list(cls, v: list[float]) -> list[float]:
        for i, p in enumerate(v):
            if not p > 0:
                raise _FieldError((i,), f"p_T_kPa[{i}] = {p:g}: every p_T must be > 0 kPa")
            if p > P_MAX_KPA:
                raise _FieldError(
                    (i,), f"p_T_kPa[{i}] = {p:g}: at most {P_MAX_KPA:g} kPa (10 GPa) is accepted"
                )
        seen: dict[float, int] = {}
        for i, p in enumerate(v):
            if p in seen:
                raise _FieldError((i,), f"p_T_kPa[{i}] = {p:g} duplicates p_T_kPa[{seen[p]}]")
            seen[p] = i
        for i in range(1, len(v)):
            if v[i] < v[i - 1]:
                raise _FieldError(
                    (i,), f"p_T_kPa must be sorted ascending: {v[i]:g} after {v[i - 1]:g}"
                )
        return v

    @model_validator(mode="after")
    def _approach_below_p_T(self) -> CompressionCard:
        if self.approach_kPa >= min(self.p_T_kPa):
            raise _FieldError(
                ("approach_kPa",),
                f"approach_kPa = {self.approach_kPa:g} must be below the smallest p_T ({min(self.p_T_kPa):g} kPa)",
            )
        return self

    @model_validator(mode="after")
    def _speedup_needs_rate_free_damping(self) -> CompressionCard:
        if (
            self.gas_speedup_max > 1
            and self.approach_damping_from == "start"
            and self.damping.model == "viscous"
        ):
            raise _FieldError(
                ("gas_speedup_max",),
                f"gas_speedup_max = {self.gas_speedup_max:g} needs a rate-free damping in the "
                "approach: viscous damping from the start has a time scale of its own (set "
                "approach_damping_from: reached, a local damping model, or gas_speedup_max: 1)",
            )
        return self

    @property
    def p_T_Pa(self) -> list[float]:
        return [p * 1e3 for p in self.p_T_kPa]


# ------------------------------------------------------------------------------ heating/release
class HeatingCard(_Card):
    """Temperature increments applied by radius expansion, and what follows them (section 3.3)."""

    dT_K: list[float] = Field(
        min_length=1,
        max_length=MAX_LEVELS,
        description="Temperature changes dT [K], unique, |dT| <= 1e4; 0 allowed, negative = "
        "cooling (paper: 1, 10, 50); at most 1000.",
    )
    modes: list[Literal["fix", "release"]] = Field(
        min_length=1,
        description="'fix': particles fixed, p measured after expansion; 'release': particles move with release.mu.",
    )

    @field_validator("dT_K")
    @classmethod
    def _unique_dT(cls, v: list[float]) -> list[float]:
        seen: dict[float, int] = {}
        for i, t in enumerate(v):
            if not abs(t) <= MAX_DT_K:
                raise _FieldError((i,), f"dT_K[{i}] = {t:g}: |dT| must be <= {MAX_DT_K:g} K")
            if t in seen:
                raise _FieldError((i,), f"dT_K[{i}] = {t:g} duplicates dT_K[{seen[t]}]")
            seen[t] = i
        return v

    @field_validator("modes")
    @classmethod
    def _unique_modes(cls, v: list[str]) -> list[str]:
        for i, m in enumerate(v):
            if m in v[:i]:
                raise _FieldError((i,), f"modes[{i}] = {m!r} is listed twice")
        return v


class ReleaseCard(_Card):
    """The 'release' stage: particles move after expansion until p settles (section 3.3)."""

    mu: float = Field(
        0.35, ge=0, le=10, description="Friction coefficient mu after expansion [-] (paper: 0.35)."
    )
    damping: DampingCard = Field(default_factory=DampingCard, description="Damping during release.")
    p_rel_change_tolerance: float = Field(
        1e-5,
        gt=0,
        description="Converged when |relative change of p| over one window is below this [-].",
    )
    window_steps: int = Field(
        2000, gt=0, le=10**9, description="Length of the convergence window [time steps]."
    )
    unbalanced_force_tolerance: float = Field(
        1e-4,
        gt=0,
        description="Converged also requires mean unbalanced force / mean contact force below this [-].",
    )
    max_steps: int = Field(
        2_000_000,
        gt=0,
        le=MAX_STEPS,
        description="Time steps after which the release stage fails [time steps], at most 1e12.",
    )
