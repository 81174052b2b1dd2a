"""The generalised eq. (14) (issue 24, docs/theory.md): limits, algebra, CLI, ``predict --from``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from cards import small_card
from typer.testing import CliRunner

from thermodem import sizes, theory
from thermodem import theory_poly as tp
from thermodem.cli import app

runner = CliRunner()
M = float(theory.material_variable(29e9, 0.2))
ALPHA = 9e-6
P_T = np.array([0.0, 10e3, 100e3, 1000e3, 100e3, 100e3])
DT = np.array([10.0, 1.0, 10.0, 50.0, -0.5, 0.0])


@pytest.mark.parametrize("contacts", tp.CONTACTS)
@pytest.mark.parametrize("overlap", tp.OVERLAPS)
def test_one_size_is_eq14_exactly(contacts, overlap):
    r, n = sizes.monodisperse(0.37e-3).nodes()
    P = float(theory.packing_variable(0.65, 5.3))
    got = tp.predict_poly(P_T, DT, M, P, ALPHA, r, n, contacts=contacts, overlap=overlap)
    ref = theory.predict(P_T, DT, M, P, ALPHA)
    assert np.asarray(got.dp_Pa) == pytest.approx(np.asarray(ref.dp_Pa), rel=1e-12, abs=1e-300)
    assert np.asarray(got.p_Pa) == pytest.approx(np.asarray(ref.p_Pa), rel=1e-12)
    assert tp.size_factor(r, n, contacts) == pytest.approx(1.0, rel=1e-15)
    # cooling past the opening point: both open, p = 0
    big = tp.predict_poly(100e3, -500.0, M, P, ALPHA, r, n, overlap=overlap)
    assert big.contacts_open and big.p_Pa == 0.0 and big.dp_Pa == -100e3


def test_size_factor_of_a_bidisperse_mix_by_hand():
    a, b, na, nb = 1.0, 2.0, 0.8, 0.2
    pairs = [(a, a, na * na), (a, b, 2 * na * nb), (b, b, nb * nb)]
    w = [m * (x + y) ** 2 for x, y, m in pairs]
    g = [math.sqrt(x * y / (x + y)) * (x + y) ** 2.5 for x, y, _ in pairs]
    kappa = sum(wi * gi for wi, gi in zip(w, g, strict=True)) / sum(w)
    kappa /= 4 * (na * a**3 + nb * b**3)
    assert tp.size_factor([a, b], [na, nb]) == pytest.approx(kappa, rel=1e-14)
    # surface sharing: weights (n_i R_i^2)(n_j R_j^2)
    ws = [m * x**2 * y**2 for x, y, m in pairs]
    ks = (
        sum(wi * gi for wi, gi in zip(ws, g, strict=True)) / sum(ws) / (4 * (na * a**3 + nb * b**3))
    )
    assert tp.size_factor([a, b], [na, nb], "surface") == pytest.approx(ks, rel=1e-14)


def love_weber(rstar, s, w, delta, u, e, Z, n3):
    """p = (1/3V) sum_c f_c S_c over N_c = Z N / 2 contacts shared by the weights w, N = 1."""
    V = (4.0 / 3.0) * math.pi * n3 * (1.0 + e)
    f = (4.0 / 3.0) * M * np.sqrt(rstar * (1 + u)) * np.maximum(delta, 0.0) ** 1.5
    return (Z / 2.0) * float(np.sum(w * f * s)) / (3.0 * V)


@pytest.mark.parametrize("overlap", tp.OVERLAPS)
def test_generalised_is_the_contact_sum_it_claims(overlap):
    """The closed forms against the Love-Weber sum over the assumed contacts, done directly."""
    r = np.array([0.2e-3, 0.35e-3, 0.6e-3])
    n = np.array([0.5, 0.3, 0.2])
    e, Z, p_T, dT = 0.6, 4.8, 100e3, 50.0
    u = ALPHA * dT
    rstar, s, w = tp.pair_table(r, n)
    n3 = float(np.sum(n * r**3))
    # the overlap(s) at T that give p_T (bisection on the scale of the overlaps)
    shape = s if overlap == "strain" else np.ones_like(s)
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if love_weber(rstar, s, w, mid * shape, 0.0, e, Z, n3) < p_T:
            lo = mid
        else:
            hi = mid
    d_T = mid * shape
    expect = love_weber(rstar, s, w, d_T + u * s, u, e, Z, n3)
    P = float(theory.packing_variable(e, Z))
    got = tp.predict_poly(p_T, dT, M, P, ALPHA, r, n, overlap=overlap)
    assert got.p_Pa == pytest.approx(expect, rel=1e-12)


def test_strain_is_eq14_with_kappa_P():
    s = sizes.uniform(0.25e-3, 0.75e-3)
    r, n = s.nodes()
    k = tp.size_factor(r, n)
    assert k == pytest.approx(1.0868, abs=1e-4)
    P = 3.2
    got = tp.predict_poly(P_T, DT, M, P, ALPHA, r, n)
    assert np.array_equal(got.dp_Pa, theory.predict(P_T, DT, M, k * P, ALPHA).dp_Pa)


# ------------------------------------------------------------------------------------------ CLI
def run_json(*args: str) -> dict:
    res = runner.invoke(app, ["predict", *args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_predict_sizes_one_size_equals_eq14():
    out = run_json("--sizes", "discrete:0.5=1", "--packing", "medium", "--pT", "10,1000")
    assert out["sizes"]["kappa"] == pytest.approx(1.0, rel=1e-15)
    for row in out["results"]:
        assert row["dp_strain_kPa"] == pytest.approx(row["dp_kPa"], rel=1e-12)
        assert row["dp_equal_kPa"] == pytest.approx(row["dp_kPa"], rel=1e-12)


def test_predict_grading_file_equals_the_spec(tmp_path):
    f = tmp_path / "lbb.csv"
    f.write_text("size_mm,passing_percent\n0.6,0\n0.71,10\n0.85,50  # D50\n1.0,90\n1.18,100\n")
    a = run_json("--grading", str(f), "--packing", "dense", "--pT", "100", "--dT", "10")
    b = run_json("--sizes", "grading:0.6=0,0.71=10,0.85=50,1.0=90,1.18=100", "--packing",
                 "dense", "--pT", "100", "--dT", "10")  # fmt: skip
    assert a["results"] == b["results"] and a["sizes"]["by"] == "mass"
    assert a["results"][0]["diff_strain_percent"] > 0  # kappa > 1: a larger dp than eq. (14)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--sizes", "uniform:0.75,0.25"], "radius_min < radius_max"),
        (["--sizes", "discrete:0.4=0.5,0.8=0.4"], "sum to 0.9"),
        (["--sizes", "uniform:0.25,0.75", "--target", "200"], "drop --target"),
        (["--sizes", "uniform:0.25,0.75", "--grading", "x.csv"], "not both"),
    ],
)
def test_predict_sizes_bad_input(args, words):
    res = runner.invoke(app, ["predict", *args])
    assert res.exit_code == 2
    assert words in res.output and "Traceback" not in res.output


def test_bad_grading_file_names_the_line(tmp_path):
    f = tmp_path / "bad.csv"
    f.write_text("size_mm,passing_percent\n0.6,0\n0.71;x\n1.18,100\n")
    res = runner.invoke(app, ["predict", "--grading", str(f)])
    assert res.exit_code == 2 and "bad.csv:3" in res.output


# ------------------------------------------------------------------------- predict --from, poly
@pytest.fixture(scope="module")
def poly_300(tmp_path_factory):
    """A width-3 polydisperse packing prepared with the DEM (N = 300, mu = 0.1, 100 kPa)."""
    from thermodem.protocol.compress import compress_chain
    from thermodem.snapshot import write_snapshot

    card = small_card(n=300, mu=0.1, p_T_kPa=(100.0,))
    data = card.model_dump(mode="json")
    pk = data["samples"][0]["packing"]
    pk.pop("radius_mm")
    pk["size_distribution"] = {"kind": "uniform", "radius_min_mm": 0.25, "radius_max_mm": 0.75}
    card = type(card).model_validate(data)
    res = list(compress_chain(card.samples[0], card))[-1][1]
    h5 = tmp_path_factory.mktemp("poly") / "w3.h5"
    obs = {k: v for k, v in res.observables.items() if not isinstance(v, str)}
    write_snapshot(h5, res.state, res.history, obs, card.model_dump(mode="json"))
    return card, res, h5


def test_predict_from_polydisperse_step4_is_the_dem_fix(poly_300):
    from thermodem.protocol.heat import heat

    card, res, h5 = poly_300
    assert res.state.radius0.max() / res.state.radius0.min() > 2.9
    out = run_json("--from", str(h5), "--dT", "1,10,50")
    assert out["packing"]["monodisperse"] is False
    for row, gen in zip(out["results"], out["generalised"], strict=True):
        fix = heat(res.state, res.history, row["dT_K"], "fix", card, 0.0, 0.1).observables
        assert row["steps"][3]["p_kPa"] == pytest.approx(fix["p_kPa"], rel=1e-9)
        # the generalised prediction is closer to the DEM Fix than eq. (14) with mean values
        eq14 = abs(row["steps"][0]["dp_diff_vs_step4_percent"])
        assert abs(gen["dp_diff_vs_step4_percent"]["strain"]) < eq14
    res_t = runner.invoke(app, ["predict", "--from", str(h5), "--dT", "10"], env={"COLUMNS": "120"})
    assert res_t.exit_code == 0 and "generalised eq. (14)" in res_t.output


# ------------------------------------------------------------------- the run summary's table
def test_run_summary_shows_the_generalised_prediction():
    from rich.console import Console

    from thermodem import report
    from thermodem.report.sizes import generalised_rows

    card = small_card().model_dump(mode="json")
    pk = card["samples"][0]["packing"]
    pk.pop("radius_mm")
    sd = {"kind": "discrete", "sizes": [{"radius_mm": 0.5, "fraction": 1.0}]}
    pk["size_distribution"] = sd
    P = float(theory.packing_variable(0.6, 4.5))
    eq14 = theory.predict(100e3, 10.0, M, P, ALPHA)
    row = {"sample": "s", "stage": "heat", "mode": "fix", "p_T_target_kPa": 100.0, "dT_K": 10.0,
           "p_T_Pa": 100e3, "p_T_kPa": 100.0, "e_T": 0.6, "Z_T": 4.5, "dp_kPa": 50.0,
           "dp_analytical_kPa": eq14.dp_Pa / 1e3}  # fmt: skip
    (one,) = generalised_rows(card, [row])
    assert one["dp_generalised_kPa"] == pytest.approx(eq14.dp_Pa / 1e3, rel=1e-12)  # one size
    pk["size_distribution"] = {"kind": "uniform", "radius_min_mm": 0.25, "radius_max_mm": 0.75}
    (wide,) = generalised_rows(card, [row])
    r, n = sizes.uniform(0.25e-3, 0.75e-3).nodes()
    expect = tp.predict_poly(100e3, 10.0, M, P, ALPHA, r, n).dp_Pa / 1e3
    assert wide["dp_generalised_kPa"] == pytest.approx(expect, rel=1e-12)
    assert wide["difference_generalised_percent"] == pytest.approx(100 * (expect / 50 - 1))
    console = Console(width=160, record=True)
    console.print(report.run_summary(card, [row]))
    assert "Δp gen" in console.export_text()
    assert generalised_rows(small_card().model_dump(mode="json"), [row]) == []
