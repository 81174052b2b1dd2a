"""The DEM engine against Hertz theory, conservation laws and symmetry (issue 3's checks)."""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path

import numpy as np
import pytest

from thermodem import packing
from thermodem.dem.cell import minimum_image_array
from thermodem.dem.engine import Damping, Engine, EngineError
from thermodem.dem.state import Material, State

R = 0.5e-3
MAT = Material()


def two_spheres(gap: float, v: float = 0.0, box: float = 10e-3) -> State:
    x = np.array([[4e-3, 5e-3, 5e-3], [4e-3 + 2 * R + gap, 5e-3, 5e-3]])
    st = State(x=x, radius0=np.full(2, R), box=np.full(3, box))
    st.v[0, 0] = v / 2
    st.v[1, 0] = -v / 2
    return st


def eq5(delta: float) -> float:
    """eq. (5): F = 2*sqrt(2)/3 * G/(1-nu) * R^(1/2) * delta^(3/2), identical spheres."""
    return 2 * math.sqrt(2) / 3 * MAT.G / (1 - MAT.nu) * math.sqrt(R) * delta**1.5


@pytest.mark.parametrize("delta_over_R", [1e-6, 1e-4, 2e-3, 1e-2])
def test_force_overlap_equals_eq5(delta_over_R):
    st = two_spheres(-delta_over_R * R)
    eng = Engine(st, mu=0.0, damping=Damping("none", 0.0))
    # force on particle 0 points away from particle 1 (-x)
    f = -eng.F[0, 0]
    exact = eq5(delta_over_R * R)
    assert f == pytest.approx(exact, rel=1e-12)
    assert eng.F[1, 0] == pytest.approx(exact, rel=1e-12)
    assert eng.measure()["n_contacts"] == 1


def test_head_on_duration_and_restitution():
    """Hertz impact: t_c = (2 delta_max / v0) * (2/5) B(2/5, 1/2), restitution exactly 1."""
    v0 = 0.05
    st = two_spheres(1e-9, v=v0)
    eng = Engine(st, mu=0.0, damping=Damping("none", 0.0))
    m_star = st.mass[0] / 2
    K = 4 / 3 * MAT.M * math.sqrt(R / 2)
    dmax = (5 * m_star * v0**2 / (4 * K)) ** 0.4
    integral = 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)
    tc = 2 * dmax / v0 * integral
    eng.dt = tc / 4000
    t_in = t_out = None
    for _ in range(20000):
        eng.run(1)
        touching = eng.measure()["n_contacts"] == 1
        if touching and t_in is None:
            t_in = st.time
        if t_in is not None and not touching:
            t_out = st.time
            break
    assert t_out is not None
    assert (t_out - t_in) == pytest.approx(tc, rel=5e-3)
    v_sep = st.v[1, 0] - st.v[0, 0]  # was -v0 on approach
    assert v_sep == pytest.approx(v0, rel=1e-6)  # rebounded: e = 1


def _hertz_dashpot_restitution(zeta: float, h: float = 1e-4) -> float:
    """Restitution of y'' = -y^(3/2) - 2 zeta sqrt(3/2) y^(1/4) y', y(0) = 0, y'(0) = 1: a Hertz
    contact with the engine's dashpot 2 zeta sqrt(m* k_n), k_n = dF/d(delta) = (3/2) K delta^(1/2),
    in units delta = A y, A^(5/2) = m* v0^2 / K, t = (A / v0) tau (RK4, step h)."""
    c = 2.0 * zeta * math.sqrt(1.5)

    def acc(y, u):
        yp = max(y, 0.0)
        return -(yp**1.5) - c * yp**0.25 * u

    y, u = 0.0, 1.0
    while True:
        k1y, k1u = u, acc(y, u)
        k2y, k2u = u + 0.5 * h * k1u, acc(y + 0.5 * h * k1y, u + 0.5 * h * k1u)
        k3y, k3u = u + 0.5 * h * k2u, acc(y + 0.5 * h * k2y, u + 0.5 * h * k2u)
        k4y, k4u = u + h * k3u, acc(y + h * k3y, u + h * k3u)
        y1 = y + h / 6 * (k1y + 2 * k2y + 2 * k3y + k4y)
        u1 = u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u)
        if y1 <= 0.0 < y:  # separation: interpolate the exit velocity
            return -(u + (u1 - u) * y / (y - y1))
        y, u = y1, u1


@pytest.mark.parametrize("zeta", [0.1, 0.3])
def test_normal_dashpot_restitution_is_hertz_tsuji_and_speed_independent(zeta):
    """Normal dashpot 2 zeta sqrt(m* k_n(delta)): the restitution of a head-on impact equals the
    dimensionless Hertz-dashpot equation's (independent of the impact speed) to 2e-4 (measured 6e-6 and 3e-5)."""
    e_ref = _hertz_dashpot_restitution(zeta)
    assert 0.0 < e_ref < 1.0
    for v0 in (0.01, 0.2):
        st = two_spheres(1e-12, v=v0)
        eng = Engine(st, mu=0.0, damping=Damping("none", 0.0, contact_normal=zeta))
        m_star = st.mass[0] / 2
        K = 4 / 3 * MAT.M * math.sqrt(R / 2)
        A = (m_star * v0**2 / K) ** 0.4
        eng.dt = (A / v0) * 3.0 / 4000  # the dimensionless contact lasts ~3
        touched = False
        for _ in range(40000):
            eng.run(1)
            d = abs(st.x[1, 0] - st.x[0, 0])
            touched = touched or d < 2 * R
            if touched and d > 2 * R:
                break
        assert touched and d > 2 * R
        e = (st.v[1, 0] - st.v[0, 0]) / v0
        assert e == pytest.approx(e_ref, abs=2e-4), (v0, e, e_ref)


def test_sliding_contact_coulomb_cap_and_stick():
    """Fixed overlap, imposed tangential velocity: F_t = k_t v_t t until it reaches mu F_n."""
    delta = 1e-3 * R
    st = two_spheres(-delta)
    mu = 0.3
    eng = Engine(st, mu=mu, damping=Damping("none", 0.0))
    st.v[:] = 0.0
    st.v[1, 1] = 1e-3  # j slides in +y relative to i
    dt = 1e-7
    kt = 8 * MAT.G_star * math.sqrt(R / 2 * delta)
    fn = eq5(delta)
    for n in range(1, 4001):
        eng._forces(dt, 0.0, 0.0, False)  # forces at fixed positions, history by dt
        k = int(np.flatnonzero(np.any(eng.pf != 0, axis=1))[0])
        ft = eng.ft[k, 1]  # friction on i, dragged along +y by j
        stick = kt * 1e-3 * dt * n
        if stick < mu * fn:
            assert ft == pytest.approx(stick, rel=1e-9)
        else:
            assert ft == pytest.approx(mu * fn, rel=1e-12)
    assert stick > mu * fn  # the test reached the slip regime


def test_tangential_dashpot_adds_its_viscous_force_to_the_stored_spring():
    """Fixed overlap, steady sliding velocity, no slip: the force on i along the slide is the
    stored spring k_t v_t t plus the dashpot 2 zeta_t sqrt(m* k_t) v_t, and the dashpot force is
    not stored (the history holds the spring alone)."""
    delta = 1e-3 * R
    st = two_spheres(-delta)
    eng = Engine(st, mu=10.0, damping=Damping("none", 0.0))
    st.v[:] = 0.0
    vt = 1e-3
    st.v[1, 1] = vt
    dt, zeta = 1e-7, 0.2
    kt = 8 * MAT.G_star * math.sqrt(R / 2 * delta)
    ct = 2 * zeta * math.sqrt(st.mass[0] / 2 * kt)
    for n in range(1, 51):
        eng._forces(dt, 0.0, zeta, False)
        k = int(np.flatnonzero(np.any(eng.pf != 0, axis=1))[0])
        assert eng.ft[k, 1] == pytest.approx(kt * vt * dt * n, rel=1e-9)
        assert eng.pf[k, 1] == pytest.approx(kt * vt * dt * n + ct * vt, rel=1e-9)
        assert eng.pf[k, 0] == pytest.approx(-eq5(delta), rel=1e-12)  # normal: undamped


def _oblique_collision(v0: float, steps_per_contact: int = 2000):
    """Two touching spheres, relative velocity v0 at 45 degrees to the line of centres,
    mu = 0.3 (the contact starts sliding, then sticks), time step t_c(v0)/steps_per_contact.
    Returns the relative velocity and the two spins after separation, divided by v0."""
    st = two_spheres(0.0)  # exactly touching: the first step closes by v dt, as the scaling
    vn = vt = v0 / math.sqrt(2.0)
    st.v[0] = [vn / 2, -vt / 2, 0.0]
    st.v[1] = [-vn / 2, vt / 2, 0.0]
    eng = Engine(st, mu=0.3, damping=Damping("none", 0.0))
    m_star = st.mass[0] / 2
    K = 4 / 3 * MAT.M * math.sqrt(R / 2)
    dmax = (5 * m_star * vn**2 / (4 * K)) ** 0.4
    eng.dt = 2 * dmax / vn / steps_per_contact  # ~ t_c, which scales as v0^(-1/5)
    touched = False
    for _ in range(4 * steps_per_contact):
        eng.run(1)
        touching = eng.measure()["n_contacts"] == 1
        touched |= touching
        if touched and not touching:
            break
    assert touched and not touching
    return (st.v[1] - st.v[0]) / v0, st.omega.copy() / v0


def test_oblique_frictional_collision_is_self_similar_in_impact_speed():
    """Hertz-Mindlin with Coulomb friction has no velocity scale of its own: overlap ~ v^(4/5),
    duration ~ v^(-1/5), and k_t v_t dt grows as F_n does, so a binary collision's outcome
    divided by the impact speed is the same at any speed, up to the turn of the contact normal
    during the impact, a finite-size effect of order delta/R ~ v^(4/5). This is what lets the
    approach's dilute gas be run faster (compression.gas_speedup_max): its collisions are
    binary, and the speed-up keeps delta/R* below 3e-3."""
    speeds = (1e-3, 1e-2, 1e-1)
    outs = [_oblique_collision(v) for v in speeds]
    d = [
        max(np.abs(b[0] - a[0]).max(), np.abs(b[1] - a[1]).max() * R)
        for a, b in itertools.pairwise(outs)
    ]
    assert d[0] < 1e-4  # 1 and 10 mm/s: the same outcome to 1e-4 of the impact speed
    assert d[1] / d[0] == pytest.approx(10**0.8, rel=0.1)  # and the rest vanishes as v^(4/5)
    out, spin = outs[0]
    # not a trivial collision: the normal velocity reversed (no loss: e_n = 1), friction took
    # tangential velocity into spin, both spheres the same way
    assert out[0] == pytest.approx(1 / math.sqrt(2), rel=1e-3)
    assert 0.1 < out[1] < 0.95 / math.sqrt(2)
    assert spin[0, 2] == pytest.approx(spin[1, 2], rel=1e-12) and abs(spin[0, 2]) * R > 0.1


@pytest.mark.parametrize("kind,z", [("fcc", 12), ("sc", 6)])
def test_static_lattice_virial(kind, z):
    """Love-Weber virial of a compressed lattice = (Z/2) F(delta) d / (3 V_p), exactly."""
    d = 2 * R * (1 - 1e-3)
    st = packing.lattice(kind, 3, R, spacing=d)
    eng = Engine(st, mu=0.0)
    m = eng.measure()
    vp = d**3 / math.sqrt(2) if kind == "fcc" else d**3
    exact = (z / 2) * eq5(2 * R - d) * d / (3 * vp)
    assert m["p"] == pytest.approx(exact, rel=1e-9)
    assert m["Z"] == z
    np.testing.assert_allclose(np.diag(m["sigma"]), exact, rtol=1e-9)


def test_kinetic_energy_split_by_load_and_motion():
    """measure() splits the kinetic energy of loaded particles (two or more contacts) into
    translation (m v^2 / 2) and rotation (I w^2 / 2, I = 2 m R^2 / 5); a rattler is excluded."""
    d = 2 * R * (1 - 1e-3)
    st = packing.lattice("sc", 3, R, spacing=d)
    st.x[0, 0] += 0.4 * R  # particle 0 now touches one neighbour only: a rattler by our count
    rng = np.random.default_rng(5)
    st.v[:] = rng.normal(size=st.v.shape) * 1e-3
    st.omega[:] = rng.normal(size=st.omega.shape) * 1.0
    eng = Engine(st, mu=0.1)
    m = eng.measure()
    nc = m["contacts_per_particle"]
    assert nc[0] == 1 and np.all(nc[1:] >= 2)
    mass = st.mass
    inertia = 0.4 * mass * st.radius**2
    kt = 0.5 * mass * np.sum(st.v**2, axis=1)
    kr = 0.5 * inertia * np.sum(st.omega**2, axis=1)
    assert m["kinetic_energy_loaded_translational"] == pytest.approx(kt[1:].sum(), rel=1e-12)
    assert m["kinetic_energy_loaded_rotational"] == pytest.approx(kr[1:].sum(), rel=1e-12)
    assert m["kinetic_energy"] == pytest.approx(kt.sum() + kr.sum(), rel=1e-12)


def test_translation_and_relabelling_invariance(dense_frictionless):
    _, res = dense_frictionless
    st = res.state
    p0 = Engine(st.copy(), mu=0.0).measure()["p"]
    moved = st.copy()
    moved.x = (moved.x + np.array([0.37, 0.61, 0.93]) * moved.box) % moved.box
    p1 = Engine(moved, mu=0.0).measure()["p"]
    perm = np.random.default_rng(0).permutation(st.n)
    rel = State(
        x=st.x[perm], radius0=st.radius0[perm], box=st.box.copy(), density_scale=st.density_scale
    )
    p2 = Engine(rel, mu=0.0).measure()["p"]
    assert p1 == pytest.approx(p0, rel=1e-12)
    assert p2 == pytest.approx(p0, rel=1e-12)


def test_energy_conservation_frictionless(dense_frictionless):
    """No damping, fixed cell: total energy drift < 1e-6 relative over 20 000 steps."""
    _, res = dense_frictionless
    st = res.state.copy()
    rng = np.random.default_rng(1)
    eng = Engine(st, mu=0.0, damping=Damping("none", 0.0), dt_factor=0.05)
    e_el = eng.measure()["elastic_energy"]
    st.v[:] = rng.normal(size=st.v.shape) * math.sqrt(1e-4 * e_el / (0.5 * st.mass.sum()))
    eng.evaluate()
    m0 = eng.measure()
    e0 = m0["kinetic_energy"] + m0["elastic_energy"]
    eng.run(20000)
    m1 = eng.measure()
    e1 = m1["kinetic_energy"] + m1["elastic_energy"]
    assert m1["kinetic_energy"] > 0.2 * m0["kinetic_energy"]  # it really moves
    assert m1["n_contacts"] > 3 * st.n  # and stays a jammed, dense packing
    assert abs(e1 - e0) / e0 < 1e-6


@pytest.mark.parametrize("block_pairs", [None, 32])
def test_one_and_two_threads_bitwise(dense_frictional, monkeypatch, block_pairs):
    """Same bits on 1 and 2 threads, with the list as one block and cut into 16 blocks (so the
    cross-block slots carry part of the forces)."""
    import numba

    from thermodem.dem import neighbors

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 threads")
    if block_pairs is not None:
        monkeypatch.setattr(neighbors, "BLOCK_PAIRS", block_pairs)
    _, stages = dense_frictional
    res = stages[-1][1]
    out = []
    for threads in (1, 2):
        st = res.state.copy()
        st.v[:] = np.random.default_rng(5).normal(scale=1e-6, size=st.v.shape)
        eng = Engine(st, res.history, mu=0.35, damping=Damping("viscous", 0.1), threads=threads)
        eng.run(10000)
        out.append((st.x.copy(), st.v.copy(), eng.measure()["sigma"]))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert eng.nblock == (1 if block_pairs is None else 16)
    assert (eng.bs[-1] > 0) == (block_pairs is not None)
    for a, b in zip(out[0], out[1], strict=True):
        assert np.array_equal(a, b)


def test_blocks_change_only_the_summation_order(dense_frictional, monkeypatch):
    """Forces and torques with the pairs cut into 16 blocks equal those of one block to
    rounding, and Newton's third law holds through the cross-block slots: the net force on the
    packing sums to zero."""
    from thermodem.dem import neighbors

    _, stages = dense_frictional
    res = stages[-1][1]
    one = Engine(res.state.copy(), res.history, mu=0.35)
    monkeypatch.setattr(neighbors, "BLOCK_PAIRS", 32)
    many = Engine(res.state.copy(), res.history, mu=0.35)
    assert one.nblock == 1 and many.nblock == 16 and many.bs[-1] > 0.1 * res.state.n
    scale = np.abs(one.pf).max()  # contact forces: the net forces are their small residuals
    tscale = scale * float(res.state.radius.max())
    assert np.abs(many.F - one.F).max() < 1e-13 * scale
    assert np.abs(many.T - one.T).max() < 1e-13 * tscale
    assert np.abs(many.F.sum(axis=0)).max() < 1e-13 * scale * res.state.n
    # the per-pair forces do not depend on the blocks (each block orders its pairs itself)
    assert np.array_equal(many._csr(many.pf), one._csr(one.pf))


def test_unstable_time_step_is_detected(dense_frictionless):
    _, res = dense_frictionless
    st = res.state.copy()
    eng = Engine(st, mu=0.0, damping=Damping("none", 0.0))
    eng.dt *= 40.0  # far beyond the critical step
    st.v[:] = np.random.default_rng(2).normal(scale=1e-2, size=st.v.shape)
    with pytest.raises(EngineError, match="timestep_factor"):
        eng.run(2000)


def test_frictionless_kernel_has_no_history(dense_frictionless):
    _, res = dense_frictionless
    st = res.state.copy()
    st.omega[:] = np.random.default_rng(0).normal(size=st.omega.shape)
    omega0 = st.omega.copy()
    eng = Engine(st, mu=0.0)
    eng.run(100)
    assert not np.any(eng.ft)
    assert np.array_equal(st.omega, omega0)  # no torques at mu = 0
    assert len(eng.history()) == 0


def test_state_wraps_into_the_half_open_cell():
    """(-tiny) % L rounds to L in floating point: the State must still hold x in [0, L)."""
    st = State(x=np.array([[-1e-20, 0.5, 1.0], [0.3, -0.25, 2.5]]), radius0=np.full(2, 0.1),
               box=np.ones(3))  # fmt: skip
    assert np.all((st.x >= 0.0) & (st.x < 1.0))
    assert st.x[0, 0] == 0.0 and st.x[0, 2] == 0.0 and st.x[1, 1] == 0.75 and st.x[1, 2] == 0.5


def test_local_damping_opposes_the_velocity_of_each_component():
    """Cundall local damping F - c|F|sign(v) per component, exactly: against the motion where
    v > 0 or v < 0, nothing where v = 0 (or -0.0); the same on the rotational half kick."""
    from thermodem.dem.integrate import LOCAL, _kick

    F = np.array([[2.0, -3.0, 5.0], [-4.0, 6.0, -7.0]])
    v = np.array([[1.0, -1.0, 0.0], [-2.0, 3.0, -0.0]])
    omega = v[::-1].copy()
    T = F[::-1].copy()
    ones = np.ones(2)
    acc = np.hstack([F, T])  # the engine's accumulator rows: force | torque
    v1, om1 = v.copy(), omega.copy()
    for p in range(2):
        _kick(p, v1, om1, acc, 0.5, ones, ones, ones, ones, LOCAL, 0.1, 1.0, True)
    sign = np.sign(v)
    np.testing.assert_array_equal(v1, v + 0.5 * (F - 0.1 * np.abs(F) * sign))
    np.testing.assert_array_equal(om1, omega + 0.5 * (T - 0.1 * np.abs(T) * np.sign(omega)))
    assert v1[0, 2] == 0.0 + 0.5 * 5.0 and v1[1, 2] == 0.5 * -7.0  # v = 0: undamped


def test_kernel_cache_is_keyed_by_every_source_file(tmp_path):
    """Numba revalidates a cached kernel against its own file only; the cache directory is
    keyed by all sources, so an edit anywhere (here: a helper in another module) moves it."""
    import shutil

    import numba

    import thermodem
    from thermodem.dem import source_key

    root = tmp_path / "thermodem"
    shutil.copytree(
        Path(thermodem.__file__).parent, root, ignore=shutil.ignore_patterns("__pycache__")
    )
    k0 = source_key(root)
    cell = root / "dem" / "cell.py"
    cell.write_text(cell.read_text() + "\n# an edit\n")
    assert source_key(root) != k0
    ours = os.path.join("thermodem", "numba", source_key(Path(thermodem.__file__).parent))
    if os.path.join("thermodem", "numba") in numba.config.CACHE_DIR:  # not a user's own dir
        assert numba.config.CACHE_DIR.endswith(ours)


def test_pairs_are_ordered_contacts_first_within_each_block(dense_frictional, monkeypatch):
    """The force pass's pair order: each block is a permutation of its own CSR pairs with the
    pairs in contact at the build first, each part in list order; back in CSR order the list is
    the linked-cell list (rows sorted by j)."""
    from thermodem.dem import neighbors

    _, stages = dense_frictional
    st = stages[-1][1].state.copy()
    monkeypatch.setattr(neighbors, "BLOCK_PAIRS", 64)
    eng = Engine(st, stages[-1][1].history, mu=0.35)
    assert eng.nblock > 1
    d = minimum_image_array(st.x[eng.pj] - st.x[eng.pi], st.box)
    closed = np.sum(d * d, axis=1) < (st.radius[eng.pi] + st.radius[eng.pj]) ** 2
    assert 0.3 < closed.mean() < 0.95  # both kinds present
    for b in range(eng.nblock):
        lo, hi = eng.bk[b], eng.bk[b + 1]
        assert np.array_equal(np.sort(eng.perm[lo:hi]), np.arange(lo, hi))
        c = closed[lo:hi]
        n = int(c.sum())
        assert c[:n].all() and not c[n:].any()
        assert np.all(np.diff(eng.perm[lo:hi][:n]) > 0) and np.all(np.diff(eng.perm[lo:hi][n:]) > 0)
    ptr, pi, pj = neighbors.build_half_list(st.x, st.radius, st.box, eng.skin)
    assert np.array_equal(eng.ptr, ptr)
    assert np.array_equal(eng._csr(eng.pi), pi) and np.array_equal(eng._csr(eng.pj), pj)
