"""Mixtures of materials: several species in one sample, each with its own material and sizes.

A :class:`Mixture` is a list of :class:`Species`: a name, the material's four properties (SI:
G [Pa], nu, density [kg/m^3], alpha [1/K]), a number distribution of radii
(:class:`thermodem.sizes.Sizes`; one size is a one-row discrete distribution) and the species'
*number* fraction of the particles. A card may state fractions by volume; it converts them here
(:func:`number_fractions`), so everything downstream counts particles.

Sampling N particles (:meth:`Mixture.sample`): each species gets round(X_s N) particles by the
largest-remainder rule (the counts sum to N; ties go to the earlier species), draws its radii
from its own distribution (stratified, as `Sizes.sample`) and labels them with its index. The
packing (`thermodem.packing.random_packing`) places them largest first.

Light on purpose (numpy only): the card imports it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from thermodem.sizes import Sizes

__all__ = ["Mixture", "Species", "number_fractions", "one_size"]


def one_size(radius: float) -> Sizes:
    """The distribution of a single radius [m]."""
    return Sizes("discrete", "number", np.array([float(radius)]), np.array([1.0]))


@dataclass(frozen=True)
class Species:
    """One material of a mixture: properties in SI, its radii, its number fraction."""

    name: str
    G: float
    nu: float
    density: float
    alpha: float
    sizes: Sizes
    fraction: float

    @property
    def M(self) -> float:
        """M = G/(1-nu) (eq. 12), the E* of two spheres of this species."""
        return self.G / (1.0 - self.nu)


def number_fractions(fractions, mean_volumes) -> np.ndarray:
    """Number fractions X_s from solid-volume fractions phi_s: X_s ~ phi_s / E_s[v]."""
    x = np.asarray(fractions, dtype=np.float64) / np.asarray(mean_volumes, dtype=np.float64)
    return x / x.sum()


@dataclass(frozen=True)
class Mixture:
    """Species with number fractions summing to 1."""

    species: tuple[Species, ...]

    def __post_init__(self) -> None:
        x = np.array([s.fraction for s in self.species])
        if (
            len(self.species) < 1
            or np.any(x <= 0.0)
            or not math.isclose(x.sum(), 1.0, rel_tol=1e-9)
        ):
            raise ValueError("Mixture: give species with positive number fractions summing to 1")

    @property
    def fractions(self) -> np.ndarray:
        """Number fractions X_s."""
        return np.array([s.fraction for s in self.species])

    @property
    def r_min(self) -> float:
        return min(s.sizes.r_min for s in self.species)

    @property
    def r_max(self) -> float:
        return max(s.sizes.r_max for s in self.species)

    def moment(self, k: float) -> float:
        """Number moment E[R^k] over all particles [m^k]."""
        return float(sum(s.fraction * s.sizes.moment(k) for s in self.species))

    @property
    def mean(self) -> float:
        """Number-mean radius [m]."""
        return self.moment(1.0)

    def mean_volume(self) -> float:
        """Mean sphere volume over all particles [m^3]."""
        return (4.0 / 3.0) * math.pi * self.moment(3.0)

    def volume_fractions(self) -> np.ndarray:
        """Solid-volume fractions phi_s = X_s E_s[R^3] / E[R^3]."""
        v = np.array([s.fraction * s.sizes.moment(3.0) for s in self.species])
        return v / v.sum()

    def mean_density(self) -> float:
        """Solid-volume mean density [kg/m^3] (the mixture's mass over its solid volume)."""
        return float(np.sum(self.volume_fractions() * [s.density for s in self.species]))

    def components(self) -> list:
        """The species as `thermodem.theory_mix.Component` (quadrature radii of each species'
        distribution, `Sizes.nodes`), for the generalised prediction."""
        from thermodem.theory_mix import Component

        out = []
        for s in self.species:
            radii, number = s.sizes.nodes()
            out.append(Component(radii, number, s.fraction, s.G, s.nu, s.alpha))
        return out

    def counts(self, n: int) -> np.ndarray:
        """Particles per species: round(X_s n), largest remainder, summing to ``n``."""
        raw = self.fractions * n
        c = np.floor(raw).astype(np.int64)
        order = np.argsort(-(raw - c), kind="stable")
        c[order[: n - int(c.sum())]] += 1
        return c

    def sample(self, rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(radii [m], species index) of ``n`` particles, species after species."""
        radii, labels = [], []
        for k, (s, c) in enumerate(zip(self.species, self.counts(n), strict=True)):
            if c:
                radii.append(s.sizes.sample(rng, int(c)))
                labels.append(np.full(int(c), k, np.int64))
        return np.concatenate(radii), np.concatenate(labels)
