"""The trade-off's statistics on fixed numbers: t quantiles, intervals, the target's pick."""

from __future__ import annotations

import math

import pytest

from thermodem._yaml import safe_load
from thermodem.card import NumericsCard
from thermodem.tradeoff import LADDER, Rung, fragment, select
from thermodem.tradeoff.stats import betainc, paired, relative, t_cdf, t_quantile, welch


@pytest.mark.parametrize(
    ("dof", "t"),
    [(1, 12.706), (2, 4.303), (4, 2.776), (9, 2.262), (30, 2.042), (math.inf, 1.960)],
)
def test_t_quantile_975_matches_the_tables(dof, t):
    assert t_quantile(0.975, dof) == pytest.approx(t, abs=5e-4)


def test_t_quantile_other_levels_symmetry_and_round_trip():
    assert t_quantile(0.995, 3) == pytest.approx(5.841, abs=5e-4)  # table value
    assert t_quantile(0.95, 7) == pytest.approx(1.895, abs=5e-4)
    assert t_quantile(0.025, 4) == pytest.approx(-2.776, abs=5e-4)
    assert t_quantile(0.5, 6) == pytest.approx(0.0, abs=1e-12)
    for dof in (1.0, 2.5, 7.3, 40.0):  # real dof, as Welch's interval has
        for p in (0.6, 0.9, 0.975, 0.999):
            assert t_cdf(t_quantile(p, dof), dof) == pytest.approx(p, abs=1e-12)
    assert t_quantile(0.975, 1e9) == pytest.approx(t_quantile(0.975, math.inf), abs=1e-6)
    with pytest.raises(ValueError, match="dof"):
        t_quantile(0.975, 0)
    with pytest.raises(ValueError, match="p = 1"):
        t_quantile(1.0, 3)


def test_incomplete_beta_closed_forms():
    for x in (0.05, 0.3, 0.7, 0.95):
        assert betainc(1.0, 1.0, x) == pytest.approx(x, rel=1e-13)
        assert betainc(3.0, 1.0, x) == pytest.approx(x**3, rel=1e-12)
        assert betainc(0.5, 0.5, x) == pytest.approx(2 / math.pi * math.asin(math.sqrt(x)))
    # dof 1 is the Cauchy distribution: P(T <= t) = 1/2 + atan(t) / pi
    assert t_cdf(2.0, 1) == pytest.approx(0.5 + math.atan(2.0) / math.pi, rel=1e-13)


def test_paired_interval_by_hand():
    # d = x - y = 0.5, 1.0, 1.5: mean 1, sd 0.5, se 0.5/sqrt(3), t_{0.975,2} = 4.302653
    iv = paired([1.0, 2.0, 3.5], [0.5, 1.0, 2.0])
    half = 4.302653 * 0.5 / math.sqrt(3)
    assert iv.bias == pytest.approx(1.0)
    assert iv.se == pytest.approx(0.5 / math.sqrt(3))
    assert iv.dof == 2 and iv.n == 3
    assert iv.half == pytest.approx(half, rel=1e-6)
    assert (iv.lo, iv.hi) == pytest.approx((1 - half, 1 + half), rel=1e-6)
    assert iv.contains_zero and iv.worst == pytest.approx(1 + half, rel=1e-6)
    tight = paired([1.0, 2.0, 3.0], [0.5, 1.4, 2.5])  # d = 0.5, 0.6, 0.5
    assert not tight.contains_zero and tight.lo > 0
    same = paired([1.0, 2.0, 4.0], [1.0, 2.0, 4.0])  # a rung identical to the reference
    assert (same.bias, same.half) == (0.0, 0.0) and same.contains_zero


def test_welch_interval_by_hand():
    # x: mean 2.5, var 5/3 over 4; y: mean 4, var 4 over 3
    iv = welch([1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0])
    va, vb = (5 / 3) / 4, 4 / 3
    dof = (va + vb) ** 2 / (va**2 / 3 + vb**2 / 2)
    assert dof == pytest.approx(3.2347, abs=1e-4)
    assert iv.dof == pytest.approx(dof) and iv.n == 7
    assert iv.bias == pytest.approx(-1.5)
    assert iv.se == pytest.approx(math.sqrt(va + vb))
    assert iv.half == pytest.approx(t_quantile(0.975, dof) * math.sqrt(va + vb))
    assert 3.0 < iv.t < 3.2  # between t_{0.975,4} = 2.776 and t_{0.975,3} = 3.182
    flat = welch([1.0, 1.0], [1.0, 1.0, 1.0])
    assert flat.half == 0.0 and flat.dof == 3.0


def test_relative_interval_and_too_few_realisations():
    iv = relative(paired([1.0, 2.0, 3.5], [0.5, 1.0, 2.0]), -4.0)
    assert iv.bias == pytest.approx(25.0) and iv.half == pytest.approx(25.0 * 1.242069, rel=1e-6)
    with pytest.raises(ValueError, match="at least 2"):
        paired([1.0], [2.0])


def _row(label: str, wall: float, bounds: list[tuple[float, float]]) -> dict:
    st = {f"q{i}": {"interval": {"lo": lo, "hi": hi}} for i, (lo, hi) in enumerate(bounds)}
    worst = max(max(abs(lo), abs(hi)) for lo, hi in bounds)
    return {"label": label, "wall": {"mean_s": wall}, "stats": st, "worst": worst,
            "speedup": 10.0 / wall, "numerics": {}, "tolerance_multiplier": 1.0}  # fmt: skip


def test_target_error_picks_the_fastest_rung_inside_the_target():
    rows = [
        _row("reference", 10.0, [(0.0, 0.0), (0.0, 0.0)]),
        _row("slow, tight", 8.0, [(-0.2, 0.1), (-0.3, 0.3)]),
        _row("fast, loose", 2.0, [(-0.2, 0.9), (-0.1, 0.1)]),
        _row("faster, tight", 4.0, [(-0.4, 0.2), (0.1, 0.45)]),
        _row("fastest, biased", 1.0, [(0.6, 1.4), (0.0, 0.2)]),
    ]
    rows.append({"label": "failed", "realisations": [], "failed": {"s": "unstable"}})
    assert select(rows, 0.5).chosen["label"] == "faster, tight"
    assert select(rows, 0.35).chosen["label"] == "slow, tight"
    assert select(rows, 1.0).chosen["label"] == "fast, loose"
    assert select(rows, 2.0).chosen["label"] == "fastest, biased"
    none = select(rows, 0.2)
    assert none.chosen is None
    assert none.best_worst == pytest.approx(0.3) and none.best_label == "slow, tight"


def test_the_fragment_is_a_card_that_selects_the_rung():
    compression = {
        "stress_tolerance": 1e-3,
        "unbalanced_force_tolerance": 1e-3,
        "kinetic_energy_ratio_tolerance": 1e-5,
    }
    fast_tol = next(r for r in LADDER if r.label == "fast preset + tolerances x10")
    text = fragment(fast_tol, compression)
    data = safe_load(text)
    assert data["numerics"] == {"density_scaling": 1e5, "timestep_factor": 0.3}
    assert data["compression"] == {
        "stress_tolerance": pytest.approx(1e-2),
        "unbalanced_force_tolerance": pytest.approx(1e-2),
        "kinetic_energy_ratio_tolerance": pytest.approx(1e-4),
    }
    num = NumericsCard.model_validate(data["numerics"])
    assert (num.density_scaling, num.timestep_factor) == (1e5, 0.3)
    cap_off = safe_load(fragment(Rung("x", {"approach_max_inertial_number": None}), compression))
    assert cap_off == {"numerics": {"approach_max_inertial_number": None}}
    assert NumericsCard.model_validate(cap_off["numerics"]).approach_max_inertial_number is None
