"""Initial packings: FCC / SC lattices, the exact lattice spacing for a target p_T, and random
sequential addition (RSA) of non-overlapping spheres in a periodic cube (paper section 3.1).

No dynamics here: every function returns a :class:`~thermodem.dem.state.State` at rest.
SI units throughout (m, Pa).
"""

from __future__ import annotations

import math

import numpy as np

from thermodem.dem.state import Material, State
from thermodem.sizes import Sizes
from thermodem.species import Mixture

try:  # numba is optional: the RSA kernel falls back to (slow) pure Python without it
    from numba import njit
except ImportError:  # pragma: no cover - numba is a hard dependency of the engine

    def njit(*args, **kwargs):  # type: ignore[no-redef]
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda f: f


__all__ = [
    "RSA_JAMMING_FRACTION",
    "lattice",
    "lattice_pressure",
    "lattice_spacing_for_pressure",
    "lattice_state_for_pressure",
    "random_packing",
]

# --------------------------------------------------------------------------------------------------
# Regular lattices
# --------------------------------------------------------------------------------------------------

# kind -> (coordination number Z, basis in units of the cubic cell edge a, a / d)
_LATTICES: dict[str, tuple[int, np.ndarray, float]] = {
    # FCC: 4 atoms per cubic cell, nearest neighbours at d = a/sqrt(2). Shifted by a/4 so that no
    # particle sits on the cell boundary.
    "fcc": (
        12,
        np.array([[0.0, 0.0, 0.0], [0.0, 0.5, 0.5], [0.5, 0.0, 0.5], [0.5, 0.5, 0.0]]) + 0.25,
        math.sqrt(2.0),
    ),
    # SC: one atom per cell (at its centre), d = a.
    "sc": (6, np.array([[0.5, 0.5, 0.5]]), 1.0),
}


def _lattice_kind(kind: str) -> tuple[int, np.ndarray, float]:
    try:
        return _LATTICES[kind.lower()]
    except (KeyError, AttributeError):
        raise ValueError(f"lattice kind must be 'fcc' or 'sc', got {kind!r}") from None


def lattice(
    kind: str,
    cells: int,
    radius: float,
    spacing: float | None = None,
    material: Material | None = None,
) -> State:
    """``cells`` x ``cells`` x ``cells`` cubic unit cells of an FCC or SC lattice in a periodic cube.

    ``spacing`` is the nearest-neighbour centre distance d (default 2R: just touching). FCC has 4
    particles per cubic cell of edge a = d*sqrt(2); SC has one, a = d. Particles are monodisperse
    with radius ``radius`` [m], at rest.
    """
    _, basis, a_over_d = _lattice_kind(kind)
    if int(cells) != cells or cells < 3:
        raise ValueError(
            f"lattice: cells must be an integer >= 3 (minimum image needs it), got {cells!r}"
        )
    cells = int(cells)
    if not (radius > 0.0 and math.isfinite(radius)):
        raise ValueError(f"lattice: radius must be positive and finite, got {radius!r}")
    d = 2.0 * radius if spacing is None else float(spacing)
    if not (d > 0.0 and math.isfinite(d)):
        raise ValueError(f"lattice: spacing must be positive and finite, got {spacing!r}")
    a = d * a_over_d
    idx = np.arange(cells, dtype=np.float64)
    origins = np.stack(np.meshgrid(idx, idx, idx, indexing="ij"), axis=-1).reshape(-1, 1, 3)
    x = ((origins + basis[None, :, :]) * a).reshape(-1, 3)
    n = x.shape[0]
    return State(
        x=x,
        radius0=np.full(n, float(radius)),
        box=np.full(3, cells * a),
        material=material if material is not None else Material(),
    )


def _hertz_prefactor(material: Material) -> float:
    """(2*sqrt(2)/3) * G/(1-nu): F = prefactor * sqrt(R) * delta^(3/2) for like spheres (eq. 5)."""
    return (2.0 * math.sqrt(2.0) / 3.0) * material.M


def lattice_pressure(kind: str, spacing: float, radius: float, material: Material) -> float:
    """Love-Weber virial pressure [Pa] of a static, affinely strained FCC / SC lattice.

    p = (1/(3V)) sum_c F(delta) d = (Z/2) F(delta) d / (3 V_p), with V_p the volume per particle
    (FCC a^3/4 = d^3/sqrt(2), SC d^3), delta = 2R - d and F from eq. (5); 0 if not in contact.
    """
    z, _, _ = _lattice_kind(kind)
    d = float(spacing)
    delta = 2.0 * radius - d
    if delta <= 0.0:
        return 0.0
    force = _hertz_prefactor(material) * math.sqrt(radius) * delta**1.5  # eq. (5)
    vp = d**3 / math.sqrt(2.0) if z == 12 else d**3
    return 0.5 * z * force * d / (3.0 * vp)


def lattice_spacing_for_pressure(
    kind: str, p_T: float, radius: float, material: Material | None = None
) -> float:
    """The nearest-neighbour distance d [m] at which the static lattice's virial pressure
    (:func:`lattice_pressure`) equals ``p_T`` [Pa].

    Safeguarded Newton on log p(delta) in float64, then polished over the neighbouring float64
    values of d, so the result is the representable d whose pressure is closest to p_T. (The
    residual is then set by the resolution of d itself: |dp/p| <= 1.5 * ulp(d) / (2 delta), about
    1e-12 at 100 kPa and 6e-12 at 10 kPa for the paper's glass beads.)
    """
    material = material if material is not None else Material()
    z, _, _ = _lattice_kind(kind)
    p_T = float(p_T)
    if not (math.isfinite(p_T) and p_T >= 0.0):
        raise ValueError(f"lattice_spacing_for_pressure: p_T must be >= 0 and finite, got {p_T!r}")
    if not (radius > 0.0 and math.isfinite(radius)):
        raise ValueError(f"lattice_spacing_for_pressure: radius must be positive, got {radius!r}")
    if not (material.M > 0.0 and math.isfinite(material.M)):
        raise ValueError(f"lattice_spacing_for_pressure: G/(1-nu) must be positive, got {material}")
    two_r = 2.0 * radius
    if p_T == 0.0:
        return two_r
    # p(delta) = c * K sqrt(R) delta^1.5 / (2R - delta)^2 with c = 2 sqrt(2) (FCC) or 1 (SC).
    c = 2.0 * math.sqrt(2.0) if z == 12 else 1.0
    log_a = math.log(c * _hertz_prefactor(material) * math.sqrt(radius)) - math.log(p_T)

    def f(delta: float) -> float:
        return log_a + 1.5 * math.log(delta) - 2.0 * math.log(two_r - delta)

    lo, hi = 0.0, two_r  # f(lo+) = -inf, f(hi-) = +inf, f increasing
    # first guess: d ~ 2R in the denominator
    delta = math.exp((2.0 / 3.0) * (math.log(two_r**2) - log_a))
    if not 0.0 < delta < two_r:
        delta = 0.5 * two_r
    for _ in range(400):
        fv = f(delta)
        if fv == 0.0:
            break
        if fv < 0.0:
            lo = delta
        else:
            hi = delta
        step = fv / (1.5 / delta + 2.0 / (two_r - delta))
        new = delta - step
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        if new == delta or abs(new - delta) <= 4.0 * math.ulp(delta):
            delta = new
            break
        delta = new
    d = two_r - delta

    # polish: walk over neighbouring floats of d while the residual in the pressure decreases
    def resid(dd: float) -> float:
        return abs(lattice_pressure(kind, dd, radius, material) - p_T)

    best = resid(d)
    for direction in (math.inf, -math.inf):
        while True:
            cand = math.nextafter(d, direction)
            r = resid(cand)
            if r < best:
                d, best = cand, r
            else:
                break
    if not 0.0 < d < two_r:  # pragma: no cover - only for absurd inputs
        raise ValueError(f"lattice_spacing_for_pressure: no solution for p_T = {p_T} Pa")
    return d


def lattice_state_for_pressure(
    kind: str, cells: int, radius: float, p_T: float, material: Material | None = None
) -> State:
    """The static lattice whose virial pressure is ``p_T`` [Pa] (no dynamics needed: under isotropic
    stress a perfect lattice deforms affinely)."""
    material = material if material is not None else Material()
    d = lattice_spacing_for_pressure(kind, p_T, radius, material)
    return lattice(kind, cells, radius, spacing=d, material=material)


# --------------------------------------------------------------------------------------------------
# Random sequential addition
# --------------------------------------------------------------------------------------------------

# Saturation (jamming) solid fraction of monodisperse RSA in 3D (Torquato et al. 2006: 0.3841).
RSA_JAMMING_FRACTION = 0.3841

_BATCH = 1 << 16  # candidate positions drawn per rng call (fixed: part of the reproducible stream)


@njit(cache=True)
def _kill_subcells(p, s, side, ns, live, where, n_live):  # pragma: no cover - numba
    """Remove from the live list every subcell lying entirely within distance ``s`` of ``p``
    (periodic): no later centre can be placed there. Returns the new live count."""
    h = side / ns
    i0 = int(np.floor((p[0] - s) / h))
    i1 = int(np.floor((p[0] + s) / h))
    j0 = int(np.floor((p[1] - s) / h))
    j1 = int(np.floor((p[1] + s) / h))
    k0 = int(np.floor((p[2] - s) / h))
    k1 = int(np.floor((p[2] + s) / h))
    s2 = s * s
    for i in range(i0, i1 + 1):
        ax = max(abs(i * h - p[0]), abs((i + 1) * h - p[0]))
        if ax * ax >= s2:
            continue
        ci = i % ns
        for j in range(j0, j1 + 1):
            ay = max(abs(j * h - p[1]), abs((j + 1) * h - p[1]))
            if ax * ax + ay * ay >= s2:
                continue
            cj = j % ns
            for k in range(k0, k1 + 1):
                az = max(abs(k * h - p[2]), abs((k + 1) * h - p[2]))
                if ax * ax + ay * ay + az * az >= s2:
                    continue
                c = (ci * ns + cj) * ns + k % ns
                pos = where[c]
                if pos >= 0:  # swap-remove c from the live list
                    last = live[n_live - 1]
                    live[pos] = last
                    where[last] = pos
                    where[c] = -1
                    n_live -= 1
    return n_live


@njit(cache=True)
def _rsa_fill(
    x, radii, n_placed, cand, side, nc, head, nxt, ns, live, where, n_live, r_min
):  # pragma: no cover - numba
    """Try the candidates ``cand`` (rows of 4 uniforms in [0,1)) in order for particles n_placed,
    n_placed+1, ...: each picks a live subcell and a uniform point in it; a point that overlaps no
    placed sphere is accepted. Candidates are uniform over the live subcells, a superset of the
    available space, so accepted centres are uniform over the available space (exact RSA).
    Returns (n_placed, candidates used, n_live)."""
    n_target = radii.shape[0]
    inv_cell = nc / side
    h = side / ns
    p = np.empty(3)
    top = np.nextafter(side, 0.0)  # largest coordinate < side
    k = 0
    n_cand = cand.shape[0]
    while n_placed < n_target and k < n_cand and n_live > 0:
        c = live[min(int(cand[k, 0] * n_live), n_live - 1)]
        iz = c % ns
        iy = (c // ns) % ns
        ix = c // (ns * ns)
        px = min((ix + cand[k, 1]) * h, top)
        py = min((iy + cand[k, 2]) * h, top)
        pz = min((iz + cand[k, 3]) * h, top)
        k += 1
        ri = radii[n_placed]
        cx = min(int(px * inv_cell), nc - 1)
        cy = min(int(py * inv_cell), nc - 1)
        cz = min(int(pz * inv_cell), nc - 1)
        ok = True
        for ox in range(-1, 2):
            if not ok:
                break
            jx = (cx + ox) % nc
            for oy in range(-1, 2):
                if not ok:
                    break
                jy = (cy + oy) % nc
                for oz in range(-1, 2):
                    jz = (cz + oz) % nc
                    j = head[(jx * nc + jy) * nc + jz]
                    while j >= 0:
                        dx = px - x[j, 0]
                        dx -= side * np.rint(dx / side)
                        dy = py - x[j, 1]
                        dy -= side * np.rint(dy / side)
                        dz = pz - x[j, 2]
                        dz -= side * np.rint(dz / side)
                        s = ri + radii[j]
                        if dx * dx + dy * dy + dz * dz < s * s:
                            ok = False
                            break
                        j = nxt[j]
                    if not ok:
                        break
        if ok:
            x[n_placed, 0] = px
            x[n_placed, 1] = py
            x[n_placed, 2] = pz
            cc = (cx * nc + cy) * nc + cz
            nxt[n_placed] = head[cc]
            head[cc] = n_placed
            p[0] = px
            p[1] = py
            p[2] = pz
            n_live = _kill_subcells(p, ri + r_min, side, ns, live, where, n_live)
            n_placed += 1
    return n_placed, k, n_live


def spatial_order(state: State) -> np.ndarray:
    """Permutation that puts particles in Morton (Z-curve) order of cells of one largest diameter
    (``state.reordered(order)`` applies it): neighbours in space become neighbours in memory, so
    the pair loop stays in cache and most pairs stay inside one force block (5093 spheres: 7 %
    faster pair pass, measured)."""
    box = state.box
    nc = np.maximum(1, np.floor(box / (2.0 * float(state.radius.max())))).astype(np.int64)
    c = np.minimum((state.x / box * nc).astype(np.int64), nc - 1)
    key = np.zeros(c.shape[0], dtype=np.int64)
    for bit in range(20):  # 3 x 20 bits: up to 10^6 cells per axis
        for a in range(3):
            key |= ((c[:, a] >> bit) & 1) << (3 * bit + a)
    return np.argsort(key, kind="stable")


def _sphere_volume(r: np.ndarray | float) -> np.ndarray | float:
    return (4.0 / 3.0) * np.pi * np.asarray(r, dtype=np.float64) ** 3


def random_packing(
    radius: float,
    void_ratio: float,
    seed: int,
    n_particles: int | None = None,
    box_side: float | None = None,
    radius_spread: float = 0.0,
    material: Material | None = None,
    max_attempts: int | None = None,
    sizes: Sizes | None = None,
    mixture: Mixture | None = None,
) -> State:
    """Random sequential addition of non-overlapping spheres in a periodic cube (section 3.1).

    Give exactly one of

    - ``box_side`` [m]: spheres are added until the void ratio reaches ``void_ratio``: N is the count
      whose solid volume is closest to V/(1+e) (monodisperse: N = round(V/((1+e) v_p)); the paper's
      20 mm cube, R = 0.5 mm, e = 2.0 gives N = 5093);
    - ``n_particles``: the cube is sized so that V = V_solid (1+e) exactly.

    ``radius_spread`` s > 0 makes the packing polydisperse: radii uniform in R[1-s, 1+s], drawn from
    the seeded rng before any position (and e then refers to the actual solid volume); they are
    placed largest first. The State lists the spheres in spatial (Morton) order. Positions
    are drawn from ``numpy.random.default_rng(seed)``: the same arguments give bitwise the same
    State. The rng stream: radii (only if s > 0), then candidate positions in fixed batches.

    ``sizes`` (a :class:`thermodem.sizes.Sizes`, instead of ``radius_spread``; ``radius`` is then
    unused) draws the radii from a size distribution by stratified sampling: N radii with
    ``n_particles``, or N = round(V / ((1 + e) E[v])) with ``box_side`` (e then refers to the
    actual solid volume). Largest first, RSA reaches e = 2.0 for widths R_max/R_min up to at
    least 10 (docs/theory.md, measured at N = 5000).

    ``mixture`` (a :class:`thermodem.species.Mixture`, with ``n_particles``, instead of ``sizes``)
    makes a sample of several materials: each species' count by its number fraction, its radii
    from its own distribution (the rng stream: species after species), all placed largest first
    (ties in species order); the State carries each particle's species and the species'
    materials (``material`` is then unused).

    Candidates are drawn only in subcells (edge ~R_min/2) not yet entirely excluded by a single
    placed sphere, which keeps the acceptance rate up near saturation without biasing the RSA
    statistics. RSA saturates near solid fraction 0.384 (e ~ 1.60): monodisperse targets beyond
    that raise at once, and a run that needs more than ``max_attempts`` candidates (default
    max(10^7, 2000 N); e ~ 1.66 is about the densest reached with it at N ~ 5000) raises
    ValueError instead of hanging.
    """
    if not (radius > 0.0 and math.isfinite(radius)):
        raise ValueError(f"random_packing: radius must be positive and finite, got {radius!r}")
    if not (void_ratio > 0.0 and math.isfinite(void_ratio)):
        raise ValueError(f"random_packing: void_ratio must be positive, got {void_ratio!r}")
    if not 0.0 <= radius_spread < 1.0:
        raise ValueError(f"random_packing: radius_spread must be in [0, 1), got {radius_spread!r}")
    if (n_particles is None) == (box_side is None):
        raise ValueError("random_packing: give exactly one of n_particles and box_side")
    if sizes is not None and radius_spread != 0.0:
        raise ValueError("random_packing: give radius_spread or sizes, not both")
    if mixture is not None and (sizes is not None or radius_spread != 0.0 or n_particles is None):
        raise ValueError("random_packing: a mixture needs n_particles, without sizes or spread")
    labels = None
    material = material if material is not None else Material()
    rng = np.random.default_rng(seed)
    phi = 1.0 / (1.0 + void_ratio)
    poly = radius_spread > 0.0 or (sizes is not None and sizes.r_min < sizes.r_max)
    lo_r, hi_r = radius * (1.0 - radius_spread), radius * (1.0 + radius_spread)

    if n_particles is not None:
        if int(n_particles) != n_particles or n_particles < 1:
            raise ValueError(f"random_packing: n_particles must be >= 1, got {n_particles!r}")
        n = int(n_particles)
        if mixture is not None:
            radii, labels = mixture.sample(rng, n)
            poly = bool(radii.min() < radii.max())
        elif sizes is not None:
            radii = sizes.sample(rng, n)
        else:
            radii = rng.uniform(lo_r, hi_r, size=n) if poly else np.full(n, float(radius))
        mono = not poly and sizes is None and mixture is None
        v_solid = n * _sphere_volume(radius) if mono else float(np.sum(_sphere_volume(radii)))
        side = (v_solid * (1.0 + void_ratio)) ** (1.0 / 3.0)
    else:
        side = float(box_side)
        if not (side > 0.0 and math.isfinite(side)):
            raise ValueError(f"random_packing: box_side must be positive, got {box_side!r}")
        target = side**3 * phi  # solid volume to reach
        if sizes is not None:
            n = round(float(target / sizes.mean_volume()))
            radii = sizes.sample(rng, n)
        elif not poly:
            n = round(float(target / _sphere_volume(radius)))
            radii = np.full(n, float(radius))
        else:
            chunks: list[np.ndarray] = []
            total = 0.0
            chunk = max(16, int(target / _sphere_volume(radius)) // 4)
            while total < target:
                r = rng.uniform(lo_r, hi_r, size=chunk)
                chunks.append(r)
                total += float(np.sum(_sphere_volume(r)))
            allr = np.concatenate(chunks)
            cum = np.cumsum(_sphere_volume(allr))
            k = int(np.searchsorted(cum, target))  # cum[k-1] < target <= cum[k]
            if k > 0 and target - cum[k - 1] <= cum[k] - target:
                k -= 1
            n = k + 1
            radii = allr[:n].copy()
        if n < 1:
            raise ValueError(
                f"random_packing: a {side} m cube at e = {void_ratio} holds no sphere of R = {radius}"
            )

    if labels is not None and poly:  # largest first, ties in species order
        first = np.lexsort((labels, -radii))
        radii, labels = radii[first].copy(), labels[first].copy()
    elif poly:  # largest first: the usual polydisperse RSA order (a big sphere late rarely fits)
        radii = np.sort(radii)[::-1].copy()
    rmax = float(np.max(radii))
    if side < 4.0 * rmax:
        raise ValueError(
            f"random_packing: box side {side:.6g} m is smaller than 2 diameters (4 R_max = "
            f"{4 * rmax:.6g} m); minimum image needs a larger box (more particles)"
        )
    phi_actual = float(np.sum(_sphere_volume(radii))) / side**3
    if not poly and phi_actual > RSA_JAMMING_FRACTION:
        raise ValueError(
            f"random_packing: void ratio {void_ratio} (solid fraction {phi_actual:.4f}) is beyond "
            f"the random sequential addition limit (solid fraction {RSA_JAMMING_FRACTION}, e = "
            f"{1 / RSA_JAMMING_FRACTION - 1:.3f}); start looser and compress"
        )
    budget = int(max_attempts) if max_attempts is not None else max(10_000_000, 2000 * n)

    nc = max(1, int(side / (2.0 * rmax)))  # cell edge >= 2 R_max: overlaps only in adjacent cells
    head = np.full(nc**3, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    r_min = float(np.min(radii))
    # exclusion subcells of edge ~ R_min/2 (at most 128 per side): a subcell entirely inside some
    # sphere's exclusion zone (distance < R_j + R_min) is never sampled again
    ns = int(min(128, max(1, side / (0.5 * r_min))))
    live = np.arange(ns**3, dtype=np.int64)
    where = np.arange(ns**3, dtype=np.int64)
    n_live = ns**3
    x = np.zeros((n, 3))
    placed, used = 0, 0
    while placed < n:
        if used >= budget or n_live == 0:
            solid = float(np.sum(_sphere_volume(radii[:placed]))) / side**3
            why = "no free space left" if n_live == 0 else f"after {used} random attempts"
            raise ValueError(
                f"random_packing: placed only {placed} of {n} spheres, {why} (solid fraction "
                f"{solid:.4f} of target {phi_actual:.4f}): void ratio {void_ratio} is too dense for "
                f"random sequential addition, which saturates near solid fraction "
                f"{RSA_JAMMING_FRACTION} (e ~ 1.60); start looser (e >= ~1.65) and compress"
            )
        cand = rng.random((min(_BATCH, budget - used), 4))
        placed, k, n_live = _rsa_fill(
            x, radii, placed, cand, side, nc, head, nxt, ns, live, where, n_live, r_min
        )
        used += int(k)

    mats = None
    if mixture is not None:
        mats = tuple(
            Material(G=z.G, nu=z.nu, density=z.density, alpha=z.alpha) for z in mixture.species
        )
    st = State(
        x=x, radius0=radii, box=np.full(3, side), material=material, species=labels,
        materials=mats,
    )  # fmt: skip
    return st.reordered(spatial_order(st))
