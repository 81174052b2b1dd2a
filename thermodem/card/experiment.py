"""The whole experiment card: every section in one model, and its JSON schema.

``ExperimentCard`` composes the sections (``sample``, ``stages``, ``numerics``, ``path``) and
checks the rules that span them (unique sample and path names, at least one of ``heating`` and
``paths``, |alpha dT| < 1 for every single change and every temperature of every path);
``schema_json`` is the schema ``thermodem schema`` writes to schemas/experiment.schema.json
(sorted keys: byte-stable).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from pydantic import Field, model_validator

from thermodem.card._base import NAME_PATTERN, SafeName, _Card, _FieldError
from thermodem.card.numerics import NumericsCard, OutputCard
from thermodem.card.path import PathCard
from thermodem.card.sample import MaterialCard, SampleCard
from thermodem.card.stages import CompressionCard, HeatingCard, ReleaseCard


class ExperimentCard(_Card):
    """A whole experiment: material, samples, compression, heating and/or temperature paths,
    release, numerics, output."""

    name: SafeName = Field(
        pattern=NAME_PATTERN,
        description="Experiment name (letters, digits, '_', '.', '-'): the folder results/<name>; "
        "at most 100 characters, not '.' or '..', not a Windows device name (CON, NUL, ...).",
    )
    description: str = Field("", description="Free text.")
    material: MaterialCard = Field(
        default_factory=MaterialCard, description="Particle material (Table 1)."
    )
    samples: list[SampleCard] = Field(
        min_length=1, max_length=1000, description="Samples, unique names; at most 1000."
    )
    compression: CompressionCard = Field(description="Isotropic compression (section 3.2).")
    heating: HeatingCard | None = Field(
        None,
        description="Single temperature changes from p_T and their modes (section 3.3); "
        "optional when paths are given (at least one of heating and paths).",
    )
    paths: list[PathCard] = Field(
        default_factory=list,
        max_length=100,
        description="Temperature paths (thermal cycles) applied to every p_T state, unique "
        "names; at most 100.",
    )
    release: ReleaseCard = Field(default_factory=ReleaseCard, description="Release stage settings.")
    numerics: NumericsCard = Field(default_factory=NumericsCard, description="Numerical settings.")
    output: OutputCard = Field(default_factory=OutputCard, description="Output settings.")

    @model_validator(mode="after")
    def _cross(self) -> ExperimentCard:
        raw = {
            "samples": [{"name": s.name} for s in self.samples],
            "material": {"alpha_per_K": self.material.alpha_per_K}
            | (
                {"temperature_dependence": {"dT_K": self.material.temperature_dependence.dT_K}}
                if self.material.temperature_dependence is not None
                else {}
            ),
            "heating": {"dT_K": self.heating.dT_K} if self.heating is not None else None,
            "paths": [p.model_dump(mode="json") for p in self.paths],
        }
        for loc, message in cross_problems(raw):
            raise _FieldError(loc, message)
        return self

    @property
    def output_directory(self) -> Path:
        """The output directory, relative to the project root: ``output.directory`` or results/<name>."""
        return Path(self.output.directory) if self.output.directory else Path("results") / self.name


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def cross_problems(data: Any) -> list[tuple[tuple[str | int, ...], str]]:
    """The rules spanning sections, checked on raw card data: (location, reason) per problem.

    Tolerant of every other error in ``data`` (values of the wrong type are skipped), so the loader
    reports these beside the field errors of the same card; ``ExperimentCard`` raises the first."""
    if not isinstance(data, dict):
        return []
    out: list[tuple[tuple[str | int, ...], str]] = []
    samples = data.get("samples")
    seen: dict[str, int] = {}
    for i, s in enumerate(samples if isinstance(samples, list) else []):
        name = s.get("name") if isinstance(s, dict) else None
        if isinstance(name, str) and name in seen:
            out.append(
                (
                    ("samples", i, "name"),
                    f"sample name {name!r} is used by samples[{seen[name]}] too",
                )
            )
        elif isinstance(name, str):
            seen[name] = i
    material = data.get("material", {})
    alpha = material.get("alpha_per_K", _ALPHA_DEFAULT) if isinstance(material, dict) else None
    heating = data.get("heating")
    dT = heating.get("dT_K") if isinstance(heating, dict) else None
    if _number(alpha) and isinstance(dT, list):
        for i, t in enumerate(dT):
            if _number(t) and not abs(alpha * t) < 1.0:
                out.append(
                    (
                        ("heating", "dT_K", i),
                        f"|alpha * dT| = {abs(alpha * t):g} must be < 1 (dT = {t:g} K)",
                    )
                )
    paths = data.get("paths")
    if heating is None and not paths:
        out.append(
            (("heating",), "give heating (single changes), paths (temperature paths), or both")
        )
    out += _path_problems(paths if isinstance(paths, list) else [], alpha)
    out += _table_problems(material, dT, paths)
    out += _mixture_problems(samples if isinstance(samples, list) else [], material, paths)
    return out


def _mixture_problems(
    samples: list[Any], material: Any, paths: Any
) -> list[tuple[tuple[str | int, ...], str]]:
    """A mixture (a sample with species) heats by its species' constant alpha: not with temperature
    paths, nor with a temperature_dependence of the card's material, in this version (raw data)."""
    table = isinstance(material, dict) and material.get("temperature_dependence") is not None
    out: list[tuple[tuple[str | int, ...], str]] = []
    for i, s in enumerate(samples):
        pk = s.get("packing") if isinstance(s, dict) else None
        if not (isinstance(pk, dict) and pk.get("species")):
            continue
        if paths:
            why = "a mixture (species) is heated by single changes only in this version, not paths"
            out.append((("samples", i, "packing", "species"), why))
        if table:
            why = (
                "a mixture's species have constant properties: material.temperature_dependence "
                "cannot apply to it"
            )
            out.append((("samples", i, "packing", "species"), why))
    return out


def _table_problems(material: Any, dT: Any, paths: Any) -> list[tuple[tuple[str | int, ...], str]]:
    """A temperature_dependence table is not extrapolated: every heating dT inside its range;
    temperature paths keep constant properties in this version (raw data)."""
    table = material.get("temperature_dependence") if isinstance(material, dict) else None
    rows = table.get("dT_K") if isinstance(table, dict) else None
    if not (isinstance(rows, list) and len(rows) >= 2 and all(_number(t) for t in rows)):
        return []
    lo, hi = rows[0], rows[-1]
    out: list[tuple[tuple[str | int, ...], str]] = []
    for i, t in enumerate(dT if isinstance(dT, list) else []):
        if _number(t) and not lo <= t <= hi:
            why = (
                f"dT = {t:g} K is outside material.temperature_dependence.dT_K "
                f"[{lo:g}, {hi:g}] K (the table is not extrapolated)"
            )
            out.append((("heating", "dT_K", i), why))
    if paths:
        why = (
            "temperature paths need constant material properties in this version: "
            "material.temperature_dependence applies to heating (single changes) only"
        )
        out.append((("paths",), why))
    return out


def _path_problems(paths: list[Any], alpha: Any) -> list[tuple[tuple[str | int, ...], str]]:
    """Unique path names; |alpha T| < 1 at every temperature of every path (raw data)."""
    out: list[tuple[tuple[str | int, ...], str]] = []
    seen: dict[str, int] = {}
    for i, p in enumerate(paths):
        if not isinstance(p, dict):
            continue
        name = p.get("name")
        if isinstance(name, str) and name in seen:
            out.append(
                (("paths", i, "name"), f"path name {name!r} is used by paths[{seen[name]}] too")
            )
        elif isinstance(name, str):
            seen[name] = i
        if not _number(alpha):
            continue
        if alpha == 0 and p.get("application") == "ramp" and p.get("ramp_rate_K_per_s") is None:
            why = "a ramp with alpha = 0 needs ramp_rate_K_per_s (the default: cap / alpha)"
            out.append((("paths", i, "ramp_rate_K_per_s"), why))
        temps = p.get("temperatures_K")
        for k, t in enumerate(temps if isinstance(temps, list) else []):
            if _number(t) and not abs(alpha * t) < 1.0:
                out.append(
                    (
                        ("paths", i, "temperatures_K", k),
                        f"|alpha * T| = {abs(alpha * t):g} must be < 1 (T = {t:g} K)",
                    )
                )
        cycles = p.get("cycles")
        a = cycles.get("amplitude_K") if isinstance(cycles, dict) else None
        if _number(a) and not abs(alpha * a) < 1.0:
            out.append(
                (
                    ("paths", i, "cycles", "amplitude_K"),
                    f"|alpha * amplitude| = {abs(alpha * a):g} must be < 1 (amplitude = {a:g} K)",
                )
            )
    return out


_ALPHA_DEFAULT = MaterialCard.model_fields["alpha_per_K"].default


def schema_json() -> str:
    """The JSON schema of ``ExperimentCard``: sorted keys, indent 2, trailing newline."""
    return json.dumps(ExperimentCard.model_json_schema(), indent=2, sort_keys=True) + "\n"
