"""Eq. (14) generalised to a packing of several materials (docs/theory.md, eqs. T16-T27).

:mod:`thermodem.theory_poly` lifts eq. (14)'s one size; this module lifts its one material. The
sample holds S *species* s, each with number fraction X_s of the particles, its own radius number
distribution (radii R_k, fractions n_sk), shear modulus G_s, Poisson's ratio nu_s and expansion
alpha_s. Flatten (species, size) into *classes* k with global number fraction q_k = X_s n_sk;
every contact joins two classes. The stress is the Love-Weber sum p = (1/3V) sum_c f_c l_c with

- the Hertz force of unlike spheres f = (4/3) E*_st sqrt(R*) delta^(3/2), R* = R_i R_j / S,
  S = R_i + R_j, and E*_st from :func:`thermodem.dem.state.pair_moduli`, the engine's own
  (1/E* = (1-nu_s)/(2 G_s) + (1-nu_t)/(2 G_t); E* = M = G/(1-nu) for like material);
- the branch l_c ~ S_c (assumption iv, as eq. 14 and T1-T12);
- V = N (4/3) pi E[R^3] (1+e) and Z N / 2 contacts, so only P = Z/(1+e) enters (eq. 13).

Heating by dT with the centres fixed grows every radius linearly, R_i -> R_i (1 + alpha_s dT):
each overlap grows by c dT with c = alpha_s R_i + alpha_t R_j, and R* by the factor
(1 + alpha_s dT)(1 + alpha_t dT) / (1 + c dT / S) (the branch vectors do not change). Two
assumptions, each a choice, as in theory_poly:

- **contact sharing** (``contacts``), species-blind geometry: ``"pair"`` -- a contact joins
  classes (k, l) with probability ~ q_k q_l S_kl^2 (as T3); ``"surface"`` -- ~ q_k R_k^2 q_l R_l^2
  (as T3');
- **overlaps at T** (``overlap``): ``"strain"`` -- delta_c = eps S_c (one contact strain);
  ``"equal"`` -- delta_c = delta; ``"force"`` -- every contact carries the same force f, so
  delta_c = (3 f / (4 E*_c sqrt(R*_c)))^(2/3) (eq. T28): the opposite of the affine strain for
  a mixture, where a stiff pair at the same strain carries many times a soft pair's force.

Either way p is homogeneous of degree 3/2 in eps (or delta), so p_T fixes it in closed form, and
the heated stress is a weighted sum over the pair classes of each pair's own eq. (14)-like ratio
(eqs. T21, T25). When the species' alphas differ the pairs' ratios differ and there is *no*
closed form like T8; with one alpha and the strain model it is eq. (14) with M replaced by the
contact mean M_c = E_w[E* sqrt(R*) S^(5/2)] / (4 E[R^3]) (eq. T22); for one size and to first
order in dT it is eq. (14) with M_c and the stress-share mean of c/S for alpha (eq. T23). One
component is ``predict_poly`` and one component of one size eq. (14), to rounding
(tests/test_theory_mix.py).

``predict_contacts`` is the same prediction over an explicit contact population (one entry per
contact of a real packing) instead of the sharing rule. Vectorised numpy, float64, SI.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from thermodem import theory
from thermodem.dem.state import pair_moduli
from thermodem.theory_poly import CONTACTS, OVERLAPS

MIX_OVERLAPS = (*OVERLAPS, "force")  # theory_poly's two, and equal contact forces (T28)

__all__ = [
    "Component",
    "MixTable",
    "mean_values",
    "mixture_table",
    "predict_contacts",
    "predict_mix",
]


@dataclass(frozen=True)
class Component:
    """One species: radii [m] with number fractions within the species (normalised inside), the
    species' number fraction of all particles (normalised over the components inside), and its
    shear modulus G [Pa], Poisson's ratio nu [-] and linear expansion alpha [1/K]."""

    radii: np.ndarray
    number: np.ndarray
    fraction: float
    G: float
    nu: float
    alpha: float


class MixTable(NamedTuple):
    """Flattened arrays over the contact classes (all (species, size) pairs in ``mixture_table``,
    one entry per contact in ``predict_contacts``)."""

    rstar: np.ndarray  # R* = R_i R_j / S at T [m]
    S: np.ndarray  # S = R_i + R_j at T [m], the branch (assumption iv)
    w: np.ndarray  # contact weight (sums to 1 in mixture_table)
    E_star: np.ndarray  # Hertz E* of the pair [Pa] (pair_moduli, eq. T17)
    c: np.ndarray  # heating overlap coefficient alpha_i R_i + alpha_j R_j [m/K]: d_delta = c dT
    alpha_i: np.ndarray  # expansion of the two spheres [1/K]: with c and S they give
    alpha_j: np.ndarray  # the growth of R* (rstar_growth)

    def rstar_growth(self, dT: ArrayLike) -> np.ndarray:
        """ln(R*_{T+dT} / R*_T) = ln(1 + alpha_i dT) + ln(1 + alpha_j dT) - ln(1 + c dT / S)
        (eq. T18), shape dT.shape + (classes,); exactly ln(1 + alpha dT) for like alphas."""
        t = np.asarray(dT, dtype=np.float64)[..., None]
        ai, aj = self.alpha_i * t, self.alpha_j * t
        return np.log1p(ai) + np.log1p(aj) - np.log1p(self.c * t / self.S)


def _choices(contacts: str, overlap: str) -> None:
    if contacts not in CONTACTS:
        raise ValueError(f"contacts must be one of {', '.join(CONTACTS)}, got {contacts!r}")
    if overlap not in MIX_OVERLAPS:
        raise ValueError(f"overlap must be one of {', '.join(MIX_OVERLAPS)}, got {overlap!r}")


def _fractions(name: str, value: ArrayLike) -> np.ndarray:
    a = theory._arr(name, np.atleast_1d(value)).ravel()
    theory._require(name, a, a >= 0.0, "must be >= 0")
    theory._require(name, a.sum(), a.sum() > 0.0, "must not all be 0")
    return a / a.sum()


def _classes(components: Iterable[Component]) -> tuple[np.ndarray, ...]:
    """Per (species, size) class: R, q (global number fraction), G, nu, alpha, species index."""
    comps = list(components)
    if not comps:
        raise ValueError("at least one component is needed")
    X = _fractions("fraction", [c.fraction for c in comps])
    cols: list[list[np.ndarray]] = [[], [], [], [], [], []]
    for s, (c, x) in enumerate(zip(comps, X, strict=True)):
        r = theory._positive("radii", np.atleast_1d(c.radii)).ravel()
        n = _fractions("number", c.number)
        if n.size != r.size:
            raise theory.TheoryInputError(
                "number", n.size, f"needs one fraction per radius ({r.size})"
            )
        theory.material_variable(c.G, c.nu)  # G > 0, -1 < nu < 0.5
        theory._arr("alpha", c.alpha)
        for col, v in zip(cols, (r, x * n, c.G, c.nu, c.alpha, s), strict=True):
            col.append(np.broadcast_to(np.float64(v), r.shape) if np.ndim(v) == 0 else v)
    return tuple(np.concatenate(col) for col in cols)


def _pairs(ri, rj, Gi, nui, ai, Gj, nuj, aj, w) -> MixTable:
    """The table from broadcastable per-sphere arrays (eqs. T16-T18), flattened."""
    ri, rj, Gi, nui, ai, Gj, nuj, aj, w = (
        np.ravel(v) for v in np.broadcast_arrays(ri, rj, Gi, nui, ai, Gj, nuj, aj, w)
    )
    s = ri + rj
    e_star, _ = pair_moduli(Gi, nui, Gj, nuj)  # eq. (T17)
    return MixTable(ri * rj / s, s, w, e_star, ai * ri + aj * rj, ai, aj)


def _mixture(components, contacts: str) -> tuple[MixTable, float]:
    r, q, G, nu, a, _ = _classes(components)
    ri, rj = r[:, None], r[None, :]
    if contacts == "pair":
        w = q[:, None] * q[None, :] * (ri + rj) ** 2  # eq. (T16)
    else:
        b = q * r**2
        w = b[:, None] * b[None, :]  # eq. (T16')
    tab = _pairs(ri, rj, G[:, None], nu[:, None], a[:, None], G, nu, a, w / w.sum())
    return tab, float(np.sum(q * r**3))


def mixture_table(components: Iterable[Component], contacts: str = "pair") -> MixTable:
    """(R*, S, w, E*, c, alpha_i, alpha_j) over all (species, size) x (species, size) pairs,
    flattened row-major over the classes in component order; w sums to 1 (eqs. T16-T18)."""
    _choices(contacts, "strain")
    return _mixture(components, contacts)[0]


def mean_values(components: Iterable[Component]) -> tuple[float, float]:
    """(M_mean [Pa], alpha_mean [1/K]): the solid-volume-weighted means of M_s = G_s/(1-nu_s)
    and alpha_s, phi_s = X_s E_s[R^3] / sum_t X_t E_t[R^3] (eq. T26); eq. (14) with these is
    "eq. (14) with mean values"."""
    r, q, G, nu, a, _ = _classes(components)
    phi = q * r**3 / np.sum(q * r**3)  # per class; summing over a species' sizes gives phi_s
    return float(np.sum(phi * G / (1.0 - nu))), float(np.sum(phi * a))


def _check_u(t: np.ndarray, tab: MixTable) -> None:
    amax = max(float(np.max(np.abs(tab.alpha_i))), float(np.max(np.abs(tab.alpha_j))))
    u = np.abs(t) * amax
    if not np.all(u < 1.0):
        raise theory.TheoryInputError("alpha*dT", float(u[~(u < 1.0)].flat[0]), "must be < 1")


def _shape(tab: MixTable, overlap: str) -> np.ndarray:
    """Each pair's overlap at T up to one common factor: S (uniform strain), 1 (equal
    overlaps) or (E* sqrt(R*))^(-2/3) (equal forces, T28)."""
    if overlap == "strain":
        return tab.S
    if overlap == "equal":
        return np.ones_like(tab.S)
    return np.cbrt(tab.E_star * np.sqrt(tab.rstar)) ** -2.0


def _heat(p: np.ndarray, t: np.ndarray, k: np.ndarray, tab: MixTable, overlap: str):
    """p = k sum_c w_c E*_c sqrt(R*_c) S_c delta_c^(3/2) (eq. T19) on a grid (p, t, k broadcast,
    same shape): the overlaps at T from p (T20 / T24), then the heated sum (T21 / T25)."""
    p, t, k = (np.asarray(v, dtype=np.float64)[..., None] for v in (p, t, k))
    b = tab.w * tab.E_star * np.sqrt(tab.rstar) * tab.S
    shape = _shape(tab, overlap)  # delta_c = eps x shape_c
    bs = b * shape**1.5  # each pair's stress share at T, times eps^(-3/2)
    a1 = float(np.sum(bs))
    d0 = np.cbrt(p / (k * a1)) ** 2 * shape  # overlaps at T (eq. T20 / T24)
    ct = tab.c * t
    g = d0 + ct  # heated overlaps (eq. T18)
    closed = (g > 0.0) & (tab.w > 0.0)
    lr = tab.rstar_growth(t[..., 0])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        pos = p > 0.0
        x = np.where(pos & closed, ct / np.where(pos, d0, 1.0), 0.0)
        # each pair's f_{T+dT}/f_T - 1, -1 where it opens (T21 / T25), without cancellation
        rel = np.where(closed, np.expm1(0.5 * lr + 1.5 * np.log1p(x)), -1.0)
        dp_pos = p[..., 0] * np.sum(bs * rel, axis=-1) / a1
        # p_T = 0: only the thermal overlaps c dT remain (eq. T19 directly)
        heated = b * np.exp(0.5 * lr) * np.maximum(g, 0.0) ** 1.5
        direct = k[..., 0] * np.sum(heated, axis=-1)
    p0 = p[..., 0]
    is_open = ~np.any(closed, axis=-1)
    dp = np.where(is_open, -p0, np.where(pos[..., 0], dp_pos, direct))
    p_new = np.where(is_open, 0.0, p0 + dp)
    mean_g = np.sum(tab.w * g / (0.5 * tab.S), axis=-1) / np.sum(tab.w)
    return theory.HeatedStress(
        p_Pa=theory._out(p_new),
        dp_Pa=theory._out(dp),
        contacts_open=theory._out(is_open),
        overlap_over_R=theory._out(mean_g),
    )


def predict_mix(
    p_T: ArrayLike,
    dT: ArrayLike,
    P: ArrayLike,
    components: Iterable[Component],
    *,
    contacts: str = "pair",
    overlap: str = "strain",
) -> theory.HeatedStress:
    """Eq. (14) for a mixture of species (eqs. T19-T25): p_T [Pa], dT [K], P = Z/(1+e) [-]
    broadcast as in ``theory.predict``. ``overlap_over_R`` is the contact-weighted mean of the
    heated overlap / (S/2) (<= 0: open), as in ``theory_poly``."""
    _choices(contacts, overlap)
    tab, m3 = _mixture(components, contacts)
    p, t, pp = np.broadcast_arrays(
        theory._check_p_T(p_T), theory._arr("dT", dT), theory._positive("P", P)
    )
    _check_u(t, tab)
    return _heat(p, t, pp / (6.0 * math.pi * m3), tab, overlap)  # N_c/V = 3P/(8 pi E[R^3])


def predict_contacts(
    p_T: ArrayLike,
    dT: ArrayLike,
    r_i: ArrayLike,
    r_j: ArrayLike,
    G_i: ArrayLike,
    nu_i: ArrayLike,
    alpha_i: ArrayLike,
    G_j: ArrayLike,
    nu_j: ArrayLike,
    alpha_j: ArrayLike,
    *,
    volume: float,
    weights: ArrayLike | None = None,
    overlap: str = "strain",
) -> theory.HeatedStress:
    """The prediction of ``predict_mix`` over an explicit contact population (eq. T27): one entry
    per contact (radii [m] and materials of its two spheres, broadcast to one 1-d population),
    in a cell of ``volume`` [m^3], so p = (1/3V) sum_c m_c f_c S_c with multiplicities
    ``weights`` m_c (default 1 each: a real packing's contact list). The overlaps at T follow
    ``overlap`` as in ``predict_mix``; p_T [Pa] and dT [K] broadcast with each other."""
    _choices("pair", overlap)
    v = float(np.asarray(theory._positive("volume", volume)))
    ri, rj = theory._positive("r_i", r_i), theory._positive("r_j", r_j)
    theory.material_variable(G_i, nu_i)
    theory.material_variable(G_j, nu_j)
    m = np.ones(1) if weights is None else theory._arr("weights", weights)
    theory._require("weights", m, m >= 0.0, "must be >= 0")
    args = (ri, rj, G_i, nu_i, theory._arr("alpha_i", alpha_i), G_j, nu_j)
    tab = _pairs(*args, theory._arr("alpha_j", alpha_j), m)
    theory._require("weights", tab.w, np.sum(tab.w) > 0.0, "must not all be 0")
    p, t = np.broadcast_arrays(theory._check_p_T(p_T), theory._arr("dT", dT))
    _check_u(t, tab)
    return _heat(p, t, np.full(p.shape, 4.0 / (9.0 * v)), tab, overlap)  # (1/3V) (4/3)
