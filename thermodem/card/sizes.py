"""A random sample's size distribution in the card: ``packing.size_distribution``, by ``kind``.

Four kinds, each converting to a :class:`thermodem.sizes.Sizes` (the number distribution the
packing draws from; ``thermodem.sizes`` explains the conventions):

- ``uniform`` -- uniform in radius on [radius_min_mm, radius_max_mm];
- ``lognormal`` -- median_mm and sigma (of ln R), truncated at median exp(+-3 sigma);
- ``discrete`` -- ``sizes: [{radius_mm, fraction}, ...]``, fractions summing to 1 within 1e-3;
- ``grading`` -- ``sieves: [{size_mm, passing_percent}, ...]``: sieve aperture = sphere
  diameter, percent passing by mass, log-linear in size between sieves, from 0 % to 100 %.

``by`` says what the fractions count: number, volume or mass (one material: volume = mass);
default number, mass for a grading curve. Bad input is refused at the entry, with the reason.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from thermodem import sizes as _sizes
from thermodem.card._base import _Card, _FieldError

RADIUS_MM: dict[str, float] = {"ge": 1e-6, "le": 1e4}  # = card.sample.RADIUS_MM
By = Literal["number", "volume", "mass"]
_BY = "What the fractions count: number, volume or mass (one material: volume = mass)."


class UniformSizes(_Card):
    """Uniform in radius between two bounds."""

    kind: Literal["uniform"] = Field(description="Uniform in radius.")
    radius_min_mm: float = Field(**RADIUS_MM, description="Smallest radius [mm].")
    radius_max_mm: float = Field(**RADIUS_MM, description="Largest radius [mm], > radius_min_mm.")
    by: By = Field("number", description=_BY + " Default number.")

    @model_validator(mode="after")
    def _ordered(self) -> UniformSizes:
        if not self.radius_max_mm > self.radius_min_mm:
            raise _FieldError(
                ("radius_max_mm",),
                f"radius_max_mm = {self.radius_max_mm:g} must exceed radius_min_mm = "
                f"{self.radius_min_mm:g} (one size: use radius_mm)",
            )
        return self

    def to_sizes(self) -> _sizes.Sizes:
        return _sizes.uniform(self.radius_min_mm * 1e-3, self.radius_max_mm * 1e-3, self.by)


class LognormalSizes(_Card):
    """Log-normal radii, truncated at median exp(+-3 sigma)."""

    kind: Literal["lognormal"] = Field(description="Log-normal in radius.")
    median_mm: float = Field(**RADIUS_MM, description="Median radius [mm] (of the 'by' measure).")
    sigma: float = Field(gt=0, le=1.0, description="Standard deviation of ln R [-], in (0, 1].")
    by: By = Field("number", description=_BY + " Default number.")

    def to_sizes(self) -> _sizes.Sizes:
        return _sizes.lognormal(self.median_mm * 1e-3, self.sigma, self.by)


class SizeClass(_Card):
    """One size of a discrete distribution and its fraction (by the distribution's ``by``)."""

    radius_mm: float = Field(**RADIUS_MM, description="Radius [mm].")
    fraction: float = Field(gt=0, le=1, description="Fraction of this size [-], in (0, 1].")


class DiscreteSizes(_Card):
    """A list of radii with their fractions (summing to 1 within 1e-3)."""

    kind: Literal["discrete"] = Field(description="Discrete sizes.")
    sizes: list[SizeClass] = Field(
        min_length=1, max_length=1000, description="[{radius_mm, fraction}, ...]."
    )
    by: By = Field("number", description=_BY + " Default number.")

    @model_validator(mode="after")
    def _sum_to_one(self) -> DiscreteSizes:
        seen: dict[float, int] = {}
        for i, c in enumerate(self.sizes):
            if c.radius_mm in seen:
                raise _FieldError(
                    ("sizes", i, "radius_mm"),
                    f"radius_mm = {c.radius_mm:g} is listed twice (sizes[{seen[c.radius_mm]}])",
                )
            seen[c.radius_mm] = i
        total = sum(c.fraction for c in self.sizes)
        if abs(total - 1.0) > _sizes.FRACTION_TOL:
            raise _FieldError(
                ("sizes",),
                f"the fractions sum to {total:.6g}, not 1 (within {_sizes.FRACTION_TOL:g})",
            )
        return self

    def to_sizes(self) -> _sizes.Sizes:
        return _sizes.discrete(
            [c.radius_mm * 1e-3 for c in self.sizes], [c.fraction for c in self.sizes], self.by
        )


class Sieve(_Card):
    """One sieve of a grading curve: its aperture and the percent of the sample passing it."""

    size_mm: float = Field(gt=0, le=2e4, description="Sieve aperture = sphere diameter [mm].")
    passing_percent: float = Field(ge=0, le=100, description="Percent passing [%], 0 to 100.")


class GradingCurve(_Card):
    """A grading curve: percent passing (by mass) against sieve size, log-linear between sieves."""

    kind: Literal["grading"] = Field(description="Grading curve.")
    sieves: list[Sieve] = Field(
        min_length=2,
        max_length=100,
        description="[{size_mm, passing_percent}, ...], sizes increasing, percent "
        "non-decreasing from 0 to 100.",
    )
    by: By = Field("mass", description=_BY + " Default mass (as labs report).")

    @model_validator(mode="after")
    def _monotone(self) -> GradingCurve:
        sv = self.sieves
        for i in range(1, len(sv)):
            if not sv[i].size_mm > sv[i - 1].size_mm:
                raise _FieldError(
                    ("sieves", i, "size_mm"),
                    f"size_mm = {sv[i].size_mm:g} must exceed the previous sieve's "
                    f"{sv[i - 1].size_mm:g} (list the sieves from the finest)",
                )
            if sv[i].passing_percent < sv[i - 1].passing_percent:
                raise _FieldError(
                    ("sieves", i, "passing_percent"),
                    f"passing_percent = {sv[i].passing_percent:g} is below the finer sieve's "
                    f"{sv[i - 1].passing_percent:g}: a grading curve never decreases",
                )
        if sv[0].passing_percent != 0.0:
            raise _FieldError(
                ("sieves", 0, "passing_percent"),
                "the finest sieve must pass 0 % (add the size below which nothing passes)",
            )
        if sv[-1].passing_percent != 100.0:
            raise _FieldError(
                ("sieves", len(sv) - 1, "passing_percent"),
                "the coarsest sieve must pass 100 % (add the size that everything passes)",
            )
        return self

    def to_sizes(self) -> _sizes.Sizes:
        return _sizes.grading(
            [s.size_mm * 1e-3 for s in self.sieves],
            [s.passing_percent for s in self.sieves],
            self.by,
        )


SizeDistribution = Annotated[
    UniformSizes | LognormalSizes | DiscreteSizes | GradingCurve, Field(discriminator="kind")
]
