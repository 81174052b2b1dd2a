"""A tiny trade-off ladder through the real code (runner, engine): the intervals it reports are
recomputed by hand from the values it records in tradeoff.json.

N = 150, k = 3 realisations (seeds 3, 4, 5), p_T 100 kPa, dT 10 K; rungs: the reference (dt
factor 0.1), a rung identical to it, dt factor 0.2, and dt factor 1 (unstable: a failed rung).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from thermodem.cli import app
from thermodem.tradeoff import QUANTITIES, Rung, main, sizes_only

T_975_2 = 4.302653  # t_{0.975, 2}: the tables' value, not the code's

CARD = """\
name: tiny
samples:
  - name: s
    packing: {kind: random, n_particles: 150, seed: 3}
    mu_compression: 0.1
compression:
  p_T_kPa: [100]
  approach_tolerance_factor: 20.0
  stress_tolerance: 2.0e-3
  unbalanced_force_tolerance: 2.0e-3
  kinetic_energy_ratio_tolerance: 1.0e-4
heating: {dT_K: [10], modes: [fix, release]}
release: {p_rel_change_tolerance: 1.0e-4, unbalanced_force_tolerance: 1.0e-3, window_steps: 1000}
numerics: {density_scaling: 1.0e+5}
"""

LADDER = [
    Rung("dt factor 0.1", {"timestep_factor": 0.1}),
    Rung("same as the reference", {"timestep_factor": 0.1}),
    Rung("dt factor 0.2", {"timestep_factor": 0.2}),
    Rung("dt factor 1", {"timestep_factor": 1.0}),
]


@pytest.fixture(scope="module")
def ladder(tmp_path_factory) -> tuple[Path, Path, dict]:
    root = tmp_path_factory.mktemp("tradeoff")
    card = root / "tiny.yaml"
    card.write_text(CARD)
    out = root / "out"
    main(card, None, 150, 100.0, 10.0, out, k=3, ladder=LADDER, workers=2, log=lambda s: None)
    return card, out, json.loads((out / "tradeoff.json").read_text())


def _rung(data: dict, label: str) -> dict:
    return next(r for r in data["rungs"] if r["label"] == label)


def test_the_intervals_are_the_hand_computation_on_the_recorded_values(ladder):
    _card, _out, data = ladder
    assert (data["k"], data["seeds"], data["design"]) == (3, [3, 4, 5], "paired")
    ref = _rung(data, "dt factor 0.1")
    rung = _rung(data, "dt factor 0.2")
    assert [r["seed"] for r in rung["realisations"]] == [3, 4, 5]
    for q in QUANTITIES:
        x = [r[q.key] for r in rung["realisations"]]
        y = [r[q.key] for r in ref["realisations"]]
        d = [a - b for a, b in zip(x, y, strict=True)]
        mean = sum(d) / 3
        sd = math.sqrt(sum((v - mean) ** 2 for v in d) / 2)
        half = T_975_2 * sd / math.sqrt(3)
        scale = 100 / abs(sum(y) / 3) if q.relative else 1.0
        iv = rung["stats"][q.key]["interval"]
        assert iv["bias"] == pytest.approx(mean * scale, rel=1e-9, abs=1e-12), q.key
        assert iv["half"] == pytest.approx(half * scale, rel=1e-6), q.key
        assert (iv["lo"], iv["hi"]) == pytest.approx(
            ((mean - half) * scale, (mean + half) * scale), rel=1e-6, abs=1e-9
        )
        assert iv["contains_zero"] == (iv["lo"] <= 0 <= iv["hi"])
        assert rung["stats"][q.key]["correlation"] == pytest.approx(np.corrcoef(x, y)[0, 1])
        sd_x = float(np.std(x, ddof=1))
        assert rung["stats"][q.key]["sd_scaled"] == pytest.approx(sd_x * scale)
    # the quantities are what the runs measured: a packing near e ~ 0.6, Fix dp > 0
    e = [r["e"] for r in ref["realisations"]]
    assert all(0.5 < v < 0.8 for v in e) and len(set(e)) == 3  # three realisations
    assert all(r["dp_fix_kPa"] > 0 for r in ref["realisations"])


def test_a_rung_identical_to_the_reference_has_a_bias_interval_holding_0(ladder):
    _card, out, data = ladder
    same = _rung(data, "same as the reference")
    for q in QUANTITIES:
        iv = same["stats"][q.key]["interval"]
        assert iv["contains_zero"] and iv["lo"] <= 0 <= iv["hi"]
        assert iv["bias"] == 0.0  # the same tasks (keys): the same bits
    row = next(ln for ln in (out / "tradeoff.md").read_text().splitlines() if "same as" in ln)
    assert row.count("≈0") == len(QUANTITIES)


def test_particle_steps_are_the_deterministic_cost(ladder):
    """Each realisation records its four tasks' time steps and steps x N; the cost is the mean of
    those, the same for a rung identical to the reference (x fewer = 1), and halving the time
    step (0.2 -> 0.1) costs more of them; the summaries' own steps add up to the record."""
    _card, out, data = ladder
    ref, same, coarse = (_rung(data, x) for x in ("dt factor 0.1", "same as the reference",
                                                  "dt factor 0.2"))  # fmt: skip
    for r in (ref, coarse):
        for x in r["realisations"]:
            assert x["steps"] > 0 and x["particle_steps"] == 150 * x["steps"]
        assert r["cost"]["mean"] == pytest.approx(np.mean([x["particle_steps"]
                                                           for x in r["realisations"]]))  # fmt: skip
    assert same["cost"] == ref["cost"] and same["cost_ratio"] == 1.0
    assert coarse["cost_ratio"] > 1.2
    rows = json.loads((out / "runs" / "s-n150-p100kPa-dT10K" / "dt-factor-0.2" /
                       "summary.json").read_text())["rows"]  # fmt: skip
    seed3 = [r for r in rows if r["sample"].endswith("s3")]
    assert sum(int(r.get("steps") or 0) for r in seed3) == coarse["realisations"][0]["steps"]


def test_wall_times_failed_rungs_and_the_files(ladder):
    _card, out, data = ladder
    for label in ("dt factor 0.1", "dt factor 0.2"):
        r = _rung(data, label)
        timed = [x["wall_s"] for x in r["realisations"] if not x["kernel_load"]]
        timed = timed or [x["wall_s"] for x in r["realisations"]]
        assert r["wall"]["mean_s"] == pytest.approx(np.mean(timed))
        assert r["wall"]["n"] == len(timed)
        assert all(x["wall_s"] > 0 for x in r["realisations"])
    bad = _rung(data, "dt factor 1")
    assert "stats" not in bad and len(bad["failed"]) == 3
    assert all("timestep_factor" in msg for msg in bad["failed"].values())
    md = (out / "tradeoff.md").read_text()
    assert "| dt factor 1 | 3 | 3 of 3 stopped |" in md
    assert "dt factor 0.1 (reference)" in md
    assert (out / "tradeoff.png").stat().st_size > 10_000
    assert (out / "runs" / "s-n150-p100kPa-dT10K" / "dt-factor-0.2" / "summary.json").exists()


def test_cli_target_error_reuses_the_runs_and_names_the_fragment(ladder, monkeypatch):
    card, out, _data = ladder
    runner = CliRunner()
    args = ["tradeoff", str(card), "--n", "150", "--k", "3", "--out", str(out),
            "--timestep-factors", "0.1,0.2", "--workers", "1"]  # fmt: skip
    res = runner.invoke(app, [*args, "--target-error", "1000"])
    assert res.exit_code == 0, res.output
    assert "the fastest rung whose intervals all lie inside it is 'dt factor 0.2'" in res.output
    assert "numerics: {timestep_factor: 0.2}" in res.output
    data = json.loads((out / "tradeoff_timestep.json").read_text())
    first = json.loads((out / "tradeoff.json").read_text())
    assert (
        _rung(data, "dt factor 0.2")["realisations"]
        == _rung(first, "dt factor 0.2")["realisations"]
    )  # cached: the same runs, nothing recomputed
    res = runner.invoke(app, [*args, "--target-error", "0.001"])
    assert res.exit_code == 0, res.output
    assert "no rung's intervals all lie inside it" in res.output
    assert "The smallest target any rung meets is ±" in res.output


def test_cli_refuses_bad_input_with_exit_2(ladder):
    card, out, _data = ladder
    runner = CliRunner()
    res = runner.invoke(app, ["tradeoff", str(card), "--sample", "nope", "--out", str(out)])
    assert res.exit_code == 2 and "no random sample named 'nope'" in res.output
    res = runner.invoke(app, ["tradeoff", str(card), "--timestep-factors", "0.1"])
    assert res.exit_code == 2 and "at least two factors" in res.output
    res = runner.invoke(app, ["tradeoff", str(card), "--target-error", "-1"])
    assert res.exit_code == 2 and "must be > 0" in res.output
    res = runner.invoke(app, ["tradeoff", str(card), "--k", "1"])
    assert res.exit_code == 2
    res = runner.invoke(app, ["tradeoff", str(card), "--n", "1", "--out", str(out / "bad")])
    assert res.exit_code == 2 and "samples.packing.n_particles" in res.output
    assert "Traceback" not in res.output and not (out / "bad").exists()


def test_sizes_ladder_welch_against_the_largest_n(ladder, tmp_path):
    card, _out, _data = ladder
    rows = sizes_only(card, None, [150, 80], 100.0, 10.0, tmp_path, k=3, target_error=1000,
                      workers=2, log=lambda s: None)  # fmt: skip
    data = json.loads((tmp_path / "tradeoff_sizes.json").read_text())
    assert data["design"] == "welch" and data["sizes"] == [80, 150]
    assert [r["n_particles"] for r in rows] == [80, 150]
    small, big = data["rungs"]
    x = np.array([r["Z"] for r in small["realisations"]])
    y = np.array([r["Z"] for r in big["realisations"]])
    va, vb = x.var(ddof=1) / 3, y.var(ddof=1) / 3
    dof = (va + vb) ** 2 / (va**2 / 2 + vb**2 / 2)
    iv = small["stats"]["Z"]["interval"]
    assert iv["dof"] == pytest.approx(dof)
    assert iv["bias"] == pytest.approx(100 * (x.mean() - y.mean()) / y.mean())
    assert iv["se"] == pytest.approx(100 * math.sqrt(va + vb) / y.mean())
    assert 2 <= iv["dof"] <= 4  # between min(n) - 1 and n1 + n2 - 2
    md = (tmp_path / "tradeoff_sizes.md").read_text()
    assert "| N = 150 (reference) | 3 |" in md and "Welch" in md
    assert "the fastest N whose intervals all lie inside it is 'N = 80'" in md
    assert "n_particles: 80" in md
    assert data["target_error"]["chosen"] == "N = 80"
    assert data["target_error"]["smallest_target"] == pytest.approx(small["worst"])
