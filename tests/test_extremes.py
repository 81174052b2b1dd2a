"""Numerics at the extremes (issue 7, item 2): eq. (14) and the DEM Fix / Release cases over
dT in {1e-6, 1e-3, 1, 50, 500, -50} K, p_T in {0.01, 10, 1000, 1e5} kPa, G in {10 MPa, 29 GPa,
1 TPa}; a time step far too large; float64 resolution at dT = 1e-6 K.

Every cell of the matrix is asserted; where an assertion cannot hold (the Hertz range is left, the
void ratio of a lattice squeezed by overlaps is <= 0, a second neighbour shell touches), the test
asserts what must hold there instead and says why. Small lattices (cells = 3), one Numba thread.

How DEM Fix and eq. (14) must differ on a lattice (exact, not a fit). All contacts carry the same
overlap delta at spacing d = 2R - delta. Heating by dT with the centres fixed (u = alpha dT):

    DEM:      p / p_T = (1 + u)^(1/2) (1 + x)^(3/2),      x = 2 R u / delta       (eqs. 7-9, virial)
    eq. (14): p / p_T = (1 + u)^(1/2) (1 + c x)^(3/2),    c = (2R / d)^(2/3)

because eq. (14), fed the packing's own p_T, e_T, Z_T, infers the overlap from eq. (11), which
takes the branch length as 2R (assumption iv) where the virial used d: p_T = N_c F(delta) d / (3V)
gives delta_11 = delta (d/2R)^(2/3). So p_eq14 / p_DEM = ((1 + c x)/(1 + x))^(3/2) exactly, and
since c - 1 ~ delta/(3R), |p_DEM / p_eq14 - 1| <= 2 delta/R wherever contacts stay closed.
"""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest
from cards import small_card
from typer.testing import CliRunner

from thermodem import packing, theory
from thermodem.card import ExperimentCard
from thermodem.cli import app
from thermodem.dem.cell import minimum_image_array
from thermodem.dem.engine import HERTZ_OVERLAP_WARN, Engine, EngineError
from thermodem.dem.state import ContactHistory, Material
from thermodem.protocol.compress import compress_to, initial_state
from thermodem.protocol.heat import heat

DTS = (1e-6, 1e-3, 1.0, 50.0, 500.0, -50.0)  # K
PTS_KPA = (0.01, 10.0, 1000.0, 1e5)
GS = (10e6, 29e9, 1e12)  # Pa
NU = 0.2
ALPHA = 9e-6
R = 0.5e-3
Z_LATTICE = {"fcc": 12, "sc": 6}
ULP1 = math.ulp(1.0)


def card_for(G: float) -> ExperimentCard:
    return ExperimentCard.model_validate(
        {
            "name": "extremes",
            "material": {"G_GPa": G / 1e9, "nu": NU, "alpha_per_K": ALPHA},
            "samples": [
                {"name": "fcc", "packing": {"kind": "fcc", "cells": 3}, "mu_compression": 0.0}
            ],
            "compression": {"p_T_kPa": [10.0]},
            "heating": {"dT_K": [1.0], "modes": ["fix", "release"]},
            "numerics": {"threads": 1},
        }
    )


@functools.cache
def lattice_at(kind: str, G: float, p_T_kPa: float):
    """(state at the exact spacing, DEM measurement at T, mean overlap delta_T [m])."""
    st = packing.lattice_state_for_pressure(kind, 3, R, p_T_kPa * 1e3, Material(G=G, nu=NU))
    eng = Engine(st.copy(), mu=0.0, threads=1)
    m = eng.measure()
    return st, m, float(np.mean(eng.contacts()["overlap"]))


def all_finite(obj) -> bool:
    if isinstance(obj, dict):
        return all(all_finite(v) for v in obj.values())
    if isinstance(obj, np.ndarray) and obj.dtype.kind in "biuf":
        return bool(np.all(np.isfinite(obj)))
    if isinstance(obj, (list, tuple, np.ndarray)):
        return all(all_finite(v) for v in obj)
    if isinstance(obj, (bool, str, type(None))):
        return True
    return math.isfinite(float(obj))


def growth_rounding(radius: float) -> float:
    """Bound [m] on the float64 error of a heated overlap relative to the unheated one.

    delta' - delta = (R_i' + R_j') - (R_i + R_j) with R' = R * (1 + alpha dT): the centre distance
    d is computed once from the same positions before and after (it cancels), and R_i + R_j - d is
    exact (Sterbenz: both near 2R). What is left: rounding 1 + alpha dT (ulp(1)/2, times 2R),
    rounding each R * (1 + u) (ulp(R)/2 each) and their sum (ulp(2R)/2); a factor 2 for safety."""
    return 2.0 * (2.0 * radius * ULP1 / 2 + 2 * math.ulp(radius) / 2 + math.ulp(2 * radius) / 2)


# --------------------------------------------------------------------------- (1) analytical
PACKINGS = {
    "fcc": theory.LATTICES["fcc"],
    "sc": theory.LATTICES["sc"],
    "dense": (0.5738, 5.895),  # Table 4, 100 kPa
    "loose": (0.7161, 4.321),
}


def test_analytical_matrix_is_finite_and_opens_cleanly():
    dT, pT, G, P = np.meshgrid(
        np.array(DTS),
        np.array(PTS_KPA) * 1e3,
        np.array(GS),
        np.array([theory.packing_variable(e, z) for e, z in PACKINGS.values()]),
        indexing="ij",
    )
    M = theory.material_variable(G, NU)
    r = theory.predict(pT, dT, M, P, ALPHA)
    p, dp, g = np.asarray(r.p_Pa), np.asarray(r.dp_Pa), np.asarray(r.overlap_over_R)
    is_open = np.asarray(r.contacts_open)
    slope = np.asarray(theory.dp_ddT(pT, dT, M, P, ALPHA))
    for a in (p, dp, g, slope):
        assert np.all(np.isfinite(a))
    s = np.asarray(theory.mean_overlap(pT, M, P, 1.0))  # eq. (11) / R
    np.testing.assert_array_equal(is_open, s + 2 * ALPHA * dT <= 0)
    assert np.any(is_open) and np.any(~is_open)  # the matrix has both
    # cooling past the opening point: p = 0, the whole p_T lost, the flag set (never p < 0)
    assert np.all(p[is_open] == 0.0) and np.all(dp[is_open] == -pT[is_open])
    assert np.all(dT[is_open] < 0)
    assert np.all(p[~is_open] > 0.0)
    # heating raises p even at dT = 1e-6 K (no increment lost to cancellation), cooling lowers it
    assert np.all(dp[dT > 0] > 0.0) and np.all(dp[dT < 0] < 0.0)
    # the tiniest dT: the increment is the slope at dT = 0 times dT. With u = alpha dT and
    # x = 2u/s, dp/p_T = (0.5u + 1.5x) + (0.375x^2 + 0.75ux - 0.125u^2) + ..., so the relative
    # second-order term is below x/4 + u/2 (x <= 3e-4, at G = 1 TPa and p_T = 0.01 kPa); the
    # expm1/log1p evaluation adds ~1e-15: no cancellation, even 1e-6 K resolves
    tiny = (dT == 1e-6) & ~is_open
    u = ALPHA * dT[tiny]
    x = 2 * u / s[tiny]
    linear = np.asarray(theory.dp_ddT(pT[tiny], 0.0, M[tiny], P[tiny], ALPHA)) * dT[tiny]
    assert np.all(np.abs(dp[tiny] / linear - 1) <= 0.3 * x + 0.6 * u + 1e-13)
    # the inverse comes back to dT wherever the target stress resolves it: the target p is a
    # float64, so dT is known to ~ ulp(p) / (dp/ddT) (plus Newton's 1e-15 on alpha dT)
    back = np.asarray(
        theory.dT_for_target(p[~is_open], pT[~is_open], M[~is_open], P[~is_open], ALPHA)
    )
    tol = 4 * np.spacing(p[~is_open]) / slope[~is_open] + 1e-12 * np.abs(dT[~is_open])
    assert np.all(np.abs(back - dT[~is_open]) <= tol)


def test_cli_predict_at_the_extremes_prints_no_nan():
    for G_GPa in ("0.01", "29", "1000"):
        res = CliRunner().invoke(
            app,
            [
                "predict",
                "--pT",
                "0.01,10,1000,1e5",
                "--dT",
                "1e-6,0.001,1,50,500,-50",
                "--G",
                G_GPa,
                "--json",
            ],
        )
        assert res.exit_code == 0, res.output
        assert "NaN" not in res.stdout and "Infinity" not in res.stdout
        rows = json.loads(res.stdout)["results"]
        assert len(rows) == 4 * 6 * 5 and all(all_finite(r) for r in rows)


# --------------------------------------------------------------------------- (2) DEM Fix
def repulsive_only(state) -> None:
    """Every listed pair pushes or is idle: force on i from j never points towards j."""
    eng = Engine(state.copy(), mu=0.0, threads=1)
    s = eng.state
    lvec = s.x[eng.pj] - s.x[eng.pi]
    lvec = minimum_image_array(lvec, s.box)
    assert np.all(np.sum(eng.pf * lvec, axis=1) <= 0.0)


@pytest.mark.parametrize("p_T_kPa", PTS_KPA)
@pytest.mark.parametrize("G", GS, ids=["G10MPa", "G29GPa", "G1TPa"])
@pytest.mark.parametrize("kind", ["fcc", "sc"])
def test_dem_fix_matrix(kind, G, p_T_kPa):
    st, m0, delta = lattice_at(kind, G, p_T_kPa)
    card = card_for(G)
    p_T = m0["p"]  # the DEM's own p_T, as the runner feeds eq. (14)
    M = theory.material_variable(G, NU)
    regular = m0["Z"] == Z_LATTICE[kind]
    if not regular:
        # G = 10 MPa at 1e5 kPa: delta/R > 2 - sqrt(2), the second neighbour shell overlaps too.
        # lattice_spacing_for_pressure counts only the first shell, so the lattice is not at
        # p_T: eq. (14) and the lattice algebra do not apply. What must hold: a far-out-of-range
        # state that says so, and the Hertz warning on every result below.
        assert (G, p_T_kPa) == (10e6, 1e5)
        assert m0["Z"] > Z_LATTICE[kind] and m0["max_overlap_ratio"] > 1.0
    for dT in DTS:
        where = f"{kind} G={G:g} p_T={p_T_kPa:g} kPa dT={dT:g} K"
        h = heat(st, ContactHistory.empty(), dT, "fix", card, p_T)
        o = h.observables
        assert all_finite({k: v for k, v in o.items() if k != "warnings"}), where
        assert all_finite([h.state.x, h.state.radius]), where
        p = o["p_kPa"] * 1e3
        assert p >= 0.0, where
        repulsive_only(h.state)
        # the Hertz range: a warning exactly when the heated overlaps leave it
        if o["max_overlap_ratio"] > HERTZ_OVERLAP_WARN:
            assert "Hertz small-strain range" in o.get("warnings", ""), where
        else:
            assert "warnings" not in o, where
        if not regular:
            assert "warnings" in o, where
            continue
        u = ALPHA * dT
        x = 2 * R * u / delta
        if 1 + x <= 0:
            # cooling opens every contact at once: the loss is reported, p = 0, never p < 0
            assert o["contacts_open"] and o["n_contacts"] == 0, where
            assert o["lost_contacts"] == m0["n_contacts"] and o["new_contacts"] == 0, where
            assert p == 0.0 and o["dp_kPa"] == -p_T / 1e3, where
            e_T = m0["void_ratio"]
            if e_T > 0:  # eq. (14) opens too (it opens earlier: c > 1)
                P = theory.packing_variable(e_T, m0["Z"])
                assert theory.predict(p_T, dT, M, P, ALPHA).contacts_open, where
            continue
        assert not o["contacts_open"] and o["lost_contacts"] == 0, where
        assert o["new_contacts"] == 0 and o["Z"] == Z_LATTICE[kind], where
        # float64 tolerance of p after heating (see growth_rounding) and of the virial sums
        tol = 1.5 * growth_rounding(R * (1 + u)) / (delta + 2 * R * u)
        tol += 2 * m0["n_contacts"] * ULP1 + 1e-13
        # delta here comes from numpy; the kernel forms |d|^2 with fused multiply-adds, so its
        # centre distance (and delta) may differ by up to 2 ulp(2R), amplified by x / (1 + x)
        tol += 1.5 * x / (1 + x) * 2 * math.ulp(2 * R) / delta
        # the DEM's own Hertz algebra holds in every closed cell, inside the Hertz range or not
        own = p_T * math.sqrt(1 + u) * (1 + x) ** 1.5
        assert abs(p / own - 1) <= tol, where
        e_T = m0["void_ratio"]
        if e_T <= 0:
            # 1000 kPa and up at G = 10 MPa: overlaps of 20-130 % of R; the solid volume, counted
            # without overlaps, exceeds the cell, so e_T <= 0 and eq. (14) is undefined: theory
            # says so by name instead of returning a number. (Far outside Hertz: warned above.)
            assert o["max_overlap_ratio"] > HERTZ_OVERLAP_WARN, where
            with pytest.raises(theory.TheoryInputError, match="invalid e"):
                theory.packing_variable(e_T, m0["Z"])
            continue
        P = theory.packing_variable(e_T, m0["Z"])
        ana = theory.predict(p_T, dT, M, P, ALPHA)
        assert not ana.contacts_open, where
        c = (2 * R / (2 * R - delta)) ** (2.0 / 3.0)
        expected = ana.p_Pa / ((1 + c * x) / (1 + x)) ** 1.5  # the assumption (iv) gap, exactly
        assert abs(p / expected - 1) <= tol, where
        # and the rough bound O(delta/R). Where the Hertz range holds this is the agreement of
        # the paper's Tables 2 and 3; at p_T = 0.01 kPa and G = 1 TPa (delta/R = 5e-8) the gap
        # is below the float64 resolution of the overlap itself, hence + tol.
        assert abs(p / ana.p_Pa - 1) <= 2 * delta / R + tol, where


# --------------------------------------------------------------------------- (3) DEM Release
@pytest.mark.parametrize(
    ("kind", "G", "p_T_kPa", "dT"),
    [
        ("fcc", 29e9, 10.0, 1e-3),
        ("fcc", 29e9, 1000.0, 500.0),
        ("sc", 1e12, 1e5, 1.0),
        ("sc", 10e6, 10.0, 50.0),
        ("fcc", 10e6, 10.0, -50.0),
    ],
)
def test_dem_release_on_a_lattice_equals_fix(kind, G, p_T_kPa, dT):
    """A perfect lattice stays in equilibrium after heating: Release (mu = 0.35, frictional
    kernel, time integration) must end where Fix is, with nothing moved."""
    st, m0, delta = lattice_at(kind, G, p_T_kPa)
    card = card_for(G)
    st = st.copy()
    st.density_scale = card.numerics.density_scaling
    fix = heat(st, ContactHistory.empty(), dT, "fix", card, m0["p"])
    rel = heat(st, ContactHistory.empty(), dT, "release", card, m0["p"])
    o = rel.observables
    assert card.release.mu > 0 and o["steps"] > 0
    assert all_finite({k: v for k, v in o.items() if k not in ("warnings", "criterion")})
    assert all_finite([rel.state.x, rel.state.v, rel.state.omega])
    # forces cancel on every particle to rounding (~1e-16 F); what is left may move a particle by
    # an ulp of its position, which changes p by 1.5 ulp(x)/delta: allow four of them
    tol = max(1e-12, 1.5 * 4 * math.ulp(float(st.box.max())) / delta)
    assert o["p_kPa"] == pytest.approx(fix.observables["p_kPa"], rel=tol)
    assert o["max_displacement_m"] < 1e-15
    assert o["n_contacts"] == fix.observables["n_contacts"]


# --------------------------------------------------------------------------- (4) time step
@pytest.fixture(scope="module")
def compressed100():
    card = small_card(n=100, threads=1)
    res, _ = compress_to(
        initial_state(card.samples[0], card),
        None,
        100e3,
        0.0,
        card,
        card.compression.max_strain_rate_per_s,
        "100 spheres",
    )
    return res


def test_time_step_far_too_large_stops_naming_the_remedy(compressed100):
    st = compressed100.state.copy()
    assert st.n == 100 and compressed100.observables["Z"] > 4
    eng = Engine(st, mu=0.0, dt_factor=1.0, threads=1)
    eng.dt *= 50.0  # 50 x sqrt(m/k): far past the Verlet stability limit 2/omega
    st.v[:] = np.random.default_rng(2).normal(scale=1e-2, size=st.v.shape)
    with pytest.raises(EngineError, match="timestep_factor") as err:
        eng.run(2000)
    assert "unstable" in str(err.value)
    assert eng.steps <= 2000


# --------------------------------------------------------------------------- (5) float64
def test_float64_resolution_at_dT_1e_6():
    """dT = 1e-6 K on FCC at 10 kPa (glass): growth 2 R alpha dT = 9e-15 m on overlaps of
    2.8e-8 m and coordinates up to 4.2e-3 m (ulp 8.7e-19 m).

    Tolerance, derived: the coordinates do not enter (the centre distance is the same float
    before and after heating and cancels, see growth_rounding), so the increment of every overlap
    is known to eps = growth_rounding(R) ~ 6.6e-19 m, relative eps / 9e-15 = 7e-5; dp is linear
    in it. The two virial sums of 648 terms, subtracted, add <= 2 N_c ulp(1) p_T / dp ~ 6e-7.
    The slope times dT differs from the increment by the second-order term (computed, ~1e-7).
    Eq. (14)'s slope exceeds the DEM's by the assumption (iv) gap g = (c - 1) q / (1/2 + q),
    q = 3R/delta (see the module docstring, linearised: ~1.9e-5 here): asserted once corrected
    by it, to the float64 tolerance, and once uncorrected, to g + that tolerance."""
    st, m0, delta = lattice_at("fcc", 29e9, 10.0)
    card = card_for(29e9)
    p_T = m0["p"]
    dT = 1e-6
    h = heat(st, ContactHistory.empty(), dT, "fix", card, p_T)
    dp = h.observables["dp_kPa"] * 1e3
    assert dp > 0.0
    M = theory.material_variable(29e9, NU)
    P = theory.packing_variable(m0["void_ratio"], m0["Z"])
    slope = theory.dp_ddT(p_T, 0.0, M, P, ALPHA)
    linear = slope * dT
    second = abs(theory.delta_p(p_T, dT, M, P, ALPHA) - linear) / linear
    growth = 2 * R * ALPHA * dT
    tol = growth_rounding(R) / growth + 2 * m0["n_contacts"] * ULP1 * p_T / dp + second
    assert 1e-5 < tol < 1e-4  # the derivation's numbers (not a vacuous tolerance)
    q = 3 * R / delta
    c = (2 * R / (2 * R - delta)) ** (2.0 / 3.0)
    g = (c - 1) * q / (0.5 + q)
    assert 1.5e-5 < g < 2.5e-5  # ~ delta / (3R)
    assert abs(dp * (1 + g) / linear - 1) <= tol
    assert abs(dp / linear - 1) <= g + tol


def test_release_after_cooling_opens_every_contact_reports_finite_observables():
    """Cooling a lattice by more than its overlap opens every contact: Release has nothing to
    relax (0 steps, p = 0), and its kinetic-energy ratios, with no elastic energy to compare
    with, are recorded as None, never inf."""
    st, m0, delta = lattice_at("fcc", 29e9, 10.0)
    card = card_for(29e9)
    st = st.copy()
    st.density_scale = card.numerics.density_scaling
    dT = -2.0 * delta / (2 * R * ALPHA)  # shrinks each gap by twice the overlap
    rel = heat(st, ContactHistory.empty(), dT, "release", card, m0["p"])
    o = rel.observables
    assert o["contacts_open"] and o["n_contacts"] == 0 and o["steps"] == 0
    assert o["p_kPa"] == 0.0 and o["dp_kPa"] == pytest.approx(-m0["p"] / 1e3, rel=1e-12)
    assert o["ke_ratio"] is None and o["ke_ratio_rotational"] is None
    assert all_finite({k: v for k, v in o.items() if k not in ("warnings", "criterion")})
