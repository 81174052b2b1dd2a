"""Experiment cards: the models, YAML loading with paths and line numbers, validate, schema."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from thermodem.card import (
    CardError,
    ExperimentCard,
    card_problems,
    load_card,
    parse_card,
    schema_json,
)
from thermodem.cli import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()

BASE = """\
name: t
material:
  G_GPa: 29.0
  nu: 0.2
  density_kg_m3: 2700
  alpha_per_K: 9.0e-6
samples:
  - name: s
    packing:
      kind: fcc
      cells: 3
      radius_mm: 0.5
    mu_compression: 0.0
compression:
  p_T_kPa: [10, 100, 1000]
  approach_kPa: 1.0
heating:
  dT_K: [1, 10, 50]
  modes: [fix]
output:
  directory: ""
"""


def mutate(line: int, new: str | None) -> str:
    """BASE with 1-based ``line`` replaced (None deletes it)."""
    lines = BASE.splitlines()
    if new is None:
        del lines[line - 1]
    else:
        lines[line - 1] = new
    return "\n".join(lines) + "\n"


def test_base_card_is_valid_and_converts_to_si():
    card = parse_card(BASE)
    assert card.samples[0].packing.n_particles == 108
    assert card.compression.p_T_Pa == [10e3, 100e3, 1000e3]
    m = card.material.to_material()
    assert (m.G, m.nu, m.density, m.alpha) == (29e9, 0.2, 2700.0, 9e-6)
    assert m.M == pytest.approx(36.25e9)
    assert card.output_directory == Path("results/t")
    assert card.release.mu == 0.35 and card.compression.max_strain_rate_per_s == 0.002


def test_yaml12_floats_are_numbers():
    card = parse_card(mutate(6, "  alpha_per_K: 9e-6"))
    assert card.material.alpha_per_K == 9e-6


MALFORMED = [
    # (case, card text, dotted path, line, words in the reason)
    ("wrong type", mutate(3, "  G_GPa: abc"), "material.G_GPa", 3, "valid number"),
    ("unknown key", mutate(5, "  colour: red"), "material.colour", 5, "unknown key"),
    (
        "negative modulus",
        mutate(3, "  G_GPa: -29"),
        "material.G_GPa",
        3,
        "greater than or equal to 0.000001",
    ),
    ("empty dT list", mutate(18, "  dT_K: []"), "heating.dT_K", 18, "at least 1"),
    (
        "mu < 0",
        mutate(13, "    mu_compression: -0.1"),
        "samples[0].mu_compression",
        13,
        "greater than or equal to 0",
    ),
    (
        "duplicate p_T",
        mutate(15, "  p_T_kPa: [10, 100, 100]"),
        "compression.p_T_kPa[2]",
        15,
        "duplicates",
    ),
    ("YAML syntax error", mutate(4, "  nu: 0.2: 3"), "", 4, "YAML syntax error"),
    (
        "python tag",
        mutate(1, "name: !!python/object/apply:os.system ['echo hi']"),
        "",
        1,
        "refused",
    ),
    ("path escape", mutate(21, '  directory: "../elsewhere"'), "output.directory", 21, "'..'"),
    ("absolute path", mutate(21, "  directory: /tmp/x"), "output.directory", 21, "relative"),
    (
        "both n_particles and box_side",
        BASE.replace(
            "kind: fcc\n      cells: 3", "kind: random\n      n_particles: 9\n      box_side_mm: 2"
        ),
        "samples[0].packing",
        9,
        "exactly one of n_particles and box_side_mm",
    ),
    ("nu = 0.5", mutate(4, "  nu: 0.5"), "material.nu", 4, "less than 0.5"),
    (
        "unsorted p_T",
        mutate(15, "  p_T_kPa: [100, 10]"),
        "compression.p_T_kPa[1]",
        15,
        "sorted ascending",
    ),
    ("unknown mode", mutate(19, "  modes: [fix, melt]"), "heating.modes[1]", 19, "'fix' or"),
    ("missing required field", mutate(11, None), "samples[0].packing.cells", 9, "required"),
    (
        "approach above p_T",
        mutate(16, "  approach_kPa: 10"),
        "compression.approach_kPa",
        16,
        "below the smallest p_T",
    ),
    (
        "float for int",
        mutate(11, "      cells: 3.5"),
        "samples[0].packing.cells",
        11,
        "valid integer",
    ),
    (
        "bool for float",
        mutate(16, "  approach_kPa: true"),
        "compression.approach_kPa",
        16,
        "valid number",
    ),
    (
        "too few cells",
        mutate(11, "      cells: 2"),
        "samples[0].packing.cells",
        11,
        "greater than or equal to 3",
    ),
    ("unknown packing kind", mutate(10, "      kind: hex"), "samples[0].packing.kind", 10, "'hex'"),
    ("missing kind", mutate(10, None), "samples[0].packing", 9, "missing key 'kind'"),
    ("duplicate key", mutate(5, "  G_GPa: 30"), "material.G_GPa", 5, "duplicate key"),
    ("unknown section", mutate(20, "outputs:"), "outputs", 20, "unknown key"),
    (
        "alpha dT >= 1",
        mutate(6, "  alpha_per_K: 9.0e-3").replace("[1, 10, 50]", "[1, 200]"),
        "heating.dT_K[1]",
        18,
        "alpha * dT",
    ),
    ("bad name", mutate(1, "name: bad name!"), "name", 1, "pattern"),
    ("duplicate dT", mutate(18, "  dT_K: [1, 10, 1]"), "heating.dT_K[2]", 18, "duplicates"),
    (
        "speed-up with viscous damping from the start",
        mutate(
            16,
            "  approach_kPa: 1.0\n  gas_speedup_max: 10\n  approach_damping_from: start\n"
            "  damping: {model: viscous, coefficient: 0.1}",
        ),
        "compression.gas_speedup_max",
        17,
        "time scale of its own",
    ),
    ("empty card", "", "", 1, "empty"),
    ("not a mapping", "- a\n- b\n", "", 1, "mapping"),
]


@pytest.mark.parametrize(
    ("case", "text", "path", "line", "reason"), MALFORMED, ids=[m[0] for m in MALFORMED]
)
def test_malformed_card_reports_path_and_line(case, text, path, line, reason):
    card, problems = card_problems(text, "bad.yaml")
    assert card is None
    assert len(problems) >= 1
    hit = [p for p in problems if p.path == path and p.line == line]
    assert hit, [str(p) for p in problems]
    assert reason in hit[0].message
    assert str(hit[0]).startswith(f"bad.yaml:{line}: ")


def test_duplicate_sample_names_point_at_the_second():
    text = BASE.replace(
        "    mu_compression: 0.0\n",
        "    mu_compression: 0.0\n  - {name: s, packing: {kind: sc, cells: 5}, mu_compression: 0}\n",
    )
    _, problems = card_problems(text, "x.yaml")
    assert [(p.path, p.line) for p in problems] == [("samples[1].name", 14)]
    assert "samples[0]" in problems[0].message


def test_every_problem_of_a_card_is_reported_at_once():
    text = mutate(3, "  G_GPa: -1").replace("  nu: 0.2", "  nu: 2").replace("[fix]", "[]")
    _, problems = card_problems(text, "x.yaml")
    assert {(p.path, p.line) for p in problems} == {
        ("material.G_GPa", 3),
        ("material.nu", 4),
        ("heating.modes", 19),
    }


def test_load_card_raises_card_error_with_problems(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text(mutate(4, "  nu: 0.5"))
    with pytest.raises(CardError) as info:
        load_card(f)
    (p,) = info.value.problems
    assert (p.file, p.path, p.line) == (str(f), "material.nu", 4)
    assert isinstance(info.value, ValueError) and f"{f}:4: material.nu" in str(info.value)
    with pytest.raises(CardError, match="cannot read"):
        load_card(tmp_path / "missing.yaml")


def test_python_tags_are_never_constructed(tmp_path):
    marker = tmp_path / "pwned"
    text = f"name: !!python/object/apply:os.system ['touch {marker}']\n"
    _, problems = card_problems(text)
    assert problems and "refused" in problems[0].message
    assert not marker.exists()


def test_validate_command_reports_all_cards_and_writes_nothing(tmp_path):
    (tmp_path / "good.yaml").write_text(BASE)
    (tmp_path / "a.yaml").write_text(mutate(3, "  G_GPa: -29"))
    (tmp_path / "b.yaml").write_text(mutate(18, "  dT_K: []").replace("[fix]", "[boil]"))
    (tmp_path / "c.yaml").write_text(mutate(4, "  nu: 0.2: 3"))
    before = sorted(tmp_path.iterdir())
    names = ["good.yaml", "a.yaml", "b.yaml", "c.yaml"]
    res = runner.invoke(app, ["validate", *[str(tmp_path / n) for n in names]])
    assert res.exit_code == 2
    out = res.stdout
    assert f"{tmp_path / 'good.yaml'}: ok (1 sample(s), 3 p_T, 3 dT, modes fix)" in out
    assert f"{tmp_path / 'a.yaml'}:3: material.G_GPa:" in out
    assert f"{tmp_path / 'b.yaml'}:18: heating.dT_K:" in out
    assert f"{tmp_path / 'b.yaml'}:19: heating.modes[0]:" in out
    assert f"{tmp_path / 'c.yaml'}:4: <card>: YAML syntax error" in out
    assert sorted(tmp_path.iterdir()) == before


def test_validate_ok_exits_0():
    res = runner.invoke(app, ["validate", str(ROOT / "experiments" / "quickstart.yaml")])
    assert res.exit_code == 0 and "ok (2 sample(s)" in res.stdout


EXPERIMENTS = sorted((ROOT / "experiments").glob("*.yaml"))


def test_the_campaign_cards_exist():
    assert {p.name for p in EXPERIMENTS} >= {
        "regular_fix.yaml",
        "random_fix.yaml",
        "random_release.yaml",
        "quickstart.yaml",
    }


@pytest.mark.parametrize("path", EXPERIMENTS, ids=[p.name for p in EXPERIMENTS])
def test_every_experiment_card_validates(path):
    first = path.read_text().splitlines()[0]
    assert first == "# yaml-language-server: $schema=../schemas/experiment.schema.json"
    card = load_card(path)
    assert card.name == path.stem
    if path.stem == "temperature_dependent_steel":  # EN 1993-1-2's carbon steel at 100 C
        td = card.material.temperature_dependence
        assert card.material.G_GPa == td.G_GPa[0] == pytest.approx(210.0 / 2.6, abs=5e-3)
        assert (
            card.material.alpha_per_K == td.alpha_per_K[0] == pytest.approx(1.2e-5 + 0.8e-8 * 100)
        )
        assert td.alpha_per_K[-1] == pytest.approx(1.2e-5 + 0.8e-8 * 150)
        assert td.G_GPa[-1] == pytest.approx(0.95 * 210.0 / 2.6, abs=5e-3)  # k_E 1 -> 0.9 at 200 C
    else:  # the paper's glass beads (Table 1)
        assert card.material.G_GPa == 29.0 and card.material.alpha_per_K == 9.0e-6


def test_campaign_cards_follow_the_paper():
    reg = load_card(ROOT / "experiments" / "regular_fix.yaml")
    assert [(s.name, s.packing.n_particles, s.mu_compression) for s in reg.samples] == [
        ("fcc", 108, 0.0),
        ("sc", 125, 0.0),
    ]
    assert reg.compression.p_T_kPa == [10, 100, 1000] and reg.heating.dT_K == [0, 1, 10, 50]
    for name, modes in (("random_fix", ["fix"]), ("random_release", ["fix", "release"])):
        c = load_card(ROOT / "experiments" / f"{name}.yaml")
        assert [(s.name, s.mu_compression, s.packing.seed) for s in c.samples] == [
            ("dense", 0.01, 1),
            ("medium", 0.10, 2),
            ("loose", 0.34, 3),
        ]
        assert all(s.packing.box_side_mm == 20.0 for s in c.samples)
        assert all(s.packing.initial_void_ratio == 2.0 for s in c.samples)
        assert c.heating.dT_K == [1, 10, 50] and c.heating.modes == modes
        assert c.release.mu == 0.35
    q = load_card(ROOT / "experiments" / "quickstart.yaml")
    assert [s.packing.kind for s in q.samples] == ["fcc", "random"]
    assert q.samples[1].packing.n_particles == 400 and q.heating.modes == ["fix", "release"]


def test_committed_schema_is_not_stale():
    committed = (ROOT / "schemas" / "experiment.schema.json").read_text()
    assert committed == schema_json(), "run: thermodem schema"


def test_schema_command_writes_the_schema(tmp_path):
    out = tmp_path / "s" / "experiment.schema.json"
    res = runner.invoke(app, ["schema", "--out", str(out)])
    assert res.exit_code == 0
    text = out.read_text()
    assert text == schema_json() and text.endswith("}\n")
    schema = json.loads(text)
    assert schema["additionalProperties"] is False
    assert schema["required"] == ["name", "samples", "compression"]  # heating or paths
    assert runner.invoke(app, ["schema", "--out", str(out), "--check"]).exit_code == 0
    out.write_text("{}\n")
    assert runner.invoke(app, ["schema", "--out", str(out), "--check"]).exit_code == 1


def test_every_model_forbids_extra_keys_and_documents_every_field():
    seen = set()
    stack = [ExperimentCard]
    while stack:
        model = stack.pop()
        if model in seen:
            continue
        seen.add(model)
        assert model.model_config["extra"] == "forbid", model.__name__
        for name, field in model.model_fields.items():
            assert field.description, f"{model.__name__}.{name}"
            for t in getattr(field.annotation, "__args__", ()) + (field.annotation,):
                for sub in getattr(t, "__args__", ()) + (t,):
                    if isinstance(sub, type) and hasattr(sub, "model_fields"):
                        stack.append(sub)
    assert (
        len(seen) == 15
    )  # with PathCard, CyclesCard (issue 23), TemperatureDependence, SpeciesCard (24)


def test_validate_imports_neither_numba_nor_h5py():
    code = (
        "import sys\n"
        "from thermodem.card import load_card\n"
        f"load_card({str(ROOT / 'experiments' / 'random_release.yaml')!r})\n"
        "print('HEAVY', [m for m in ('numba', 'h5py') if m in sys.modules])\n"
    )
    res = subprocess.run(
        [sys.executable, "-c", code], check=False, capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0, res.stderr
    assert "HEAVY []" in res.stdout


def test_numerics_preset_fills_unset_fields_and_explicit_values_win():
    from thermodem.card import PRESETS, NumericsCard

    fast = NumericsCard.model_validate({"preset": "fast"})
    assert fast.density_scaling == PRESETS["fast"]["density_scaling"]
    assert fast.timestep_factor == PRESETS["fast"]["timestep_factor"]
    mine = NumericsCard.model_validate({"preset": "fast", "timestep_factor": 0.1})
    assert mine.timestep_factor == 0.1
    assert mine.density_scaling == PRESETS["fast"]["density_scaling"]
    assert NumericsCard.model_validate({"preset": "balanced"}) == NumericsCard(preset="balanced")
