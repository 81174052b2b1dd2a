"""thermodem.theory against the paper (eqs. 4-14, Table 2) and against its own analytic calculus."""

from __future__ import annotations

import math

import numpy as np
import pytest

from thermodem import theory as th
from thermodem.reference import paper

REF = paper()
G, NU, ALPHA = REF["material"]["G_Pa"], REF["material"]["nu"], REF["material"]["alpha_per_K"]
M = th.material_variable(G, NU)
P = {k: th.packing_variable(lat.e, lat.Z) for k, lat in th.LATTICES.items()}
TABLE2 = [
    (packing, p_T, dT, value)
    for packing, rows in REF["table2_analytical_p_kPa"].items()
    for p_T, cols in rows.items()
    for dT, value in cols.items()
]


def test_reference_table2_has_24_cells():
    assert len(TABLE2) == 24


@pytest.mark.parametrize(("packing", "p_T", "dT", "value"), TABLE2)
def test_table2_cell_to_the_printed_digit(packing, p_T, dT, value):
    p = th.p_heated(p_T * 1e3, dT, M, P[packing], ALPHA) / 1e3
    assert f"{p:.1f}" == f"{value:.1f}"
    assert abs(p - value) <= 0.05


def test_lattice_constants_are_exact_and_match_table1():
    fcc, sc = th.LATTICES["fcc"], th.LATTICES["sc"]
    assert fcc.phi == pytest.approx(math.pi / (3 * math.sqrt(2)), rel=1e-15)
    assert sc.phi == pytest.approx(math.pi / 6, rel=1e-15)
    assert fcc.e == pytest.approx(0.350474474235659, rel=1e-14)
    assert sc.e == pytest.approx(0.909859317102744, rel=1e-14)
    assert round(fcc.e, 4) == REF["samples"]["fcc"]["e_T"] == 0.3505
    assert round(sc.e, 4) == REF["samples"]["sc"]["e_T"] == 0.9099
    assert (fcc.Z, sc.Z) == (12, 6)


def test_material_and_packing_variables():
    assert M == pytest.approx(29e9 / 0.8, rel=1e-15)  # eq. (12): 36.25 GPa
    assert th.packing_variable(0.5, 6.0) == pytest.approx(4.0, rel=1e-15)  # eq. (13)


def test_eqs_3_4_5_11_are_mutually_consistent():
    # mean overlap from eq. (11) -> Hertz force eq. (5) -> stress eq. (4) gives p_T back
    R = 0.5e-3
    for name, lat in th.LATTICES.items():
        for p_T in (10e3, 100e3, 1000e3):
            d = th.mean_overlap(p_T, M, P[name], R)
            F = th.hertz_force(d, R, G, NU)
            assert th.stress_from_force(F, lat.Z, lat.e, R) == pytest.approx(p_T, rel=1e-12)
            # eq. (1) with eqs. (2), (3): p = m_v d F / 3
            mv = th.contact_density(lat.Z, lat.e, R)
            assert mv * 2 * R * F / 3 == pytest.approx(p_T, rel=1e-12)
    # FCC at 100 kPa: overlap / R = (3 sqrt2 pi 1e5 / (M P))^(2/3)
    s = (3 * math.sqrt(2) * math.pi * 1e5 / (M * P["fcc"])) ** (2 / 3)
    assert th.mean_overlap(1e5, M, P["fcc"], 1.0) == pytest.approx(s, rel=1e-13)
    assert s == pytest.approx(2.57744e-4, rel=1e-5)


def test_eq14_equals_eq9_in_eq4():
    R, lat = 0.5e-3, th.LATTICES["sc"]
    for p_T in (10e3, 1e6):
        for dT in (-3.0, 1.0, 50.0):
            d = th.mean_overlap(p_T, M, P["sc"], R)
            F = th.heated_force(d, R, G, NU, ALPHA, dT)  # eq. (9)
            p10 = th.stress_from_force(F, lat.Z, lat.e, R)  # eq. (10): R_T in the denominator
            assert th.p_heated(p_T, dT, M, P["sc"], ALPHA) == pytest.approx(p10, rel=1e-12)
    assert th.heated_radius(R, ALPHA, 50.0) == pytest.approx(0.5e-3 * (1 + 4.5e-4), rel=1e-15)
    assert th.heated_overlap(1e-7, R, ALPHA, 10.0) == pytest.approx(1e-7 + 9e-8, rel=1e-12)


def test_vectorised_broadcasting():
    p_T = np.array([10e3, 100e3, 1000e3])[:, None]
    dT = np.array([0.0, 1.0, 10.0, 50.0])
    r = th.predict(p_T, dT, M, P["fcc"], ALPHA)
    assert r.p_Pa.shape == (3, 4)
    assert np.array_equal(r.p_Pa[:, 0], p_T[:, 0])  # dT = 0 returns p_T exactly
    assert np.all(r.dp_Pa[:, 0] == 0.0)
    np.testing.assert_allclose(r.p_kPa[:, 3], [713.9708, 952.2113, 2320.1057], rtol=1e-6)
    assert not np.any(r.contacts_open)


@pytest.mark.parametrize("packing", ["fcc", "sc"])
@pytest.mark.parametrize("p_T", [10e3, 100e3, 1000e3])
def test_increment_at_tiny_dT_matches_the_derivative(packing, p_T):
    h = 1e-6
    dp = th.delta_p(p_T, h, M, P[packing], ALPHA)
    slope0 = th.dp_ddT(p_T, 0.0, M, P[packing], ALPHA)
    assert dp > 0
    assert abs(dp / (slope0 * h) - 1) < 1e-6  # the criterion
    # midpoint rule is exact to O(h^3): only rounding is left, far below what p(h) - p_T could give
    mid = th.dp_ddT(p_T, h / 2, M, P[packing], ALPHA) * h
    assert abs(dp / mid - 1) < 1e-12


def test_naive_subtraction_would_not_pass_the_midpoint_check():
    # documents why delta_p uses expm1/log1p: p(h) - p_T loses ~9 digits at h = 1e-6 K
    h, p_T = 1e-6, 1000e3
    naive = th.p_heated(p_T, h, M, P["fcc"], ALPHA) - p_T
    mid = th.dp_ddT(p_T, h / 2, M, P["fcc"], ALPHA) * h
    assert abs(naive / mid - 1) > 1e-11
    assert abs(th.delta_p(p_T, h, M, P["fcc"], ALPHA) / mid - 1) < 1e-12


def test_derivative_matches_central_difference():
    for dT in (-2.0, 1.0, 10.0, 50.0):
        h = 1e-3
        fd = (
            th.p_heated(100e3, dT + h, M, P["sc"], ALPHA)
            - th.p_heated(100e3, dT - h, M, P["sc"], ALPHA)
        ) / (2 * h)
        assert th.dp_ddT(100e3, dT, M, P["sc"], ALPHA) == pytest.approx(fd, rel=1e-7)


def test_cooling_opens_contacts_with_a_flag_never_nan():
    s = th.mean_overlap(100e3, M, P["fcc"], 1.0)
    dT_open = -s / (2 * ALPHA)  # mean overlap reaches 0 (eq. 8 with eq. 11)
    assert dT_open == pytest.approx(-14.3191199, rel=1e-7)
    just_closed = th.predict(100e3, dT_open * (1 - 1e-6), M, P["fcc"], ALPHA)
    assert not just_closed.contacts_open and 0 < just_closed.p_Pa < 1e-3
    dTs = np.array([-5.0, dT_open * (1 + 1e-9), -20.0, -1000.0])
    r = th.predict(100e3, dTs, M, P["fcc"], ALPHA)
    assert not np.any(np.isnan(r.p_Pa)) and not np.any(np.isnan(r.dp_Pa))
    assert r.contacts_open.tolist() == [False, True, True, True]
    assert r.p_Pa[1:].tolist() == [0.0, 0.0, 0.0]
    assert r.dp_Pa[1:].tolist() == [-100e3, -100e3, -100e3]
    # the closed contact at -5 K from eq. (14) written out
    u = ALPHA * -5.0
    expected = 100e3 * math.sqrt(1 + u) * (1 + 2 * u / s) ** 1.5
    assert r.p_Pa[0] == pytest.approx(expected, rel=1e-13)
    assert r.p_kPa[0] == pytest.approx(52.50227, rel=1e-6)


def test_zero_initial_stress_is_well_defined():
    # only the thermal overlap 2 R alpha dT remains: p = sqrt2/(6 pi) M P alpha*^(1/2) (2 alpha dT)^(3/2)
    r = th.predict(0.0, 10.0, M, P["fcc"], ALPHA)
    u = ALPHA * 10.0
    expected = math.sqrt(2) / (6 * math.pi) * M * P["fcc"] * math.sqrt(1 + u) * (2 * u) ** 1.5
    assert r.p_Pa == pytest.approx(expected, rel=1e-13)
    assert r.p_kPa == pytest.approx(58.364, rel=1e-4)
    assert r.dp_Pa == r.p_Pa and not r.contacts_open
    # continuous with a vanishing p_T
    assert th.p_heated(1e-9, 10.0, M, P["fcc"], ALPHA) == pytest.approx(expected, rel=1e-4)
    for dT in (0.0, -1.0):
        z = th.predict(0.0, dT, M, P["fcc"], ALPHA)
        assert z.p_Pa == 0.0 and z.dp_Pa == 0.0 and z.contacts_open


def test_inverse_round_trip():
    p_T = np.array([10e3, 100e3, 1000e3])[:, None]
    targets = np.array([0.5, 0.9, 1.0, 1.000001, 1.5, 10.0, 100.0]) * p_T
    for name in ("fcc", "sc"):
        dT = th.dT_for_target(targets, p_T, M, P[name], ALPHA)
        back = th.p_heated(p_T, dT, M, P[name], ALPHA)
        np.testing.assert_allclose(back, targets, rtol=1e-9, atol=0)
    assert np.all(dT[:, 2] == 0.0)  # target = p_T
    # Table 2: 221.3435 kPa from 100 kPa in FCC is 10 K
    p10 = th.p_heated(100e3, 10.0, M, P["fcc"], ALPHA)
    assert th.dT_for_target(p10, 100e3, M, P["fcc"], ALPHA) == pytest.approx(10.0, rel=1e-12)


def test_inverse_special_cases():
    s = th.mean_overlap(100e3, M, P["sc"], 1.0)
    # target 0: the contact-opening point
    assert th.dT_for_target(0.0, 100e3, M, P["sc"], ALPHA) == pytest.approx(
        -s / (2 * ALPHA), rel=1e-14
    )
    # from p_T = 0
    p = th.p_heated(0.0, 7.0, M, P["sc"], ALPHA)
    assert th.dT_for_target(p, 0.0, M, P["sc"], ALPHA) == pytest.approx(7.0, rel=1e-12)
    # negative expansion coefficient: heating lowers p
    dT = th.dT_for_target(150e3, 100e3, M, P["sc"], -ALPHA)
    assert dT < 0
    assert th.p_heated(100e3, dT, M, P["sc"], -ALPHA) == pytest.approx(150e3, rel=1e-12)
    with pytest.raises(th.TheoryInputError, match="p_target"):
        th.dT_for_target(1e15, 100e3, M, P["sc"], ALPHA)  # needs alpha*dT >= 1
    with pytest.raises(th.TheoryInputError, match="alpha"):
        th.dT_for_target(150e3, 100e3, M, P["sc"], 0.0)
    assert th.dT_for_target(100e3, 100e3, M, P["sc"], 0.0) == 0.0


@pytest.mark.parametrize(
    ("call", "parameter", "value"),
    [
        (lambda: th.material_variable(0.0, 0.2), "G", 0.0),
        (lambda: th.material_variable(-29e9, 0.2), "G", -29e9),
        (lambda: th.material_variable(29e9, 0.5), "nu", 0.5),
        (lambda: th.material_variable(29e9, -1.0), "nu", -1.0),
        (lambda: th.material_variable(29e9, [0.2, 0.7]), "nu", 0.7),
        (lambda: th.packing_variable(0.0, 12), "e", 0.0),
        (lambda: th.packing_variable(-0.3, 12), "e", -0.3),
        (lambda: th.packing_variable(0.35, 0), "Z", 0.0),
        (lambda: th.packing_variable(0.35, -6), "Z", -6.0),
        (lambda: th.p_heated(-1.0, 10, M, 8.0, ALPHA), "p_T", -1.0),
        (lambda: th.p_heated(1e5, 2e5, M, 8.0, ALPHA), "alpha*dT", 1.8),
        (lambda: th.p_heated(1e5, -1.2e5, M, 8.0, ALPHA), "alpha*dT", -1.08),
        (lambda: th.p_heated(1e5, float("nan"), M, 8.0, ALPHA), "dT", None),
        (lambda: th.mean_overlap(1e5, M, 8.0, 0.0), "R", 0.0),
        (lambda: th.dT_for_target(-5.0, 1e5, M, 8.0, ALPHA), "p_target", -5.0),
    ],
)
def test_invalid_parameters_raise_one_clear_error(call, parameter, value):
    with pytest.raises(th.TheoryInputError) as info:
        call()
    err = info.value
    assert isinstance(err, ValueError)
    assert err.parameter == parameter
    assert f"invalid {parameter} = " in str(err)
    if value is not None:
        assert err.value == pytest.approx(value)
