"""What is simulated: the particle material and the samples (packing + compression friction).

``MaterialCard`` is Table 1 (glass beads) or a named material of :mod:`thermodem.materials`
(``preset``, the short form ``material: quartz``) and converts to the SI ``Material`` of the engine;
``LatticePacking`` (FCC / SC, exact) and ``RandomPacking`` (random sequential addition) are the two
packings of section 3.1, told apart by their ``kind`` key; ``SampleCard`` names one of them and
gives the friction used while compressing it (section 3.2).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, model_serializer, model_validator

from thermodem import materials as _materials
from thermodem import theory
from thermodem.card._base import NAME_PATTERN, SafeName, _Card, _FieldError
from thermodem.card.sizes import SizeDistribution
from thermodem.card.thermal import TemperatureDependence, fill_scalars
from thermodem.theory import G_MAX_PA, G_MIN_PA

# The largest sample: 4 x 10^6 spheres (an FCC lattice of 100 cells per side); the engine holds
# ~1 kB per sphere and its neighbour list, so this is already a few GB.
MAX_PARTICLES = 4_000_000
# Saturation solid fraction of monodisperse random sequential addition in 3D (Torquato et al.
# 2006); thermodem.packing.RSA_JAMMING_FRACTION, which refuses denser targets at once (the card
# must not import packing: it loads numba). tests/test_card_bounds.py checks they agree.
RSA_JAMMING_FRACTION = 0.3841
RSA_MIN_VOID_RATIO = 1.0 / RSA_JAMMING_FRACTION - 1.0  # e = 1.6035
RADIUS_MM: dict[str, float] = {"ge": 1e-6, "le": 1e4}  # a particle radius: 1 nm to 10 m

_TABLED = ("G_GPa", "nu", "alpha_per_K")  # the properties a temperature_dependence table can give

# the library's names, for the schema and the error of an unknown preset
_MATERIAL_NAMES = Literal[_materials.names()]  # type: ignore[valid-type]


class MaterialCard(_Card):
    """Particle material: the paper's glass beads (Table 1), or a named material of the library
    (``thermodem predict --material list``). ``material: quartz`` is short for
    ``material: {preset: quartz}``; the fields given beside ``preset`` override its values."""

    preset: _MATERIAL_NAMES | None = Field(  # type: ignore[valid-type]
        None,
        exclude=True,  # only the four values below reach the task keys and card.yaml
        description="Named material whose values fill the fields not given "
        "(thermodem predict --material list); unset: Table 1's glass beads.",
    )
    G_GPa: float = Field(
        29.0,
        ge=G_MIN_PA / 1e9,
        le=G_MAX_PA / 1e9,
        description="Shear modulus G [GPa], in [1e-6, 1e4] (1 kPa to 10 TPa) (Table 1: 29).",
    )
    nu: float = Field(
        0.20, gt=-1, lt=0.5, description="Poisson's ratio nu [-], in (-1, 0.5) (Table 1: 0.20)."
    )
    density_kg_m3: float = Field(
        2700.0,
        ge=1,
        le=1e5,
        description="Particle density [kg/m^3], in [1, 1e5] (Table 1: 2700).",
    )
    alpha_per_K: float = Field(
        9.0e-6,
        gt=-1e-2,
        lt=1e-2,
        description="Linear thermal expansion coefficient alpha [1/K], |alpha| < 1e-2 (Table 1: 9e-6).",
    )
    temperature_dependence: TemperatureDependence | None = Field(
        None,
        description="G, nu and alpha against T - T_0 (a table, linear between rows); the "
        "properties it gives take their T_0 values from it. Unset: constant properties, as the "
        "paper (assumption iii).",
    )

    @model_validator(mode="before")
    @classmethod
    def _fill_from_preset(cls, data: Any) -> Any:
        """``quartz`` -> ``{preset: quartz}``; a known preset's values under the given fields."""
        if isinstance(data, str):
            data = {"preset": data}
        elif not isinstance(data, dict | MaterialCard):
            raise ValueError(  # noqa: TRY004 - pydantic reports ValueError, not TypeError
                "give a material's name (thermodem predict --material list) or a mapping "
                "{preset: NAME, G_GPa: ..., nu: ..., density_kg_m3: ..., alpha_per_K: ...}"
            )
        if isinstance(data, dict) and "name" in data and "preset" not in data:
            raise ValueError("a material is named by 'preset: NAME' (or 'material: NAME')")
        if isinstance(data, dict) and data.get("preset") in _MATERIAL_NAMES.__args__:
            table = data.get("temperature_dependence")
            tabled = {k for k in _TABLED if isinstance(table, dict) and table.get(k) is not None}
            preset = _materials.get(data["preset"]).values()
            data = {**{k: v for k, v in preset.items() if k not in tabled}, **data}
        return data

    @model_validator(mode="after")
    def _table_sets_its_scalars(self) -> MaterialCard:
        """The scalars of the properties the table gives are its values at dT = 0."""
        if self.temperature_dependence is not None:
            given = {k: getattr(self, k) for k in _TABLED if k in self.model_fields_set}
            for k, v in fill_scalars(self.temperature_dependence, given).items():
                setattr(self, k, v)
        return self

    @model_serializer(mode="wrap")
    def _drop_constant(self, handler: Any) -> dict[str, Any]:
        out = handler(self)
        if out.get("temperature_dependence", 0) is None:
            del out["temperature_dependence"]  # constant properties: dumps and task keys as before
        return out

    @property
    def temperature_dependent(self) -> bool:
        return self.temperature_dependence is not None

    def thermal_strain(self, dT: float) -> float:
        """ε = ∫_0^dT α: the radius at T_0 + dT is R_T (1 + ε); α dT for a constant α (eq. 7)."""
        td = self.temperature_dependence
        eps = td.strain(dT) if td is not None else None
        return self.alpha_per_K * dT if eps is None else eps

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema: Any, handler: Any) -> dict[str, Any]:
        """The schema accepts the short form too: a preset's name instead of the mapping."""
        schema = handler.resolve_ref_schema(handler(core_schema))
        return {
            "anyOf": [
                {"type": "string", "enum": list(_MATERIAL_NAMES.__args__)},
                dict(schema),
            ],
            "description": schema.get("description", ""),
        }

    @property
    def label(self) -> str:
        """``quartz``, ``quartz (modified: G)``, ``glass`` (Table 1) or ``custom``."""
        base = _materials.get(self.preset or _materials.DEFAULT)
        values = self.model_dump(exclude={"temperature_dependence"})
        if self.preset is None:  # the fields the card gave
            given = {f: values[f] for f in self.model_fields_set if f in values}
        else:  # the preset filled the rest: what differs from it was given
            given = {f: v for f, v in values.items() if v != getattr(base, f)}
        text = _materials.label(base.name, base.values(), given)
        return text + (", temperature-dependent" if self.temperature_dependent else "")

    def to_material(self, dT: float = 0.0) -> Any:
        """SI ``thermodem.dem.state.Material`` (G [Pa], nu, density [kg/m^3], alpha [1/K]) at
        T_0 + dT (the same at every dT for constant properties)."""
        from thermodem.dem.state import Material

        values = {k: getattr(self, k) for k in _TABLED}  # G_GPa, nu, alpha_per_K at T_0
        td = self.temperature_dependence
        if td is not None and dT != 0.0:
            for k in _TABLED:
                v = td.value(k, dT)
                values[k] = values[k] if v is None else v
        return Material(
            G=values["G_GPa"] * 1e9, nu=values["nu"], density=self.density_kg_m3,
            alpha=values["alpha_per_K"],
        )  # fmt: skip

    def heated_stress(self, p_T: float, dT: float, P: float) -> Any:
        """The analytical stress after heating a state of stress ``p_T`` [Pa] and packing
        variable ``P`` by ``dT`` [K]: eq. (14), or with a temperature table its generalisation
        (T15 in docs/theory.md: the integrated strain, the contacts' M at T_0 + dT)."""
        M0 = float(theory.material_variable(self.G_GPa * 1e9, self.nu))  # eq. (12) at T_0
        if self.temperature_dependence is None:
            return theory.predict(p_T, dT, M0, P, self.alpha_per_K)  # eq. (14)
        return theory.predict_varying(p_T, self.thermal_strain(dT), M0, self.to_material(dT).M, P)


# ------------------------------------------------------------------------------------- packing
class LatticePacking(_Card):
    """A regular lattice (section 3.1): FCC (4 spheres per cell, Z = 12) or SC (1 per cell, Z = 6)."""

    kind: Literal["fcc", "sc"] = Field(description="Lattice type: 'fcc' or 'sc'.")
    cells: int = Field(
        ge=3,
        le=100,
        description="Unit cells per side of the periodic cube [-], in [3, 100] (100: 4 x 10^6 "
        "FCC spheres).",
    )
    radius_mm: float = Field(
        0.5,
        **RADIUS_MM,
        description="Particle radius R_T [mm], in [1e-6, 1e4] (1 nm to 10 m) (Table 1: 0.5).",
    )

    @property
    def radius_m(self) -> float:
        return self.radius_mm * 1e-3

    @property
    def n_particles(self) -> int:
        """Number of spheres: 4 cells^3 (FCC) or cells^3 (SC)."""
        return (4 if self.kind == "fcc" else 1) * self.cells**3


class SpeciesCard(_Card):
    """One material of a mixture: its name, material, share of the sample and (optionally) sizes.

    ``fraction`` is of the particles by number or of the solid volume, as the packing's
    ``species_fraction_by`` says; the fractions of a packing's species sum to 1."""

    name: SafeName = Field(
        pattern=NAME_PATTERN, description="Species name (letters, digits, '_', '.', '-'); unique."
    )
    material: MaterialCard = Field(
        description="The species' material: a library name (thermodem predict --material list) "
        "or {preset: NAME, G_GPa: ..., nu: ..., density_kg_m3: ..., alpha_per_K: ...}; constant "
        "properties (no temperature_dependence in a mixture)."
    )
    fraction: float = Field(
        gt=0, le=1, description="Share of the sample (0, 1], by number or by solid volume."
    )
    size_distribution: SizeDistribution | None = Field(
        None,
        description="The species' radii (as the packing's size_distribution); unset: the "
        "packing's radius_mm, one size.",
    )

    @model_serializer(mode="wrap")
    def _drop_unset_sizes(self, handler: Any) -> dict[str, Any]:
        out = handler(self)
        if out.get("size_distribution", 0) is None:
            del out["size_distribution"]
        return out

    @model_validator(mode="after")
    def _constant_properties(self) -> SpeciesCard:
        if self.material.temperature_dependence is not None:
            raise _FieldError(
                ("material", "temperature_dependence"),
                "a mixture's species have constant properties: temperature_dependence is for "
                "one-material samples",
            )
        return self


class RandomPacking(_Card):
    """Random sequential addition in a periodic cube to ``initial_void_ratio`` (section 3.1).

    Give exactly one of ``n_particles`` (the box follows from e) and ``box_side_mm`` (N follows).
    The radii: ``radius_mm`` (and ``radius_spread``), or a ``size_distribution``
    (:mod:`thermodem.card.sizes`), which then sets ``radius_mm`` to its number-mean radius. An
    absent size_distribution is left out of the dump, so older cards keep their task keys."""

    kind: Literal["random"] = Field(description="Random packing.")
    n_particles: int | None = Field(
        None,
        ge=2,
        le=MAX_PARTICLES,
        description="Number of spheres N [-], in [2, 4 x 10^6]; or give box_side_mm.",
    )
    box_side_mm: float | None = Field(
        None,
        gt=0,
        description="Side of the initial periodic cube [mm] (paper: 20 -> 5093 spheres); or give "
        "n_particles. It must hold 2 to 4 x 10^6 spheres and be at least 4 R_max (two diameters: "
        "the minimum image).",
    )
    radius_mm: float = Field(
        0.5,
        **RADIUS_MM,
        description="Mean particle radius R_T [mm], in [1e-6, 1e4] (Table 1: 0.5).",
    )
    radius_spread: float = Field(
        0.0,
        ge=0,
        lt=0.5,
        description="Relative half-width of a uniform radius distribution [-]; 0 = mono-disperse.",
    )
    initial_void_ratio: float = Field(
        2.0,
        gt=0,
        le=100,
        description="Void ratio e at which random addition stops [-], at most 100 (paper: 2.0). "
        "Mono-disperse: at least 1.6035, the random sequential addition limit (solid fraction "
        "0.3841); targets below ~1.66 may exhaust the attempt budget.",
    )
    seed: int = Field(
        0,
        ge=0,
        le=2**63 - 1,
        description="Seed of numpy.random.default_rng for the positions [-], in [0, 2^63 - 1].",
    )

    size_distribution: SizeDistribution | None = Field(
        None,
        description="Size distribution {kind: uniform|lognormal|discrete|grading, ..., by: "
        "number|volume|mass} (docs/theory.md); unset: radius_mm and radius_spread.",
    )

    species: list[SpeciesCard] | None = Field(
        None,
        min_length=2,
        max_length=16,
        description="A mixture of materials: two or more species, each {name, material, fraction, "
        "size_distribution?}; the experiment's material is then not used for the particles. "
        "Needs n_particles; not with radius_spread or the packing's own size_distribution.",
    )
    species_fraction_by: Literal["number", "volume"] = Field(
        "number",
        description="What the species' fractions count: 'number' of particles or solid 'volume'.",
    )

    @model_serializer(mode="wrap")
    def _drop_unset_sizes(self, handler: Any) -> dict[str, Any]:
        out = handler(self)
        if out.get("size_distribution", 0) is None:
            del out["size_distribution"]  # older cards' dumps (and task keys) unchanged
        if out.get("species", 0) is None:
            del out["species"]
            if out.get("species_fraction_by") == "number":
                del out["species_fraction_by"]
        return out

    @model_validator(mode="after")
    def _one_size(self) -> RandomPacking:
        if (self.n_particles is None) == (self.box_side_mm is None):
            both = "both" if self.n_particles is not None else "neither"
            raise ValueError(f"give exactly one of n_particles and box_side_mm ({both} given)")
        if self.size_distribution is not None:
            self._mean_from_sizes()
        if self.species is not None:
            self._check_species()
        self._check_reachable()
        return self

    def _check_species(self) -> None:
        """A mixture: n_particles, unique names, fractions summing to 1; radius_mm := the
        species' number-mean radius when every species has its size_distribution."""
        for name in ("box_side_mm", "size_distribution"):
            if getattr(self, name) is not None:
                raise _FieldError(
                    (name,), "a mixture (species) needs n_particles and per-species sizes"
                )
        if self.radius_spread != 0.0:
            raise _FieldError(("radius_spread",), "not with species: give their size_distribution")
        names = [sp.name for sp in self.species]
        for k, name in enumerate(names):
            if name in names[:k]:
                raise _FieldError(("species", k, "name"), f"species name {name!r} repeated")
        total = sum(sp.fraction for sp in self.species)
        if not math.isclose(total, 1.0, rel_tol=0.0, abs_tol=1e-6):
            raise _FieldError(("species",), f"the species' fractions sum to {total:.9g}, not 1")
        mix = self.mixture
        mean_mm = mix.mean * 1e3
        sized = all(sp.size_distribution is not None for sp in self.species)
        if (
            sized
            and "radius_mm" in self.model_fields_set
            and not math.isclose(self.radius_mm, mean_mm, rel_tol=1e-9)
        ):
            raise _FieldError(
                ("radius_mm",),
                f"radius_mm = {self.radius_mm:g} differs from the species' number-mean radius "
                f"{mean_mm:.6g} mm: leave radius_mm out (every species has its size_distribution)",
            )
        if sized:  # else radius_mm is the radius of the species without a size_distribution
            self.radius_mm = mean_mm

    @property
    def mixture(self) -> Any:
        """The ``thermodem.species.Mixture`` of ``species`` (number fractions), or None."""
        if self.species is None:
            return None
        from thermodem.species import Mixture, Species, number_fractions, one_size

        sizes = [
            one_size(self.radius_mm * 1e-3)
            if sp.size_distribution is None
            else sp.size_distribution.to_sizes()
            for sp in self.species
        ]
        x = [sp.fraction for sp in self.species]
        if self.species_fraction_by == "volume":
            x = number_fractions(x, [z.mean_volume() for z in sizes])
        x = [float(v) / float(sum(x)) for v in x]
        return Mixture(
            tuple(
                Species(
                    sp.name,
                    sp.material.G_GPa * 1e9,
                    sp.material.nu,
                    sp.material.density_kg_m3,
                    sp.material.alpha_per_K,
                    z,
                    xs,
                )
                for sp, z, xs in zip(self.species, sizes, x, strict=True)
            )
        )

    def _mean_from_sizes(self) -> None:
        """radius_mm := the distribution's number-mean radius (refused if given otherwise)."""
        if self.radius_spread != 0.0:
            raise _FieldError(
                ("radius_spread",), "give radius_spread or size_distribution, not both"
            )
        mean_mm = self.sizes.mean * 1e3
        if "radius_mm" in self.model_fields_set and not math.isclose(
            self.radius_mm, mean_mm, rel_tol=1e-9
        ):
            raise _FieldError(
                ("radius_mm",),
                f"radius_mm = {self.radius_mm:g} differs from the size distribution's mean "
                f"radius {mean_mm:.6g} mm: leave radius_mm out (the distribution sets it)",
            )
        self.radius_mm = mean_mm

    @property
    def sizes(self) -> Any:
        """The ``thermodem.sizes.Sizes`` of ``size_distribution``, or None."""
        sd = self.size_distribution
        return None if sd is None else sd.to_sizes()

    def _check_reachable(self) -> None:
        """What random_packing would refuse at once: too few / many spheres, a box below two
        diameters, a mono-disperse void ratio beyond the RSA limit (all from the card alone)."""
        r = self.radius_m
        r_max = r * (1.0 + self.radius_spread)
        v_mean = (
            (4.0 / 3.0) * math.pi * r**3 * (1.0 + self.radius_spread**2)
        )  # E[r^3] of U(R(1 +- s))
        sizes = self.sizes if self.species is None else self.mixture
        if sizes is not None:
            r_max, v_mean = sizes.r_max, sizes.mean_volume()
        e = self.initial_void_ratio
        if self.n_particles is not None:
            n, side, where = (
                self.n_particles,
                (self.n_particles * v_mean * (1.0 + e)) ** (1 / 3),
                "n_particles",
            )
        else:
            side, where = self.box_side_m, "box_side_mm"
            n = round(side**3 / (1.0 + e) / v_mean)
            if not 2 <= n <= MAX_PARTICLES:
                raise _FieldError(
                    (where,),
                    f"a {self.box_side_mm:g} mm cube at e = {e:g} holds {n:g} spheres of R = "
                    f"{self.radius_mm:g} mm; give a box for 2 to {MAX_PARTICLES} spheres",
                )
        if side < 4.0 * r_max:
            raise _FieldError(
                (where,),
                f"the box side ({side * 1e3:.4g} mm) is below two diameters (4 R_max = "
                f"{4e3 * r_max:.4g} mm); the minimum image needs more particles or a looser e",
            )
        mono = self.radius_spread == 0.0 and (sizes is None or sizes.r_max == sizes.r_min)
        if mono and n * v_mean / side**3 > RSA_JAMMING_FRACTION:
            raise _FieldError(
                ("initial_void_ratio",),
                f"e = {e:g} is denser than random sequential addition reaches (solid fraction "
                f"{RSA_JAMMING_FRACTION}, e >= {RSA_MIN_VOID_RATIO:.4f}); start looser and compress",
            )

    @property
    def radius_m(self) -> float:
        return self.radius_mm * 1e-3

    @property
    def box_side_m(self) -> float | None:
        return None if self.box_side_mm is None else self.box_side_mm * 1e-3


Packing = Annotated[LatticePacking | RandomPacking, Field(discriminator="kind")]


class SampleCard(_Card):
    """One sample: a packing and the inter-particle friction used while compressing it (section 3.2)."""

    name: SafeName = Field(
        pattern=NAME_PATTERN,
        description="Sample name (letters, digits, '_', '.', '-'); unique; at most 100 "
        "characters, not '.' or '..', not a Windows device name (CON, NUL, ...).",
    )
    packing: Packing = Field(
        description="Packing: {kind: fcc|sc, cells, ...} or {kind: random, ...}."
    )
    mu_compression: float = Field(
        ge=0,
        le=10,
        description="Friction coefficient mu during isotropic compression [-] (paper: 0 / 0.01 / 0.10 / 0.34).",
    )
