"""The error budget of eq. (14) for a given packing: ``thermodem predict --from PACKING``.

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

No dynamics, no numba: numpy (a linked-cell pair search) and ``thermodem.theory`` only;
``load`` imports ``thermodem.snapshot`` (h5py) for the file. SI inside; kPa at the edges.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from thermodem import theory
from thermodem.dem.state import Material, State

__all__ = [
    "HERTZ_OVERLAP_WARN",
    "STEPS",
    "Budget",
    "BudgetError",
    "BudgetRow",
    "PackingSummary",
    "Source",
    "as_json",
    "error_budget",
    "load",
    "near_pairs",
    "render",
]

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


# ------------------------------------------------------------------------------- pair search
@dataclass(frozen=True)
class Pairs:
    """Pairs i < j (minimum image) whose centres are closer than ``reach`` (R_i + R_j)."""

    i: np.ndarray
    j: np.ndarray
    dist: np.ndarray  # |l| [m]


def _axis_offsets(nc: np.ndarray) -> list[tuple[int, int, int]]:
    ax = [(-1, 0, 1) if n >= 3 else (0,) for n in nc]
    return [(a, b, c) for a in ax[0] for b in ax[1] for c in ax[2]]


def near_pairs(x: np.ndarray, radius: np.ndarray, box: np.ndarray, reach: float = 1.0) -> Pairs:
    """All pairs i < j with |l_ij| < reach (R_i + R_j), l the minimum-image branch vector.

    Linked cells of edge >= reach * 2 R_max (numpy, O(N)); an axis with fewer than 3 cells is one
    cell (every pair along it is then a candidate, so nothing is found twice). The distance is
    computed as the engine computes it (minimum image per axis, then sqrt of the sum of squares in
    x, y, z order); the floor form used here (numba-free) and the engine's compare form
    (`cell.minimum_image`) differ only at |d| = L/2 to rounding, far beyond any contact."""
    x = np.asarray(x, dtype=np.float64)
    r = np.asarray(radius, dtype=np.float64)
    box = np.asarray(box, dtype=np.float64)
    n = r.shape[0]
    cut = 2.0 * float(r.max()) * reach * (1.0 + 1e-9)
    nc = np.maximum(np.floor(box / cut).astype(np.int64), 1)
    nc[nc < 3] = 1
    cell = np.minimum(np.floor(x / box * nc).astype(np.int64), nc - 1)
    cell = np.maximum(cell, 0)
    key = (cell[:, 0] * nc[1] + cell[:, 1]) * nc[2] + cell[:, 2]
    ncell = int(np.prod(nc))
    order = np.argsort(key, kind="stable")
    counts = np.bincount(key, minlength=ncell)
    starts = np.cumsum(counts) - counts
    ii_all, jj_all = [], []
    idx = np.arange(n)
    for ox, oy, oz in _axis_offsets(nc):
        g = (cell + np.array([ox, oy, oz])) % nc
        nkey = (g[:, 0] * nc[1] + g[:, 1]) * nc[2] + g[:, 2]
        cnt = counts[nkey]
        total = int(cnt.sum())
        if total == 0:
            continue
        ii = np.repeat(idx, cnt)
        first = np.repeat(np.cumsum(cnt) - cnt, cnt)
        jj = order[np.repeat(starts[nkey], cnt) + (np.arange(total) - first)]
        keep = ii < jj
        ii_all.append(ii[keep])
        jj_all.append(jj[keep])
    if ii_all:
        pi = np.concatenate(ii_all)
        pj = np.concatenate(jj_all)
    else:
        pi = pj = np.zeros(0, np.int64)
    d = x[pj] - x[pi]
    d -= box * np.floor(d / box + 0.5)  # minimum image (see the docstring)
    dist = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    keep = dist < reach * (r[pi] + r[pj]) * (1.0 + 1e-9)
    o = np.lexsort((pj[keep], pi[keep]))
    return Pairs(i=pi[keep][o], j=pj[keep][o], dist=dist[keep][o])


def _hertz(ri: np.ndarray, rj: np.ndarray, dist: np.ndarray, E_star: float):
    """(overlap, normal force) of pairs at radii ri, rj, as the engine's kernel computes them."""
    rs = ri + rj
    delta = rs - dist
    closed = delta > 0.0
    dd = np.where(closed, delta, 0.0)
    a = np.sqrt(ri * rj / rs * dd)  # contact radius sqrt(R* delta)
    return delta, np.where(closed, (4.0 / 3.0) * E_star * a * dd, 0.0)  # eq. (5)


# ------------------------------------------------------------------------------- the budget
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


def error_budget(state: State, dT_K: list[float], material: Material | None = None) -> Budget:
    """The four-step budget of eq. (14) for ``state`` (positions, current radii, box) at each dT [K].

    ``material`` (G, nu, alpha) defaults to ``state.material``. No dynamics: positions stay fixed."""
    mat = material if material is not None else state.material
    E_star = theory.material_variable(mat.G, mat.nu)  # eq. (12): E* of like spheres
    alpha = float(mat.alpha)
    dTs = [float(t) for t in dT_K]
    for t in dTs:
        if not math.isfinite(t):
            raise BudgetError(f"dT = {t!r} K must be finite")
        if abs(alpha * t) >= 1.0:
            raise BudgetError(f"dT = {t:g} K: |alpha*dT| = {abs(alpha * t):.3g} must be < 1")
    r = np.asarray(state.radius, dtype=np.float64)
    n = r.shape[0]
    volume = state.volume
    reach = max([1.0] + [1.0 + alpha * t for t in dTs])
    pairs = near_pairs(state.x, r, state.box, reach)
    ri, rj, dist = r[pairs.i], r[pairs.j], pairs.dist
    rsum = ri + rj  # 2R of eq. (2), per contact
    rstar = ri * rj / rsum
    delta_T, f_T = _hertz(ri, rj, dist, E_star)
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
    M = float(E_star)
    # eq. (13); undefined without contacts, or when overlaps are so large that the solid volume
    # (counted without subtracting them) fills the cell: e <= 0
    P = float(theory.packing_variable(e, Z)) if n_c and e > 0.0 else None
    rows = []
    for t in dTs:
        rh = r * (1.0 + alpha * t)  # eq. (7), as protocol.heat computes it
        delta, f = _hertz(rh[pairs.i], rh[pairs.j], dist, E_star)  # eq. (8)-(9) per contact
        closed = delta > 0.0
        kept = closed & at_T
        new = closed & ~at_T
        if P is not None:
            hs = theory.predict(p_T, t, M, P, alpha)  # eq. (14)
            p1: float | None = float(hs.p_Pa)
            open1 = bool(hs.contacts_open)
        else:
            p1, open1 = None, False
        p2 = float(np.sum(f[kept] * rsum[kept])) / (3.0 * volume)
        p3 = p2 + float(np.sum(f[new] * rsum[new])) / (3.0 * volume)
        p4 = float(np.sum(f[closed] * dist[closed])) / (3.0 * volume)
        rstar_h = rh[pairs.i] * rh[pairs.j] / (rh[pairs.i] + rh[pairs.j])
        mx = float(np.max(delta[closed] / rstar_h[closed])) if np.any(closed) else 0.0
        rows.append(
            BudgetRow(
                dT_K=t,
                p_T_Pa=p_T,
                p_Pa={
                    "eq14": p1,
                    "own_overlaps": p2,
                    "closed_contacts": p3,
                    "exact_branches": p4,
                },
                contacts={
                    "eq14": 0 if open1 else n_c,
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
        )
    return Budget(packing=summary, material=mat, rows=rows)


# ------------------------------------------------------------------------------- files
_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"


@dataclass
class Source:
    """A packing read from a file, with the material the budget uses and where it came from."""

    path: str
    format: str  # "h5md" | "lammps-data"
    state: State
    material: Material
    material_name: str
    material_origin: str  # "file" | "options" | "file + options"
    recorded: dict[str, Any] = field(default_factory=dict)  # observables stored in the file


def _is_hdf5(path: str) -> bool:
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError:
        return False
    return head == _HDF5_MAGIC or os.path.splitext(path)[1].lower() in (".h5", ".hdf5", ".h5md")


def load(
    path: str | os.PathLike[str],
    material: str | None = None,
    G_GPa: float | None = None,
    nu: float | None = None,
    alpha: float | None = None,
) -> Source:
    """Read a thermodem H5MD snapshot or a LAMMPS data file (``atom_style sphere``, SI units).

    The material: a snapshot's own (``/parameters/material``) unless ``material`` names one;
    a LAMMPS data file carries none, so ``material`` (default glass, Table 1). ``G_GPa``, ``nu``,
    ``alpha`` override single properties either way. Bad files raise
    :class:`thermodem.snapshot.SnapshotError` naming the file and the field or line."""
    from thermodem import predict as pr
    from thermodem import snapshot

    p = os.fspath(path)
    if not os.path.exists(p):
        raise snapshot.SnapshotError(p, "file", "does not exist")
    if os.path.isdir(p):
        raise snapshot.SnapshotError(p, "file", "is a directory, not a snapshot or data file")
    custom = {"G_GPa": G_GPa, "nu": nu, "alpha_per_K": alpha}
    overrides = {k: v for k, v in custom.items() if v is not None}
    if _is_hdf5(p):
        sentinel = Material()
        state, _history, recorded, _params = snapshot.read_snapshot(p, material=sentinel)
        fmt = "h5md"
        from_file = state.material is not sentinel
    else:
        state = snapshot.read_lammps_data(p)
        fmt, recorded, from_file = "lammps-data", {}, False
    if from_file and material is None:
        m = state.material
        spec = pr.MaterialSpec(
            name="from the snapshot", G_GPa=m.G / 1e9, nu=m.nu, alpha_per_K=m.alpha
        )
        base = Material(G=m.G, nu=m.nu, density=m.density, alpha=m.alpha)
        origin = "file"
    else:
        spec = pr.material(material, None, None, None)
        base = Material(
            G=spec.G_GPa * 1e9, nu=spec.nu, density=state.material.density, alpha=spec.alpha_per_K
        )
        origin = "options"
    if overrides:
        spec = pr.MaterialSpec(
            name=f"{spec.name} (modified)",
            **{k: overrides.get(k, getattr(spec, k)) for k in ("G_GPa", "nu", "alpha_per_K")},
        )
        base = Material(
            G=spec.G_GPa * 1e9 if G_GPa is not None else base.G,
            nu=spec.nu,
            density=base.density,
            alpha=spec.alpha_per_K,
        )
        origin = "file + options" if origin == "file" else "options"
    _ = spec.M_Pa  # validates G > 0 and -1 < nu < 0.5 (ValueError in the CLI's units)
    if not math.isfinite(base.alpha):
        raise BudgetError(f"alpha = {base.alpha!r} 1/K must be finite")
    state.material = base
    return Source(
        path=p,
        format=fmt,
        state=state,
        material=base,
        material_name=spec.name,
        material_origin=origin,
        recorded=recorded,
    )


# ------------------------------------------------------------------------------- output
def _kPa(v: float | None) -> float | None:
    return None if v is None else v / 1e3


def _notes(src: Source, b: Budget) -> list[str]:
    notes = []
    pk = b.packing
    if not pk.monodisperse:
        notes.append(
            f"polydisperse (R {pk.radius_min_m * 1e3:.4g}-{pk.radius_max_m * 1e3:.4g} mm): eq. (14) "
            "assumes equal spheres (i); steps 2-4 use each contact's R* and R_i + R_j"
        )
    s = src.state
    if not np.array_equal(s.radius, s.radius0):
        notes.append(
            "the file's radii differ from its reference radii: dT counts from the radii as found"
        )
    rec = src.recorded.get("p_kPa")
    if isinstance(rec, float) and rec > 0:
        rel = abs(pk.p_T_Pa / 1e3 - rec) / rec
        if rel > 1e-6:
            notes.append(
                f"the file records p = {rec:.6g} kPa; the virial here gives {pk.p_T_Pa / 1e3:.6g} "
                f"kPa ({100 * rel:.3g} % apart): another material?"
            )
    if pk.n_contacts == 0:
        notes.append("no contacts at T: eq. (14) needs Z > 0 (step 1 undefined)")
    elif pk.e <= 0.0:
        notes.append(
            f"e = {pk.e:.4g} <= 0 (overlaps fill the cell): eq. (14) is undefined (step 1)"
        )
    return notes


def as_json(src: Source, b: Budget) -> dict[str, Any]:
    """Everything at full precision, kPa and K."""
    pk = b.packing
    m = b.material
    steps = [
        {"step": k + 1, "key": key, "removes": rem, "description": STEP_DESCRIPTIONS[key]}
        for k, (key, _, rem) in enumerate(STEPS)
    ]
    results = []
    for row in b.rows:
        diff = row.diff_percent()
        dp = row.dp_Pa
        results.append(
            {
                "dT_K": row.dT_K,
                "steps": [
                    {
                        "step": k + 1,
                        "key": key,
                        "p_kPa": _kPa(row.p_Pa[key]),
                        "dp_kPa": _kPa(dp[key]),
                        "dp_diff_vs_step4_percent": diff[key],
                        "contacts": row.contacts[key],
                    }
                    for k, (key, _, _) in enumerate(STEPS)
                ],
                "assumption_percent": row.assumption_percent(),
                "contacts_lost": row.contacts_lost,
                "contacts_new": row.contacts_new,
                "eq14_contacts_open": row.eq14_contacts_open,
                "max_overlap_over_Rstar": row.max_overlap_over_Rstar,
                "warnings": list(row.warnings),
            }
        )
    return {
        "model": "error budget of eq. (14) (Morimoto et al.), particle centres fixed",
        "source": {"path": src.path, "format": src.format},
        "units": {"stress": "kPa", "temperature": "K", "G": "GPa", "alpha": "1/K", "length": "m"},
        "material": {
            "name": src.material_name,
            "origin": src.material_origin,
            "G_GPa": m.G / 1e9,
            "nu": m.nu,
            "alpha_per_K": m.alpha,
            "M_GPa": m.G / (1.0 - m.nu) / 1e9,
        },
        "packing": {
            "n_particles": pk.n_particles,
            "n_contacts": pk.n_contacts,
            "Z": pk.Z,
            "e": pk.e,
            "p_T_kPa": pk.p_T_Pa / 1e3,
            "volume_m3": pk.volume_m3,
            "radius_mean_m": pk.radius_mean_m,
            "radius_min_m": pk.radius_min_m,
            "radius_max_m": pk.radius_max_m,
            "monodisperse": pk.monodisperse,
            "mean_overlap_over_R": pk.mean_overlap_over_R,
            "max_overlap_over_Rstar": pk.max_overlap_over_Rstar,
            "warnings": list(pk.warnings),
        },
        "steps": steps,
        "notes": _notes(src, b),
        "results": results,
    }


def _pct(v: float | None) -> str:
    if v is None:
        return "—"
    if v == 0.0:
        return "0"
    return f"{v:+.3f}%"


def render(src: Source, b: Budget, digits: int = 3) -> Any:
    """Heading (file, material, the packing at T), one table row per (dT, step), the legend."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    pk = b.packing
    m = b.material
    fmt = "LAMMPS data, atom_style sphere" if src.format == "lammps-data" else "H5MD snapshot"
    radius = (
        f"R = {pk.radius_mean_m * 1e3:.4g} mm"
        if pk.monodisperse
        else f"R = {pk.radius_min_m * 1e3:.4g}-{pk.radius_max_m * 1e3:.4g} mm"
    )
    head = Text(
        "Error budget of eq. (14): p_{T+dT} [kPa], particle centres fixed\n"
        f"{src.path} ({fmt})\n"
        f"N = {pk.n_particles}, {pk.n_contacts} contacts, Z = {pk.Z:.4g}, e = {pk.e:.4f}, "
        f"{radius}\n"
        f"p_T = {pk.p_T_Pa / 1e3:.{digits}f} kPa (virial), mean overlap/R = "
        f"{pk.mean_overlap_over_R:.3g}\n"
        f"{src.material_name}: G = {m.G / 1e9:g} GPa, nu = {m.nu:g}, alpha = {m.alpha:g} 1/K"
    )
    table = Table()
    for name, just in (
        ("dT [K]", "right"),
        ("step", "left"),
        ("p [kPa]", "right"),
        ("dp [kPa]", "right"),
        ("dp vs 4", "right"),
        ("contacts", "right"),
    ):
        table.add_column(Text(name), justify=just)
    warned = []
    for row in b.rows:
        diff = row.diff_percent()
        dp = row.dp_Pa
        for k, (key, label, rem) in enumerate(STEPS):
            p = row.p_Pa[key]
            ptxt = "—" if p is None else f"{p / 1e3:.{digits}f}"
            if key == "eq14" and row.eq14_contacts_open:
                ptxt += " open"
            dtxt = "—" if dp[key] is None else f"{dp[key] / 1e3:.{digits}f}"
            c = str(row.contacts[key])
            if key == "own_overlaps" and row.contacts_lost:
                c = f"-{row.contacts_lost} {c}"
            if key == "closed_contacts" and row.contacts_new:
                c = f"+{row.contacts_new} {c}"
            table.add_row(
                f"{row.dT_K:g}" if k == 0 else "",
                f"{k + 1} {label}" + (f" -{rem}" if rem else ""),
                ptxt,
                dtxt,
                _pct(diff[key]),
                c,
                end_section=k == len(STEPS) - 1,
            )
        if row.warnings:
            warned.append(f"dT = {row.dT_K:g} K: {row.warnings[0]}")
    legend = [f"{k + 1} {STEP_DESCRIPTIONS[key]}" for k, (key, _, _) in enumerate(STEPS)]
    legend.append("dp vs 4 = (dp - dp_4)/dp_4, Table 5's measure; contacts: -opened, +closed")
    parts: list[Any] = [head, table, Text("\n".join(legend))]
    notes = (
        _notes(src, b) + [f"warning: {w}" for w in pk.warnings] + [f"warning: {w}" for w in warned]
    )
    if notes:
        parts.append(Text("\n".join(notes)))
    return Group(*parts)
