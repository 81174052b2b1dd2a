"""The material library: its entries, names, labels, ``predict --material``, and cards by name."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from typer.testing import CliRunner

from thermodem import materials
from thermodem import theory as th
from thermodem.card import MaterialCard, card_problems, load_card
from thermodem.cli import app
from thermodem.reference import paper
from thermodem.runner import plan

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
QUICKSTART = (ROOT / "experiments" / "quickstart.yaml").read_text(encoding="utf-8")
QUICK_MATERIAL = "material: {G_GPa: 29.0, nu: 0.20, density_kg_m3: 2700, alpha_per_K: 9.0e-6}"


def test_library_has_the_papers_glass_and_sourced_handbook_materials():
    lib = materials.library()
    t1 = paper()["material"]
    glass = lib["glass"]
    assert (glass.G_GPa, glass.nu, glass.density_kg_m3, glass.alpha_per_K) == (
        t1["G_Pa"] / 1e9,
        t1["nu"],
        t1["density_kg_m3"],
        t1["alpha_per_K"],
    )
    assert "Table 1" in glass.source
    for name in ("quartz", "quartz_sand", "steel", "pmma", "alumina", "soda_lime_glass"):
        assert name in lib
    for m in lib.values():
        assert m.source and m.title
        assert m.G_GPa > 0 and -1 < m.nu < 0.5 and m.density_kg_m3 > 0 and 0 < m.alpha_per_K < 1e-3
        assert th.material_variable(m.G_GPa * 1e9, m.nu) > 0  # eq. (12) accepts every entry
    # physical order: steel and alumina stiffer than glass, PMMA far softer and more expansive
    assert lib["alumina"].G_GPa > lib["steel"].G_GPa > lib["quartz"].G_GPa > glass.G_GPa
    assert lib["pmma"].G_GPa < 2 and lib["pmma"].alpha_per_K > 5 * glass.alpha_per_K
    assert lib["steel"].density_kg_m3 > 2.5 * lib["quartz"].density_kg_m3


def test_names_are_forgiving_and_unknown_names_list_the_known():
    assert materials.get("Quartz").name == "quartz"
    assert materials.get("soda-lime glass").name == "soda_lime_glass"
    with pytest.raises(ValueError, match="known: glass, .*steel"):
        materials.get("unobtainium")


@pytest.mark.parametrize(
    ("name", "overrides", "label"),
    [
        (None, {}, "glass"),
        ("quartz", {"G_GPa": 40.0}, "quartz (modified: G)"),
        ("quartz", {"G_GPa": 44.0}, "quartz"),  # the same value is no modification
        (None, {"nu": 0.3, "alpha_per_K": 1e-5}, "glass (modified: nu, alpha)"),
        (None, {"G_GPa": 10.0, "nu": 0.3, "alpha_per_K": 2e-5}, "custom"),
        ("steel", {"G_GPa": 1.0, "nu": 0.3, "alpha_per_K": 1e-5}, "custom"),  # nu as steel's
    ],
)
def test_labels_say_custom_never_modified_glass_for_an_entirely_custom_material(
    name, overrides, label
):
    full = {"G_GPa": None, "nu": None, "alpha_per_K": None, **overrides}
    values, got = materials.resolve(name, full)
    assert got == label
    assert values["G_GPa"] == overrides.get("G_GPa", materials.get(name or "glass").G_GPa)


def predict_json(*args: str) -> dict:
    res = runner.invoke(app, ["predict", "--packing", "fcc", "--pT", "100", *args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_predict_material_by_name_is_eq14_with_its_values():
    out = predict_json("--material", "quartz", "--dT", "10")
    assert out["material"]["name"] == "quartz"
    assert out["material"]["G_GPa"] == 44.0 and out["material"]["nu"] == 0.08
    (r,) = out["results"]
    # eq. (14) by hand: s = (3 sqrt2 pi p_T / (M P))^(2/3), p = p_T sqrt(1+u) (1 + 2u/s)^(3/2)
    M, P, u = 44e9 / (1 - 0.08), 12 / 1.3505, 1.2e-5 * 10
    s = (3 * math.sqrt(2) * math.pi * 100e3 / (M * P)) ** (2 / 3)
    expected = 100 * math.sqrt(1 + u) * (1 + 2 * u / s) ** 1.5
    assert r["p_kPa"] == pytest.approx(expected, rel=1e-3)  # e_T of FCC rounded to 1.3505 here
    assert r["p_kPa"] == pytest.approx(308.7, abs=0.05)
    glass = predict_json("--dT", "10")["results"][0]["p_kPa"]
    assert glass == pytest.approx(221.3, abs=0.05)  # Table 2
    # the same values given one by one are the same numbers, labelled custom
    custom = predict_json("--G", "44", "--nu", "0.08", "--alpha", "1.2e-5", "--dT", "10")
    assert custom["material"]["name"] == "custom"
    assert custom["results"][0]["p_kPa"] == r["p_kPa"]
    mod = predict_json("--material", "steel", "--G", "70", "--dT", "10")
    assert mod["material"]["name"] == "steel (modified: G)"


def test_predict_material_list_shows_every_material_with_its_source():
    res = runner.invoke(app, ["predict", "--material", "list"])
    assert res.exit_code == 0, res.output
    text = " ".join(res.stdout.split())
    for m in materials.library().values():
        assert m.name in text
    assert "EN 1993-1-1" in text and "Table 1" in text and "room-temperature" in text
    data = json.loads(runner.invoke(app, ["predict", "--material", "list", "--json"]).stdout)
    assert [m["name"] for m in data["materials"]] == list(materials.names())
    assert data["materials"][0]["G_GPa"] == 29.0


def card_with(material_line: str):
    text = QUICKSTART.replace(QUICK_MATERIAL, material_line)
    assert text != QUICKSTART or material_line == QUICK_MATERIAL
    return card_problems(text, "card.yaml")


def test_card_material_by_name_keeps_the_task_keys_of_the_same_values():
    explicit, problems = card_with(QUICK_MATERIAL)
    assert not problems
    for line in (
        "material: glass",
        "material: {preset: glass}",
        "material: {preset: glass, nu: 0.2}",
    ):
        card, problems = card_with(line)
        assert not problems, problems
        assert [t.key for t in plan(card)] == [t.key for t in plan(explicit)]
        assert card.material.label == "glass"
    q_vals = materials.get("quartz").values()
    values_line = "material: " + json.dumps(q_vals)
    by_values, _ = card_with(values_line)
    by_name, _ = card_with("material: quartz")
    assert by_name.material.model_dump() == q_vals  # exactly the four values, no 'preset'
    assert [t.key for t in plan(by_name)] == [t.key for t in plan(by_values)]
    assert [t.key for t in plan(by_name)] != [t.key for t in plan(explicit)]
    assert by_values.material.label == "custom" and by_name.material.label == "quartz"


def test_card_preset_with_an_override():
    card, problems = card_with("material: {preset: steel, nu: 0.25}")
    assert not problems
    assert card.material.model_dump() == {**materials.get("steel").values(), "nu": 0.25}
    assert card.material.label == "steel (modified: nu)"
    assert card.material.to_material().G == 81e9
    assert MaterialCard().label == "glass"


@pytest.mark.parametrize(
    ("line", "needle"),
    [
        ("material: quarz", "material.preset: Input should be 'glass'"),
        ("material: {preset: quarz}", "(got 'quarz')"),
        ("material: {name: quartz}", "named by 'preset: NAME'"),
        ("material: {preset: quartz, G_GPa: -1}", "material.G_GPa: Input should be greater than"),
        ("material: [quartz]", "give a material's name"),
    ],
)
def test_card_material_problems_name_the_line_and_the_field(line, needle):
    card, problems = card_with(line)
    assert card is None or problems
    (p,) = problems
    assert p.line == 7 and needle in str(p)


def test_every_shipped_card_loads_and_dumps_exactly_four_material_values():
    for path in sorted((ROOT / "experiments").glob("*.yaml")):
        card = load_card(path)
        dump = card.material.model_dump()
        assert set(dump) - {"temperature_dependence"} == set(materials.FIELDS)
        # the table is dumped only where the card gives one (task keys of the others unchanged)
        assert ("temperature_dependence" in dump) == ("temperature_dependence" in path.read_text())


@pytest.mark.parametrize(
    ("args", "label"),
    [
        (["--material", "quartz"], "quartz"),
        (["--material", "quartz", "--G", "40"], "quartz (modified: G)"),
        (["--G", "10", "--nu", "0.3", "--alpha", "2e-5"], "custom"),
    ],
)
def test_predict_from_a_packing_names_the_material_it_used(args, label):
    data = ROOT / "examples" / "fcc3_100kPa.data"
    res = runner.invoke(app, ["predict", "--from", str(data), "--dT", "10", *args, "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["material"]["name"] == label
