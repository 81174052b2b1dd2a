"""The experiment card: pydantic v2 models, the single source of every parameter of a run.

The card speaks the units in its field names (kPa, mm, K, GPa, 1/s); ``MaterialCard.to_material``
and the ``*_m`` / ``*_Pa`` properties convert to SI.  ``load_card`` parses YAML with ``safe_load``
semantics (no object-constructing tags; YAML 1.2 floats such as ``9e-6`` are read as numbers) and
reports every problem with its file, dotted YAML path and line number (``CardError``).

Must not import numba or h5py.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from thermodem._yaml import SafeLoader as _CardLoader

__all__ = [
    "CardError",
    "CardProblem",
    "CompressionCard",
    "DampingCard",
    "ExperimentCard",
    "HeatingCard",
    "LatticePacking",
    "MaterialCard",
    "NumericsCard",
    "OutputCard",
    "RandomPacking",
    "ReleaseCard",
    "SampleCard",
    "card_problems",
    "load_card",
    "parse_card",
    "schema_json",
]

NAME_PATTERN = r"^[A-Za-z0-9_.-]+$"


class _FieldError(ValueError):
    """Raised by cross-field validators to point at a sub-path of the model being validated."""

    def __init__(self, path: tuple[str | int, ...], message: str) -> None:
        self.path = path
        super().__init__(message)


class _Card(BaseModel):
    model_config = ConfigDict(
        extra="forbid", strict=True, allow_inf_nan=False, validate_default=True
    )


# ------------------------------------------------------------------------------------ material
class MaterialCard(_Card):
    """Particle material (Table 1: glass beads)."""

    G_GPa: float = Field(29.0, gt=0, description="Shear modulus G [GPa] (Table 1: 29).")
    nu: float = Field(
        0.20, gt=-1, lt=0.5, description="Poisson's ratio nu [-], in (-1, 0.5) (Table 1: 0.20)."
    )
    density_kg_m3: float = Field(
        2700.0, gt=0, description="Particle density [kg/m^3] (Table 1: 2700)."
    )
    alpha_per_K: float = Field(
        9.0e-6,
        gt=-1e-2,
        lt=1e-2,
        description="Linear thermal expansion coefficient alpha [1/K], |alpha| < 1e-2 (Table 1: 9e-6).",
    )

    def to_material(self) -> Any:
        """SI ``thermodem.dem.state.Material`` (G [Pa], nu, density [kg/m^3], alpha [1/K])."""
        from thermodem.dem.state import Material

        return Material(
            G=self.G_GPa * 1e9, nu=self.nu, density=self.density_kg_m3, alpha=self.alpha_per_K
        )


# ------------------------------------------------------------------------------------- packing
class LatticePacking(_Card):
    """A regular lattice (section 3.1): FCC (4 spheres per cell, Z = 12) or SC (1 per cell, Z = 6)."""

    kind: Literal["fcc", "sc"] = Field(description="Lattice type: 'fcc' or 'sc'.")
    cells: int = Field(ge=3, description="Unit cells per side of the periodic cube [-] (>= 3).")
    radius_mm: float = Field(0.5, gt=0, description="Particle radius R_T [mm] (Table 1: 0.5).")

    @property
    def radius_m(self) -> float:
        return self.radius_mm * 1e-3

    @property
    def n_particles(self) -> int:
        """Number of spheres: 4 cells^3 (FCC) or cells^3 (SC)."""
        return (4 if self.kind == "fcc" else 1) * self.cells**3


class RandomPacking(_Card):
    """Random sequential addition in a periodic cube to ``initial_void_ratio`` (section 3.1).

    Give exactly one of ``n_particles`` (the box follows from e) and ``box_side_mm`` (N follows)."""

    kind: Literal["random"] = Field(description="Random packing.")
    n_particles: int | None = Field(
        None, ge=2, description="Number of spheres N [-] (>= 2); or give box_side_mm."
    )
    box_side_mm: float | None = Field(
        None,
        gt=0,
        description="Side of the initial periodic cube [mm] (paper: 20 -> 5093 spheres); or give n_particles.",
    )
    radius_mm: float = Field(0.5, gt=0, description="Mean particle radius R_T [mm] (Table 1: 0.5).")
    radius_spread: float = Field(
        0.0,
        ge=0,
        lt=0.5,
        description="Relative half-width of a uniform radius distribution [-]; 0 = mono-disperse.",
    )
    initial_void_ratio: float = Field(
        2.0, gt=0, description="Void ratio e at which random addition stops [-] (paper: 2.0)."
    )
    seed: int = Field(
        0, ge=0, description="Seed of numpy.random.default_rng for the positions [-]."
    )

    @model_validator(mode="after")
    def _one_size(self) -> RandomPacking:
        if (self.n_particles is None) == (self.box_side_mm is None):
            both = "both" if self.n_particles is not None else "neither"
            raise ValueError(f"give exactly one of n_particles and box_side_mm ({both} given)")
        return self

    @property
    def radius_m(self) -> float:
        return self.radius_mm * 1e-3

    @property
    def box_side_m(self) -> float | None:
        return None if self.box_side_mm is None else self.box_side_mm * 1e-3


Packing = Annotated[LatticePacking | RandomPacking, Field(discriminator="kind")]


class SampleCard(_Card):
    """One sample: a packing and the inter-particle friction used while compressing it (section 3.2)."""

    name: str = Field(
        pattern=NAME_PATTERN, description="Sample name (letters, digits, '_', '.', '-'); unique."
    )
    packing: Packing = Field(
        description="Packing: {kind: fcc|sc, cells, ...} or {kind: random, ...}."
    )
    mu_compression: float = Field(
        ge=0,
        le=10,
        description="Friction coefficient mu during isotropic compression [-] (paper: 0 / 0.01 / 0.10 / 0.34).",
    )


# --------------------------------------------------------------------------------- compression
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
        description="Isotropic stresses p_T [kPa] to reach, > 0, ascending, no duplicates.",
    )
    approach_kPa: float = Field(
        1.0, gt=0, description="Stress of the first (approach) stage [kPa] (paper: 1), < min p_T."
    )
    approach_max_strain_rate_per_s: float = Field(
        0.01, gt=0, description="Strain-rate cap up to approach_kPa [1/s] (paper: 1%/s)."
    )
    max_strain_rate_per_s: float = Field(
        0.002, gt=0, description="Strain-rate cap above approach_kPa [1/s] (paper: 0.2%/s)."
    )
    approach_tolerance_factor: float = Field(
        10.0,
        ge=1,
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
        "damping in the approach (README).",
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
        "paper's Dense sample crept at ~8 % of the rate cap for 280 k steps (README).",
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
        "1 kPa for 580 k more steps with e and the unbalanced force unchanged (README).",
    )
    consecutive_checks: int = Field(
        3, ge=1, description="Consecutive passing checks that end a stage [-]."
    )
    max_steps_per_stage: int = Field(
        5_000_000, gt=0, description="Time steps after which a stage fails [-]."
    )

    @field_validator("p_T_kPa")
    @classmethod
    def _p_T_list(cls, v: list[float]) -> list[float]:
        for i, p in enumerate(v):
            if not p > 0:
                raise _FieldError((i,), f"p_T_kPa[{i}] = {p:g}: every p_T must be > 0 kPa")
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
        description="Temperature changes dT [K], unique; 0 allowed, negative = cooling (paper: 1, 10, 50).",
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
        2000, gt=0, description="Length of the convergence window [time steps]."
    )
    unbalanced_force_tolerance: float = Field(
        1e-4,
        gt=0,
        description="Converged also requires mean unbalanced force / mean contact force below this [-].",
    )
    max_steps: int = Field(
        2_000_000, gt=0, description="Time steps after which the release stage fails [-]."
    )


# ----------------------------------------------------------------------------- numerics/output
# Named numerics blocks a card can pick (`numerics: {preset: fast}`); fields the card sets itself
# win. Measured trade of each: README, "Speed against accuracy" (thermodem tradeoff).
PRESETS: dict[str, dict[str, float]] = {
    # 0.3, not 0.35: with the undamped approach (section 3.2) 0.35 blew up in the hot gas in 5 of
    # 12 approaches at N = 1000 (all four Dense seeds); 0.3 ran all 12 (README)
    "fast": {"density_scaling": 1e5, "timestep_factor": 0.3},
    "balanced": {"density_scaling": 1e5, "timestep_factor": 0.2},
    "paper": {"density_scaling": 1e4, "timestep_factor": 0.1},
}


class NumericsCard(_Card):
    """Integration and neighbour-search settings."""

    preset: Literal["fast", "balanced", "paper"] | None = Field(
        None,
        description="Named numerics block: 'fast', 'balanced' (the defaults) or 'paper'; it "
        "fills density_scaling and timestep_factor where the card does not set them.",
    )

    @model_validator(mode="before")
    @classmethod
    def _apply_preset(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("preset") in PRESETS:
            data = {**PRESETS[data["preset"]], **data}
        return data

    timestep_factor: float = Field(
        0.2, gt=0, le=1, description="Time step = factor * sqrt(m_min / k_max) [-], in (0, 1]."
    )
    density_scaling: float = Field(
        1e5,
        ge=1,
        description="Density scaling s >= 1: m = s rho (4/3) pi R^3 [-]. At a given strain "
        "rate the inertial number grows as sqrt(s); the default 1e5 with the paper's rates "
        "gives I ~ 5e-3 at the approach's rate cap at 1 kPa, lowered where the gas jams "
        "(approach_max_inertial_number) and in the p_T stages (stage_max_inertial_number); "
        "README, 'Speed knobs'.",
    )
    approach_density_scaling: float | None = Field(
        None,
        ge=1,
        description="Density scaling of the approach stage alone (the gas compressed to "
        "approach_kPa and held there) [-]; null = density_scaling. The approach is where the "
        "inertial number is high (I ~ 5e-3 at 1 kPa with s = 1e5); every p_T stage after it "
        "runs at its own scaling s (density_scaling, capped by stage_max_inertial_number), its "
        "velocities rescaled by sqrt(s_before / s) (the same path at the new time scale). "
        "README: 'Density scaling per stage'.",
    )
    stage_max_inertial_number: float | None = Field(
        3e-4,
        gt=0,
        description="Cap on the inertial number I = eps_dot d sqrt(rho s / p) of every p_T "
        "stage at its rate cap and starting stress (the previous target) [-]: a stage whose "
        "I at density_scaling would exceed it runs at the density scaling that gives this I "
        "(velocities rescaled, see approach_density_scaling); null = density_scaling for every "
        "stage. Below ~1e-3 is the quasi-static range; the default 3e-4 runs the paper's 10 "
        "and 100 kPa stages at s = 8.3e3 and 8.3e4 (README).",
    )
    approach_max_inertial_number: float | None = Field(
        3e-4,
        gt=0,
        description="Cap on the inertial number at which the undamped approach jams [-]: "
        "while the gas's stress rises towards approach_kPa its time rescaling lambda "
        "(compression.gas_speedup_max) may fall below 1, compression rate and velocities "
        "together, down to the lambda that gives I = lambda eps_dot d sqrt(rho s / p_a) = this "
        "at the approach stress (the same path as density scaling lambda^2 s, where the gas "
        "jams, at no cost in the dilute gas); lambda is 1 again from the first p >= "
        "approach_kPa, when damping starts. null = lambda >= 1 (I ~ 5e-3 at s = 1e5). Applies "
        "with approach_damping_from: reached (README 'Where the approach jams').",
    )
    strain_rate_multiplier: float = Field(
        1.0,
        gt=0,
        description="Multiplies both strain-rate caps of the compression (speed vs. fidelity) [-].",
    )
    skin_diameters: float = Field(
        0.1, gt=0, le=1, description="Verlet skin as a fraction of the mean diameter [-]."
    )
    check_interval_steps: int = Field(
        200, gt=0, description="Time steps between equilibrium / convergence checks."
    )
    threads: int | None = Field(
        None, ge=1, description="Numba threads (>= 1); null = all available cores."
    )
    checkpoint_interval_s: float = Field(
        60.0,
        ge=0,
        description="A compression stage run by `thermodem run` saves itself this often [s of "
        "wall time] and an interrupted run resumes it from there, bit for bit; 0 = never.",
    )


class OutputCard(_Card):
    """Where results go and which snapshots are kept."""

    directory: str = Field(
        "", description="Output directory, relative, without '..'; empty = results/<card name>."
    )
    snapshots: Literal["all", "final", "none"] = Field(
        "all",
        description="H5MD snapshots: after every stage ('all'), only final states ('final'), or 'none'.",
    )

    @field_validator("directory")
    @classmethod
    def _relative(cls, v: str) -> str:
        if (
            PurePosixPath(v).is_absolute()
            or PureWindowsPath(v).is_absolute()
            or PureWindowsPath(v).drive
        ):
            raise ValueError(f"directory {v!r} must be a relative path (empty = results/<name>)")
        if ".." in re.split(r"[\\/]", v):
            raise ValueError(f"directory {v!r} must not contain '..' (it would escape the project)")
        return v


# ------------------------------------------------------------------------------------ the card
class ExperimentCard(_Card):
    """A whole experiment: material, samples, compression, heating, release, numerics, output."""

    name: str = Field(
        pattern=NAME_PATTERN, description="Experiment name (letters, digits, '_', '.', '-')."
    )
    description: str = Field("", description="Free text.")
    material: MaterialCard = Field(
        default_factory=MaterialCard, description="Particle material (Table 1)."
    )
    samples: list[SampleCard] = Field(min_length=1, description="Samples, unique names.")
    compression: CompressionCard = Field(description="Isotropic compression (section 3.2).")
    heating: HeatingCard = Field(description="Temperature changes and modes (section 3.3).")
    release: ReleaseCard = Field(default_factory=ReleaseCard, description="Release stage settings.")
    numerics: NumericsCard = Field(default_factory=NumericsCard, description="Numerical settings.")
    output: OutputCard = Field(default_factory=OutputCard, description="Output settings.")

    @model_validator(mode="after")
    def _cross(self) -> ExperimentCard:
        seen: dict[str, int] = {}
        for i, s in enumerate(self.samples):
            if s.name in seen:
                raise _FieldError(
                    ("samples", i, "name"),
                    f"sample name {s.name!r} is used by samples[{seen[s.name]}] too",
                )
            seen[s.name] = i
        a = self.material.alpha_per_K
        for i, t in enumerate(self.heating.dT_K):
            if not abs(a * t) < 1.0:
                raise _FieldError(
                    ("heating", "dT_K", i),
                    f"|alpha * dT| = {abs(a * t):g} must be < 1 (dT = {t:g} K)",
                )
        return self

    @property
    def output_directory(self) -> Path:
        """The output directory, relative to the project root: ``output.directory`` or results/<name>."""
        return Path(self.output.directory) if self.output.directory else Path("results") / self.name


def schema_json() -> str:
    """The JSON schema of ``ExperimentCard``: sorted keys, indent 2, trailing newline."""
    return json.dumps(ExperimentCard.model_json_schema(), indent=2, sort_keys=True) + "\n"


# --------------------------------------------------------------------------------- YAML loading
@dataclass(frozen=True)
class CardProblem:
    """One problem of a card: file, dotted YAML path (``samples[0].packing.radius_mm``), line, reason."""

    file: str
    path: str
    line: int | None
    message: str

    def __str__(self) -> str:
        where = f"{self.file}:{self.line}" if self.line is not None else self.file
        return f"{where}: {self.path or '<card>'}: {self.message}"


class CardError(ValueError):
    """A card failed to load; ``problems`` lists every problem found."""

    def __init__(self, problems: list[CardProblem]) -> None:
        self.problems = problems
        super().__init__("\n".join(str(p) for p in problems))


def _line(node: yaml.Node | None) -> int | None:
    return None if node is None else node.start_mark.line + 1


def _duplicate_keys(node: yaml.Node, path: str, out: list[tuple[str, int | None, str]]) -> None:
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int | None] = {}
        for k, v in node.value:
            key = k.value if isinstance(k, yaml.ScalarNode) else None
            sub = f"{path}.{key}" if path else str(key)
            if key is not None and key in seen:
                out.append((sub, _line(k), f"duplicate key {key!r} (first on line {seen[key]})"))
            else:
                seen[key] = _line(k)
            _duplicate_keys(v, sub, out)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _duplicate_keys(v, f"{path}[{i}]", out)


def _locate(root: yaml.Node | None, loc: tuple[Any, ...]) -> tuple[str, int | None]:
    """Map a pydantic error location to (dotted YAML path, line).

    The line is that of the mapping key (``radius_mm:``) or sequence item the location ends at; a
    missing field points at the line of the mapping that lacks it."""
    node = root
    anchor = root
    parts: list[str] = []
    for i, elem in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(node, yaml.MappingNode):
            keys = {k.value: (k, v) for k, v in node.value if isinstance(k, yaml.ScalarNode)}
            if isinstance(elem, str) and elem in keys:
                anchor, node = keys[elem]
                parts.append(f".{elem}")
                continue
            kind = keys.get("kind", (None, None))[1]
            if isinstance(kind, yaml.ScalarNode) and kind.value == elem:
                continue  # discriminated-union tag inserted by pydantic
            if isinstance(elem, str) and (
                last or not elem.startswith(("function-", "list[", "union["))
            ):
                parts.append(f".{elem}")  # a missing field: point at its parent mapping
                break
            continue
        if isinstance(node, yaml.SequenceNode) and isinstance(elem, int):
            if 0 <= elem < len(node.value):
                node = anchor = node.value[elem]
            parts.append(f"[{elem}]")
            continue
        parts.append(f".{elem}" if isinstance(elem, str) else f"[{elem}]")
        break
    return "".join(parts).lstrip("."), _line(anchor)


def _message(err: dict[str, Any]) -> str:
    msg = err["msg"]
    msg = msg.removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        msg = "unknown key (not a field of this section; see schemas/experiment.schema.json)"
    elif err["type"] == "missing":
        msg = "required field is missing"
    elif err["type"] == "union_tag_not_found":
        msg = "missing key 'kind' ('fcc', 'sc' or 'random')"
    elif (
        err["type"] not in ("value_error", "missing")
        and "input" in err
        and not isinstance(err["input"], (dict, list))
    ):
        msg = f"{msg} (got {err['input']!r})"
    return msg


def card_problems(
    text: str, file: str = "<card>"
) -> tuple[ExperimentCard | None, list[CardProblem]]:
    """Parse and validate a card's YAML text; return (card or None, every problem found)."""
    problems: list[CardProblem] = []
    loader = _CardLoader(text)
    try:
        try:
            root = loader.get_single_node()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            line = mark.line + 1 if mark else None
            problems.append(CardProblem(file, "", line, f"YAML syntax error: {exc.problem or exc}"))
            return None, problems
        except yaml.YAMLError as exc:
            problems.append(CardProblem(file, "", None, f"YAML error: {exc}"))
            return None, problems
        if root is None:
            problems.append(CardProblem(file, "", 1, "the card is empty"))
            return None, problems
        dups: list[tuple[str, int | None, str]] = []
        _duplicate_keys(root, "", dups)
        problems += [CardProblem(file, p, ln, m) for p, ln, m in dups]
        try:
            data = loader.construct_document(root)
        except yaml.constructor.ConstructorError as exc:
            mark = exc.problem_mark or exc.context_mark
            line = mark.line + 1 if mark else None
            reason = exc.problem or str(exc)
            if "tag:yaml.org,2002:python/" in reason or "!!python" in reason:
                reason = f"refused: {reason} (cards are plain YAML; object-constructing tags are not allowed)"
            problems.append(CardProblem(file, "", line, reason))
            return None, problems
    finally:
        loader.dispose()
    if not isinstance(data, dict):
        problems.append(
            CardProblem(
                file, "", _line(root), f"a card is a mapping of sections, got {type(data).__name__}"
            )
        )
        return None, problems
    try:
        card = ExperimentCard.model_validate(data)
    except ValidationError as exc:
        for err in exc.errors():
            loc = tuple(err["loc"])
            cause = (err.get("ctx") or {}).get("error")
            if isinstance(cause, _FieldError):
                loc = loc + cause.path
            elif err["type"] == "union_tag_invalid":
                loc = (*loc, "kind")
            path, line = _locate(root, loc)
            problems.append(CardProblem(file, path, line, _message(err)))
        return None, problems
    if problems:
        return None, problems
    return card, problems


def parse_card(text: str, file: str = "<card>") -> ExperimentCard:
    """Parse a card from YAML text; raises ``CardError`` listing every problem."""
    card, problems = card_problems(text, file)
    if problems or card is None:
        raise CardError(problems)
    return card


def load_card(path: str | Path) -> ExperimentCard:
    """Load and validate a YAML card; raises ``CardError`` (file, YAML path, line, reason per problem)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise CardError([CardProblem(str(p), "", None, f"cannot read the card: {exc}")]) from None
    return parse_card(text, str(p))
