"""How a card is computed and where it goes: numerics (with named presets) and output.

``PRESETS`` are the named numerics blocks a card can pick (``numerics: {preset: fast}``);
``NumericsCard`` holds the integration, density-scaling and neighbour-search settings;
``OutputCard`` the results directory (relative, never escaping the project) and which snapshots
are kept.
"""

from __future__ import annotations

import re
from pathlib import PurePosixPath, PureWindowsPath
from typing import Any, Literal

from pydantic import Field, field_validator, model_validator

from thermodem.card._base import _Card, file_name_problem

# Named numerics blocks a card can pick (`numerics: {preset: fast}`); fields the card sets itself
# win. Measured trade of each: docs/tradeoff.md (thermodem tradeoff), "The presets".
PRESETS: dict[str, dict[str, float]] = {
    # 0.3, not 0.35: with the undamped approach (section 3.2) 0.35 blew up in the hot gas in 5 of
    # 12 approaches at N = 1000 (all four Dense seeds); 0.3 ran all 12 (docs/tradeoff.md)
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
        le=1e12,
        description="Density scaling s in [1, 1e12]: m = s rho (4/3) pi R^3 [-]. At a given strain "
        "rate the inertial number grows as sqrt(s); the default 1e5 with the paper's rates "
        "gives I ~ 5e-3 at the approach's rate cap at 1 kPa, lowered where the gas jams "
        "(approach_max_inertial_number) and in the p_T stages (stage_max_inertial_number); "
        "docs/numerics.md, 'Speed knobs, and what they trade'.",
    )
    approach_density_scaling: float | None = Field(
        None,
        ge=1,
        le=1e12,
        description="Density scaling of the approach stage alone (the gas compressed to "
        "approach_kPa and held there) [-]; null = density_scaling. The approach is where the "
        "inertial number is high (I ~ 5e-3 at 1 kPa with s = 1e5); every p_T stage after it "
        "runs at its own scaling s (density_scaling, capped by stage_max_inertial_number), its "
        "velocities rescaled by sqrt(s_before / s) (the same path at the new time scale). "
        "docs/numerics.md, 'Density scaling per stage'.",
    )
    stage_max_inertial_number: float | None = Field(
        3e-4,
        gt=0,
        description="Cap on the inertial number I = eps_dot d sqrt(rho s / p) of every p_T "
        "stage at its rate cap and starting stress (the previous target) [-]: a stage whose "
        "I at density_scaling would exceed it runs at the density scaling that gives this I "
        "(velocities rescaled, see approach_density_scaling); null = density_scaling for every "
        "stage. Below ~1e-3 is the quasi-static range; the default 3e-4 runs the paper's 10 "
        "and 100 kPa stages at s = 8.3e3 and 8.3e4 (docs/numerics.md).",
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
        "with approach_damping_from: reached (docs/numerics.md, 'Where the approach jams').",
    )
    strain_rate_multiplier: float = Field(
        1.0,
        gt=0,
        le=1e3,
        description="Multiplies both strain-rate caps of the compression (speed vs. fidelity) "
        "[-], at most 1000.",
    )
    skin_diameters: float = Field(
        0.1, gt=0, le=1, description="Verlet skin as a fraction of the mean diameter [-]."
    )
    check_interval_steps: int = Field(
        200,
        gt=0,
        le=10**9,
        description="Time steps between equilibrium / convergence checks [time steps].",
    )
    threads: int | None = Field(
        None, ge=1, le=1024, description="Numba threads [-], in [1, 1024]; null = all cores."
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
        "",
        description="Output directory, relative, without '..', not the results root itself "
        "('.'), at most 1000 characters, each folder a safe name (at most 100 characters, no "
        "control character, not a Windows device name); empty = results/<card name>.",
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
        parts = [p for p in re.split(r"[\\/]", v) if p not in ("", ".")]
        if v and not parts:
            raise ValueError(
                f"directory {v!r} is the results root itself: name a folder (empty = results/<name>)"
            )
        if len(v) > 1000:
            raise ValueError(f"directory is {len(v)} characters long, more than 1000")
        for part in parts:
            why = file_name_problem(part)
            if why is not None:
                raise ValueError(f"directory {v[:60]!r}: folder {part[:40]!r} {why}")
        return v
