"""Temperature paths in the card (issue 23): every problem named at its field and line, and the
segment tasks' keys following exactly what determines each segment."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from thermodem import runner as rn
from thermodem.card import card_problems, load_card, parse_card
from thermodem.cli import app

ROOT = Path(__file__).resolve().parents[1]

BASE = """\
name: t
material: {alpha_per_K: 9.0e-6}
samples:
  - {name: s, packing: {kind: fcc, cells: 3}, mu_compression: 0.0}
compression: {p_T_kPa: [100]}
paths:
  - name: a
    temperatures_K: [30, 0, 30, 0]
  - name: b
    cycles: {n: 2, amplitude_K: 10, start: cool}
    boundary: constant_stress
"""


def problems(text: str) -> list[tuple[str, int | None, str]]:
    card, found = card_problems(text, "c.yaml")
    assert card is None and found
    return [(p.path, p.line, p.message) for p in found]


def test_a_card_with_paths_and_no_heating_is_valid_and_expands_its_cycles():
    card = parse_card(BASE)
    assert card.heating is None
    a, b = card.paths
    assert a.temperatures() == [30.0, 0.0, 30.0, 0.0]
    assert b.temperatures() == [-10.0, 0.0, -10.0, 0.0]


def test_validate_outlines_paths(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(BASE)
    res = CliRunner().invoke(app, ["validate", str(p)])
    assert res.exit_code == 0, res.output
    assert "1 sample(s), 1 p_T, 2 path(s) (8 segments)" in res.output


@pytest.mark.parametrize(
    ("old", "new", "where", "line", "words"),
    [
        (  # a temperature that is not a number
            "temperatures_K: [30, 0, 30, 0]",
            "temperatures_K: [30, hot]",
            "paths[0].temperatures_K[1]",
            8,
            "valid number",
        ),
        (  # beyond the bound
            "temperatures_K: [30, 0, 30, 0]",
            "temperatures_K: [30, 2.0e4]",
            "paths[0].temperatures_K[1]",
            8,
            "<= 10000 K",
        ),
        (  # a segment that changes nothing
            "temperatures_K: [30, 0, 30, 0]",
            "temperatures_K: [30, 30]",
            "paths[0].temperatures_K[1]",
            8,
            "equals the temperature before it",
        ),
        (  # both descriptions
            "    temperatures_K: [30, 0, 30, 0]",
            "    temperatures_K: [30, 0]\n    cycles: {n: 1, amplitude_K: 5}",
            "paths[0].temperatures_K",
            8,
            "both given",
        ),
        (  # neither
            "    temperatures_K: [30, 0, 30, 0]\n",
            "",
            "paths[0].temperatures_K",
            7,
            "neither given",
        ),
        (  # duplicate names
            "  - name: b",
            "  - name: a",
            "paths[1].name",
            9,
            "path name 'a' is used by paths[0] too",
        ),
        (  # |alpha T| >= 1 at an explicit temperature
            "alpha_per_K: 9.0e-6",
            "alpha_per_K: 1.0e-3",
            "paths[0].temperatures_K[1]",
            8,
            None,
        ),
    ],
)
def test_path_problems_name_field_and_line(old, new, where, line, words):
    text = BASE.replace(old, new)
    if words is None:  # alpha 1e-3: T = 1000 K makes |alpha T| = 1, refused at its place
        text = text.replace("temperatures_K: [30, 0, 30, 0]", "temperatures_K: [30, 1000]")
        words = "|alpha * T| = 1 must be < 1 (T = 1000 K)"
    found = problems(text)
    assert any(p == where and ln == line and words in m for p, ln, m in found), found


def test_alpha_times_amplitude_of_cycles_is_refused_at_the_amplitude():
    text = BASE.replace("alpha_per_K: 9.0e-6", "alpha_per_K: 0.2").replace(
        "amplitude_K: 10", "amplitude_K: 5"
    )
    found = problems(text)
    why = "|alpha * amplitude| = 1 must be < 1 (amplitude = 5 K)"
    assert ("paths[1].cycles.amplitude_K", 10, why) in found


def test_a_ramp_without_rate_needs_alpha():
    text = BASE.replace("alpha_per_K: 9.0e-6", "alpha_per_K: 0.0").replace(
        "    temperatures_K: [30, 0, 30, 0]", "    temperatures_K: [30, 0, 30, 0]\n"
        "    application: ramp"
    )  # fmt: skip
    ((where, line, why),) = problems(text)
    assert (where, line) == ("paths[0].ramp_rate_K_per_s", 7) and "needs ramp_rate_K_per_s" in why
    parse_card(text.replace("application: ramp", "application: ramp\n    ramp_rate_K_per_s: 9"))


def test_neither_heating_nor_paths_is_one_clear_problem():
    text = BASE.split("paths:")[0]
    assert problems(text) == [
        ("heating", 1, "give heating (single changes), paths (temperature paths), or both")
    ]


def test_an_unknown_path_key_is_located():
    found = problems(BASE.replace("boundary: constant_stress", "boundary: open"))
    assert any(p == "paths[1].boundary" and ln == 11 for p, ln, _ in found), found


# ---------------------------------------------------------------------------------- the keys
def segments(text: str, path: str) -> list[rn.Task]:
    return [t for t in rn.plan(parse_card(text)) if t.kind == "segment" and t.path == path]


def test_segment_chain_parents_labels_and_temperatures():
    card = parse_card(BASE)
    tasks = rn.plan(card)
    (lattice,) = [t for t in tasks if t.kind == "lattice"]
    a = [t for t in tasks if t.path == "a"]
    assert [t.segment for t in a] == [1, 2, 3, 4]
    assert [(t.T_start_K, t.T_end_K, t.dT_K) for t in a] == [
        (0.0, 30.0, 30.0), (30.0, 0.0, -30.0), (0.0, 30.0, 30.0), (30.0, 0.0, -30.0),
    ]  # fmt: skip
    assert a[0].parent == lattice.key
    assert [t.parent for t in a[1:]] == [t.key for t in a[:-1]]
    assert a[0].label == "s: 100 kPa, path a 1/4: +0 -> +30 K"
    assert len({t.key for t in tasks}) == len(tasks)  # segments 1 and 3 differ by their parent
    assert a[0].describe()["T_end_K"] == 30.0 and "path" not in tasks[0].describe()


def test_a_segment_key_changes_with_an_earlier_temperature_not_a_later_one():
    before = segments(BASE, "a")
    later = segments(BASE.replace("[30, 0, 30, 0]", "[30, 0, 30, 5]"), "a")
    assert [t.key for t in later[:3]] == [t.key for t in before[:3]]
    assert later[3].key != before[3].key
    earlier = segments(BASE.replace("[30, 0, 30, 0]", "[31, 0, 30, 0]"), "a")
    assert all(e.key != b.key for e, b in zip(earlier, before, strict=True))


def test_segment_keys_follow_boundary_application_rate_release_and_not_the_name():
    def first(text: str, path: str = "a") -> str:
        return segments(text, path)[0].key

    k = first(BASE)
    assert first(BASE.replace("  - name: a", "  - name: renamed"), "renamed") == k
    assert first(BASE.replace("[30, 0, 30, 0]", "[30, 0]")) == k  # later segments only
    ramp = BASE.replace("    temperatures_K: [30, 0, 30, 0]", "    temperatures_K: [30, 0, 30, 0]"
                        "\n    application: ramp")  # fmt: skip
    assert first(ramp) != k
    rate = ramp.replace("application: ramp", "application: ramp\n    ramp_rate_K_per_s: 50")
    assert first(rate) not in (k, first(ramp))
    # the default ramp rate follows the compression's strain-rate cap and alpha
    cap = ramp.replace("p_T_kPa: [100]}", "p_T_kPa: [100], max_strain_rate_per_s: 0.001}")
    assert first(cap) != first(ramp)
    assert first(BASE + "release: {mu: 0.2}\n") != k  # friction during the segment
    assert first(BASE + "release: {max_steps: 12345}\n") != k
    cs = BASE.replace("    temperatures_K: [30, 0, 30, 0]", "    temperatures_K: [30, 0, 30, 0]"
                      "\n    boundary: constant_stress")  # fmt: skip
    assert first(cs) != k
    tol = "compression: {p_T_kPa: [100], stress_tolerance: 3.0e-3}"
    # the servo's tolerances enter a constant-stress segment's key, not a fixed-cell one's
    assert first(cs.replace("compression: {p_T_kPa: [100]}", tol)) != first(cs)
    assert first(BASE.replace("compression: {p_T_kPa: [100]}", tol)) == k
    assert first(BASE + "numerics: {threads: 2, checkpoint_interval_s: 5}\n") == k


def test_existing_cards_keys_are_unchanged():
    """The cards committed before paths existed plan exactly the task keys they had then: the
    sha256 of their keys (one a line, cards in name order)."""
    keys = "".join(f"{t.key}\n" for name in BEFORE_PATHS
                   for t in rn.plan(load_card(ROOT / "experiments" / name)))  # fmt: skip
    assert hashlib.sha256(keys.encode()).hexdigest() == KEYS_BEFORE_PATHS


# the cards of experiments/ before issue 23, and the sha256 of their task keys then
BEFORE_PATHS = (
    "dense_weak_damping.yaml", "quickstart.yaml", "random_fix.yaml", "random_release.yaml",
    "random_release_ds1e4.yaml", "random_release_fast.yaml", "random_release_seeds.yaml",
    "random_release_seeds_ds1e4.yaml", "regular_fix.yaml",
)  # fmt: skip
KEYS_BEFORE_PATHS = "a0d23bf406c8e49ee9622ea59693a97f74181dab861f1e0dfc904d6f2fd4d289"
