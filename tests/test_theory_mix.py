"""Eq. (14) for mixtures of materials (docs/theory.md, T16-T25): limits, algebra, brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thermodem import theory
from thermodem import theory_mix as tm
from thermodem import theory_poly as tp

GLASS = {"G": 29e9, "nu": 0.2, "alpha": 9e-6}
PMMA = {"G": 1.1e9, "nu": 0.37, "alpha": 7e-5}
STEEL = {"G": 81e9, "nu": 0.30, "alpha": 1.2e-5}
M_GLASS = 29e9 / 0.8
P_T = np.array([0.0, 10e3, 100e3, 1000e3, 100e3, 100e3, 100e3, 100e3])
DT = np.array([10.0, 1.0, 10.0, 50.0, 1e-6, -0.5, -500.0, 0.0])
P = 4.6 / 1.6


def comp(radii, number, fraction, mat):
    return tm.Component(np.asarray(radii, float), np.asarray(number, float), fraction, **mat)


def e_star(G1, nu1, G2, nu2):
    """Hertz E* from Young's moduli, 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2 (independent form)."""
    E1, E2 = 2 * G1 * (1 + nu1), 2 * G2 * (1 + nu2)
    return 1.0 / ((1 - nu1**2) / E1 + (1 - nu2**2) / E2)


def same(a, b, rel=1e-12):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    assert np.allclose(a, b, rtol=rel, atol=0.0), (a, b)


# ----------------------------------------------------------------------------------- limits
@pytest.mark.parametrize("contacts", tp.CONTACTS)
@pytest.mark.parametrize("overlap", tp.OVERLAPS)
def test_one_component_one_size_is_eq14(contacts, overlap):
    c = comp([0.37e-3], [1.0], 1.0, GLASS)
    got = tm.predict_mix(P_T, DT, P, [c], contacts=contacts, overlap=overlap)
    ref = theory.predict(P_T, DT, M_GLASS, P, GLASS["alpha"])
    same(got.dp_Pa, ref.dp_Pa)
    same(got.p_Pa, ref.p_Pa)
    same(got.overlap_over_R, ref.overlap_over_R)
    assert np.array_equal(got.contacts_open, ref.contacts_open)
    assert got.contacts_open[6] and got.p_Pa[6] == 0.0 and got.dp_Pa[6] == -100e3  # cooled open
    assert got.dp_Pa[4] > 0.0 and got.dp_Pa[7] == 0.0  # dT = 1e-6 K resolved; dT = 0 nothing


@pytest.mark.parametrize("contacts", tp.CONTACTS)
@pytest.mark.parametrize("overlap", tp.OVERLAPS)
def test_one_component_is_predict_poly(contacts, overlap):
    r, n = [0.2e-3, 0.35e-3, 0.6e-3], [0.5, 0.3, 0.2]
    c = comp(r, n, 0.3, GLASS)  # a lone component's fraction is normalised to 1
    got = tm.predict_mix(P_T, DT, P, [c], contacts=contacts, overlap=overlap)
    ref = tp.predict_poly(P_T, DT, M_GLASS, P, GLASS["alpha"], r, n, contacts=contacts,
                          overlap=overlap)  # fmt: skip
    same(got.dp_Pa, ref.dp_Pa)
    same(got.p_Pa, ref.p_Pa)
    same(got.overlap_over_R, ref.overlap_over_R)
    assert np.array_equal(got.contacts_open, ref.contacts_open)


@pytest.mark.parametrize("contacts", tp.CONTACTS)
@pytest.mark.parametrize("overlap", tp.OVERLAPS)
def test_two_components_of_one_material_are_the_merged_distribution(contacts, overlap):
    a = comp([0.2e-3, 0.4e-3], [0.6, 0.4], 0.3, GLASS)
    b = comp([0.4e-3, 0.7e-3], [0.5, 0.5], 0.7, GLASS)
    merged_r = [0.2e-3, 0.4e-3, 0.7e-3]
    merged_n = [0.3 * 0.6, 0.3 * 0.4 + 0.7 * 0.5, 0.7 * 0.5]
    got = tm.predict_mix(P_T, DT, P, [a, b], contacts=contacts, overlap=overlap)
    one = tm.predict_mix(P_T, DT, P, [comp(merged_r, merged_n, 1.0, GLASS)], contacts=contacts,
                         overlap=overlap)  # fmt: skip
    poly = tp.predict_poly(P_T, DT, M_GLASS, P, GLASS["alpha"], merged_r, merged_n,
                           contacts=contacts, overlap=overlap)  # fmt: skip
    for ref in (one, poly):
        same(got.dp_Pa, ref.dp_Pa)
        same(got.p_Pa, ref.p_Pa)
    assert tm.mean_values([a, b]) == pytest.approx((M_GLASS, GLASS["alpha"]), rel=1e-15)


def test_one_alpha_strain_is_eq14_with_the_contact_mean_modulus():
    """Eq. (T22): like alphas, strain model, one size: eq. (14) with M_c = sum X_s X_t E*_st."""
    x = (0.25, 0.75)
    mats = [GLASS, {**PMMA, "alpha": GLASS["alpha"]}]
    cs = [comp([0.5e-3], [1.0], xi, m) for xi, m in zip(x, mats, strict=True)]
    Mc = sum(x[i] * x[j] * e_star(mats[i]["G"], mats[i]["nu"], mats[j]["G"], mats[j]["nu"])
             for i in range(2) for j in range(2))  # fmt: skip
    got = tm.predict_mix(P_T, DT, P, cs)
    same(got.dp_Pa, theory.predict(P_T, DT, Mc, P, GLASS["alpha"]).dp_Pa)


def test_small_dT_is_eq14_with_the_stress_share_means():
    """Eq. (T23), one size: to first order in dT, eq. (14) with M_c and alpha_w = E_omega[c/S]."""
    R = 0.5e-3
    cs = [comp([R], [1.0], 0.5, GLASS), comp([R], [1.0], 0.5, PMMA)]
    E = {(i, j): e_star(a["G"], a["nu"], b["G"], b["nu"]) for i, a in enumerate((GLASS, PMMA))
         for j, b in enumerate((GLASS, PMMA))}  # fmt: skip
    al = (GLASS["alpha"], PMMA["alpha"])
    Mc = sum(E.values()) / 4  # w = 1/4 each; sqrt(R*) S^(5/2) = 4 R^3 cancels
    aw = sum(E[i, j] * (al[i] + al[j]) / 2 for i, j in E) / sum(E.values())
    err = []
    for dT in (1e-3, 1e-4):
        mix = tm.predict_mix(100e3, dT, P, cs).dp_Pa
        err.append(theory.predict(100e3, dT, Mc, P, aw).dp_Pa / mix - 1)
    assert abs(err[0]) < 1e-4 and abs(err[1]) == pytest.approx(abs(err[0]) / 10, rel=0.02)
    big = tm.predict_mix(100e3, 10.0, P, cs).dp_Pa  # and not beyond: alphas differ, no T8
    assert abs(theory.predict(100e3, 10.0, Mc, P, aw).dp_Pa / big - 1) > 1e-2


# ------------------------------------------------------------------------------------ table
def test_mixture_table_by_hand():
    a = comp([0.3e-3, 0.5e-3], [1.0, 3.0], 2.0, GLASS)  # fractions normalised inside
    b = comp([0.4e-3], [5.0], 1.0, PMMA)
    cls = [(0.3e-3, 2 / 3 * 0.25, GLASS), (0.5e-3, 2 / 3 * 0.75, GLASS), (0.4e-3, 1 / 3, PMMA)]
    for contacts in tp.CONTACTS:
        t = tm.mixture_table([a, b], contacts)
        assert t.w.sum() == pytest.approx(1.0, rel=1e-15) and t.w.shape == (9,)
        w = []
        for k, (ri, qi, mi) in enumerate(cls):
            for m, (rj, qj, mj) in enumerate(cls):
                i = 3 * k + m
                s = ri + rj
                w.append(qi * qj * s**2 if contacts == "pair" else qi * ri**2 * qj * rj**2)
                assert t.S[i] == pytest.approx(s, rel=1e-15)
                assert t.rstar[i] == pytest.approx(ri * rj / s, rel=1e-15)
                assert t.c[i] == pytest.approx(mi["alpha"] * ri + mj["alpha"] * rj, rel=1e-15)
                assert t.E_star[i] == pytest.approx(
                    e_star(mi["G"], mi["nu"], mj["G"], mj["nu"]), rel=1e-14
                )
                if mi is mj:  # like pairs: E* = M = G/(1-nu)
                    assert t.E_star[i] == pytest.approx(mi["G"] / (1 - mi["nu"]), rel=1e-15)
                # R* after heating, from the heated radii
                dT = 40.0
                hi, hj = ri * (1 + mi["alpha"] * dT), rj * (1 + mj["alpha"] * dT)
                lg = t.rstar_growth(dT)[i]
                assert lg == pytest.approx(math.log(hi * hj / (hi + hj) / t.rstar[i]), rel=1e-9)
        same(t.w, np.array(w) / sum(w), rel=1e-14)


# ---------------------------------------------------------------------------- brute force
def brute_force(classes, w, e, Z, dT, scale, overlap):
    """Love-Weber over the contacts of the sharing weights w (N = 1 particle, Z/2 contacts):
    overlaps at T from ``scale`` (eps or delta), then the heated radii and overlaps from the
    fixed centre distances. Returns (p_T, p_{T+dT}, number of pair classes opened)."""
    m3 = sum(q * r**3 for r, q, _ in classes)
    V = (4 / 3) * math.pi * m3 * (1 + e)
    p0 = p1 = 0.0
    opened = 0
    for k, (ri, _, mi) in enumerate(classes):
        for m, (rj, _, mj) in enumerate(classes):
            E = e_star(mi["G"], mi["nu"], mj["G"], mj["nu"])
            s = ri + rj
            d = scale * s if overlap == "strain" else scale
            dist = s - d  # centre distance, fixed
            hi, hj = ri * (1 + mi["alpha"] * dT), rj * (1 + mj["alpha"] * dT)
            d1 = hi + hj - dist
            opened += d1 <= 0.0
            f0 = (4 / 3) * E * math.sqrt(ri * rj / s) * d**1.5
            f1 = (4 / 3) * E * math.sqrt(hi * hj / (hi + hj)) * max(d1, 0.0) ** 1.5
            c = (Z / 2) * w[k * len(classes) + m]
            p0 += c * f0 * s / (3 * V)
            p1 += c * f1 * s / (3 * V)  # the branch stays S at T (assumption iv)
    return p0, p1, opened


def two_by_two():
    a = comp([0.3e-3, 0.6e-3], [0.7, 0.3], 0.4, GLASS)
    b = comp([0.25e-3, 0.5e-3], [0.5, 0.5], 0.6, PMMA)
    cls = [(0.3e-3, 0.4 * 0.7, GLASS), (0.6e-3, 0.4 * 0.3, GLASS),
           (0.25e-3, 0.6 * 0.5, PMMA), (0.5e-3, 0.6 * 0.5, PMMA)]  # fmt: skip
    return [a, b], cls


@pytest.mark.parametrize("contacts", tp.CONTACTS)
@pytest.mark.parametrize("overlap", tp.OVERLAPS)
@pytest.mark.parametrize("dT", [50.0, 5.0, -20.0, -300.0])
def test_predict_mix_is_the_love_weber_sum(contacts, overlap, dT):
    comps, cls = two_by_two()
    w = [qi * qj * ((ri + rj) ** 2 if contacts == "pair" else ri**2 * rj**2)
         for ri, qi, _ in cls for rj, qj, _ in cls]  # fmt: skip
    w = np.array(w) / sum(w)
    e, Z = 0.6, 4.6
    scale = 1e-3 if overlap == "strain" else 0.4e-6
    p_T, p_1, opened = brute_force(cls, w, e, Z, dT, scale, overlap)
    got = tm.predict_mix(p_T, dT, Z / (1 + e), comps, contacts=contacts, overlap=overlap)
    assert got.p_Pa == pytest.approx(p_1, rel=1e-12, abs=1e-9)
    assert got.dp_Pa == pytest.approx(p_1 - p_T, rel=1e-10, abs=1e-9)
    assert got.contacts_open == (p_1 == 0.0)
    if dT == -20.0 and overlap == "strain":  # the PMMA pairs open, the glass ones do not
        assert 0 < opened < 16 and 0.0 < p_1 < p_T
    # p_T = 0: the thermal overlaps alone
    _, q1, _ = brute_force(cls, w, e, Z, abs(dT), 0.0, overlap)
    assert tm.predict_mix(0.0, abs(dT), Z / (1 + e), comps, contacts=contacts,
                          overlap=overlap).p_Pa == pytest.approx(q1, rel=1e-12)  # fmt: skip
    cold = tm.predict_mix(0.0, -abs(dT), Z / (1 + e), comps, overlap=overlap)
    assert cold.contacts_open and cold.p_Pa == 0.0 and cold.dp_Pa == 0.0


# ------------------------------------------------------------------------- explicit contacts
def table_population(cls):
    """Per entry of the mixture table (row-major over classes): the two spheres."""
    rows = [(ci, cj) for ci in cls for cj in cls]
    cols = [[a[0] for a, _ in rows], [b[0] for _, b in rows]]
    mats = {k: [a[2][k] for a, _ in rows] for k in ("G", "nu", "alpha")}
    matj = {k: [b[2][k] for _, b in rows] for k in ("G", "nu", "alpha")}
    return (cols[0], cols[1], mats["G"], mats["nu"], mats["alpha"], matj["G"], matj["nu"],
            matj["alpha"])  # fmt: skip


@pytest.mark.parametrize("overlap", tp.OVERLAPS)
def test_predict_contacts_over_the_full_table_is_predict_mix(overlap):
    comps, cls = two_by_two()
    e, Z, N = 0.6, 4.6, 1000.0
    t = tm.mixture_table(comps)
    m3 = sum(q * r**3 for r, q, _ in cls)
    V = N * (4 / 3) * math.pi * m3 * (1 + e)
    pt, dt = P_T[:, None], DT[None, :]
    got = tm.predict_contacts(pt, dt, *table_population(cls), volume=V, weights=t.w * Z * N / 2,
                              overlap=overlap)  # fmt: skip
    ref = tm.predict_mix(pt, dt, Z / (1 + e), comps, overlap=overlap)
    assert np.shape(got.dp_Pa) == (P_T.size, DT.size)
    same(got.dp_Pa, ref.dp_Pa)
    same(got.p_Pa, ref.p_Pa)
    same(got.overlap_over_R, ref.overlap_over_R)
    assert np.array_equal(got.contacts_open, ref.contacts_open)


def test_predict_contacts_one_entry_per_contact():
    """X = 1/4, 3/4, one size: the pair rule's weights are 1:3:3:9 -- 16 contacts, equal weight."""
    R, e, Z = 0.5e-3, 0.6, 4.6
    mats = [GLASS] * 1 + [PMMA] * 3
    pop = [(mi, mj) for mi in mats for mj in mats]  # 16 contacts, 1 + 3 + 3 + 9
    N = 2 * len(pop) / Z
    V = N * (4 / 3) * math.pi * R**3 * (1 + e)
    cols = [[m[k] for m, _ in pop] for k in ("G", "nu", "alpha")]
    colj = [[m[k] for _, m in pop] for k in ("G", "nu", "alpha")]
    got = tm.predict_contacts(P_T, DT, R, R, *cols, *colj, volume=V)
    cs = [comp([R], [1.0], 0.25, GLASS), comp([R], [1.0], 0.75, PMMA)]
    ref = tm.predict_mix(P_T, DT, Z / (1 + e), cs)
    same(got.dp_Pa, ref.dp_Pa)
    same(got.p_Pa, ref.p_Pa)


def test_predict_contacts_drawn_from_the_pair_rule_converges():
    comps, cls = two_by_two()
    e, Z = 0.6, 4.6
    t = tm.mixture_table(comps)
    m3 = sum(q * r**3 for r, q, _ in cls)
    pop = [np.asarray(v) for v in table_population(cls)]
    ref = tm.predict_mix(100e3, 10.0, Z / (1 + e), comps).dp_Pa
    errs = []
    for n in (200, 200_000):
        pick = np.random.default_rng(7).choice(t.w.size, size=n, p=t.w)
        V = (2 * n / Z) * (4 / 3) * math.pi * m3 * (1 + e)  # N = 2 N_c / Z particles
        got = tm.predict_contacts(100e3, 10.0, *(v[pick] for v in pop), volume=V).dp_Pa
        errs.append(abs(got / ref - 1))
    assert errs[1] < 5e-3 and errs[1] < errs[0]


# ------------------------------------------------------------------------------- mean values
def test_mean_values_by_hand():
    a = tm.Component(np.array([1e-3, 2e-3]), np.array([0.5, 0.5]), 1.0, G=2e9, nu=0.0,
                     alpha=9e-6)  # fmt: skip
    b = tm.Component(np.array([2e-3]), np.array([1.0]), 3.0, G=9e9, nu=0.25, alpha=18e-6)
    # solid volume: a 1/4 * (1 + 8)/2 = 9/8, b 3/4 * 8 = 6 (mm^3): phi = 3/19, 16/19
    M, al = tm.mean_values([a, b])
    assert M == pytest.approx((3 * 2e9 + 16 * 12e9) / 19, rel=1e-14)
    assert al == pytest.approx((3 * 9e-6 + 16 * 18e-6) / 19, rel=1e-14)


# ---------------------------------------------------------------------------------- sanity
def test_dp_is_larger_when_the_expanding_species_is_stiffer():
    R = [0.5e-3]
    stiff_hot = [
        comp(R, [1], 0.5, {**GLASS, "alpha": 1e-5}),
        comp(R, [1], 0.5, {**PMMA, "alpha": 0}),
    ]
    soft_hot = [
        comp(R, [1], 0.5, {**GLASS, "alpha": 0}),
        comp(R, [1], 0.5, {**PMMA, "alpha": 1e-5}),
    ]
    for overlap in tp.OVERLAPS:
        a = tm.predict_mix(100e3, 10.0, P, stiff_hot, overlap=overlap).dp_Pa
        b = tm.predict_mix(100e3, 10.0, P, soft_hot, overlap=overlap).dp_Pa
        assert a > b > 0.0
    dps = []
    for g in (1e9, 1e10, 1e11):
        hot = comp(R, [1], 0.5, {"G": g, "nu": 0.2, "alpha": 1e-5})
        dps.append(
            tm.predict_mix(100e3, 10.0, P, [hot, comp(R, [1], 0.5, {**STEEL, "alpha": 0})]).dp_Pa
        )
    assert dps[0] < dps[1] < dps[2]


def test_bad_input():
    c = comp([0.5e-3], [1.0], 1.0, GLASS)
    with pytest.raises(ValueError, match="contacts"):
        tm.predict_mix(1e5, 1.0, P, [c], contacts="touch")
    with pytest.raises(ValueError, match="overlap"):
        tm.predict_mix(1e5, 1.0, P, [c], overlap="mean")
    with pytest.raises(theory.TheoryInputError, match="alpha"):
        tm.predict_mix(1e5, 2e4, P, [c, comp([0.5e-3], [1.0], 1.0, PMMA)])
    with pytest.raises(theory.TheoryInputError, match="p_T"):
        tm.predict_mix(-1.0, 1.0, P, [c])
    with pytest.raises(theory.TheoryInputError, match="nu"):
        tm.predict_mix(1e5, 1.0, P, [comp([0.5e-3], [1.0], 1.0, {**GLASS, "nu": 0.5})])
    with pytest.raises(theory.TheoryInputError, match="number"):
        tm.mixture_table([comp([0.5e-3, 1e-3], [1.0], 1.0, GLASS)])


# ---- equal contact forces (T28)


def test_equal_forces_of_one_size_and_one_material_is_eq14():
    one = [tm.Component(np.array([0.5e-3]), np.array([1.0]), 1.0, 29e9, 0.2, 9e-6)]
    dT = np.array([1e-6, 1.0, 10.0, 50.0, -5.0])
    got = tm.predict_mix(100e3, dT, 4.6 / 1.6, one, overlap="force")
    ref = theory.predict(100e3, dT, 29e9 / 0.8, 4.6 / 1.6, 9e-6)
    np.testing.assert_allclose(got.dp_Pa, ref.dp_Pa, rtol=1e-12)


def test_equal_forces_against_the_love_weber_sum_of_every_contact():
    """Two species, two sizes each: every contact of the pair-rule table at the same force f,
    heated with the centres fixed, summed contact by contact (T19 with delta from T28)."""
    from thermodem.dem.state import pair_moduli

    comps = [
        tm.Component(np.array([0.4e-3, 0.6e-3]), np.array([0.3, 0.7]), 0.4, 29e9, 0.2, 9e-6),
        tm.Component(np.array([0.5e-3, 0.8e-3]), np.array([0.5, 0.5]), 0.6, 1.1e9, 0.37, 7e-5),
    ]
    cls = [(r, q * c.fraction, c) for c in comps for r, q in zip(c.radii, c.number, strict=True)]
    m3 = sum(q * r**3 for r, q, _ in cls)
    P, p_T = 3.0, 50e3
    w = np.array([qa * qb * (ra + rb) ** 2 for ra, qa, _ in cls for rb, qb, _ in cls])
    w /= w.sum()
    S = np.array([ra + rb for ra, _, _ in cls for rb, _, _ in cls])
    f = p_T * 8 * np.pi * m3 / (P * np.sum(w * S))  # p = P f E_w[S] / (8 pi E[R^3])
    for dT in (1.0, 20.0, -30.0):
        heated = []
        for a, (ra, _, ca) in enumerate(cls):
            for b, (rb, _, cb) in enumerate(cls):
                e, _ = pair_moduli(ca.G, ca.nu, cb.G, cb.nu)
                if ca is cb:
                    e = ca.G / (1 - ca.nu)
                delta = (3 * f / (4 * e * np.sqrt(ra * rb / (ra + rb)))) ** (2 / 3)
                dist = ra + rb - delta  # the centres stay
                ha, hb = ra * (1 + ca.alpha * dT), rb * (1 + cb.alpha * dT)
                d = max(ha + hb - dist, 0.0)
                fh = 4 / 3 * e * np.sqrt(ha * hb / (ha + hb)) * d**1.5
                heated.append(fh * (ra + rb))
        p_new = P * np.sum(w * np.array(heated)) / (8 * np.pi * m3)
        got = tm.predict_mix(p_T, dT, P, comps, overlap="force")
        assert float(got.p_Pa) == pytest.approx(p_new, rel=1e-12)
