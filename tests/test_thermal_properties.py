"""Temperature-dependent material properties (issue 24, assumption iii): the card's table, the
thermal strain, and the DEM Fix on a lattice against the generalised eq. (14), exactly."""

from __future__ import annotations

import math

import pytest
from runner_cases import rows_of

from thermodem import runner as rn
from thermodem import theory
from thermodem.card import CardError, parse_card
from thermodem.card.sample import MaterialCard

TABLE = {
    "dT_K": [-50.0, 0.0, 50.0, 100.0],
    "G_GPa": [29.6, 29.0, 27.0, 26.0],
    "nu": [0.20, 0.20, 0.24, 0.25],
    "alpha_per_K": [8.0e-6, 9.0e-6, 13.0e-6, 14.0e-6],
    "source": "made up for the test: a large change, so that it shows",
}

CARD = """\
name: tdep
material:
  temperature_dependence:
    dT_K: [-50, 0, 50, 100]
    G_GPa: [29.6, 29.0, 27.0, 26.0]
    nu: [0.20, 0.20, 0.24, 0.25]
    alpha_per_K: [8.0e-6, 9.0e-6, 13.0e-6, 14.0e-6]
samples:
  - {name: fcc, packing: {kind: fcc, cells: 3}, mu_compression: 0.0}
  - {name: sc, packing: {kind: sc, cells: 4}, mu_compression: 0.0}
compression: {p_T_kPa: [100]}
heating: {dT_K: [-30, 10, 50, 80], modes: [fix, release]}
"""


def test_a_table_interpolates_and_integrates_alpha_exactly():
    m = MaterialCard.model_validate({"temperature_dependence": TABLE})
    assert (m.G_GPa, m.nu, m.alpha_per_K) == (29.0, 0.20, 9.0e-6)  # the table's dT = 0 row
    hot = m.to_material(25.0)
    assert hot.G == pytest.approx(28.0e9, rel=1e-15) and hot.nu == pytest.approx(0.22)
    assert hot.alpha == pytest.approx(11.0e-6) and hot.density == m.density_kg_m3
    # eps(dT) = integral of the piecewise-linear alpha: by hand, row by row
    assert m.thermal_strain(50.0) == pytest.approx(50 * (9.0e-6 + 13.0e-6) / 2, rel=1e-14)
    assert m.thermal_strain(75.0) == pytest.approx(
        50 * 11.0e-6 + 25 * (13.0e-6 + 13.5e-6) / 2, rel=1e-14
    )
    assert m.thermal_strain(-50.0) == pytest.approx(-50 * (8.0e-6 + 9.0e-6) / 2, rel=1e-14)
    assert m.thermal_strain(0.0) == 0.0
    # a constant alpha in a table is eq. (7)'s alpha dT
    flat = MaterialCard.model_validate(
        {"temperature_dependence": {"dT_K": [0, 40, 100], "alpha_per_K": [9e-6, 9e-6, 9e-6]}}
    )
    for dT in (1.0, 37.5, 100.0):
        assert flat.thermal_strain(dT) == pytest.approx(9e-6 * dT, rel=1e-14)
    assert flat.to_material(60.0).G == 29.0e9  # G not in the table: the scalar throughout


def test_constant_properties_keep_their_dump_and_task_keys():
    """No table: the material's dump (and so every task key) is as before the field existed."""
    assert MaterialCard().model_dump() == {
        "G_GPa": 29.0,
        "nu": 0.20,
        "density_kg_m3": 2700.0,
        "alpha_per_K": 9.0e-6,
    }
    card = parse_card(CARD)
    assert "temperature_dependence" in card.material.model_dump()
    assert card.material.label == "glass, temperature-dependent"  # the table's T_0 row: glass


@pytest.mark.parametrize(
    ("edit", "where", "why"),
    [
        (("dT_K: [-50, 0, 50, 100]", "dT_K: [-50, 0, 0, 100]"), "dT_K[2]", "must increase"),
        (("G_GPa: [29.6, 29.0, 27.0, 26.0]", "G_GPa: [29.6, 29.0]"), "G_GPa", "2 values"),
        (("nu: [0.20, 0.20, 0.24, 0.25]", "nu: [0.2, 0.2, 0.6, 0.2]"), "nu[2]", "(-1, 0.5)"),
        (("dT_K: [-30, 10, 50, 80]", "dT_K: [-30, 10, 150]"), "heating.dT_K[2]",
         "outside material.temperature_dependence.dT_K [-50, 100] K"),
        (("dT_K: [-50, 0, 50, 100]", "dT_K: [10, 20, 50, 100]"), "temperature_dependence.dT_K",
         "does not hold dT = 0"),
        (("material:\n", "material:\n  G_GPa: 30\n"), "material.G_GPa",
         "temperature_dependence.G_GPa gives 29 at dT = 0"),
    ],
)  # fmt: skip
def test_a_bad_table_is_refused_naming_the_field_and_line(edit, where, why):
    text = CARD.replace(*edit)
    assert text != CARD
    with pytest.raises(CardError) as exc:
        parse_card(text, "tdep.yaml")
    msg = str(exc.value)
    assert where in msg and why in msg and "tdep.yaml:" in msg, msg


def test_paths_with_a_table_are_refused():
    text = CARD.replace(
        "heating: {dT_K: [-30, 10, 50, 80], modes: [fix, release]}\n",
        "paths: [{name: c, cycles: {n: 1, amplitude_K: 10}}]\n",
    )
    with pytest.raises(CardError, match="temperature paths need constant material properties"):
        parse_card(text, "tdep.yaml")


def _by_hand(p_T, e, Z, M0, M1, eps):
    """The generalised eq. (14) written out: overlap from p_T with M0 (eq. 11), grown by 2 R eps,
    force with M1: p = (M1/M0) p_T (1 + eps)^(1/2) (1 + 2 eps / s)^(3/2)."""
    P = Z / (1.0 + e)
    s = (3.0 * math.sqrt(2.0) * math.pi * p_T / (M0 * P)) ** (2.0 / 3.0)
    if s + 2.0 * eps <= 0:
        return 0.0
    return (M1 / M0) * p_T * math.sqrt(1.0 + eps) * (1.0 + 2.0 * eps / s) ** 1.5


def test_lattice_fix_is_exact_and_the_generalised_eq14_follows_it(tmp_path):
    """The DEM Fix (and Release: a lattice does not move) of FCC and SC equals the exact lattice
    virial pressure at the spacing of p_T, radius R_T (1 + eps) and G, nu of T_0 + dT, to 1e-9;
    the generalised eq. (14) is within 3e-4 of it (eq. 14's own error on lattices at constant
    properties: its e_T, Z_T mean-field), where eq. (14) with T_0's properties misses by > 1 %."""
    from thermodem.packing import lattice_pressure, lattice_spacing_for_pressure

    card = parse_card(CARD)
    outcome = rn.run([(card, "tdep.yaml")], out=tmp_path, workers=1)
    assert not outcome.failed
    mat = card.material
    cold = mat.to_material()
    checked = 0
    for r in rows_of(tmp_path / "tdep"):
        if r["stage"] != "heat":
            continue
        dT, kind = r["dT_K"], r["sample"]
        hot, eps = mat.to_material(dT), mat.thermal_strain(dT)
        d = lattice_spacing_for_pressure(kind, 1e5, 0.5e-3, cold)
        exact = lattice_pressure(kind, d, 0.5e-3 * (1.0 + eps), hot)
        assert r["p_kPa"] * 1e3 == pytest.approx(exact, rel=1e-9, abs=1e-9), (kind, dT)
        gen = _by_hand(r["p_T_Pa"], r["e_T"], r["Z_T"], cold.M, hot.M, eps)
        assert r["p_analytical_kPa"] * 1e3 == pytest.approx(gen, rel=1e-12, abs=1e-12)
        if dT < 0:  # -30 K opens every contact (2 eps < -s): p = 0, flagged, in both
            assert exact == 0.0 and gen == 0.0 and r["contacts_open"]
        else:
            assert abs(gen / exact - 1.0) < 3e-4
            P = r["Z_T"] / (1 + r["e_T"])
            const = float(theory.predict(r["p_T_Pa"], dT, cold.M, P, 9e-6).p_Pa)
            assert abs(const - exact) > 0.01 * (exact - r["p_T_Pa"])
        checked += 1
    assert checked == 16  # 2 lattices x 4 dT x (fix, release)


def test_heating_conserves_each_particle_mass():
    from thermodem.dem.state import ContactHistory
    from thermodem.packing import lattice_state_for_pressure
    from thermodem.protocol.heat import heat

    card = parse_card(CARD)
    st = lattice_state_for_pressure("fcc", 3, 0.5e-3, 1e5, card.material.to_material())
    m0 = st.mass.copy()
    res = heat(st, ContactHistory.empty(), 50.0, "release", card, 1e5)
    assert res.state.material.G == pytest.approx(27.0e9)
    assert (res.state.mass == m0).all()
    assert res.state.radius == pytest.approx(st.radius0 * (1 + card.material.thermal_strain(50)))


def test_predict_takes_the_material_and_its_table_from_a_card(tmp_path):
    """``predict --card`` evaluates (T15) with the card's table, the same numbers as by hand;
    out-of-table dT, a clashing material option and --target are refused (exit 2, one line)."""
    import json

    from typer.testing import CliRunner

    from thermodem.cli import app

    card = tmp_path / "tdep.yaml"
    card.write_text(CARD)
    cli = CliRunner()
    res = cli.invoke(app, ["predict", "--packing", "fcc,dense", "--pT", "100", "--dT", "-30,10,50",
                           "--card", str(card), "--json"])  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["material"]["temperature_dependence"]["G_GPa"] == TABLE["G_GPa"]
    mat = parse_card(CARD).material
    M0 = mat.to_material().M
    for r in doc["results"]:
        hot = mat.to_material(r["dT_K"]).M
        expect = _by_hand(1e5, r["e_T"], r["Z_T"], M0, hot, mat.thermal_strain(r["dT_K"]))
        assert r["p_kPa"] * 1e3 == pytest.approx(expect, rel=1e-12, abs=1e-9)
    assert {r["dT_K"] for r in doc["results"] if r["contacts_open"]} == {-30.0}
    for extra, why in (
        (["--dT", "150"], "dT = 150 K is outside the card's temperature_dependence.dT_K"),
        (["--dT", "10", "--material", "quartz"], "--card gives the material: drop --material"),
        (["--target", "200"], "--target with a temperature-dependent material"),
    ):
        res = cli.invoke(app, ["predict", "--packing", "fcc", "--pT", "100", "--card", str(card),
                               *extra])  # fmt: skip
        assert res.exit_code == 2 and why in res.output, res.output
        assert "Traceback" not in res.output
