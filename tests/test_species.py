"""Mixtures of materials (issue 24): per-pair moduli against Hertz and Mindlin for unlike spheres,
an exact two-species lattice, mass per species under heating, the card, the packing, snapshots."""

from __future__ import annotations

import math

import numpy as np
import pytest
from cards import small_card

from thermodem import packing
from thermodem.dem.engine import Damping, Engine
from thermodem.dem.state import Material, State, pair_moduli

GLASS = Material(G=29.2e9, nu=0.20, density=2500.0, alpha=9.0e-6)  # soda_lime_glass
PMMA = Material(G=1.1e9, nu=0.37, density=1190.0, alpha=7.0e-5)
STEEL = Material(G=81e9, nu=0.30, density=7850.0, alpha=1.2e-5)


def _E(m: Material) -> float:
    return 2.0 * m.G * (1.0 + m.nu)  # Young's modulus


def hertz_E_star(a: Material, b: Material) -> float:
    """Hertz's E* of unlike spheres in Young's moduli: 1/E* = (1-nu1^2)/E1 + (1-nu2^2)/E2."""
    return 1.0 / ((1.0 - a.nu**2) / _E(a) + (1.0 - b.nu**2) / _E(b))


def mindlin_G_star(a: Material, b: Material) -> float:
    """Mindlin's G* of unlike spheres: 1/G* = 2(2-nu1)(1+nu1)/E1 + 2(2-nu2)(1+nu2)/E2."""
    return 1.0 / (
        2.0 * (2.0 - a.nu) * (1.0 + a.nu) / _E(a) + 2.0 * (2.0 - b.nu) * (1.0 + b.nu) / _E(b)
    )


def pair_state(ra: float, rb: float, delta: float, mats, species=(0, 1)) -> State:
    x = np.array([[4e-3, 5e-3, 5e-3], [4e-3 + ra + rb - delta, 5e-3, 5e-3]])
    return State(
        x=x, radius0=np.array([ra, rb]), box=np.full(3, 12e-3), species=np.array(species),
        materials=mats,
    )  # fmt: skip


@pytest.mark.parametrize("a, b", [(GLASS, PMMA), (GLASS, STEEL), (PMMA, STEEL)])
def test_pair_moduli_are_hertz_and_mindlin_for_unlike_spheres(a, b):
    e, g = pair_moduli(a.G, a.nu, b.G, b.nu)
    assert e == pytest.approx(hertz_E_star(a, b), rel=1e-14)
    assert g == pytest.approx(mindlin_G_star(a, b), rel=1e-14)
    e_aa, g_aa = pair_moduli(a.G, a.nu, a.G, a.nu)
    assert e_aa == pytest.approx(a.M, rel=1e-15) and g_aa == pytest.approx(a.G_star, rel=1e-15)


@pytest.mark.parametrize("species, ref", [((0, 1), "ab"), ((1, 0), "ab"), ((1, 1), "bb")])
def test_engine_force_of_unlike_spheres_is_hertz(species, ref):
    """Glass (R = 0.5 mm) on PMMA (R = 0.3 mm): F = 4/3 E* sqrt(R*) delta^(3/2), E* of the pair."""
    ra, rb, delta = 0.5e-3, 0.3e-3, 2e-6
    st = pair_state(ra, rb, delta, (GLASS, PMMA), species)
    eng = Engine(st, mu=0.0, damping=Damping("none", 0.0))
    e = hertz_E_star(GLASS, PMMA) if ref == "ab" else PMMA.M
    exact = 4.0 / 3.0 * e * math.sqrt(ra * rb / (ra + rb)) * delta**1.5
    assert -eng.F[0, 0] == pytest.approx(exact, rel=1e-9)
    assert eng.F[1, 0] == pytest.approx(exact, rel=1e-9)
    m = eng.measure()
    assert m["elastic_energy_normal"] == pytest.approx(0.4 * exact * delta, rel=1e-9)


def test_engine_tangential_stiffness_of_unlike_spheres_is_mindlin():
    """A small tangential slide s at fixed overlap stores F_t = 8 G* sqrt(R* delta) s."""
    ra, rb, delta = 0.5e-3, 0.5e-3, 1e-6
    st = pair_state(ra, rb, delta, (GLASS, STEEL))
    eng = Engine(st, mu=10.0, damping=Damping("none", 0.0))
    v = 1e-4
    st.v[1, 1] = v  # j slides along +y
    eng.dt = 1e-8
    eng.run(1)
    kt = 8.0 * mindlin_G_star(GLASS, STEEL) * math.sqrt(ra * rb / (ra + rb) * delta)
    # the stored force after one step: k_t v_t dt (velocity Verlet: v at the half step)
    assert abs(eng.ft[0, 1]) == pytest.approx(kt * v * eng.dt, rel=1e-3)


def checkerboard(cells: int, radius: float, spacing: float) -> State:
    """An SC lattice whose neighbours are always of the other species (glass / PMMA)."""
    st = packing.lattice("sc", cells, radius, spacing=spacing)
    idx = np.floor(st.x / spacing).astype(np.int64)
    sp = idx.sum(axis=1) % 2
    return State(
        x=st.x, radius0=st.radius0, box=st.box, species=sp, materials=(GLASS, PMMA),
        density_scale=1.0,
    )  # fmt: skip


@pytest.mark.parametrize("dT", [1.0, 10.0, 50.0, -1.0])
def test_two_species_lattice_fix_is_exact(dT):
    """SC checkerboard of glass and PMMA: every contact is glass-PMMA, p = f / d^2 (three
    contacts of branch d per sphere, volume d^3 per sphere); heated with the centres fixed,
    f' = 4/3 E*_gp sqrt(R*') (delta + R (alpha_g + alpha_p) dT)^(3/2), R*' from the grown radii."""
    R, cells = 0.5e-3, 4
    d = 2 * R * (1 - 2e-4)
    st = checkerboard(cells, R, d)
    eng = Engine(st, mu=0.0, damping=Damping("none", 0.0))
    e = hertz_E_star(GLASS, PMMA)
    delta0 = 2 * R - d
    p0 = 4.0 / 3.0 * e * math.sqrt(R / 2) * delta0**1.5 / d**2
    assert eng.measure()["p"] == pytest.approx(p0, rel=1e-11)
    eng.set_radii(st.thermal_radius(np.array([GLASS.alpha, PMMA.alpha]) * dT))
    rg, rp = R * (1 + GLASS.alpha * dT), R * (1 + PMMA.alpha * dT)
    f = 4.0 / 3.0 * e * math.sqrt(rg * rp / (rg + rp)) * (rg + rp - d) ** 1.5
    m = eng.measure()
    assert m["p"] == pytest.approx(f / d**2, rel=1e-11)
    assert m["Z"] == 6.0


def test_mixture_card_packing_fractions_and_masses():
    card = mixture_card(n=400, by="volume", fractions=(0.25, 0.75))
    pk = card.samples[0].packing
    mix = pk.mixture
    # by volume with glass 0.4 mm and PMMA 0.6 mm: X_s ~ phi_s / R_s^3
    x = np.array([0.25 / 0.4**3, 0.75 / 0.6**3])
    np.testing.assert_allclose(mix.fractions, x / x.sum(), rtol=1e-12)
    st = packing.random_packing(
        pk.radius_m, pk.initial_void_ratio, pk.seed, n_particles=400, mixture=mix
    )
    counts = np.bincount(st.species, minlength=2)
    np.testing.assert_array_equal(counts, mix.counts(400))
    assert counts.sum() == 400 and abs(counts[0] - 400 * mix.fractions[0]) <= 0.5
    np.testing.assert_array_equal(np.unique(st.radius0[st.species == 0]), [0.4e-3])
    rho = np.where(st.species == 0, GLASS.density, PMMA.density)
    np.testing.assert_allclose(st.mass, rho * 4 / 3 * np.pi * st.radius0**3, rtol=1e-15)
    phi = st.solid_volume() / st.volume
    assert 1 / phi - 1 == pytest.approx(2.0, rel=1e-12)  # e of the card


def mixture_card(n=200, by="number", fractions=(0.5, 0.5), p_T_kPa=(100.0,)):
    card = small_card(n=n, mu=0.1, p_T_kPa=p_T_kPa).model_dump(mode="json")
    card["samples"][0]["packing"] = {
        "kind": "random",
        "n_particles": n,
        "seed": 5,
        "species_fraction_by": by,
        "species": [
            {"name": "glass", "material": "soda_lime_glass", "fraction": fractions[0],
             "size_distribution": {"kind": "discrete", "sizes": [{"radius_mm": 0.4, "fraction": 1}]}},
            {"name": "pmma", "material": "pmma", "fraction": fractions[1],
             "size_distribution": {"kind": "discrete", "sizes": [{"radius_mm": 0.6, "fraction": 1}]}},
        ],
    }  # fmt: skip
    from thermodem.card import ExperimentCard

    return ExperimentCard.model_validate(card)


@pytest.fixture(scope="module")
def mixed_100kPa():
    """(card, StageResult) of 200 glass / PMMA spheres (half the volume each) at 100 kPa."""
    from thermodem.protocol.compress import compress_chain

    card = mixture_card(n=200, by="volume")
    ((_, res),) = list(compress_chain(card.samples[0], card))
    return card, res


def test_mixture_compresses_to_target_and_keeps_its_species(mixed_100kPa):
    card, res = mixed_100kPa
    st = res.state
    assert st.mixed and len(st.materials) == 2
    assert res.observables["p_kPa"] == pytest.approx(100.0, rel=5e-3)
    mix = card.samples[0].packing.mixture
    np.testing.assert_array_equal(np.bincount(st.species), mix.counts(200))
    # the species keep their own radii through the compression (radius = radius0)
    np.testing.assert_array_equal(np.unique(st.radius0[st.species == 1]), [0.6e-3])


@pytest.mark.parametrize("mode", ["fix", "release"])
def test_heating_grows_each_species_by_its_alpha_and_conserves_its_mass(mixed_100kPa, mode):
    from thermodem.protocol.heat import heat

    card, res = mixed_100kPa
    st = res.state
    dT = 10.0
    out = heat(st, res.history, dT, mode, card, res.observables["p_kPa"] * 1e3, 0.1)
    hot = out.state
    alpha = np.array([m.alpha for m in st.materials])[st.species]
    np.testing.assert_array_equal(hot.radius, st.radius0 * (1.0 + alpha * dT))
    for k in range(2):  # mass per species: from the reference radii, unchanged
        sel = st.species == k
        assert hot.mass[sel].sum() == st.mass[sel].sum()
    np.testing.assert_array_equal(hot.species, st.species)
    assert out.observables["dp_kPa"] > 0.0


def test_predict_from_step4_equals_the_dem_fix_on_a_mixture(mixed_100kPa):
    """The budget's step 4 (exact branches, per-pair E*, per-species alpha) is the DEM Fix."""
    from thermodem.budget import error_budget
    from thermodem.protocol.heat import heat

    card, res = mixed_100kPa
    st = res.state
    dTs = [1.0, 10.0, 50.0]
    b = error_budget(st, dTs)
    for row in b.rows:
        fix = heat(st, res.history, row.dT_K, "fix", card, res.observables["p_kPa"] * 1e3, 0.1)
        assert row.p_Pa["exact_branches"] == pytest.approx(fix.observables["p_kPa"] * 1e3, rel=1e-9)
    # step 1 uses the solid-volume means of the packing's species (eq. T26)
    from thermodem import theory
    from thermodem.predict_mix import components
    from thermodem.theory_mix import mean_values

    M, a = mean_values(components(st))  # the packing's own composition
    P = float(theory.packing_variable(b.packing.e, b.packing.Z))
    ref = theory.predict(b.packing.p_T_Pa, 10.0, M, P, a)
    assert b.rows[1].p_Pa["eq14"] == pytest.approx(float(ref.p_Pa), rel=1e-12)


def test_mixture_snapshot_round_trip(mixed_100kPa, tmp_path):
    from thermodem import snapshot

    _card, res = mixed_100kPa
    st = res.state
    path = tmp_path / "mix.h5"
    snapshot.write_snapshot(path, st, res.history, {}, {"card": "test"})
    back, hist, _obs, _par = snapshot.read_snapshot(path)
    np.testing.assert_array_equal(back.species, st.species)
    assert back.materials == st.materials
    np.testing.assert_array_equal(back.mass, st.mass)
    one = State(x=st.x, radius0=st.radius0, box=st.box)
    snapshot.write_snapshot(tmp_path / "one.h5", one, hist, {}, {"card": "test"})
    import h5py

    with h5py.File(tmp_path / "one.h5") as f:  # one material: the file as before species
        assert "species" not in f["particles/all"] and "species" not in f["parameters"]


def test_mixture_run_is_bitwise_equal_on_1_and_2_threads(mixed_100kPa):
    import numba

    _card, res = mixed_100kPa
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 numba threads")
    out = []
    for threads in (1, 2):
        st = res.state.copy()
        st.radius = st.thermal_radius(np.array([m.alpha for m in st.materials]) * 20.0)
        eng = Engine(st, res.history, mu=0.35, damping=Damping("local", 0.1), threads=threads)
        eng.run(300)
        out.append((st.x.copy(), st.v.copy(), eng.ft.copy()))
    for a, b in zip(*out, strict=True):
        np.testing.assert_array_equal(a, b)


def _problems(card: dict):
    import yaml

    from thermodem.card.load import card_problems

    _card, problems = card_problems(yaml.safe_dump(card, sort_keys=False), "mix.yaml")
    return problems


@pytest.mark.parametrize(
    "change, field, words",
    [
        (lambda s: s[1].update(fraction=0.4), "species", "sum to 0.9"),
        (lambda s: s[1].update(name="glass"), "species[1].name", "repeated"),
        (
            lambda s: s[0].update(
                material={
                    "preset": "pmma",
                    "temperature_dependence": {"dT_K": [0, 50], "G_GPa": [1.1, 1.0]},
                }
            ),
            "species[0].material.temperature_dependence",
            "constant properties",
        ),
    ],
)
def test_mixture_card_errors_name_the_field_and_line(change, field, words):
    card = mixture_card().model_dump(mode="json")
    change(card["samples"][0]["packing"]["species"])
    (p,) = _problems(card)
    assert p.path.endswith(field) and words in p.message and p.line is not None


def test_mixture_needs_n_particles():
    card = mixture_card().model_dump(mode="json")
    pk = card["samples"][0]["packing"]
    del pk["n_particles"]
    pk["box_side_mm"] = 10.0
    (p,) = _problems(card)
    assert p.path.endswith("packing.box_side_mm") and "n_particles" in p.message


def test_mixture_is_refused_with_paths():
    card = mixture_card().model_dump(mode="json")
    card["paths"] = [{"name": "c", "kind": "cycle", "amplitude_K": 5, "cycles": 1}]
    problems = _problems(card)
    assert any(p.path.endswith("packing.species") and "paths" in p.message for p in problems)


def test_predict_card_on_a_mixture_prints_the_mixture_prediction(tmp_path):
    """``predict --card`` with a mixture card: T28 (theory_mix, equal forces) of its mixture."""
    import json

    import yaml
    from typer.testing import CliRunner

    from thermodem import theory, theory_mix
    from thermodem.cli import app

    card = mixture_card(by="volume")
    path = tmp_path / "mix.yaml"
    path.write_text(yaml.safe_dump(card.model_dump(mode="json"), sort_keys=False))
    res = CliRunner().invoke(
        app, ["predict", "--card", str(path), "--pT", "100", "--dT", "10", "--e", "0.6", "--Z",
              "5.2", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    P = float(theory.packing_variable(0.6, 5.2))
    comps = card.samples[0].packing.mixture.components()
    ref = theory_mix.predict_mix(100e3, 10.0, P, comps, overlap="force")  # T28
    assert out["results"][0]["p_kPa"] == pytest.approx(float(ref.p_Pa) / 1e3, rel=1e-12)
    assert [q["name"] for q in out["material"]["species"]] == ["glass", "pmma"]
    bad = CliRunner().invoke(
        app, ["predict", "--card", str(path), "--pT", "100", "--target", "200"]
    )
    assert bad.exit_code == 2 and "mixture" in bad.output


def test_generalised_groups_average_the_realisations():
    from thermodem.report.generalised import generalised_groups
    from thermodem.report.match import base_name

    assert [base_name(s) for s in ("w3_1", "medium1000.a", "gp_12", "dense")] == [
        "w3", "medium1000", "gp", "dense",
    ]  # fmt: skip
    rows = [
        {
            "card": "c",
            "sample": f"gp_{k}",
            "stage": "heat",
            "p_T_target_kPa": 100.0,
            "dT_K": 10.0,
            "mode": "fix",
            "dp_kPa": dp,
            "difference_percent": d14,
            "difference_generalised_percent": dg,
        }
        for k, (dp, d14, dg) in enumerate([(50.0, 250.0, -8.0), (52.0, 256.0, -6.0)], 1)
    ]
    (g,) = generalised_groups(rows)
    assert g["group"] == "gp" and g["n"] == 2
    assert g["dp_kPa"] == 51.0 and g["difference_eq14_percent"] == 253.0
    assert g["difference_generalised_percent"] == -7.0
    assert g["difference_generalised_sd"] == pytest.approx(math.sqrt(2.0), rel=1e-12)


def test_a_mixture_card_round_trips_through_its_dump():
    """Species with and without their own sizes: the dump validates to the same mixture."""
    from thermodem.card import ExperimentCard

    card = mixture_card(by="volume").model_dump(mode="json")
    del card["samples"][0]["packing"]["species"][1]["size_distribution"]  # pmma: radius_mm
    card["samples"][0]["packing"]["radius_mm"] = 0.7
    a = ExperimentCard.model_validate(card)
    b = ExperimentCard.model_validate(a.model_dump(mode="json"))
    ma, mb = a.samples[0].packing.mixture, b.samples[0].packing.mixture
    assert [z.sizes.radii.tolist() for z in ma.species] == [[0.4e-3], [0.7e-3]]
    assert [z.sizes.radii.tolist() for z in mb.species] == [[0.4e-3], [0.7e-3]]
    np.testing.assert_array_equal(ma.fractions, mb.fractions)


def test_a_mixed_engine_continues_from_its_checkpoint_bit_for_bit(mixed_100kPa):
    """kill -9 safety for mixtures: checkpoint, restore with the species' materials, go on."""
    _card, res = mixed_100kPa
    st = res.state.copy()
    st.radius = st.thermal_radius(np.array([m.alpha for m in st.materials]) * 10.0)
    eng = Engine(st, res.history, mu=0.35, damping=Damping("local", 0.1), threads=1)
    eng.run(100)
    saved = eng.checkpoint()
    eng.run(200)
    back = Engine.restore(saved, st.species_materials, 0.35, Damping("local", 0.1), threads=1)
    assert back.state.mixed
    np.testing.assert_array_equal(back.state.species, eng.state.species)
    back.run(200)
    for a, b in ((eng.state.x, back.state.x), (eng.state.v, back.state.v), (eng.ft, back.ft)):
        np.testing.assert_array_equal(a, b)


def test_viewer_exports_carry_the_species(mixed_100kPa, tmp_path):
    """extxyz: a ``material`` column 1, 2 (ASE reads it back); LAMMPS dump: type = species + 1."""
    from thermodem import snapshot
    from thermodem.snapshot.export import export

    _card, res = mixed_100kPa
    st = res.state
    path = tmp_path / "mix.h5"
    snapshot.write_snapshot(path, st, res.history, {}, {"card": "test"})
    (xyz,) = export(path, "extxyz", tmp_path / "mix.extxyz")
    ase_io = pytest.importorskip("ase.io")
    atoms = ase_io.read(xyz)
    np.testing.assert_array_equal(atoms.arrays["material"], st.species + 1)
    np.testing.assert_array_equal(atoms.arrays["radius"], st.radius)
    dump = export(path, "lammps-dump", tmp_path / "mix.dump")[0]
    lines = dump.read_text().splitlines()
    start = lines.index(next(x for x in lines if x.startswith("ITEM: ATOMS"))) + 1
    types = np.array([int(x.split()[1]) for x in lines[start : start + st.n]])
    np.testing.assert_array_equal(types, st.species + 1)


def test_predict_card_with_a_size_distribution_prints_the_generalisation():
    """``predict --card`` on a polydisperse card: the --sizes table of its first sample (T8)."""
    import json
    from pathlib import Path

    from typer.testing import CliRunner

    from thermodem import theory, theory_poly
    from thermodem.card import load_card
    from thermodem.cli import app

    path = Path(__file__).parents[1] / "experiments" / "poly_uniform.yaml"
    args = ["predict", "--card", str(path), "--pT", "100", "--dT", "10", "--e", "0.6", "--Z", "5"]
    res = CliRunner().invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    (row,) = json.loads(res.stdout)["results"]
    card = load_card(path)
    m = card.material
    P = float(theory.packing_variable(0.6, 5.0))
    M = float(theory.material_variable(m.G_GPa * 1e9, m.nu))
    ref = theory_poly.predict_poly(
        100e3, 10.0, M, P, m.alpha_per_K, *card.samples[0].packing.sizes.nodes()
    )
    assert row["dp_strain_kPa"] == pytest.approx(float(ref.dp_Pa) / 1e3, rel=1e-12)
    assert row["dp_kPa"] == pytest.approx(
        float(theory.predict(100e3, 10.0, M, P, m.alpha_per_K).dp_Pa) / 1e3, rel=1e-12
    )
