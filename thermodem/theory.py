"""Analytical thermal stress of an isotropic mono-disperse packing (Morimoto et al., eqs. 1-14).

Everything here is vectorised numpy in SI units (Pa, m, K); the CLI converts to kPa.  This module
must stay light: it imports numpy and the standard library only (``thermodem predict`` relies on it).

Notation (the paper's):  M = G/(1-nu) (eq. 12), P = Z_T/(1+e_T) (eq. 13), alpha* = 1 + alpha*dT
(eq. 7), s = mean overlap / R_T = (3*sqrt(2)*pi*p_T/(M*P))^(2/3) (eq. 11).  Eq. (14) is then

    p_{T+dT} / p_T = alpha*^(1/2) * (1 + x)^(3/2),   x = 2*alpha*dT / s,

which is how ``delta_p`` evaluates the increment without cancellation.

Thermal paths (protocol.path): ``segment_stress`` applies eq. (14) to one segment T_a -> T_b of a
path from the state the segment starts in (its own p, e, Z, and its radius R_0 (1 + alpha T_a) as
R_T), cooling included; ``similarity_strain`` is the constant-stress reference: when every length
grows by (1 + alpha T) the stress of a Hertz packing is unchanged, so eps_v = (1 + alpha T)^3 - 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "G_MAX_PA",
    "G_MIN_PA",
    "HERTZ_OVERLAP_WARN",
    "LATTICES",
    "P_MAX_PA",
    "HeatedStress",
    "Lattice",
    "TheoryInputError",
    "contact_density",
    "dT_for_target",
    "delta_p",
    "dp_ddT",
    "heated_force",
    "heated_overlap",
    "heated_radius",
    "hertz_force",
    "material_variable",
    "mean_overlap",
    "p_heated",
    "packing_variable",
    "predict",
    "predict_varying",
    "segment_stress",
    "similarity_strain",
    "stress_from_force",
]

_SQRT2 = math.sqrt(2.0)
_C11 = 3.0 * _SQRT2 * math.pi  # eq. (11): delta/R = (C11 * p / (M P))^(2/3)
_C14 = _SQRT2 / (6.0 * math.pi)  # eq. (14) prefactor; C14 * C11 = 1


class TheoryInputError(ValueError):
    """An input of the analytical model is outside its domain; names the parameter and value."""

    def __init__(self, parameter: str, value: object, requirement: str) -> None:
        self.parameter = parameter
        self.value = value
        self.requirement = requirement
        super().__init__(f"invalid {parameter} = {value!r}: {requirement}")


class Lattice(NamedTuple):
    """A regular packing: void ratio e and coordination number Z (exact values)."""

    e: float
    Z: int

    @property
    def phi(self) -> float:
        """Solid fraction phi = 1/(1+e)."""
        return 1.0 / (1.0 + self.e)


# FCC: phi = pi/(3*sqrt(2)) -> e = 1/phi - 1 = 0.35047...;  SC: phi = pi/6 -> e = 0.90986...
LATTICES: dict[str, Lattice] = {
    "fcc": Lattice(e=3.0 * _SQRT2 / math.pi - 1.0, Z=12),
    "sc": Lattice(e=6.0 / math.pi - 1.0, Z=6),
}


# -------------------------------------------------------------------------- accepted input ranges
# Physically absurd inputs are refused before any formula, by the card (thermodem validate) and by
# ``thermodem predict``: generous bounds no real granular material leaves, narrow enough that no
# unit conversion overflows (G = 1e300 GPa is inf Pa). The functions below check only the domain
# of the formulas (finite, > 0, |alpha dT| < 1).
G_MIN_PA = 1e3  # shear modulus: 1 kPa (the softest gels) ...
G_MAX_PA = 1e13  # ... to 10 TPa (ten times diamond)
P_MAX_PA = 1e10  # isotropic stress p_T: 10 GPa, beyond the crushing strength of any grain
# The Hertz contact is a small-strain theory: past this overlap / R* (R* = R/2 for like spheres)
# a result carries a warning (thermodem.dem.engine.HERTZ_OVERLAP_WARN, the engine's own limit).
HERTZ_OVERLAP_WARN = 0.05


# ----------------------------------------------------------------------------------- validation
def _arr(name: str, value: ArrayLike) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        bad = a[~np.isfinite(a)].flat[0] if a.ndim else a
        raise TheoryInputError(name, float(bad), "must be finite")
    return a


def _require(name: str, a: np.ndarray, ok: np.ndarray, requirement: str) -> None:
    if not np.all(ok):
        bad = np.broadcast_to(a, np.shape(ok))[~np.asarray(ok)].flat[0]
        raise TheoryInputError(name, float(bad), requirement)


def _positive(name: str, value: ArrayLike) -> np.ndarray:
    a = _arr(name, value)
    _require(name, a, a > 0.0, "must be > 0")
    return a


def _check_p_T(value: ArrayLike) -> np.ndarray:
    a = _arr("p_T", value)
    _require("p_T", a, a >= 0.0, "must be >= 0")
    return a


def _check_expansion(alpha: ArrayLike, dT: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = _arr("alpha", alpha)
    t = _arr("dT", dT)
    u = a * t
    if not np.all(np.abs(u) < 1.0):
        bad = np.broadcast_to(u, u.shape)[~(np.abs(u) < 1.0)].flat[0]
        raise TheoryInputError("alpha*dT", float(bad), "|alpha*dT| must be < 1")
    return a, t, u


def _out(a: np.ndarray) -> np.ndarray | float | bool:
    """0-d arrays come back as Python scalars, everything else as arrays."""
    if np.ndim(a) == 0:
        return a.item()
    return a


# ------------------------------------------------------------------------------ the equations
def material_variable(G: ArrayLike, nu: ArrayLike) -> np.ndarray | float:
    """M = G/(1-nu) [Pa] (eq. 12); G [Pa] > 0, -1 < nu < 0.5."""
    g = _positive("G", G)
    n = _arr("nu", nu)
    _require("nu", n, (n > -1.0) & (n < 0.5), "must lie in (-1, 0.5)")
    return _out(g / (1.0 - n))  # eq. (12)


def packing_variable(e: ArrayLike, Z: ArrayLike) -> np.ndarray | float:
    """P = Z_T/(1+e_T) [-] (eq. 13); e > 0, Z > 0."""
    ee = _positive("e", e)
    z = _positive("Z", Z)
    return _out(z / (1.0 + ee))  # eq. (13)


def contact_density(Z: ArrayLike, e: ArrayLike, R: ArrayLike) -> np.ndarray | float:
    """Contacts per unit volume m_v = Z/((8/3) pi (1+e) R^3) [1/m^3] (eq. 3)."""
    z, ee, r = _positive("Z", Z), _positive("e", e), _positive("R", R)
    return _out(z / ((8.0 / 3.0) * math.pi * (1.0 + ee) * r**3))  # eq. (3)


def stress_from_force(F: ArrayLike, Z: ArrayLike, e: ArrayLike, R: ArrayLike) -> np.ndarray | float:
    """Isotropic stress p = Z F/(4 pi (1+e) R^2) [Pa] from the mean normal force F [N] (eq. 4)."""
    f = _arr("F", F)
    z, ee, r = _positive("Z", Z), _positive("e", e), _positive("R", R)
    return _out(z * f / (4.0 * math.pi * (1.0 + ee) * r**2))  # eq. (4)


def hertz_force(delta: ArrayLike, R: ArrayLike, G: ArrayLike, nu: ArrayLike) -> np.ndarray | float:
    """Hertz normal force of two like spheres F = (2 sqrt2/3) M R^(1/2) delta^(3/2) [N] (eq. 5).

    A non-positive overlap ``delta`` [m] is an open contact: F = 0."""
    d = _arr("delta", delta)
    r = _positive("R", R)
    m = np.asarray(material_variable(G, nu))
    return _out((2.0 * _SQRT2 / 3.0) * m * np.sqrt(r) * np.maximum(d, 0.0) ** 1.5)  # eq. (5)


def heated_radius(R: ArrayLike, alpha: ArrayLike, dT: ArrayLike) -> np.ndarray | float:
    """R_{T+dT} = R_T (1 + alpha dT) [m] (eq. 7)."""
    r = _positive("R", R)
    _, _, u = _check_expansion(alpha, dT)
    return _out(r * (1.0 + u))  # eq. (7)


def heated_overlap(
    delta: ArrayLike, R: ArrayLike, alpha: ArrayLike, dT: ArrayLike
) -> np.ndarray | float:
    """delta_{T+dT} = delta_T + 2 R_T alpha dT [m], centres fixed (eq. 8)."""
    d = _arr("delta", delta)
    r = _positive("R", R)
    _, _, u = _check_expansion(alpha, dT)
    return _out(d + 2.0 * r * u)  # eq. (8)


def heated_force(
    delta: ArrayLike, R: ArrayLike, G: ArrayLike, nu: ArrayLike, alpha: ArrayLike, dT: ArrayLike
) -> np.ndarray | float:
    """F_{T+dT} = (2 sqrt2/3) M R_T^(1/2) alpha*^(1/2) (delta_T + 2 R_T alpha dT)^(3/2) [N] (eq. 9)."""
    r = _positive("R", R)
    _, _, u = _check_expansion(alpha, dT)
    m = np.asarray(material_variable(G, nu))
    d = _arr("delta", delta) + 2.0 * r * u  # eq. (8)
    return _out(
        (2.0 * _SQRT2 / 3.0) * m * np.sqrt(r * (1.0 + u)) * np.maximum(d, 0.0) ** 1.5
    )  # eq. (9)


def _s(p_T: np.ndarray, M: np.ndarray, P: np.ndarray) -> np.ndarray:
    return np.cbrt(_C11 * p_T / (M * P)) ** 2  # eq. (11) divided by R_T


def mean_overlap(p_T: ArrayLike, M: ArrayLike, P: ArrayLike, R: ArrayLike) -> np.ndarray | float:
    """Mean contact overlap delta_T = R_T (3 sqrt2 pi p_T/(M P))^(2/3) [m] (eq. 11)."""
    p = _check_p_T(p_T)
    m, pp, r = _positive("M", M), _positive("P", P), _positive("R", R)
    return _out(r * _s(p, m, pp))  # eq. (11)


@dataclass(frozen=True)
class HeatedStress:
    """Result of eq. (14) for (broadcast) inputs; SI inside, kPa accessors for display.

    ``contacts_open`` is True where the mean overlap after the temperature change would be <= 0
    (cooling below the contact-opening point, or p_T = 0 and dT <= 0): there p = 0, dp = -p_T."""

    p_Pa: np.ndarray | float
    dp_Pa: np.ndarray | float
    contacts_open: np.ndarray | bool
    overlap_over_R: np.ndarray | float  # mean overlap after the change / R_T (<= 0: open)

    @property
    def p_kPa(self) -> np.ndarray | float:
        return _out(np.asarray(self.p_Pa) / 1e3)

    @property
    def dp_kPa(self) -> np.ndarray | float:
        return _out(np.asarray(self.dp_Pa) / 1e3)


def _check_all(p_T, dT, M, P, alpha):
    p = _check_p_T(p_T)
    m, pp = _positive("M", M), _positive("P", P)
    a, t, u = _check_expansion(alpha, dT)
    p, m, pp, a, t, u = np.broadcast_arrays(p, m, pp, a, t, u)
    return p, m, pp, u


def predict(
    p_T: ArrayLike, dT: ArrayLike, M: ArrayLike, P: ArrayLike, alpha: ArrayLike
) -> HeatedStress:
    """Eq. (14) with the increment computed stably; p_T [Pa], dT [K], M [Pa], P [-], alpha [1/K]."""
    p, m, pp, u = _check_all(p_T, dT, M, P, alpha)
    s = _s(p, m, pp)
    g = s + 2.0 * u  # mean overlap after the change / R_T (eq. 8 / eq. 11)
    is_open = g <= 0.0
    ratio_ok = (p > 0.0) & ~is_open
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(ratio_ok, 2.0 * u / np.where(ratio_ok, s, 1.0), 0.0)
        # p/p_T - 1 = alpha*^(1/2) (1+x)^(3/2) - 1, without cancellation (eq. 14)
        rel = np.expm1(0.5 * np.log1p(u) + 1.5 * np.log1p(x))
        # p_T = 0: the direct form of eq. (14) (only the thermal overlap 2 R alpha dT remains)
        direct = _C14 * m * pp * np.sqrt(1.0 + u) * np.maximum(g, 0.0) ** 1.5
    dp = np.where(is_open, -p, np.where(ratio_ok, p * rel, direct))
    p_new = np.where(is_open, 0.0, p + dp)
    return HeatedStress(
        p_Pa=_out(p_new), dp_Pa=_out(dp), contacts_open=_out(is_open), overlap_over_R=_out(g)
    )


def predict_varying(
    p_T: ArrayLike, strain: ArrayLike, M_T: ArrayLike, M_heated: ArrayLike, P: ArrayLike
) -> HeatedStress:
    """Eq. (14) for properties that change with temperature (card/thermal.py): the radius grows by
    1 + ``strain`` (the integral of alpha(T) over the change, in place of alpha dT) and the
    contacts' material variable goes from ``M_T`` (at T_0, which with p_T fixes the overlap,
    eq. 11) to ``M_heated`` (at T_0 + dT). The Hertz force is linear in M at a given overlap, so

        p_{T+dT} = (M_heated / M_T) p_T (1 + strain)^(1/2) (1 + 2 strain / s)^(3/2),

    s from eq. (11) with M_T. Constant properties (M_heated = M_T, strain = alpha dT) are eq. (14)
    itself; on the FCC and SC lattices it keeps eq. (14)'s own error against the exact lattice
    (< 3e-4 at 10-80 K, tests/test_thermal_properties.py)."""
    base = predict(p_T, 1.0, M_T, P, strain)  # alpha dT -> strain
    ratio = np.asarray(_positive("M_heated", M_heated)) / np.asarray(_positive("M_T", M_T))
    p = np.asarray(base.p_Pa) * ratio
    p0 = np.broadcast_to(np.asarray(p_T, dtype=np.float64), p.shape)
    # dp without cancellation: ratio (p_T + dp_14) - p_T = ratio dp_14 + (ratio - 1) p_T
    dp = np.where(
        np.asarray(base.contacts_open), -p0, ratio * np.asarray(base.dp_Pa) + (ratio - 1.0) * p0
    )
    return HeatedStress(
        p_Pa=_out(p), dp_Pa=_out(dp), contacts_open=base.contacts_open,
        overlap_over_R=base.overlap_over_R,
    )  # fmt: skip


def p_heated(
    p_T: ArrayLike, dT: ArrayLike, M: ArrayLike, P: ArrayLike, alpha: ArrayLike
) -> np.ndarray | float:
    """p_{T+dT} [Pa] of eq. (14); 0 where the contacts open (see ``predict`` for the flag)."""
    return predict(p_T, dT, M, P, alpha).p_Pa


def delta_p(
    p_T: ArrayLike, dT: ArrayLike, M: ArrayLike, P: ArrayLike, alpha: ArrayLike
) -> np.ndarray | float:
    """dp = p_{T+dT} - p_T [Pa] of eq. (14), free of cancellation for tiny dT (expm1/log1p)."""
    return predict(p_T, dT, M, P, alpha).dp_Pa


def dp_ddT(
    p_T: ArrayLike, dT: ArrayLike, M: ArrayLike, P: ArrayLike, alpha: ArrayLike
) -> np.ndarray | float:
    """Analytic derivative d p_{T+dT} / d dT [Pa/K] of eq. (14); 0 where the contacts are open."""
    p, m, pp, u = _check_all(p_T, dT, M, P, alpha)
    a = np.broadcast_to(np.asarray(alpha, dtype=np.float64), p.shape)
    s = _s(p, m, pp)
    g = np.maximum(s + 2.0 * u, 0.0)
    # d/d dT of C14 M P (1+u)^(1/2) g^(3/2), u = alpha dT, dg/d dT = 2 alpha
    d = _C14 * m * pp * a * (0.5 * g**1.5 / np.sqrt(1.0 + u) + 3.0 * np.sqrt(1.0 + u) * np.sqrt(g))
    return _out(np.where(s + 2.0 * u <= 0.0, 0.0, d))


def dT_for_target(
    p_target: ArrayLike, p_T: ArrayLike, M: ArrayLike, P: ArrayLike, alpha: ArrayLike
) -> np.ndarray | float:
    """Inverse of eq. (14): the dT [K] that takes p_T [Pa] to p_target [Pa] (centres fixed).

    Solved for u = alpha*dT from 0.5 log(1+u) + 1.5 log(1+2u/s) = log(p_target/p_T), which is
    increasing and concave in u: safeguarded Newton inside the bracket (max(-1, -s/2), 1), converged
    to |du| <= 1e-15 (relative).  p_target = 0 returns the contact-opening point u = -s/2.
    A target that needs |alpha*dT| >= 1, or alpha = 0 with p_target != p_T, raises TheoryInputError.
    """
    q = _arr("p_target", p_target)
    _require("p_target", q, q >= 0.0, "must be >= 0")
    p = _check_p_T(p_T)
    m, pp = _positive("M", M), _positive("P", P)
    a = _arr("alpha", alpha)
    q, p, m, pp, a = (np.array(v, dtype=np.float64) for v in np.broadcast_arrays(q, p, m, pp, a))
    s = _s(p, m, pp)
    _require("p_target", q, ~((p == 0.0) & (q == 0.0)), "p_T = 0 and p_target = 0: dT undefined")
    k = _C14 * m * pp
    with np.errstate(divide="ignore", invalid="ignore"):
        # log of the target ratio: log(p_target/p_T) (p_T > 0) or log(p_target/(C14 M P)) (p_T = 0)
        pos = p > 0.0
        logr = np.where(pos, np.log1p((q - p) / np.where(pos, p, 1.0)), np.log(q / k))
    lo = np.maximum(-1.0, -0.5 * s)
    hi = np.ones_like(s)
    u_max = 1.0 - 1e-15

    def g(uu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        with np.errstate(divide="ignore", invalid="ignore"):
            f_pos = 0.5 * np.log1p(uu) + 1.5 * np.log1p(2.0 * uu / np.where(pos, s, 1.0)) - logr
            df_pos = 0.5 / (1.0 + uu) + 3.0 / (np.where(pos, s, 1.0) + 2.0 * uu)
            f_zero = 0.5 * np.log1p(uu) + 1.5 * np.log(2.0 * uu) - logr
            df_zero = 0.5 / (1.0 + uu) + 1.5 / uu
        return np.where(pos, f_pos, f_zero), np.where(pos, df_pos, df_zero)

    # p must be reachable below |u| < 1
    f_hi, _ = g(np.full_like(s, u_max))
    _require("p_target", q, (f_hi >= 0.0) | (q == 0.0), "not reachable with |alpha*dT| < 1")
    # initial guess ignoring alpha* (1 + x = r^(2/3)), clipped into the bracket
    with np.errstate(over="ignore", invalid="ignore"):
        u = np.where(pos, 0.5 * s * np.expm1(logr / 1.5), 0.5 * np.exp(logr / 1.5))
    u = np.clip(np.nan_to_num(u, nan=0.0, posinf=0.5, neginf=-0.5), lo, hi)
    u = np.where((u <= lo) | (u >= hi), 0.5 * (lo + hi), u)
    for _ in range(200):
        f, df = g(u)
        lo = np.where(f < 0.0, u, lo)
        hi = np.where(f > 0.0, u, hi)
        step = np.where(np.isfinite(f) & (df > 0), f / df, 0.0)
        u_new = u - step
        bisect = ~np.isfinite(f) | ~((u_new > lo) & (u_new < hi))
        u_new = np.where(bisect, 0.5 * (lo + hi), u_new)
        done = np.abs(u_new - u) <= 1e-15 * np.maximum(np.abs(u), 1e-300)
        u = u_new
        if np.all(done | (f == 0.0)):
            break
    u = np.where(q == 0.0, -0.5 * s, u)  # contacts just open
    _require("p_target", q, u > -1.0, "contact opening needs alpha*dT <= -1")
    if np.any(a == 0.0):
        bad = (a == 0.0) & (np.abs(u) > 0.0)
        _require("alpha", a, ~bad, "alpha = 0: p does not depend on dT")
    with np.errstate(divide="ignore", invalid="ignore"):
        return _out(np.where(u == 0.0, 0.0, u / a))


# ---------------------------------------------------------------------------- thermal paths
def similarity_strain(alpha: ArrayLike, T: ArrayLike) -> np.ndarray | float:
    """eps_v = V/V_T - 1 = (1 + alpha T)^3 - 1 = 3u + 3u^2 + u^3 (u = alpha T) [-]: the volumetric
    strain at constant stress when every length grows by (1 + alpha T).

    Exact for a homogeneous Hertz packing of like spheres: overlaps scale with R, so F/R^2 and hence
    the stress (eq. 4) are unchanged, and the packing stays in equilibrium (the stored tangential
    forces of a frictional packing do not scale: they are the exception). Evaluated as
    u (3 + u (3 + u)), free of cancellation for small u."""
    _, _, u = _check_expansion(alpha, T)
    return _out(u * (3.0 + u * (3.0 + u)))


def segment_stress(
    p_start: ArrayLike,
    e_start: ArrayLike,
    Z_start: ArrayLike,
    T_start: ArrayLike,
    T_end: ArrayLike,
    M: ArrayLike,
    alpha: ArrayLike,
) -> HeatedStress:
    """Eq. (14) for one segment T_start -> T_end [K, both relative to T_0] of a fixed-cell path,
    from the state the segment starts in: stress ``p_start`` [Pa], void ratio ``e_start`` and
    coordination ``Z_start`` (P = Z/(1+e), eq. 13), centres fixed.

    The radius at the start is R_0 (1 + alpha T_start) and at the end R_0 (1 + alpha T_end), so
    relative to the start every radius grows by 1 + alpha' dT with dT = T_end - T_start and
    alpha' = alpha / (1 + alpha T_start): eq. (14) is evaluated with alpha', which is exact for
    the radius ratio (a cycle T_0 -> T_0 + A -> T_0 returns the radii to R_0). Cooling is
    included; where the mean overlap would become <= 0 every contact opens: p = 0 and
    ``contacts_open`` (``predict``)."""
    a, ta, _ = _check_expansion(alpha, T_start)
    _, tb, _ = _check_expansion(alpha, T_end)
    alpha_seg = a / (1.0 + a * ta)
    return predict(p_start, tb - ta, M, packing_variable(e_start, Z_start), alpha_seg)
