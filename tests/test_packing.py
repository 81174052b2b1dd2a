"""Lattices, the exact lattice spacing for p_T, and random sequential addition (paper section 3.1)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from thermodem.dem.state import Material, State
from thermodem.packing import (
    lattice,
    lattice_pressure,
    lattice_spacing_for_pressure,
    lattice_state_for_pressure,
    random_packing,
)

R = 0.5e-3  # Table 1
ALPHA = 9.0e-6  # Table 1
MAT = Material()


def pair_table(state: State) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All pairs i < j: (i, j, minimum-image distance). Brute force, small N only."""
    i, j = np.triu_indices(state.n, k=1)
    dx = state.x[j] - state.x[i]
    dx -= state.box * np.rint(dx / state.box)
    return i, j, np.sqrt(np.sum(dx * dx, axis=1))


def virial_pressure(state: State) -> float:
    """Love-Weber p = (1/(3V)) sum_c F_c |l_c| with F = 4/3 E* sqrt(R*) delta^1.5 (= eq. 5 for like
    spheres), computed pair by pair from the State's positions and current radii."""
    i, j, dist = pair_table(state)
    ri, rj = state.radius[i], state.radius[j]
    delta = ri + rj - dist
    c = delta > 0.0
    r_star = ri[c] * rj[c] / (ri[c] + rj[c])
    f = (4.0 / 3.0) * state.material.M * np.sqrt(r_star) * delta[c] ** 1.5
    return float(np.sum(f * dist[c]) / (3.0 * state.volume))


def formula_pressure(kind: str, d: float, radius: float, mat: Material) -> float:
    """The brief's formula, written out independently: p = (Z/2) F(delta) d / (3 V_p)."""
    z, vp = (12, d**3 / math.sqrt(2.0)) if kind == "fcc" else (6, d**3)
    f = (2.0 * math.sqrt(2.0) / 3.0) * mat.G / (1.0 - mat.nu) * math.sqrt(radius)
    f *= (2.0 * radius - d) ** 1.5
    return (z / 2) * f * d / (3.0 * vp)


# ---------------------------------------------------------------------------------------- lattices


@pytest.mark.parametrize(
    ("kind", "per_cell", "z", "e_touch"),
    [("fcc", 4, 12, 0.3505), ("sc", 1, 6, 0.9099)],  # e_T of Table 1
)
def test_lattice_geometry(kind: str, per_cell: int, z: int, e_touch: float) -> None:
    s = lattice(kind, 3, R)
    assert s.n == per_cell * 27
    a = 2 * R * (math.sqrt(2.0) if kind == "fcc" else 1.0)
    np.testing.assert_allclose(s.box, 3 * a, rtol=1e-15)
    assert np.all((s.x >= 0) & (s.x < s.box))
    assert round(s.void_ratio(), 4) == e_touch
    _, _, dist = pair_table(s)
    assert dist.min() == pytest.approx(2 * R, rel=1e-12)  # just touching, no overlap
    # slightly compressed: each particle has Z neighbours in contact
    s2 = lattice(kind, 4, R, spacing=2 * R * (1 - 1e-4))
    i, j, dist = pair_table(s2)
    c = dist < 2 * R
    counts = np.bincount(np.concatenate([i[c], j[c]]), minlength=s2.n)
    assert np.all(counts == z)
    assert 2 * c.sum() / s2.n == z


def test_lattice_rejects_small_or_unknown() -> None:
    with pytest.raises(ValueError, match="cells"):
        lattice("fcc", 2, R)
    with pytest.raises(ValueError, match="kind"):
        lattice("bcc", 3, R)
    with pytest.raises(ValueError, match="spacing"):
        lattice("sc", 3, R, spacing=-1.0)


@pytest.mark.parametrize("kind", ["fcc", "sc"])
@pytest.mark.parametrize("p_kpa", [10.0, 100.0, 1000.0])
def test_spacing_reproduces_p_T(kind: str, p_kpa: float) -> None:
    p_t = p_kpa * 1e3
    d = lattice_spacing_for_pressure(kind, p_t, R, MAT)
    delta = 2 * R - d
    err = abs(formula_pressure(kind, d, R, MAT) / p_t - 1.0)
    # best achievable: half an ulp of d, amplified 1.5x through delta^1.5, plus rounding
    bound = 1.5 * 0.5 * math.ulp(d) / delta + 1e-14
    assert err <= bound
    if p_kpa >= 100.0:
        assert err < 1e-12
    # machine precision: no neighbouring float of d does better
    for nb in (math.nextafter(d, 0.0), math.nextafter(d, 1.0)):
        assert abs(lattice_pressure(kind, nb, R, MAT) - p_t) >= abs(
            lattice_pressure(kind, d, R, MAT) - p_t
        )
    # the State carries it: brute-force virial of the built lattice
    s = lattice_state_for_pressure(kind, 3, R, p_t, MAT)
    assert virial_pressure(s) == pytest.approx(p_t, rel=1e-9)


# Heated lattices at the same spacing (NOTES.md: LAMMPS and YADE; Table 3 prints 221.4 / 952.4 /
# 156.7). Exact values (50-digit mpmath): 221.366989918, 952.402119288, 156.741499090 kPa.
@pytest.mark.parametrize(
    ("kind", "d_t", "exact_kpa", "peers_kpa"),
    [
        ("fcc", 10.0, 221.366989918, 221.367),
        ("fcc", 50.0, 952.402119288, 952.402),
        ("sc", 10.0, 156.741499090, 156.742),
    ],
)
def test_heated_lattice_virial(kind: str, d_t: float, exact_kpa: float, peers_kpa: float) -> None:
    s = lattice_state_for_pressure(kind, 3, R, 100e3, MAT)
    s.radius = s.radius0 * (1.0 + ALPHA * d_t)  # eq. (7), centres fixed
    p_kpa = virial_pressure(s) / 1e3
    assert p_kpa == pytest.approx(exact_kpa, rel=1e-9)
    d = lattice_spacing_for_pressure(kind, 100e3, R, MAT)
    closed = lattice_pressure(kind, d, R * (1 + ALPHA * d_t), MAT) / 1e3
    assert closed == pytest.approx(exact_kpa, rel=1e-11)
    if kind == "fcc":
        assert round(p_kpa, 3) == peers_kpa
    else:
        # 156.7414991 lies 1e-6 kPa (6e-9 relative) below the rounding boundary of the peers'
        # printed 156.742: agreement to the printed digits up to that sliver.
        assert abs(p_kpa - peers_kpa) <= 0.0005 + 2e-6


@pytest.mark.parametrize("p_kpa", [0.01, 10.0, 1000.0, 1e5])
@pytest.mark.parametrize("g", [10e6, 29e9, 1e12])
def test_spacing_extremes(p_kpa: float, g: float) -> None:
    mat = Material(G=g)
    for kind in ("fcc", "sc"):
        d = lattice_spacing_for_pressure(kind, p_kpa * 1e3, R, mat)
        assert 0.0 < d < 2 * R and math.isfinite(d)
        delta = 2 * R - d
        err = abs(lattice_pressure(kind, d, R, mat) / (p_kpa * 1e3) - 1.0)
        assert err <= 1.5 * 0.5 * math.ulp(d) / delta + 1e-13
    assert lattice_spacing_for_pressure("fcc", 0.0, R, mat) == 2 * R
    with pytest.raises(ValueError):
        lattice_spacing_for_pressure("fcc", -1.0, R, mat)


# ----------------------------------------------------------------------------------- random (RSA)


def test_rsa_paper_count_and_speed() -> None:
    random_packing(R, 2.0, seed=0, n_particles=50)  # compile / load the numba cache
    t0 = time.perf_counter()
    s = random_packing(R, 2.0, seed=1, box_side=0.020)
    wall = time.perf_counter() - t0
    assert s.n == 5093  # section 3.1
    v_p = 4.0 / 3.0 * math.pi * R**3
    assert s.n == round(0.020**3 / (3.0 * v_p))
    assert s.void_ratio() == pytest.approx(0.020**3 / (s.n * v_p) - 1.0, rel=1e-13)
    assert abs(s.void_ratio() - 2.0) < 1e-3
    np.testing.assert_array_equal(s.box, 0.020)
    assert wall < 1.0, wall


def test_rsa_n_particles_exact_e_and_no_overlap() -> None:
    s = random_packing(R, 2.0, seed=7, n_particles=400)
    assert s.n == 400
    assert s.void_ratio() == pytest.approx(2.0, rel=1e-12)
    assert np.all((s.x >= 0) & (s.x < s.box))
    i, j, dist = pair_table(s)
    assert np.all(dist >= s.radius[i] + s.radius[j])
    np.testing.assert_array_equal(s.v, 0.0)


def test_rsa_near_saturation_still_no_overlap() -> None:
    s = random_packing(R, 1.75, seed=3, n_particles=300)
    assert s.void_ratio() == pytest.approx(1.75, rel=1e-12)
    i, j, dist = pair_table(s)
    assert np.all(dist >= s.radius[i] + s.radius[j])


def test_rsa_reproducible() -> None:
    a = random_packing(R, 2.0, seed=11, n_particles=300)
    b = random_packing(R, 2.0, seed=11, n_particles=300)
    c = random_packing(R, 2.0, seed=12, n_particles=300)
    assert a.x.tobytes() == b.x.tobytes()
    assert a.radius0.tobytes() == b.radius0.tobytes()
    assert a.box.tobytes() == b.box.tobytes()
    assert not np.array_equal(a.x, c.x)


def test_rsa_polydisperse() -> None:
    s = random_packing(R, 2.0, seed=5, n_particles=300, radius_spread=0.2)
    assert np.all((s.radius0 >= 0.8 * R) & (s.radius0 <= 1.2 * R))
    assert s.radius0.std() > 0.05 * R  # actually spread (uniform: std = 0.2 R / sqrt(3))
    assert s.void_ratio() == pytest.approx(2.0, rel=1e-12)  # from the actual solid volume
    i, j, dist = pair_table(s)
    assert np.all(dist >= s.radius[i] + s.radius[j])
    s2 = random_packing(R, 2.0, seed=5, n_particles=300, radius_spread=0.2)
    assert s.x.tobytes() == s2.x.tobytes() and s.radius0.tobytes() == s2.radius0.tobytes()
    # box_side form: the count whose solid volume is closest to V/(1+e)
    side = 8e-3
    t = random_packing(R, 2.0, seed=5, box_side=side, radius_spread=0.2)
    v = 4.0 / 3.0 * math.pi * t.radius0**3
    target = side**3 / 3.0
    assert abs(v.sum() - target) <= 0.5 * max(v.max(), 1e-300)
    assert abs(t.void_ratio() - 2.0) < 0.02


def test_rsa_unreachable_void_ratio() -> None:
    with pytest.raises(ValueError, match="random sequential addition"):
        random_packing(R, 1.5, seed=1, n_particles=200)  # beyond saturation: refused at once
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="too dense"):
        random_packing(R, 1.62, seed=1, n_particles=200, max_attempts=200_000)
    assert time.perf_counter() - t0 < 5.0


def test_rsa_argument_errors() -> None:
    with pytest.raises(ValueError, match="exactly one"):
        random_packing(R, 2.0, seed=1)
    with pytest.raises(ValueError, match="exactly one"):
        random_packing(R, 2.0, seed=1, n_particles=10, box_side=0.01)
    with pytest.raises(ValueError, match="radius_spread"):
        random_packing(R, 2.0, seed=1, n_particles=10, radius_spread=1.0)
    with pytest.raises(ValueError, match="minimum image"):
        random_packing(R, 2.0, seed=1, n_particles=2)
