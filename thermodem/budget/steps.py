"""The four steps of the error budget of eq. (14): :func:`error_budget` and its result types.

Eq. (14) rests on assumptions (iv)-(vii) of section 4. With the particle centres held fixed
(vii holds by construction: the Fix case) the heated stress is computed here in four steps, each
removing one more assumption, the last being exactly what a DEM code reports for Fix:

1. **eq. (14)** with the packing's own measured p_T (Love-Weber virial), e_T and Z_T (Z over all
   particles): mean overlap from eq. (11), every contact at it.
2. **each contact's own overlap** (removes vi): eq. (4) with Z F = (2/N_p) sum_c F_c, where F_c is
   eq. (9) for that contact, i.e. its overlap delta_c + 2 R alpha dT (eq. 8) and R at T + dT.
   Contacts that the change opens (cooling) carry no force.
3. **plus the contacts the growth closes** (removes v): pairs with a gap g < 2 R alpha dT at T
   enter with the overlap 2 R alpha dT - g.
4. **plus the exact branch lengths** (removes iv): the Love-Weber virial p = (1/(3V)) sum_c F_c |l_c|
   with |l_c| = R_i + R_j - delta_c (centres fixed, so |l_c| is the same before and after), in
   place of 2R. This is the DEM Fix stress: ``protocol.heat.heat(..., "fix")`` gives the same
   number to rounding (tests/test_budget.py checks 1e-9).

Eq. (4) with (1 + e) = V / (N_p (4/3) pi R^3) is identically (1/(3V)) sum_c F_c 2R, so steps 2-3 are
evaluated as (1/(3V)) sum_c F_c (R_i + R_j). For a polydisperse packing that *is* the definition
used (each contact's R_i + R_j for 2R), with the general Hertz law F = (4/3) E* sqrt(R*) delta^(3/2),
R* = R_i R_j / (R_i + R_j) at the heated radii and delta_c = R_i + R_j - |l_c| (eq. 5 for equal
spheres; DEVELOPERS.md). Eq. (14) in step 1 assumes monodisperse spheres (i); the radius cancels.

Heated radii are R (1 + alpha dT) from the packing's current radii, computed as the engine does,
so a packing at rest (radius = radius0) gives bit-for-bit the heated radii of ``heat()``.

No dynamics, no numba: numpy (the pair search of :mod:`thermodem.budget.pairs`) and
``thermodem.theory`` only. :func:`error_budget` measures the packing at T once
(:func:`_packing_at_T`) and evaluates the four steps at each dT (:func:`_row`). SI throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from thermodem import theory
from thermodem.budget.pairs import Pairs, hertz, near_pairs
from thermodem.dem.state import Material, State

# = thermodem.dem.engine.HERTZ_OVERLAP_WARN (max overlap / R*); tests keep the two equal. Not
# imported from there: this module stays free of numba.
HERTZ_OVERLAP_WARN = 0.05

# (key, short label, assumption removed by this step)
STEPS: tuple[tuple[str, str, str | None], ...] = (
    ("eq14", "eq. (14)", None),
    ("own_overlaps", "own overlaps", "vi"),
    ("closed_contacts", "+ new contacts", "v"),
    ("exact_branches", "+ branches", "iv"),
)
STEP_DESCRIPTIONS = {
    "eq14": "eq. (14) from the packing's own p_T, e, Z (one mean overlap, eq. 11)",
    "own_overlaps": "each contact's own overlap in eq. (9), summed in eq. (4) (removes vi)",
    "closed_contacts": "+ the contacts the growth closes (removes v)",
    "exact_branches": "+ exact branch lengths |l| for 2R (removes iv) = the DEM Fix stress",
}


class BudgetError(ValueError):
    """The packing or the requested dT cannot be budgeted; the message says why."""


@dataclass(frozen=True)
class PackingSummary:
    """The packing at T as found: its own p_T (virial), e, Z (all particles), N, contacts."""

    n_particles: int
    n_contacts: int
    Z: float
    e: float
    p_T_Pa: float
    volume_m3: float
    radius_mean_m: float
    radius_min_m: float
    radius_max_m: float
    mean_overlap_over_R: float  # mean over contacts of delta / ((R_i + R_j)/2)
    max_overlap_over_Rstar: float
    warnings: tuple[str, ...] = ()

    @property
    def monodisperse(self) -> bool:
        return self.radius_min_m == self.radius_max_m


@dataclass(frozen=True)
class BudgetRow:
    """The four steps at one dT; ``p_Pa[key]`` is None where a step is undefined (step 1 with no
    contacts at T)."""

    dT_K: float
    p_T_Pa: float
    p_Pa: dict[str, float | None]
    contacts: dict[str, int]  # contacts each step counts
    contacts_lost: int  # contacts at T that the change opens
    contacts_new: int  # gaps the growth closes
    eq14_contacts_open: bool  # eq. (14)'s mean overlap is gone (p = 0)
    max_overlap_over_Rstar: float
    warnings: tuple[str, ...] = ()

    @property
    def dp_Pa(self) -> dict[str, float | None]:
        return {k: (None if v is None else v - self.p_T_Pa) for k, v in self.p_Pa.items()}

    def diff_percent(self) -> dict[str, float | None]:
        """(dp_step - dp_4) / dp_4 in percent (Table 5's measure, step 4 = DEM Fix); None when
        dp_4 = 0."""
        dp = self.dp_Pa
        ref = dp["exact_branches"]
        out: dict[str, float | None] = {}
        for k, v in dp.items():
            out[k] = None if (v is None or not ref) else 100.0 * (v - ref) / ref
        return out

    def assumption_percent(self) -> dict[str, float | None]:
        """Share of step 1's difference explained by each assumption, in percent of dp_4:
        vi = step 1 - step 2, v = step 2 - step 3, iv = step 3 - step 4 (they sum to step 1's)."""
        d = self.diff_percent()
        keys = [k for k, _, _ in STEPS]
        out: dict[str, float | None] = {}
        for a, b, (_, _, name) in zip(keys[:-1], keys[1:], STEPS[1:], strict=True):
            out[name] = None if d[a] is None or d[b] is None else d[a] - d[b]
        return out


@dataclass(frozen=True)
class Budget:
    packing: PackingSummary
    material: Material
    rows: list[BudgetRow] = field(default_factory=list)


def _warning(ratio: float) -> str:
    # the engine's wording (thermodem.dem.engine.Engine.measure)
    return (
        f"max overlap/R* = {ratio:.3g} exceeds the Hertz small-strain range "
        f"({HERTZ_OVERLAP_WARN}); results are outside the model's validity"
    )


@dataclass(frozen=True)
class _AtT:
    """The near pairs of the packing and their state at T (what every dT row starts from)."""

    pairs: Pairs
    rsum: np.ndarray  # R_i + R_j: 2R of eq. (2), per pair
    at_T: np.ndarray  # the pair is a contact at T
    n_c: int
    p_T: float  # Love-Weber virial at T [Pa]
    P: float | None  # eq. (13), None where undefined
    E: float | np.ndarray  # E* of the near pairs (one value for one material)


def _check_dTs(dT_K: list[float], alpha: float) -> list[float]:
    dTs = [float(t) for t in dT_K]
    for t in dTs:
        if not math.isfinite(t):
            raise BudgetError(f"dT = {t!r} K must be finite")
        if abs(alpha * t) >= 1.0:
            raise BudgetError(f"dT = {t:g} K: |alpha*dT| = {abs(alpha * t):.3g} must be < 1")
    return dTs


class _Law:
    """The contact law's material side: E* of every near pair and each particle's alpha (one
    material: scalars; a mixture: E* per pair from `State.moduli`, alpha per particle), and the
    (M, alpha) of step 1's eq. (14): the material's, or a mixture's solid-volume means."""

    def __init__(self, state: State, mat: Material) -> None:
        self.mixed = state.mixed
        if not self.mixed:
            self.E = float(theory.material_variable(mat.G, mat.nu))  # eq. (12): like spheres
            self.alpha = float(mat.alpha)
            self.eq14 = (self.E, self.alpha)
            return
        sp = state.species
        self.sp = sp
        # E* of every species pair: the engine's own table (State.moduli holds 2 E*, exactly)
        self.E_table = state.moduli()[..., 1] / 2.0
        M = np.diagonal(self.E_table)  # M = G/(1-nu) of each species (like pairs)
        a = np.array([m.alpha for m in state.materials])
        self.alpha = a[sp]  # per particle
        v = np.bincount(
            sp, weights=np.asarray(state.radius0, dtype=np.float64) ** 3, minlength=a.size
        )
        phi = v / v.sum()  # solid-volume fractions (eq. T26)
        self.eq14 = (float(np.sum(phi * M)), float(np.sum(phi * a)))

    def E_pairs(self, i: np.ndarray, j: np.ndarray) -> float | np.ndarray:
        if not self.mixed:
            return self.E
        return self.E_table[self.sp[i], self.sp[j]]

    @property
    def alpha_max(self) -> float:
        return float(np.max(np.abs(self.alpha)))


def _packing_at_T(
    state: State, r: np.ndarray, law: _Law, reach: float
) -> tuple[PackingSummary, _AtT]:
    """The packing as found: its contacts, virial p_T, e, Z and eq. (13)'s P."""
    n = r.shape[0]
    volume = state.volume
    pairs = near_pairs(state.x, r, state.box, reach)
    E_star = law.E_pairs(pairs.i, pairs.j)
    ri, rj, dist = r[pairs.i], r[pairs.j], pairs.dist
    rsum = ri + rj  # 2R of eq. (2), per contact
    rstar = ri * rj / rsum
    delta_T, f_T = hertz(ri, rj, dist, E_star)
    at_T = delta_T > 0.0
    n_c = int(np.count_nonzero(at_T))
    p_T = float(np.sum(f_T[at_T] * dist[at_T])) / (3.0 * volume)  # Love-Weber virial
    Z = 2.0 * n_c / n
    e = state.void_ratio()
    max_T = float(np.max(delta_T[at_T] / rstar[at_T])) if n_c else 0.0
    pk_warn = (_warning(max_T),) if max_T > HERTZ_OVERLAP_WARN else ()
    summary = PackingSummary(
        n_particles=n,
        n_contacts=n_c,
        Z=Z,
        e=e,
        p_T_Pa=p_T,
        volume_m3=volume,
        radius_mean_m=float(r.mean()),
        radius_min_m=float(r.min()),
        radius_max_m=float(r.max()),
        mean_overlap_over_R=float(np.mean(2.0 * delta_T[at_T] / rsum[at_T])) if n_c else 0.0,
        max_overlap_over_Rstar=max_T,
        warnings=pk_warn,
    )
    # eq. (13); undefined without contacts, or when overlaps are so large that the solid volume
    # (counted without subtracting them) fills the cell: e <= 0
    P = float(theory.packing_variable(e, Z)) if n_c and e > 0.0 else None
    return summary, _AtT(pairs=pairs, rsum=rsum, at_T=at_T, n_c=n_c, p_T=p_T, P=P, E=E_star)


def _row(a: _AtT, r: np.ndarray, t: float, law: _Law, volume: float) -> BudgetRow:
    """The four steps at one dT."""
    pairs, rsum, at_T, p_T = a.pairs, a.rsum, a.at_T, a.p_T
    dist = pairs.dist
    rh = r * (1.0 + law.alpha * t)  # eq. (7), as protocol.heat computes it
    delta, f = hertz(rh[pairs.i], rh[pairs.j], dist, a.E)  # eq. (8)-(9) per contact
    closed = delta > 0.0
    kept = closed & at_T
    new = closed & ~at_T
    if a.P is not None:
        hs = theory.predict(p_T, t, law.eq14[0], a.P, law.eq14[1])  # eq. (14) (mean values)
        p1: float | None = float(hs.p_Pa)
        open1 = bool(hs.contacts_open)
    else:
        p1, open1 = None, False
    p2 = float(np.sum(f[kept] * rsum[kept])) / (3.0 * volume)
    p3 = p2 + float(np.sum(f[new] * rsum[new])) / (3.0 * volume)
    p4 = float(np.sum(f[closed] * dist[closed])) / (3.0 * volume)
    rstar_h = rh[pairs.i] * rh[pairs.j] / (rh[pairs.i] + rh[pairs.j])
    mx = float(np.max(delta[closed] / rstar_h[closed])) if np.any(closed) else 0.0
    return BudgetRow(
        dT_K=t,
        p_T_Pa=p_T,
        p_Pa={"eq14": p1, "own_overlaps": p2, "closed_contacts": p3, "exact_branches": p4},
        contacts={
            "eq14": 0 if open1 else a.n_c,
            "own_overlaps": int(np.count_nonzero(kept)),
            "closed_contacts": int(np.count_nonzero(closed)),
            "exact_branches": int(np.count_nonzero(closed)),
        },
        contacts_lost=int(np.count_nonzero(at_T & ~closed)),
        contacts_new=int(np.count_nonzero(new)),
        eq14_contacts_open=open1,
        max_overlap_over_Rstar=mx,
        warnings=(_warning(mx),) if mx > HERTZ_OVERLAP_WARN else (),
    )


def error_budget(state: State, dT_K: list[float], material: Material | None = None) -> Budget:
    """The four-step budget of eq. (14) for ``state`` (positions, current radii, box) at each dT [K].

    ``material`` (G, nu, alpha) defaults to ``state.material``. A mixture (``state.mixed``) uses
    its species' materials: E* per pair (`pair_moduli`), alpha per particle, and step 1 is eq. (14)
    with the solid-volume means of M and alpha (eq. T26). No dynamics: positions stay fixed."""
    mat = material if material is not None else state.material
    law = _Law(state, mat)
    dTs = _check_dTs(dT_K, law.alpha_max)
    r = np.asarray(state.radius, dtype=np.float64)
    reach = max([1.0] + [1.0 + float(np.max(law.alpha * t)) for t in dTs])  # the fastest growth
    summary, at_T = _packing_at_T(state, r, law, reach)
    rows = [_row(at_T, r, t, law, state.volume) for t in dTs]
    return Budget(packing=summary, material=mat, rows=rows)
