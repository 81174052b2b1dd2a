"""Particle size distributions of one material: what a random sample's radii are drawn from.

A :class:`Sizes` is the *number* distribution of the radii, however the card states it; the four
kinds of the card (``thermodem.card.sizes``) build one:

- :func:`uniform` -- uniform in radius between two bounds;
- :func:`lognormal` -- log-normal (median, sigma of ln R), truncated at median exp(+-3 sigma)
  (``LOGNORMAL_TAILS``; 99.73 % of the stated distribution: a sample needs a largest sphere);
- :func:`discrete` -- a list of (radius, fraction);
- :func:`grading` -- a grading curve as geotechnical labs report it: sieve aperture D against the
  percent passing by mass. A sphere passes a sieve when its diameter 2R is below the aperture
  (the sieve size *is* the diameter), and the percent passing is interpolated **linearly in
  log D** between sieves (the convention of semi-log grading plots): within a sieve interval the
  mass is spread uniformly in ln R. The first sieve must pass 0 % and the last 100 %.

Each is stated ``by`` number, volume or mass (one material: volume and mass fractions are the
same). A fraction by volume or mass f(R) is converted to numbers as f(R)/R^3. Continuous
distributions are tabulated on ``GRID_CELLS`` cells, log-spaced in R (the grading curve's sieves
are cell edges), each carrying its number fraction: moments are sums over the cells (midpoint
rule, relative error ~1e-7); discrete ones are exact.

:meth:`Sizes.sample` draws N radii by *stratified* inverse-CDF sampling (one uniform in each
1/N stratum of the number CDF, from the caller's numpy Generator): the generated radii follow the
distribution to within ~1/N, not 1/sqrt(N), and the same generator state gives the same radii.
:meth:`Sizes.nodes` gives a coarse quadrature (``NODES`` points) for :mod:`thermodem.theory_poly`.

numpy only (no numba, no pydantic); SI (m) throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "BY",
    "FRACTION_TOL",
    "GRID_CELLS",
    "LOGNORMAL_TAILS",
    "NODES",
    "Sizes",
    "discrete",
    "grading",
    "lognormal",
    "monodisperse",
    "parse",
    "uniform",
]

BY = ("number", "volume", "mass")
_EXPONENT = {"number": 0.0, "volume": 3.0, "mass": 3.0}  # number fraction ~ f_by / R^p
FRACTION_TOL = 1e-3  # discrete fractions must sum to 1 within this (then normalised exactly)
LOGNORMAL_TAILS = 3.0  # a log-normal is truncated at median exp(+-3 sigma)
GRID_CELLS = 4096  # cells of a continuous distribution's table
NODES = 512  # quadrature points of Sizes.nodes (the generalised prediction's double sum)


@dataclass(frozen=True)
class Sizes:
    """A number distribution of radii: ``radii`` [m] with number fractions ``number`` (sum 1).

    Discrete: ``edges`` is None and ``radii`` are the sizes. Continuous: ``edges`` (K+1) bound
    K cells, ``radii`` are their midpoints and ``number`` their number fractions (the density is
    uniform in R inside a cell, for sampling and moments)."""

    kind: str
    by: str
    radii: np.ndarray
    number: np.ndarray
    edges: np.ndarray | None = None

    @property
    def r_min(self) -> float:
        return float(self.radii[0] if self.edges is None else self.edges[0])

    @property
    def r_max(self) -> float:
        return float(self.radii[-1] if self.edges is None else self.edges[-1])

    @property
    def width(self) -> float:
        """R_max / R_min (1 for one size)."""
        return self.r_max / self.r_min

    def moment(self, k: float) -> float:
        """Number moment E[R^k] [m^k] (continuous: exact over each cell's uniform density)."""
        if self.edges is None:
            return float(np.sum(self.number * self.radii**k))
        a, b = self.edges[:-1], self.edges[1:]
        cell = (b ** (k + 1.0) - a ** (k + 1.0)) / ((k + 1.0) * (b - a))
        return float(np.sum(self.number * cell))

    @property
    def mean(self) -> float:
        """Number-mean radius E[R] [m]."""
        return self.moment(1.0)

    def mean_volume(self) -> float:
        """E[(4/3) pi R^3] [m^3], the mean sphere volume."""
        return (4.0 / 3.0) * math.pi * self.moment(3.0)

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` radii [m] by stratified inverse-CDF sampling (``n`` uniforms from ``rng``),
        in increasing order."""
        u = (np.arange(n) + rng.random(n)) / n
        cdf = np.cumsum(self.number)
        cdf /= cdf[-1]
        k = np.minimum(np.searchsorted(cdf, u, side="right"), cdf.size - 1)
        if self.edges is None:
            return self.radii[k].astype(np.float64)
        lo = np.concatenate(([0.0], cdf[:-1]))[k]
        t = np.clip((u - lo) / np.maximum(cdf[k] - lo, 1e-300), 0.0, 1.0)
        return self.edges[k] + t * (self.edges[k + 1] - self.edges[k])

    def nodes(self, n: int = NODES) -> tuple[np.ndarray, np.ndarray]:
        """(radii [m], number fractions) of a quadrature with at most ``n`` points: discrete
        sizes as they are; a continuous table merged into ``n`` groups of adjacent cells, each at
        its number-mean radius."""
        if self.edges is None or self.radii.size <= n:
            return self.radii.copy(), self.number.copy()
        groups = np.array_split(np.arange(self.radii.size), n)
        w = np.array([self.number[g].sum() for g in groups])
        r = np.array([np.sum(self.number[g] * self.radii[g]) for g in groups])
        keep = w > 0.0
        return r[keep] / w[keep], w[keep]

    def mass_passing(self, diameters: np.ndarray) -> np.ndarray:
        """Fraction of the solid volume (= mass) in spheres of diameter below ``diameters`` [m]."""
        v = self.number * self.radii**3
        cdf = np.concatenate(([0.0], np.cumsum(v) / v.sum()))
        if self.edges is None:
            return np.array([v[2.0 * self.radii < d].sum() / v.sum() for d in diameters])
        return np.interp(np.asarray(diameters) / 2.0, self.edges, cdf)


def _check_by(by: str) -> float:
    if by not in _EXPONENT:
        raise ValueError(f"by must be one of {', '.join(BY)}, got {by!r}")
    return _EXPONENT[by]


def _from_cdf(kind: str, by: str, edges: np.ndarray, cdf_by: np.ndarray) -> Sizes:
    """A continuous Sizes from the ``by`` CDF at the cell ``edges``."""
    p = _check_by(by)
    mid = 0.5 * (edges[:-1] + edges[1:])
    f = np.diff(cdf_by)
    f = np.maximum(f, 0.0)
    num = f / mid**p
    return Sizes(kind=kind, by=by, radii=mid, number=num / num.sum(), edges=edges)


def _log_edges(lo: float, hi: float, knots: np.ndarray | None = None) -> np.ndarray:
    e = np.exp(np.linspace(math.log(lo), math.log(hi), GRID_CELLS + 1))
    if knots is not None:  # grid points within 1e-6 (relative) of a knot give way to it
        near = np.min(np.abs(e[:, None] / knots[None, :] - 1.0), axis=1) < 1e-6
        e = np.unique(np.concatenate((e[~near], knots)))
    e[0], e[-1] = lo, hi
    return e


def monodisperse(radius: float) -> Sizes:
    """One size: a delta distribution at ``radius`` [m]."""
    return discrete([radius], [1.0])


def uniform(r_min: float, r_max: float, by: str = "number") -> Sizes:
    """Uniform in R on [r_min, r_max] [m], by number, volume or mass."""
    if not 0.0 < r_min < r_max:
        raise ValueError(f"uniform: need 0 < radius_min < radius_max, got {r_min!r}, {r_max!r}")
    edges = _log_edges(r_min, r_max)
    return _from_cdf("uniform", by, edges, (edges - r_min) / (r_max - r_min))


def lognormal(median: float, sigma: float, by: str = "number") -> Sizes:
    """Log-normal R (``median`` [m] and ``sigma`` of ln R of the ``by`` distribution), truncated
    at median exp(+-LOGNORMAL_TAILS sigma)."""
    if not (median > 0.0 and sigma > 0.0):
        raise ValueError(f"lognormal: need median > 0 and sigma > 0, got {median!r}, {sigma!r}")
    t = LOGNORMAL_TAILS
    edges = _log_edges(median * math.exp(-t * sigma), median * math.exp(t * sigma))
    z = (np.log(edges / median) / sigma) / math.sqrt(2.0)
    cdf = 0.5 * (1.0 + np.array([math.erf(v) for v in z]))
    return _from_cdf("lognormal", by, edges, cdf)


def discrete(radii: list[float], fractions: list[float], by: str = "number") -> Sizes:
    """Radii [m] with fractions (by number, volume or mass) summing to 1 within FRACTION_TOL."""
    p = _check_by(by)
    r = np.asarray(radii, dtype=np.float64)
    f = np.asarray(fractions, dtype=np.float64)
    if r.shape != f.shape or r.ndim != 1 or r.size == 0:
        raise ValueError("discrete: give as many fractions as radii (at least one)")
    if np.any(r <= 0.0) or np.any(f <= 0.0):
        raise ValueError("discrete: radii and fractions must be > 0")
    if np.unique(r).size != r.size:
        raise ValueError("discrete: a radius is listed twice")
    if abs(f.sum() - 1.0) > FRACTION_TOL:
        raise ValueError(f"discrete: fractions sum to {f.sum():.6g}, not 1 (within {FRACTION_TOL})")
    o = np.argsort(r)
    num = f[o] / r[o] ** p
    return Sizes(kind="discrete", by=by, radii=r[o], number=num / num.sum())


def grading(diameters: list[float], percent_passing: list[float], by: str = "mass") -> Sizes:
    """A grading curve: sieve apertures = sphere diameters [m], increasing, against the percent
    passing (non-decreasing, 0 at the first sieve, 100 at the last), log-linear between sieves."""
    d = np.asarray(diameters, dtype=np.float64)
    pp = np.asarray(percent_passing, dtype=np.float64)
    if d.shape != pp.shape or d.ndim != 1 or d.size < 2:
        raise ValueError("grading: give at least two sieves, each with its percent passing")
    if np.any(d <= 0.0) or np.any(np.diff(d) <= 0.0):
        raise ValueError("grading: sieve sizes must be > 0 and strictly increasing")
    if np.any(np.diff(pp) < 0.0):
        raise ValueError("grading: percent passing must not decrease with the sieve size")
    if pp[0] != 0.0 or pp[-1] != 100.0:
        raise ValueError("grading: the first sieve must pass 0 % and the last 100 %")
    r = d / 2.0
    edges = _log_edges(r[0], r[-1], knots=r)
    cdf = np.interp(np.log(edges), np.log(r), pp / 100.0)  # linear in log D
    return _from_cdf("grading", by, edges, cdf)


def _floats(text: str, what: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{what}: {text!r} is not a comma-separated list of numbers") from None


def parse(text: str) -> Sizes:
    """The ``--sizes`` option of ``thermodem predict`` (radii in mm; ``@by`` optional):

    ``uniform:RMIN,RMAX``, ``lognormal:MEDIAN,SIGMA``, ``discrete:R1=F1,R2=F2,...``,
    ``grading:D1=P1,D2=P2,...`` (sieve size mm = percent passing), each optionally ending in
    ``@number``, ``@volume`` or ``@mass`` (default number; grading: mass)."""
    kind, _, rest = text.partition(":")
    kind = kind.strip().lower()
    rest, _, by = rest.partition("@")
    by = by.strip().lower() or ("mass" if kind == "grading" else "number")
    _check_by(by)
    if kind in ("uniform", "lognormal"):
        v = _floats(rest, kind)
        if len(v) != 2:
            raise ValueError(f"{kind}: give two numbers, got {rest!r}")
        if kind == "uniform":
            return uniform(v[0] * 1e-3, v[1] * 1e-3, by)
        return lognormal(v[0] * 1e-3, v[1], by)
    if kind in ("discrete", "grading"):
        pairs = [p.split("=") for p in rest.split(",") if p.strip()]
        if not pairs or any(len(p) != 2 for p in pairs):
            raise ValueError(f"{kind}: give SIZE=VALUE pairs separated by commas, got {rest!r}")
        a = _floats(",".join(p[0] for p in pairs), kind)
        b = _floats(",".join(p[1] for p in pairs), kind)
        if kind == "discrete":
            return discrete([x * 1e-3 for x in a], b, by)
        return grading([x * 1e-3 for x in a], b, by)
    raise ValueError(f"unknown size distribution {kind!r}: uniform, lognormal, discrete, grading")
