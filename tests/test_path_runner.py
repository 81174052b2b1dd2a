"""Temperature paths through the runner (issue 23): segment rows with the contract's columns, the
reference p_T and V_T carried down a path, a rerun that computes nothing, ``kill -9`` mid-path
and mid-segment resumed to the same bits, and the tables, CSVs and figure of ``thermodem table``
and ``plot``."""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import shutil
import signal
import time

import pytest
from runner_cases import CARD_RANDOM, numbers, rows_of
from test_runner import run_until
from typer.testing import CliRunner

from thermodem import report
from thermodem import runner as rn
from thermodem.card import load_card, parse_card
from thermodem.cli import app

cli = CliRunner()

# an FCC lattice and a 150-sphere random packing at 10 kPa, three paths of two segments each:
# a heat/cool cycle (fixed cell), a cooling that opens every contact and then a heating ramp,
# and a cycle at constant stress
CARD = (
    CARD_RANDOM.replace("name: random_small", "name: paths_small")
    .replace(
        "samples:\n",
        "samples:\n  - {name: fcc, packing: {kind: fcc, cells: 3, radius_mm: 0.5}, "
        "mu_compression: 0.0}\n",
    )
    .replace("heating: {dT_K: [1], modes: [fix, release]}\n", "")
    + """\
paths:
  - name: cycle
    cycles: {n: 1, amplitude_K: 30}
  - name: cool
    temperatures_K: [-20, 10]
    application: ramp
  - name: servo
    temperatures_K: [20, 0]
    boundary: constant_stress
"""
)

# the columns every segment row carries (cycles-contract.md), besides observables(m)'s
CONTRACT = {
    "kind", "boundary", "application", "T_start_K", "T_end_K", "dT_K", "p_kPa", "p_T_kPa",
    "dp_kPa", "p_start_kPa", "e", "Z", "Z_mech", "n_contacts", "contacts_open", "new_contacts",
    "lost_contacts", "eps_v", "eps_v_similarity", "volume_m3", "p_eq14_kPa",
    "mean_displacement_m", "max_displacement_m", "steps", "converged", "criterion",
    "path", "segment", "cycle_end", "p_T_Pa", "volume_T_m3",
}  # fmt: skip


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """The card run once, uninterrupted (one worker): (card path, results root, outcome)."""
    base = tmp_path_factory.mktemp("paths")
    card_path = base / "paths_small.yaml"
    card_path.write_text(CARD)
    outcome = rn.run([(load_card(card_path), str(card_path))], out=base / "results", workers=1)
    assert not outcome.failed, outcome.failed
    return card_path, base / "results", outcome


def segment_rows(folder):
    return {(r["sample"], r["path"], r["segment"]): r for r in rows_of(folder)
            if r["stage"] == "segment"}  # fmt: skip


def test_every_segment_has_a_row_with_the_contract_columns(done):
    _card, root, outcome = done
    card = parse_card(CARD)
    assert len(outcome.executed) == len(rn.plan(card)) == 2 + 1 + 2 * 6
    rows = segment_rows(root / "paths_small")
    assert len(rows) == 12
    for key, r in rows.items():
        assert CONTRACT <= set(r), (key, CONTRACT - set(r))
        assert r["kind"] == "segment" and r["dT_K"] == r["T_end_K"] - r["T_start_K"]
        assert all(math.isfinite(v) for v in r.values() if isinstance(v, float)), key
    states = {r["sample"]: r for r in rows_of(root / "paths_small") if r["stage"] != "segment"
              and r["stage"] != "approach"}  # fmt: skip
    for (sample, path, k), r in rows.items():
        first = rows[(sample, path, 1)]
        # one reference for the whole path: the p_T state's, measured once
        assert r["p_T_Pa"] == first["p_T_Pa"] and r["volume_T_m3"] == first["volume_T_m3"]
        assert r["p_T_kPa"] == pytest.approx(states[sample]["p_kPa"], rel=1e-9)
        if k == 2:  # each segment starts from the state the previous one left
            assert r["p_start_kPa"] == pytest.approx(first["p_kPa"], rel=1e-12, abs=1e-12)
        assert r["cycle_end"] == (1 if r["T_end_K"] == 0.0 else None)


def test_lattice_paths_are_exact(done):
    rows = segment_rows(done[1] / "paths_small")
    back = rows[("fcc", "cycle", 2)]  # fixed cell, back at T_0: p_T again
    assert back["p_kPa"] == pytest.approx(back["p_T_kPa"], rel=1e-9)
    assert abs(back["eps_v"]) < 1e-12 and back["converged"] is True
    hot = rows[("fcc", "servo", 1)]  # constant stress at +20 K: the similarity strain
    assert hot["eps_v"] == pytest.approx(hot["eps_v_similarity"], rel=1e-9)
    assert hot["eps_v_similarity"] == pytest.approx((1 + 9e-6 * 20) ** 3 - 1, rel=1e-12)
    assert hot["p_kPa"] == pytest.approx(hot["p_T_kPa"], rel=1e-9)


def test_cooling_that_opens_the_contacts_gives_zero_stress_and_goes_on(done):
    rows = segment_rows(done[1] / "paths_small")
    for sample in ("fcc", "dense"):
        cold, warm = rows[(sample, "cool", 1)], rows[(sample, "cool", 2)]
        assert cold["contacts_open"] is True and cold["p_kPa"] == 0.0 and cold["Z"] == 0.0
        assert cold["p_eq14_kPa"] == 0.0 and cold["lost_contacts"] > 0
        assert warm["contacts_open"] is False and warm["p_kPa"] > 0 and warm["new_contacts"] > 0
        assert warm["p_eq14_kPa"] is None  # eq. (14) needs contacts at the segment's start


def test_a_rerun_computes_nothing(done):
    card_path, root, _ = done
    before = numbers(rows_of(root / "paths_small"))
    outcome = rn.run([(load_card(card_path), str(card_path))], out=root, workers=1)
    assert outcome.executed == [] and not outcome.failed
    assert len(outcome.cached) == len(rn.plan(load_card(card_path)))
    assert numbers(rows_of(root / "paths_small")) == before


def test_a_later_temperature_changed_recomputes_only_the_later_segments(done, tmp_path):
    root = done[1]
    out = tmp_path / "results"
    shutil.copytree(root, out)
    edited = CARD.replace("temperatures_K: [-20, 10]", "temperatures_K: [-20, 15]")
    card = parse_card(edited)
    outcome = rn.run([(card, "edited.yaml")], out=out, workers=1)
    (changed,) = [t for t in rn.plan(card) if t.path == "cool" and t.segment == 2 and
                  t.sample == "dense"]  # fmt: skip
    assert changed.key in outcome.executed and len(outcome.executed) == 2  # fcc's and dense's


def _kill_when(card_path, out, path, poll_s):
    proc = run_until(card_path, out, path, poll_s=poll_s)
    os.killpg(proc.pid, signal.SIGKILL)  # the run and its worker
    proc.wait(10)
    time.sleep(0.5)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)


def test_kill_9_mid_path_then_rerun_gives_the_same_bits(done, tmp_path):
    """Killed once the random sample's first segment is written (the rest of the path not yet):
    the rerun keeps what was done, carries the reference down from the records, and ends with
    the bits of the uninterrupted run."""
    card_path, root, _ = done
    card = load_card(card_path)
    first = next(t for t in rn.plan(card) if t.sample == "dense" and t.path == "cycle")
    out = tmp_path / "results"
    record = out / "paths_small" / "tasks" / f"{first.key}.json"
    _kill_when(card_path, out, record, poll_s=0.002)
    tasks = out / "paths_small" / "tasks"
    for p in tasks.glob("*.json"):
        json.loads(p.read_text())  # no half-written record
    outcome = rn.run([(card, str(card_path))], out=out, workers=1)
    assert first.key in outcome.cached and not outcome.failed
    assert numbers(rows_of(out / "paths_small")) == numbers(rows_of(root / "paths_small"))


def test_kill_9_mid_segment_resumes_from_its_checkpoint(done, tmp_path):
    """checkpoint_interval_s ~ 0: the cooling segment saves itself at every check; killed while
    it runs, the rerun continues from its file and ends with the uninterrupted run's bits."""
    card_path, root, _ = done
    slow = tmp_path / "paths_small.yaml"
    slow.write_text(CARD.replace("density_scaling: 1.0e7}",
                                 "density_scaling: 1.0e7, checkpoint_interval_s: 1.0e-9}"))  # fmt: skip
    card = load_card(slow)
    cold = next(t for t in rn.plan(card) if t.sample == "dense" and t.path == "cool")
    assert cold.key in {t.key for t in rn.plan(load_card(card_path))}  # same keys
    out = tmp_path / "results"
    partial = out / "paths_small" / "tasks" / f"{cold.key}.partial.npz"
    _kill_when(slow, out, partial, poll_s=0.001)
    assert not (out / "paths_small" / "tasks" / f"{cold.key}.json").exists()
    outcome = rn.run([(card, str(slow))], out=out, workers=1)
    assert cold.key in outcome.executed and not outcome.failed
    assert not partial.exists() and not list(out.rglob("*.tmp"))
    assert numbers(rows_of(out / "paths_small")) == numbers(rows_of(root / "paths_small"))


def test_table_and_plot_report_the_paths(done, tmp_path):
    folder = done[1] / "paths_small"
    res = cli.invoke(app, ["table", str(folder), "--figure", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "the value after each full cycle" in res.output
    md = (tmp_path / "tables.md").read_text()
    assert "## Temperature paths" in md and "path cool (fixed_cell, ramp" in md
    assert "p [kPa] = " in md and "ε_v = " in md
    # its FCC's p_T state fills a cell of Table 3 (Delta T = 0): the paper tables are written
    assert "## Table 3." in md and (tmp_path / "table3_dem_p_kPa.csv").is_file()
    with open(tmp_path / "cycles_after.csv", newline="") as fh:
        after = list(csv.DictReader(fh))
    rows = segment_rows(folder)
    by = {(a["group"], a["path"]): a for a in after}
    # the after-cycle value is the segment's value that returns to T_0 (one realisation: no sd)
    assert float(by[("FCC", "cycle")]["mean"]) == rows[("fcc", "cycle", 2)]["p_kPa"]
    assert float(by[("paths_small/dense", "servo")]["mean"]) == rows[("dense", "servo", 2)]["eps_v"]
    assert by[("paths_small/dense", "servo")]["quantity"] == "eps_v"
    assert ("paths_small/dense", "cool") not in by  # the cooling path never returns to T_0
    for name in ("cycles.png", "cycles.pdf"):
        assert (tmp_path / name).stat().st_size > 1000
    assert not (tmp_path / "fig1.png").exists()  # no heating case: no Fig. 1
    res = cli.invoke(app, ["plot", str(folder), "--out", str(tmp_path / "p")])
    assert res.exit_code == 0 and (tmp_path / "p" / "cycles.png").exists()
    # one card: its name is said once (the title), not before every legend entry
    from thermodem.report.cycles_plot import cycles_figure

    _paths, data = cycles_figure(report.load_rows([folder]), tmp_path / "f")
    assert data["legend"] and not any(t.startswith("paths_small/") for t in data["legend"])
    assert any(t.startswith("dense (N = ") for t in data["legend"]), data["legend"]


def test_realisations_are_averaged_per_segment():
    rows = []
    for name, p in (("m.a", 101.0), ("m.b", 103.0), ("m.c", 105.0), ("x", 7.0)):
        for k, (t0, t1) in enumerate(((0.0, 30.0), (30.0, 0.0)), start=1):
            rows.append({"card": "c", "sample": name, "stage": "segment", "path": "p",
                         "segment": k, "T_start_K": t0, "T_end_K": t1, "boundary": "fixed_cell",
                         "application": "step", "cycle_end": 1 if t1 == 0 else None,
                         "p_kPa": p + k, "p_T_kPa": 100.0, "converged": k == 1,
                         "n_particles": 1000})  # fmt: skip
    series = {s.group: s for s in report.cycles.path_series(rows)}
    m = series["c/m"]
    assert m.n == 3 and m.n_particles == [1000]
    assert m.segments[1].mean["p_kPa"] == pytest.approx(105.0)
    assert m.segments[1].sd["p_kPa"] == pytest.approx(2.0)
    assert m.segments[0].converged == 3 and m.segments[1].converged == 0
    assert series["c/x"].n == 1 and series["c/x"].segments[0].sd["p_kPa"] is None
    # paths that fill no cell of the paper's Tables 3-6: no paper table (five empty ones before)
    assert report.build_tables(rows) == []
    assert "## Table" not in report.tables_markdown([], rows)
    assert len(report.build_tables(rows[:0])) == 5  # no results at all: the tables, all "—"
    (after,) = [t for t in report.cycles.path_tables(rows) if "after each full cycle" in t.title]
    assert ("c", "c/m", "—", "p", "fixed_cell", "1", "p [kPa] = 105.000 ± 2.000", "3") in after.rows
