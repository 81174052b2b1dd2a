"""Eq. (14) generalised to a polydisperse packing of one material (docs/theory.md, eqs. T1-T12).

Eq. (14) assumes one size (assumption i). Here the radii follow a number distribution (radii
R_k with number fractions n_k, from :mod:`thermodem.sizes`), and the stress change with the
particle centres fixed follows from the Love-Weber stress p = (1/3V) sum_c f_c l_c, the Hertz law
f_c = (4/3) M sqrt(R*_c) delta_c^(3/2) with R* = R_i R_j/(R_i + R_j) and M = E* = G/(1-nu) for
like material, and the branch l_c ~ S_c = R_i + R_j (assumption iv, as eq. 14). Two more
assumptions, each with a choice:

- **how contacts are shared among sizes** (``contacts``): ``"pair"`` -- a contact joins sizes
  (R_i, R_j) with probability ~ n_i n_j S_ij^2 (the pair's collision cross-section, eq. T3);
  ``"surface"`` -- ~ n_i R_i^2 n_j R_j^2 (each sphere's contacts in proportion to its surface).
- **the overlaps at T** (``overlap``): ``"strain"`` -- delta_c = eps S_c, a uniform contact
  strain (what an affine compression gives); then heating adds alpha dT S_c to every overlap,
  every contact force scales alike and the result is *eq. (14) with P replaced by kappa P*
  (eq. T8), kappa = E_w[sqrt(R*) S^(5/2)] / (4 E[R^3]) the size factor (eq. T7);
  ``"equal"`` -- delta_c = delta for every contact (eq. 11's mean overlap taken literally): a
  double sum over the size pairs (eq. T11), no closed form.

Both reduce to eq. (14) exactly for one size (kappa = 1); tests/test_theory_poly.py checks 1e-12.
Vectorised numpy, float64, SI (Pa, m, K); imports ``thermodem.theory`` only.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from thermodem import theory

__all__ = ["CONTACTS", "OVERLAPS", "pair_table", "predict_poly", "size_factor"]

CONTACTS = ("pair", "surface")
OVERLAPS = ("strain", "equal")


def pair_table(
    radii: ArrayLike, number: ArrayLike, contacts: str = "pair"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(R*, S = R_i + R_j, contact weight w summing to 1) over all size pairs (i, j), flattened
    (eqs. T2-T3)."""
    r = np.asarray(radii, dtype=np.float64)
    n = np.asarray(number, dtype=np.float64)
    n = n / n.sum()
    if contacts not in CONTACTS:
        raise ValueError(f"contacts must be one of {', '.join(CONTACTS)}, got {contacts!r}")
    ri, rj = r[:, None], r[None, :]
    s = ri + rj
    rstar = ri * rj / s
    if contacts == "pair":
        w = n[:, None] * n[None, :] * s**2  # eq. (T3)
    else:
        a = n * r**2
        w = a[:, None] * a[None, :]  # eq. (T3')
    w = w / w.sum()
    return rstar.ravel(), s.ravel(), w.ravel()


def size_factor(radii: ArrayLike, number: ArrayLike, contacts: str = "pair") -> float:
    """kappa = E_w[sqrt(R*) S^(5/2)] / (4 E[R^3]) (eq. T7); 1 for one size."""
    r = np.asarray(radii, dtype=np.float64)
    n = np.asarray(number, dtype=np.float64)
    rstar, s, w = pair_table(r, n, contacts)
    m3 = float(np.sum(n * r**3) / n.sum())
    return float(np.sum(w * np.sqrt(rstar) * s**2.5)) / (4.0 * m3)


def predict_poly(
    p_T: ArrayLike,
    dT: ArrayLike,
    M: ArrayLike,
    P: ArrayLike,
    alpha: ArrayLike,
    radii: ArrayLike,
    number: ArrayLike,
    *,
    contacts: str = "pair",
    overlap: str = "strain",
) -> theory.HeatedStress:
    """The generalised eq. (14) (Fix): p_T [Pa], dT [K], M [Pa], P = Z/(1+e), alpha [1/K]
    broadcast; ``radii`` [m] and ``number`` (fractions) the number distribution.

    ``overlap="strain"``: eq. (T8) (eq. 14 with kappa P); ``"equal"``: eq. (T11).
    ``overlap_over_R`` of the result is the contact-weighted mean of delta_{T+dT} / (S/2)."""
    r = np.asarray(radii, dtype=np.float64)
    n = np.asarray(number, dtype=np.float64)
    if overlap not in OVERLAPS:
        raise ValueError(f"overlap must be one of {', '.join(OVERLAPS)}, got {overlap!r}")
    if overlap == "strain":
        kappa = size_factor(r, n, contacts)
        return theory.predict(p_T, dT, M, np.asarray(P, dtype=np.float64) * kappa, alpha)
    return _equal_overlaps(p_T, dT, M, P, alpha, r, n, contacts)


def _equal_overlaps(p_T, dT, M, P, alpha, r, n, contacts) -> theory.HeatedStress:
    """Eqs. (T9)-(T11): one overlap delta at T for every contact, + alpha dT S_c on heating."""
    theory.predict(p_T, dT, M, P, alpha)  # the same domain checks as eq. (14)
    p, t, m, pp, a = (
        np.asarray(v, dtype=np.float64)[..., None]
        for v in np.broadcast_arrays(p_T, dT, M, P, alpha)
    )
    rstar, s, w = pair_table(r, n, contacts)
    m3 = float(np.sum(n * r**3) / n.sum())
    a1 = float(np.sum(w * np.sqrt(rstar) * s))  # E_w[sqrt(R*) S]
    k = pp * m / (6.0 * math.pi * m3)  # p = k E_w[sqrt(R*) S delta^(3/2)]  (eq. T9)
    u = a * t
    delta = np.cbrt(p / (k * a1)) ** 2  # eq. (T10)
    g = delta + u * s  # each pair's heated overlap
    closed = g > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        pos = delta > 0.0
        x = np.where(pos, u * s / np.where(pos, delta, 1.0), 0.0)
        rel = np.expm1(0.5 * np.log1p(u) + 1.5 * np.log1p(np.where(closed, x, 0.0)))
        # p_{T+dT}/p_T - 1 per pair, -1 where the pair opens (eq. T11)
        rel = np.where(closed, rel, -1.0)
        dp_pos = p[..., 0] * np.sum(w * np.sqrt(rstar) * s * rel, axis=-1) / a1
        direct = (
            k[..., 0]
            * np.sqrt(1.0 + u[..., 0])
            * np.sum(w * np.sqrt(rstar) * s * np.maximum(g, 0.0) ** 1.5, axis=-1)
        )
    dp = np.where(pos[..., 0], dp_pos, direct)
    is_open = ~np.any(closed, axis=-1)
    p_new = np.where(is_open, 0.0, p[..., 0] + dp)
    dp = np.where(is_open, -p[..., 0], dp)
    mean_g = np.sum(w * g / (0.5 * s), axis=-1)
    return theory.HeatedStress(
        p_Pa=theory._out(p_new),
        dp_Pa=theory._out(dp),
        contacts_open=theory._out(is_open),
        overlap_over_R=theory._out(mean_g),
    )
