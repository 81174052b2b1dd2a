"""Size distributions (issue 24): thermodem.sizes, the card's size_distribution, RSA with them."""

from __future__ import annotations

import glob

import numpy as np
import pytest
from test_card_bounds import random_card

from thermodem import packing, sizes
from thermodem.card import card_problems, load_card
from thermodem.card.sample import RandomPacking
from thermodem.runner.graph import plan

R = 0.5e-3
# Leighton Buzzard Fraction B as in experiments/poly_grading.yaml: sieve [m], percent passing
LBB = ([0.600e-3, 0.710e-3, 0.850e-3, 1.000e-3, 1.180e-3], [0.0, 10.0, 50.0, 90.0, 100.0])
GRADING_TOL = 0.002  # |mass passing of the generated radii - curve| at N = 5000 (measured 5e-4)


def test_uniform_moments_are_exact():
    s = sizes.uniform(0.25e-3, 0.75e-3)
    assert s.mean == pytest.approx(R, rel=1e-12)
    assert s.moment(3.0) == pytest.approx(R**3 * (1 + 0.5**2), rel=1e-12)  # E[R^3] of U(R(1+-s))
    assert (s.r_min, s.r_max, s.width) == (0.25e-3, 0.75e-3, 3.0)


def test_by_volume_divides_by_r_cubed():
    # uniform by volume on [a, b]: number density ~ R^-3, so E[R] = (a^-1 - b^-1) / ((a^-2 - b^-2)/2)
    a, b = 0.25e-3, 0.75e-3
    s = sizes.uniform(a, b, by="volume")
    assert s.mean == pytest.approx(2 * (1 / a - 1 / b) / (1 / a**2 - 1 / b**2), rel=1e-6)
    d = sizes.discrete([0.25e-3, 0.5e-3], [0.5, 0.5], by="mass")
    assert d.number == pytest.approx([8 / 9, 1 / 9], rel=1e-14)
    assert sizes.discrete([0.25e-3, 0.5e-3], [0.5, 0.5], by="volume").number.tolist() == (
        d.number.tolist()
    )


def test_lognormal_median_and_truncation():
    s = sizes.lognormal(R, 0.2, by="mass")
    assert s.mass_passing(np.array([2 * R]))[0] == pytest.approx(0.5, abs=1e-9)
    assert s.r_max / s.r_min == pytest.approx(np.exp(2 * sizes.LOGNORMAL_TAILS * 0.2), rel=1e-12)


def test_grading_curve_is_log_linear_between_sieves():
    s = sizes.grading(*LBB)
    d = np.array(LBB[0])
    assert s.mass_passing(d) == pytest.approx(np.array(LBB[1]) / 100, abs=1e-12)
    mid = np.sqrt(d[1] * d[2])  # halfway in log D: halfway in percent
    assert s.mass_passing(np.array([mid]))[0] == pytest.approx(0.30, abs=1e-4)


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda: sizes.discrete([1e-3, 2e-3], [0.5, 0.49]), "sum to 0.99"),
        (lambda: sizes.grading([1e-3, 2e-3, 1.5e-3], [0, 50, 100]), "strictly increasing"),
        (lambda: sizes.grading([1e-3, 2e-3, 3e-3], [0, 60, 50]), "must not decrease"),
        (lambda: sizes.grading([1e-3, 2e-3], [10, 100]), "first sieve must pass 0 %"),
        (lambda: sizes.uniform(2e-3, 1e-3), "radius_min < radius_max"),
        (lambda: sizes.parse("gamma:1,2"), "unknown size distribution"),
        (lambda: sizes.parse("uniform:0.25@weight"), "by must be one of"),
    ],
)
def test_bad_distributions_are_refused(call, words):
    with pytest.raises(ValueError, match=words):
        call()


def test_parse_matches_the_constructors():
    a = sizes.parse("uniform:0.25,0.75@volume")
    b = sizes.uniform(0.25e-3, 0.75e-3, "volume")
    assert np.array_equal(a.number, b.number) and np.array_equal(a.edges, b.edges)
    g = sizes.parse("grading:0.6=0,0.71=10,0.85=50,1.0=90,1.18=100")
    assert g.by == "mass" and g.mean == pytest.approx(sizes.grading(*LBB).mean, rel=1e-12)


def mass_cdf_error(radii: np.ndarray, s: sizes.Sizes) -> float:
    """max over the sizes of |mass fraction of the generated radii below D - the curve at D|."""
    r = np.sort(radii)
    v = np.cumsum(r**3) / np.sum(r**3)
    probe = np.exp(np.linspace(np.log(2 * s.r_min), np.log(2 * s.r_max), 400))
    got = np.array(
        [v[np.searchsorted(r, d / 2, side="left") - 1] if d / 2 > r[0] else 0.0 for d in probe]
    )
    return float(np.max(np.abs(got - s.mass_passing(probe))))


def test_grading_sample_reproduces_the_curve_at_N5000():
    """Generation only (RSA, no DEM): the mass-weighted CDF of the packed radii is the curve."""
    s = sizes.grading(*LBB)
    st = packing.random_packing(R, 2.0, 41, n_particles=5000, sizes=s)
    assert st.n == 5000
    assert st.void_ratio() == pytest.approx(2.0, rel=1e-12)
    err = mass_cdf_error(st.radius0, s)
    assert err < GRADING_TOL, err
    assert st.radius0.min() >= 0.3e-3 and st.radius0.max() <= 0.59e-3


@pytest.mark.parametrize("width", [3.0, 10.0])
def test_rsa_reaches_e2_for_wide_distributions(width):
    s = sizes.uniform(2 * R / (1 + width), 2 * R * width / (1 + width))
    st = packing.random_packing(R, 2.0, 5, n_particles=2000, sizes=s)
    assert st.void_ratio() == pytest.approx(2.0, rel=1e-12)
    assert st.box[0] >= 4 * st.radius.max()
    # no overlaps (brute force over the largest spheres' neighbours)
    from thermodem.budget import near_pairs

    assert near_pairs(st.x, st.radius, st.box).i.size == 0
    # seeds reproducible, bit for bit; another seed differs
    again = packing.random_packing(R, 2.0, 5, n_particles=2000, sizes=s)
    assert np.array_equal(st.x, again.x) and np.array_equal(st.radius0, again.radius0)
    other = packing.random_packing(R, 2.0, 6, n_particles=2000, sizes=s)
    assert not np.array_equal(st.radius0, other.radius0)


def test_box_side_mode_counts_from_the_mean_volume():
    s = sizes.discrete([0.4e-3, 0.8e-3], [0.5, 0.5], by="volume")
    st = packing.random_packing(R, 2.0, 1, box_side=10e-3, sizes=s)
    assert st.n == round(1e-6 / 3.0 / s.mean_volume())
    assert set(np.unique(st.radius0)) == {0.4e-3, 0.8e-3}
    with pytest.raises(ValueError, match="radius_spread or sizes"):
        packing.random_packing(R, 2.0, 1, n_particles=10, radius_spread=0.1, sizes=s)


# ------------------------------------------------------------------------------------- the card
UNIFORM = "{kind: uniform, radius_min_mm: 0.25, radius_max_mm: 0.75}"


def test_card_without_a_distribution_keeps_its_dump():
    pk = RandomPacking(kind="random", n_particles=400)
    assert "size_distribution" not in pk.model_dump(mode="json")
    # the sample spec of every task of the existing cards: the fields it had before issue 24
    legacy = {"kind", "n_particles", "box_side_mm", "radius_mm", "radius_spread"}
    legacy |= {"initial_void_ratio", "seed"}
    for f in sorted(glob.glob("experiments/random_*.yaml")):
        for t in plan(load_card(f)):
            if "sample" in t.spec:
                assert set(t.spec["sample"]["packing"]) == legacy, (f, t.spec["sample"])


def test_card_distribution_sets_the_mean_radius_and_round_trips():
    card, problems = card_problems(random_card(size_distribution=UNIFORM))
    assert problems == []
    pk = card.samples[0].packing
    assert pk.radius_mm == pytest.approx(0.5, rel=1e-12)
    assert pk.model_dump(mode="json")["size_distribution"]["by"] == "number"
    assert RandomPacking.model_validate(pk.model_dump(mode="json")) == pk
    assert pk.sizes.width == 3.0


@pytest.mark.parametrize(
    ("dist", "extra", "path", "words"),
    [
        (
            "{kind: discrete, sizes: [{radius_mm: 0.4, fraction: 0.5}, {radius_mm: 0.8, fraction: 0.4}]}",
            {},
            "size_distribution.sizes",
            "sum to 0.9, not 1",
        ),
        (
            "{kind: discrete, sizes: [{radius_mm: 0.4, fraction: 0.5}, {radius_mm: 0.4, fraction: 0.5}]}",
            {},
            "size_distribution.sizes[1].radius_mm",
            "listed twice",
        ),
        (
            (
                "{kind: grading, sieves: [{size_mm: 0.6, passing_percent: 0}, {size_mm: 0.5, "
                "passing_percent: 50}, {size_mm: 1.0, passing_percent: 100}]}"
            ),
            {},
            "size_distribution.sieves[1].size_mm",
            "must exceed the previous",
        ),
        (
            (
                "{kind: grading, sieves: [{size_mm: 0.6, passing_percent: 0}, {size_mm: 0.8, "
                "passing_percent: 60}, {size_mm: 0.9, passing_percent: 40}, {size_mm: 1.0, "
                "passing_percent: 100}]}"
            ),
            {},
            "size_distribution.sieves[2].passing_percent",
            "never decreases",
        ),
        (
            (
                "{kind: grading, sieves: [{size_mm: 0.6, passing_percent: 5}, {size_mm: 1.0, "
                "passing_percent: 100}]}"
            ),
            {},
            "size_distribution.sieves[0].passing_percent",
            "must pass 0 %",
        ),
        (
            "{kind: uniform, radius_min_mm: 0.75, radius_max_mm: 0.25}",
            {},
            "size_distribution.radius_max_mm",
            "must exceed radius_min_mm",
        ),
        (UNIFORM, {"radius_spread": "0.1"}, "radius_spread", "not both"),
        # the base card gives radius_mm: 0.5; this distribution's mean is 0.3 mm
        (
            "{kind: uniform, radius_min_mm: 0.2, radius_max_mm: 0.4}",
            {},
            "radius_mm",
            "differs from the size distribution",
        ),
        # mean 0.5 mm, R_max 2.75 mm: 20 spheres make a cube of 8.1 mm < 4 R_max
        (
            (
                "{kind: discrete, sizes: [{radius_mm: 0.25, fraction: 0.9}, {radius_mm: 2.75, "
                "fraction: 0.1}]}"
            ),
            {"n_particles": "20"},
            "n_particles",
            "4 R_max",
        ),
        (
            "{kind: lognormal, median_mm: 0.5, sigma: 0.2, by: weight}",
            {},
            "size_distribution.by",
            "'number', 'volume' or 'mass'",
        ),
    ],
)
def test_card_refuses_bad_distributions_at_the_field(dist, extra, path, words):
    _, problems = card_problems(random_card(size_distribution=dist, **extra))
    assert problems, dist
    where = [p for p in problems if p.path.endswith(path)]
    assert where, [(p.path, p.message) for p in problems]
    assert words in where[0].message
