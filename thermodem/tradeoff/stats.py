"""Statistics of the trade-off: Student-t quantiles and the bias intervals, in plain numpy.

scipy is not a dependency, so the Student-t distribution is computed here: its CDF through the
regularized incomplete beta function I_x(a, b) (a continued fraction, modified Lentz, as in
Numerical Recipes 6.4), its quantile by bisection on the CDF (60 halvings: below 1e-15 of the
bracket), and the normal limit (dof = inf) through ``math.erf``. Any real dof > 0 is allowed,
as Welch's interval needs.

Two intervals for a bias = mean(rung) - mean(reference):

* :func:`paired`: the realisations share their seeds (realisation j of both ran from the same
  RSA packing), so the k differences d_j are independent draws and the interval is
  mean(d) +- t_{k-1} sd(d) / sqrt(k) (what the numerics ladder uses: docs/tradeoff.md);
* :func:`welch`: independent samples of sizes n1, n2 (the sample-size ladder, where another N is
  another packing): mean1 - mean2 +- t_nu sqrt(s1^2/n1 + s2^2/n2), with the Welch-Satterthwaite
  nu.

Both return an :class:`Interval`; :func:`relative` rescales one to percent of a reference mean.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

LEVEL = 0.95  # confidence level of every interval


def _lentz(value: float) -> float:
    return value if abs(value) > 1e-300 else 1e-300


def _betacf(a: float, b: float, x: float) -> float:
    """The continued fraction of I_x(a, b) (modified Lentz), converged to 1e-15."""
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 / _lentz(1.0 - qab * x / qap)
    h = d
    for m in range(1, 1000):
        m2 = 2 * m
        even = m * (b - m) * x / ((qam + m2) * (a + m2))
        odd = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        for coef in (even, odd):
            d = 1.0 / _lentz(1.0 + coef * d)
            c = _lentz(1.0 + coef / c)
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return h


def betainc(a: float, b: float, x: float) -> float:
    """The regularized incomplete beta function I_x(a, b), a, b > 0, 0 <= x <= 1."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = (
        math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    )
    front = math.exp(log_front)
    if x < (a + 1.0) / (a + b + 2.0):  # the fraction converges fast on this side
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def t_cdf(t: float, dof: float) -> float:
    """P(T <= t) for Student's t with ``dof`` degrees of freedom (inf: the standard normal)."""
    if math.isinf(dof):
        return 0.5 * (1.0 + math.erf(t / math.sqrt(2.0)))
    tail = 0.5 * betainc(0.5 * dof, 0.5, dof / (dof + t * t))  # P(T > |t|)
    return 1.0 - tail if t >= 0 else tail


def t_quantile(p: float, dof: float) -> float:
    """The t with P(T <= t) = p (0 < p < 1), ``dof`` > 0 or inf: t_{0.975, 4} = 2.776."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"p = {p} must be in (0, 1)")
    if not dof > 0:
        raise ValueError(f"dof = {dof} must be > 0")
    if p < 0.5:
        return -t_quantile(1.0 - p, dof)
    lo, hi = 0.0, 1.0
    while t_cdf(hi, dof) < p:  # bracket: t_{0.9995, 1} = 637, so a few doublings at most
        lo, hi = hi, 2.0 * hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if t_cdf(mid, dof) < p else (lo, mid)
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Interval:
    """A bias with its confidence interval [lo, hi] = bias -+ half (t * se, t on dof)."""

    bias: float
    half: float
    se: float
    t: float
    dof: float
    n: int  # realisations (paired: pairs; Welch: n1 + n2)

    @property
    def lo(self) -> float:
        return self.bias - self.half

    @property
    def hi(self) -> float:
        return self.bias + self.half

    @property
    def contains_zero(self) -> bool:
        """True when the bias is not distinguishable from 0 at the interval's level."""
        return self.lo <= 0.0 <= self.hi

    @property
    def worst(self) -> float:
        """The largest |value| in the interval: what a target error must cover."""
        return max(abs(self.lo), abs(self.hi))

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "lo": self.lo, "hi": self.hi, "contains_zero": self.contains_zero}


def _values(x: Any, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1 or a.size < 2:
        raise ValueError(f"{what}: at least 2 realisations are needed for an interval")
    return a


def paired(x: Any, y: Any, level: float = LEVEL) -> Interval:
    """mean(x - y) with its interval from the k paired differences (t on k - 1 dof)."""
    d = _values(x, "paired") - _values(y, "paired")
    k = d.size
    se = float(np.std(d, ddof=1)) / math.sqrt(k)
    t = t_quantile(0.5 * (1.0 + level), k - 1)
    return Interval(float(np.mean(d)), t * se, se, t, float(k - 1), k)


def welch(x: Any, y: Any, level: float = LEVEL) -> Interval:
    """mean(x) - mean(y) with Welch's interval for independent samples (Satterthwaite dof)."""
    a, b = _values(x, "welch"), _values(y, "welch")
    va, vb = np.var(a, ddof=1) / a.size, np.var(b, ddof=1) / b.size
    se = math.sqrt(va + vb)
    if va + vb > 0:
        dof = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    else:  # no scatter at all: the pooled dof (the interval is 0 wide anyway)
        dof = float(a.size + b.size - 2)
    t = t_quantile(0.5 * (1.0 + level), dof)
    return Interval(float(np.mean(a) - np.mean(b)), t * se, se, t, float(dof), a.size + b.size)


def relative(iv: Interval, reference_mean: float) -> Interval:
    """The interval in percent of |reference_mean| (the reference mean taken as exact)."""
    s = 100.0 / abs(reference_mean)
    return Interval(iv.bias * s, iv.half * s, iv.se * s, iv.t, iv.dof, iv.n)


def mean_sd(x: Any) -> tuple[float, float]:
    """(mean, sample standard deviation with ddof = 1; 0 for a single value)."""
    a = np.asarray(x, dtype=np.float64)
    return float(np.mean(a)), float(np.std(a, ddof=1)) if a.size > 1 else 0.0
