"""``thermodem run``: task graph and keys, results layout, idempotence, resume after kill -9,
editing one branch, lock, incompatible folders, bad cards, Dask, path safety."""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from runner_cases import CARD_RANDOM, campaign, numbers, rows_of, stamp_version, write_cards
from typer.testing import CliRunner

import thermodem
from thermodem import runner as rn
from thermodem.card import load_card, parse_card
from thermodem.cli import app
from thermodem.snapshot import read_contacts, read_snapshot

cli = CliRunner()


@pytest.fixture(scope="module")
def camp(tmp_path_factory):
    return campaign(tmp_path_factory)


def tree_digest(folder: Path) -> dict[str, str]:
    """sha256 of every file under ``folder`` (relative path -> digest)."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


# ------------------------------------------------------------------------------------ the graph
def test_plan_keys_follow_exactly_the_fields_that_determine_a_task():
    card = parse_card(CARD_RANDOM)
    tasks = rn.plan(card)
    assert [t.kind for t in tasks] == ["approach", "compress", "heat", "heat"]
    approach, stage, fix, release = tasks
    assert stage.parent == approach.key and fix.parent == stage.key == release.parent
    assert len({t.key for t in tasks}) == 4 and all(len(t.key) == 64 for t in tasks)

    def keys(**changes):
        data = card.model_dump(mode="json")
        for path, value in changes.items():
            node = data
            *head, last = path.split("__")
            for h in head:
                node = node[int(h)] if h.isdigit() else node[h]
            node[last] = value
        from thermodem.card import ExperimentCard

        return [t.key for t in rn.plan(ExperimentCard.model_validate(data))]

    base = [t.key for t in tasks]
    # the sample's name, threads, the output policy and the description change nothing
    assert keys(samples__0__name="renamed") == base
    assert keys(numerics__threads=1) == base
    assert keys(output__snapshots="none", description="x") == base
    # release settings change only the Release branch
    k = keys(release__mu=0.5)
    assert k[:3] == base[:3] and k[3] != base[3]
    # a new dT adds branches, keeps the others
    k = keys(heating__dT_K=[1.0, 2.0])
    assert k[:4] == [base[0], base[1], base[2], base[3]] and len(set(k)) == 6
    # a compression field changes the whole chain
    k = keys(compression__servo_gain=0.2)
    assert not set(k) & set(base)
    # material changes everything, friction in compression too
    assert not set(keys(material__G_GPa=30.0)) & set(base)
    assert not set(keys(samples__0__mu_compression=0.2)) & set(base)
    # the version's major.minor is part of every key
    assert all(t.spec["thermodem"] == rn.version_tag() for t in tasks)


# ------------------------------------------------------------------------------- the first run
def test_results_layout_and_numbers(camp):
    lat, rnd = camp.lattice_dir, camp.random_dir
    for folder, card in ((lat, camp.lattice), (rnd, camp.random)):
        for name in ("card.yaml", "provenance.json", "summary.json", "summary.csv", ".lock"):
            assert (folder / name).is_file(), name
        assert load_card(folder / "card.yaml") == card  # the card as run, reloadable
        assert not list(folder.rglob("*.tmp"))
        prov = json.loads((folder / "provenance.json").read_text())
        assert prov["status"] == "complete" and prov["thermodem_version"] == thermodem.__version__
        assert set(prov["versions"]) >= {"thermodem", "numpy", "numba", "h5py", "python"}
        assert prov["numerics"]["density_scaling"] == card.numerics.density_scaling
        assert all(t["done"] and t["wall_s"] >= 0 for t in prov["tasks"].values())
    assert json.loads((rnd / "provenance.json").read_text())["seeds"] == {"dense": 1}
    assert len(camp.executed) == 6 + 4  # lattice: 2 stages + 4 heating; random: 2 + 2

    # every task has a record and (snapshots: all) a snapshot that reads back validated
    tasks = rn.plan(camp.random)
    for t in tasks:
        rec = json.loads((rnd / "tasks" / f"{t.key}.json").read_text())
        assert rec["key"] == t.key and rec["task"]["kind"] == t.kind
        state, _hist, obs, par = read_snapshot(rnd / "tasks" / f"{t.key}.h5")
        assert state.n == 150 and par["task"]["key"] == t.key
        assert obs["p_kPa"] == rec["observables"]["p_kPa"]
        # the contact list: Z from the snapshot's own contacts equals the recorded Z
        c = read_contacts(rnd / "tasks" / f"{t.key}.h5")
        assert 2 * int(c["in_contact"].sum()) / state.n == pytest.approx(rec["observables"]["Z"])
        assert set(c) >= {"i", "j", "ft", "overlap", "force_on_i", "branch"}
        with h5py.File(rnd / "tasks" / f"{t.key}.h5") as f:
            assert list(f["h5md"].attrs["version"]) == [1, 1]

    rows = {(r["sample"], r["stage"], r["dT_K"], r["mode"]): r for r in rows_of(rnd)}
    st = rows[("dense", "compress", None, None)]
    assert abs(st["p_kPa"] - 10.0) < 0.05 * 10.0  # the card's stress tolerance
    assert 0.6 < st["e"] < 0.8 and 4.5 < st["Z"] < 6.0
    fix = rows[("dense", "heat", 1.0, "fix")]
    rel = rows[("dense", "heat", 1.0, "release")]
    assert fix["p_T_kPa"] == pytest.approx(st["p_kPa"], rel=1e-12)  # the measured p_T
    assert fix["dp_kPa"] == pytest.approx(fix["p_kPa"] - fix["p_T_kPa"], rel=1e-9)
    assert fix["difference_percent"] > 0  # force inhomogeneity: eq. 14 above DEM (paper 4.2.1)
    assert rel["p_kPa"] < fix["p_kPa"] and rel["difference_percent"] > fix["difference_percent"]
    assert fix["e_T"] == st["e"] and fix["Z_T"] == st["Z"]

    lrows = {(r["stage"], r["p_T_target_kPa"], r["dT_K"]): r for r in rows_of(lat)}
    assert lrows[("heat", 100.0, 10.0)]["p_kPa"] == pytest.approx(221.367, abs=1e-3)  # NOTES
    assert lrows[("heat", 10.0, 0.0)]["dp_kPa"] == 0.0  # dT = 0: dp = 0 exactly
    assert lrows[("heat", 100.0, 0.0)]["dp_kPa"] == 0.0
    assert lrows[("lattice", 100.0, None)]["Z"] == 12.0
    # summary.csv holds the same rows, numbers exact
    import csv

    with open(lat / "summary.csv", newline="") as fh:
        csv_rows = list(csv.DictReader(fh))
    assert len(csv_rows) == len(rows_of(lat))
    assert float(csv_rows[-1]["p_kPa"]) == rows_of(lat)[-1]["p_kPa"]


def test_rerun_does_no_simulation(camp, tmp_path):
    root = camp.copy(tmp_path / "results")
    before = numbers(rows_of(root / "random_small"))
    cards = [(load_card(p), str(p)) for p in sorted(camp.cards_dir.glob("*.yaml"))]
    t0 = time.perf_counter()
    outcome = rn.run(cards, out=root, workers=1)
    wall = time.perf_counter() - t0
    assert outcome.executed == [] and not outcome.failed
    assert len(outcome.cached) == 10
    assert wall < 3.0
    assert numbers(rows_of(root / "random_small")) == before
    # through the CLI too, with the summary table printed
    res = cli.invoke(
        app, ["run", *(str(p) for p in sorted(camp.cards_dir.glob("*.yaml"))), "--out", str(root)]
    )
    assert res.exit_code == 0, res.output
    assert "0 task(s) computed, 10 already done" in res.output
    assert "221.367" in res.output and "221.4" in res.output  # DEM beside the paper
    # the two resumes kept the computing run in the provenance's history
    prov = json.loads((root / "random_small" / "provenance.json").read_text())
    first, *resumes = prov["previous_runs"]
    assert len(resumes) == 1 and prov["status"] == first["status"] == "complete"
    assert first["run_wall_s"] > resumes[0]["run_wall_s"] and first["started"] < prov["started"]


def test_editing_one_dT_reruns_only_that_branch(camp, tmp_path):
    root = camp.copy(tmp_path / "results")
    before = {r["key"]: r for r in numbers(rows_of(root / "random_small"))}
    card = parse_card(CARD_RANDOM.replace("dT_K: [1]", "dT_K: [0, 1]"))
    outcome = rn.run([(card, "edited.yaml")], out=root, workers=1)
    new = {t.key for t in rn.plan(card) if t.dT_K == 0.0}
    assert set(outcome.executed) == new and len(new) == 2  # fix and release at dT = 0
    rows = numbers(rows_of(root / "random_small"))
    for r in rows:
        if r["key"] in before:
            assert r == before[r["key"]]  # untouched branches, same bits
    fix0 = next(r for r in rows if r["dT_K"] == 0.0 and r["mode"] == "fix")
    assert fix0["dp_kPa"] == 0.0 and fix0["p_kPa"] == fix0["p_T_kPa"]  # exactly
    assert fix0["difference_percent"] is None and fix0["dp_analytical_kPa"] == 0.0


def run_until(card_path: Path, out: Path, path: Path, poll_s: float) -> subprocess.Popen:
    """Start ``thermodem run`` (one worker, its own process group) and return once ``path``
    exists; the caller kills it. A run that ends first, or 60 s without ``path``, fails."""
    cmd = [sys.executable, "-m", "thermodem.cli", "run", str(card_path), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while not path.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            pytest.fail(f"{path.name} never appeared: {proc.stderr.read().decode()[-2000:]}")
        time.sleep(poll_s)
    return proc


def test_kill_9_then_resume_gives_the_same_bits(camp, tmp_path):
    (card_path,) = [p for p in write_cards(tmp_path / "cards") if "random" in p.name]
    card = load_card(card_path)
    approach = rn.plan(card)[0]
    out = tmp_path / "results"
    record = out / "random_small" / "tasks" / f"{approach.key}.json"
    proc = run_until(card_path, out, record, poll_s=0.02)
    os.kill(proc.pid, signal.SIGKILL)  # the run, mid-way through the 10 kPa stage
    proc.wait(10)
    assert proc.returncode == -signal.SIGKILL
    time.sleep(1.0)  # the worker's watchdog ends the orphaned worker
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)  # whatever might be left of that run
    stage = rn.plan(card)[1]
    assert not (out / "random_small" / "tasks" / f"{stage.key}.json").exists()
    for p in (out / "random_small" / "tasks").glob("*.json"):
        json.loads(p.read_text())  # no half-written record
    outcome = rn.run([(card, str(card_path))], out=out, workers=1)
    assert approach.key not in outcome.executed and approach.key in outcome.cached
    assert stage.key in outcome.executed
    assert not list(out.rglob("*.tmp"))
    assert numbers(rows_of(out / "random_small")) == numbers(rows_of(camp.random_dir))


def test_kill_9_mid_stage_resumes_from_the_checkpoint(tmp_path):
    """checkpoint_interval_s ~ 0: the approach saves itself at every check; kill -9 while it runs,
    rerun: the stage continues from its file and the results equal those of an uninterrupted
    run (the interval is execution-only: same task keys)."""
    (card_path,) = [p for p in write_cards(tmp_path / "cards") if "random" in p.name]
    slow = card_path.read_text().replace(  # a longer approach (~100 checks): room to kill it
        "numerics: {density_scaling: 1.0e7}", "numerics: {density_scaling: 1.0e5}"
    )
    card_path.write_text(slow)
    reference = rn.run([(load_card(card_path), str(card_path))], out=tmp_path / "ref", workers=1)
    assert not reference.failed
    card_path.write_text(
        slow.replace(
            "density_scaling: 1.0e5}", "density_scaling: 1.0e5, checkpoint_interval_s: 1.0e-9}"
        )
    )
    card = load_card(card_path)
    approach = rn.plan(card)[0]
    assert approach.key in reference.executed  # the interval does not enter the key
    out = tmp_path / "results"
    partial = out / "random_small" / "tasks" / f"{approach.key}.partial.npz"
    proc = run_until(card_path, out, partial, poll_s=0.005)
    os.killpg(proc.pid, signal.SIGKILL)  # the run and its worker, mid-approach
    proc.wait(10)
    assert partial.exists()
    assert not (out / "random_small" / "tasks" / f"{approach.key}.json").exists()
    outcome = rn.run([(card, str(card_path))], out=out, workers=1)
    assert approach.key in outcome.executed and not outcome.failed
    assert not partial.exists() and not list(out.rglob("*.tmp"))
    assert numbers(rows_of(out / "random_small")) == numbers(
        rows_of(tmp_path / "ref" / "random_small")
    )


# ------------------------------------------------------------------------------ refusing to run
def test_second_concurrent_run_exits_2(camp, tmp_path):
    root = camp.copy(tmp_path / "results")
    folder = root / "lattice_small"
    before = tree_digest(folder)
    fd = os.open(folder / ".lock", os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # another run holds the folder
        res = cli.invoke(
            app, ["run", str(camp.cards_dir / "lattice_small.yaml"), "--out", str(root)]
        )
    finally:
        os.close(fd)
    assert res.exit_code == 2
    assert "is in use by another thermodem run" in res.output
    assert tree_digest(folder) == before


def test_incompatible_results_folder_exits_2_untouched(camp, tmp_path):
    root = camp.copy(tmp_path / "results")
    folder = root / "lattice_small"
    stamp_version(folder, "0.9.2")
    before = tree_digest(folder)
    res = cli.invoke(app, ["run", str(camp.cards_dir / "lattice_small.yaml"), "--out", str(root)])
    assert res.exit_code == 2
    assert "written by thermodem 0.9.2" in res.output and "Nothing was touched" in res.output
    assert tree_digest(folder) == before
    # a non-empty folder that is not a results folder is refused as well
    other = tmp_path / "other" / "lattice_small"
    other.mkdir(parents=True)
    (other / "notes.txt").write_text("mine")
    res = cli.invoke(
        app, ["run", str(camp.cards_dir / "lattice_small.yaml"), "--out", str(tmp_path / "other")]
    )
    assert res.exit_code == 2 and "not a thermodem results folder" in res.output
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]


def test_bad_cards_exit_2_and_write_nothing(tmp_path):
    good, _ = write_cards(tmp_path)
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "name: bad\n"
        "samples:\n"
        "  - {name: a, packing: {kind: fcc, cells: 3, radius_mm: 0}, mu_compression: 0.0}\n"
        "compression: {p_T_kPa: [10], colour: red}\n"
        "heating: {dT_K: [1], modes: [fix]}\n"
    )
    evil = tmp_path / "evil.yaml"
    evil.write_text("!!python/object/apply:os.system ['echo hi']\n")
    out = tmp_path / "results"
    res = cli.invoke(app, ["run", str(good), str(bad), str(evil), "--out", str(out)])
    assert res.exit_code == 2
    assert f"{bad}:3: samples[0].packing.radius_mm:" in res.output
    assert f"{bad}:4: compression.colour: unknown key" in res.output
    assert f"{evil}:1:" in res.output and "refused" in res.output
    assert "nothing was run or written" in res.output
    assert not out.exists()


def test_output_directory_cannot_escape_the_results_root(tmp_path):
    card = parse_card(CARD_RANDOM)
    outside = tmp_path / "outside"
    outside.mkdir()
    base = tmp_path / "project"
    base.mkdir()
    (base / "results").symlink_to(outside, target_is_directory=True)
    with pytest.raises(rn.RunnerError, match="outside"):
        rn.results_folder(card, base=base)
    assert rn.results_folder(card, out=tmp_path / "r") == (tmp_path / "r" / "random_small")
    moved = parse_card(CARD_RANDOM + "output: {directory: runs/a}\n")
    assert rn.results_folder(moved, base=tmp_path) == tmp_path / "runs" / "a"
    with pytest.raises(ValueError, match=r"\.\."):
        parse_card(CARD_RANDOM + "output: {directory: ../x}\n")


# ------------------------------------------------------------------------------------- Dask
def test_dask_cluster_gives_the_same_numbers(camp, tmp_path):
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    cards = [(load_card(p), str(p)) for p in sorted(camp.cards_dir.glob("*.yaml"))]
    with LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp://",
        dashboard_address=None,
    ) as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://")
        outcome = rn.run(cards, out=tmp_path / "results", scheduler=address)
    assert not outcome.failed and len(outcome.executed) == 10
    for name in ("lattice_small", "random_small"):
        assert numbers(rows_of(tmp_path / "results" / name)) == numbers(rows_of(camp.root / name))
    prov = json.loads((tmp_path / "results" / "random_small" / "provenance.json").read_text())
    assert prov["executor"] == {"executor": "dask distributed", "scheduler": address}
    st, *_ = read_snapshot(
        tmp_path / "results" / "random_small" / "tasks" / f"{rn.plan(cards[1][0])[1].key}.h5"
    )
    ref, *_ = read_snapshot(camp.random_dir / "tasks" / f"{rn.plan(cards[1][0])[1].key}.h5")
    assert np.array_equal(st.x, ref.x) and np.array_equal(st.v, ref.v)


def test_cores_shared_by_large_tasks_give_the_same_bits(camp, tmp_path, monkeypatch):
    """Every task made 'large' (SMALL_SAMPLE = 0): each takes cores // running tasks threads,
    re-read before every engine run, so a lone task runs on 2 threads. Same bits as the campaign
    that ran every task on 1 thread."""
    monkeypatch.setattr(rn.executors, "SMALL_SAMPLE", 0)  # read there
    cards = [(load_card(p), str(p)) for p in sorted(camp.cards_dir.glob("*.yaml"))]
    outcome = rn.run(cards, out=tmp_path / "results", workers=2)
    assert not outcome.failed and len(outcome.executed) == 10
    prov = json.loads((tmp_path / "results" / "random_small" / "provenance.json").read_text())
    assert prov["executor"]["large_tasks_share_idle_cores"] is True
    for name in ("lattice_small", "random_small"):
        assert numbers(rows_of(tmp_path / "results" / name)) == numbers(rows_of(camp.root / name))
    key = rn.plan(cards[1][0])[1].key
    st, *_ = read_snapshot(tmp_path / "results" / "random_small" / "tasks" / f"{key}.h5")
    ref, *_ = read_snapshot(camp.random_dir / "tasks" / f"{key}.h5")
    assert np.array_equal(st.x, ref.x) and np.array_equal(st.v, ref.v)


def test_thread_policy_is_asked_before_every_run(dense_frictional):
    from thermodem.dem import engine

    _, stages = dense_frictional
    res = stages[-1][1]
    asked = []
    engine.set_thread_policy(lambda: asked.append(1) or 2)
    try:
        eng = engine.Engine(res.state.copy(), res.history, mu=0.35)
        n0 = len(asked)
        eng.run(10)
        eng.run(10)
        assert len(asked) == n0 + 2
    finally:
        engine.set_thread_policy(None)
    fixed = engine.Engine(res.state.copy(), res.history, mu=0.35, threads=1)
    fixed.run(20)
    assert np.array_equal(fixed.state.x, eng.state.x)  # 2 threads by policy, 1 fixed: same bits


def test_a_failing_task_skips_its_branch_and_exits_1(tmp_path):
    card = tmp_path / "failing.yaml"
    card.write_text(
        CARD_RANDOM.replace("name: random_small", "name: failing")
        .replace("  p_T_kPa: [10]\n", "  p_T_kPa: [10]\n  max_steps_per_stage: 1\n")
        .replace(
            "samples:\n",
            "samples:\n  - {name: fcc, packing: {kind: fcc, cells: 3}, mu_compression: 0.0}\n",
        )
    )
    res = cli.invoke(app, ["run", str(card), "--out", str(tmp_path / "r"), "--workers", "1"])
    assert res.exit_code == 1, res.output
    assert "failed: dense: approach 1 kPa: EngineError:" in res.output
    assert "no equilibrium after 1 steps" in res.output
    assert "3 task(s) computed, 0 already done, 0 copied, 1 failed, 3 skipped" in res.output
    rows = rows_of(tmp_path / "r" / "failing")
    assert {r["sample"] for r in rows} == {"fcc"} and len(rows) == 3
    prov = json.loads((tmp_path / "r" / "failing" / "provenance.json").read_text())
    assert prov["status"] == "incomplete"
