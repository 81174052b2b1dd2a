"""``thermodem run`` when things go wrong: tasks whose inputs can be had all run, corrupt snapshots
and checkpoints are healed, a full disk stops the run cleanly, bad folders and an unreachable
scheduler are one line each, and the runner's cost per task does not grow with the run."""

from __future__ import annotations

import errno
import json
import os
import re
import shutil
import socket
import time
from pathlib import Path

import numpy as np
import pytest
from runner_cases import CARD_LATTICE, CARD_RANDOM, CARD_REGULAR, campaign, numbers, rows_of
from typer.testing import CliRunner

from thermodem import runner as rn
from thermodem._atomic import DiskFullError, atomic_write
from thermodem.card import parse_card
from thermodem.cli import app
from thermodem.runner import campaign as cp
from thermodem.runner import store
from thermodem.snapshot import read_snapshot

cli = CliRunner()


@pytest.fixture(scope="module")
def regular(tmp_path_factory):
    """CARD_REGULAR (FCC and SC lattices, 3 p_T x 4 dT Fix: 30 cheap tasks) run once."""
    root = tmp_path_factory.mktemp("regular") / "results"
    card = parse_card(CARD_REGULAR)
    outcome = rn.run([(card, "regular.yaml")], out=root, workers=1)
    assert not outcome.failed and len(outcome.executed) == 30
    return card, root / card.name


def copy_of(folder: Path, dest: Path) -> Path:
    shutil.copytree(folder, dest, symlinks=True)
    return dest


def truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def fcc_10(card):
    """The FCC lattice task at 10 kPa and its four heating tasks."""
    tasks = rn.plan(card)
    stage = next(t for t in tasks if t.kind == "lattice" and t.sample == "fcc" and t.p_T_kPa == 10)
    return stage, [t for t in tasks if t.parent == stage.key]


def damaged(regular, tmp_path: Path, drop_children: bool):
    """A copy of the regular results with the FCC 10 kPa snapshot truncated (and the records of
    its four heating tasks removed): (card, reference folder, folder, stage, children, snapshot)."""
    card, ref = regular
    folder = copy_of(ref, tmp_path / card.name)
    stage, children = fcc_10(card)
    snap = folder / "tasks" / f"{stage.key}.h5"
    truncate(snap)
    if drop_children:
        for t in children:
            (folder / "tasks" / f"{t.key}.json").unlink()
    return card, ref, folder, stage, children, snap


def accounted(outcome, n: int) -> bool:
    """Every task of the run is executed, cached, copied, failed or skipped, exactly once."""
    keys = [*outcome.executed, *outcome.cached, *outcome.copied, *outcome.failed, *outcome.skipped]
    return len(keys) == len(set(keys)) == n


# ------------------------------------------------------------------ (6) no task silently dropped
def test_every_task_whose_input_can_be_had_runs(regular, tmp_path, monkeypatch):
    """The first ready tasks (FCC 10 kPa heating, two workers) cannot get their input: the run
    goes on with the other 20 heating tasks instead of stopping, and says why the 4 did not run."""
    card, ref = regular
    folder = copy_of(ref, tmp_path / card.name)
    heats = [t for t in rn.plan(card) if t.kind == "heat"]
    for t in heats:
        (folder / "tasks" / f"{t.key}.json").unlink()
    stage, children = fcc_10(card)
    real = cp._Campaign.parent_input

    def parent_input(self, parent, c):
        if parent == stage.key:
            raise RuntimeError("input withheld by the test")
        return real(self, parent, c)

    monkeypatch.setattr(cp._Campaign, "parent_input", parent_input)
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=2)
    assert set(outcome.failed) == {t.key for t in children}
    assert all("input withheld by the test" in m for m in outcome.failed.values())
    assert set(outcome.executed) == {t.key for t in heats} - set(outcome.failed)
    assert accounted(outcome, 30)
    done = {r["key"]: r for r in numbers(rows_of(folder))}
    for r in numbers(rows_of(ref)):
        if r["key"] not in outcome.failed:
            assert done[r["key"]] == r


def test_tasks_that_cannot_run_are_reported_with_their_reason(tmp_path, caplog):
    card = parse_card(
        CARD_RANDOM.replace("  p_T_kPa: [10]\n", "  p_T_kPa: [10]\n  max_steps_per_stage: 1\n")
    )
    with caplog.at_level("WARNING", logger="thermodem.runner"):
        outcome = rn.run([(card, "failing.yaml")], out=tmp_path, workers=1)
    approach = rn.plan(card)[0]
    assert list(outcome.failed) == [approach.key] and len(outcome.skipped) == 3
    assert accounted(outcome, 4)
    for k in outcome.skipped:
        assert outcome.skip_reasons[k] == "not run: it needs dense: approach 1 kPa, which failed"
    (line,) = [r.getMessage() for r in caplog.records if "not run" in r.getMessage()]
    assert line.startswith("not run: it needs dense: approach 1 kPa, which failed: 3 task(s): ")
    assert "dense: 10 kPa, dT 1 K release" in line and "\n" not in line


# ------------------------------------------------------------------- (7) corrupt snapshots healed
def test_a_truncated_parent_snapshot_is_recomputed_from_its_parent(regular, tmp_path):
    card, ref, folder, stage, children, snap = damaged(regular, tmp_path, drop_children=True)
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert not outcome.failed and not outcome.skipped
    assert set(outcome.executed) == {stage.key} | {t.key for t in children}
    (warning,) = outcome.warnings
    assert str(snap) in warning and "computing it again" in warning and "\n" not in warning
    assert numbers(rows_of(folder)) == numbers(rows_of(ref))
    new, *_ = read_snapshot(snap)
    old, *_ = read_snapshot(ref / "tasks" / snap.name)
    assert np.array_equal(new.x, old.x) and np.array_equal(new.radius, old.radius)


def test_a_corrupt_snapshot_is_noticed_with_every_record_present(regular, tmp_path):
    card, ref, folder, stage, _children, snap = damaged(regular, tmp_path, drop_children=False)
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert outcome.executed == [stage.key] and len(outcome.cached) == 29
    assert len(outcome.warnings) == 1 and str(snap) in outcome.warnings[0]
    read_snapshot(snap)  # whole again
    # a missing one too
    snap.unlink()
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert outcome.executed == [stage.key] and "is missing" in outcome.warnings[0]
    assert numbers(rows_of(folder)) == numbers(rows_of(ref))


def test_a_resume_hashes_snapshot_files_and_reads_back_only_changed_ones(
    regular, tmp_path, monkeypatch
):
    """Each record holds the SHA-256 of its snapshot's bytes: a resume hashes the files (not
    reading ~200 HDF5 objects each); one bit flipped in a position, same size and mtime, is a
    changed file, read back in full, found corrupt and computed again."""
    import h5py

    card, ref = regular
    folder = copy_of(ref, tmp_path / card.name)
    stage, _children = fcc_10(card)
    snap = folder / "tasks" / f"{stage.key}.h5"
    rec = json.loads((folder / "tasks" / f"{stage.key}.json").read_text())
    assert rec["snapshot_file_sha256"] == store._file_sha256(snap)
    reads = []
    import thermodem.snapshot as snapmod

    original = snapmod.read_snapshot

    def counting(path, *a, **k):
        reads.append(Path(path).name)
        return original(path, *a, **k)

    monkeypatch.setattr(snapmod, "read_snapshot", counting)
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert not outcome.executed and len(outcome.cached) == 30 and reads == []
    with h5py.File(snap, "r") as f:
        offset = f["particles/all/position/value"].id.get_offset()
    st = snap.stat()
    raw = bytearray(snap.read_bytes())
    raw[offset + 8 * 5] ^= 0x01  # the least significant byte of x[1]
    snap.write_bytes(bytes(raw))
    os.utime(snap, ns=(st.st_atime_ns, st.st_mtime_ns))
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert reads == [snap.name] and outcome.executed == [stage.key]
    assert len(outcome.warnings) == 1 and "corrupt" in outcome.warnings[0]
    assert numbers(rows_of(folder)) == numbers(rows_of(ref))
    read_snapshot(snap)  # whole again


def test_a_parent_found_unreadable_at_submit_is_recomputed_once(regular, tmp_path, monkeypatch):
    """The snapshot check at start-up let through (patched away): the child finds its parent
    unreadable when it is about to run; the parent is computed again, then the child."""
    card, ref, folder, stage, children, _snap = damaged(regular, tmp_path, drop_children=True)
    monkeypatch.setattr(store, "_snapshot_problem", lambda p, *_: None if p.exists() else "missing")
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert not outcome.failed and stage.key in outcome.executed
    assert stage.key not in outcome.cached and accounted(outcome, 30)
    (warning,) = outcome.warnings
    assert "unreadable" in warning and "computing fcc: 10 kPa (lattice) again" in warning
    assert numbers(rows_of(folder)) == numbers(rows_of(ref))
    # a parent that stays unreadable after it was computed again: its children fail, once
    for t in children:
        (folder / "tasks" / f"{t.key}.json").unlink()

    def never(self, parent, c):
        raise cp._ParentUnreadable(f"snapshot of {parent[:8]} unreadable (test)")

    monkeypatch.setattr(cp._Campaign, "parent_input", never)
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert set(outcome.failed) == {t.key for t in children} and stage.key in outcome.executed
    assert accounted(outcome, 30)


# ------------------------------------------------------------------- (8) corrupt checkpoints
def test_a_corrupt_checkpoint_is_discarded_and_the_stage_restarts(tmp_path):
    from thermodem.protocol.api import Checkpoint

    ck = Checkpoint(tmp_path / "k.partial.npz", "task-a", interval_s=0.0)
    arrays = {"x": np.arange(30.0).reshape(10, 3), "loop_ints": np.array([3, 4])}
    ck.save(arrays)
    got = ck.load()
    assert ck.problem is None and np.array_equal(got["x"], arrays["x"])
    truncate(ck.path)  # a torn file: BadZipFile before
    assert ck.load() is None and not ck.path.exists()
    assert "is corrupt" in ck.problem and "\n" not in ck.problem
    ck.save(arrays)  # a whole zip whose arrays were altered: the checksum tells
    with np.load(ck.path) as z:
        data = {k: z[k] for k in z.files}
    data["x"][0, 0] = 1.0
    with open(ck.path, "wb") as fh:
        np.savez(fh, **data)
    assert ck.load() is None and "checksum" in ck.problem and not ck.path.exists()
    ck.save(arrays)
    assert Checkpoint(ck.path, "task-b").load() is None and ck.path.exists()  # another task's


def test_a_truncated_checkpoint_no_longer_blocks_its_task(tmp_path_factory, tmp_path):
    camp = campaign(tmp_path_factory)
    folder = copy_of(camp.random_dir, tmp_path / "random_small")
    shutil.rmtree(folder / "tasks")
    (folder / "tasks").mkdir()
    approach = rn.plan(camp.random)[0]
    partial = folder / "tasks" / f"{approach.key}.partial.npz"
    partial.write_bytes(b"PK\x03\x04" + b"\x00" * 100)  # a torn zip
    outcome = rn.run([(camp.random, "random.yaml")], out=tmp_path, workers=1)
    assert not outcome.failed and approach.key in outcome.executed
    assert any(str(partial) in w and "is corrupt" in w for w in outcome.warnings)
    assert not partial.exists()
    assert numbers(rows_of(folder)) == numbers(rows_of(camp.random_dir))


# ------------------------------------------------------------------------------- (9) disk full
def test_atomic_write_on_a_full_disk_removes_its_temporary_and_keeps_the_old_file(tmp_path):
    path = tmp_path / "a.json"
    path.write_text("old")

    def write(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            fh.write(b"half")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(DiskFullError) as info:
        atomic_write(path, write)
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(path)
    assert path.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["a.json"]

    def hdf5(tmp: str) -> None:  # how h5py reports it
        raise RuntimeError("Can't decrement id ref count (file write failed: errno = 28, ...)")

    with pytest.raises(DiskFullError):
        atomic_write(path, hdf5)
    with pytest.raises(ValueError, match="other"):
        atomic_write(path, lambda tmp: (_ for _ in ()).throw(ValueError("other")))
    assert path.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["a.json"]


def fail_nth_replace(monkeypatch, n: int) -> list[int]:
    """``os.replace`` (the last step of every atomic write) fails with ENOSPC at its n-th call."""
    calls = [0]
    real = os.replace

    def replace(src, dst, *a, **k):
        calls[0] += 1
        if calls[0] == n:
            raise OSError(errno.ENOSPC, "No space left on device", str(dst))
        return real(src, dst, *a, **k)

    monkeypatch.setattr(os, "replace", replace)
    return calls


def assert_whole(folder: Path) -> None:
    """No temporary file left, every record and snapshot reads back."""
    assert not list(folder.rglob("*.tmp"))
    for p in folder.rglob("*.json"):
        json.loads(p.read_text())
    for p in folder.rglob("*.h5"):
        read_snapshot(p)


@pytest.mark.parametrize("n", [1, 2, 4, 9, 14])
def test_a_full_disk_stops_the_run_with_one_line_and_the_rerun_completes(
    tmp_path_factory, tmp_path, monkeypatch, n
):
    camp = campaign(tmp_path_factory)
    card_path = camp.cards_dir / "lattice_small.yaml"
    out = tmp_path / "results"
    calls = fail_nth_replace(monkeypatch, n)
    res = cli.invoke(app, ["run", str(card_path), "--out", str(out), "--workers", "1"])
    assert calls[0] >= n
    assert res.exit_code == 1, res.output
    assert "Traceback" not in res.output
    (line,) = [ln for ln in res.output.splitlines() if "no space left" in ln]
    folder = out / "lattice_small"
    assert line.startswith(f"failed: {folder}: no space left to write {folder}")
    assert "MiB free there" in line and "run again" in line
    assert_whole(folder)
    monkeypatch.undo()
    res = cli.invoke(app, ["run", str(card_path), "--out", str(out), "--workers", "1"])
    assert res.exit_code == 0, res.output
    assert_whole(folder)
    assert numbers(rows_of(folder)) == numbers(rows_of(camp.lattice_dir))
    assert json.loads((folder / "provenance.json").read_text())["status"] == "complete"


def test_a_snapshot_is_not_attempted_into_a_disk_without_room(tmp_path, monkeypatch):
    """Too little free space for the next snapshot: the run stops before HDF5 writes a byte,
    and says about how much the rest needs."""
    card = parse_card(CARD_LATTICE)
    monkeypatch.setattr(store, "_free_bytes", lambda folder: 50_000)
    outcome = rn.run([(card, "lattice.yaml")], out=tmp_path, workers=1)
    ((where, msg),) = outcome.failed.items()
    assert where == str(tmp_path / card.name)
    assert re.search(r"the rest of this run needs about \d+\.\d MiB free there, 0\.0 MiB is", msg)
    assert not list((tmp_path / card.name / "tasks").iterdir())
    assert len(outcome.skipped) == 6 and set(outcome.skip_reasons.values()) == {
        "not run: the disk is full"
    }


# ------------------------------------------------------------------------ (10) bad --out places
def one_line_error(res, *parts: str) -> None:
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    for p in parts:
        assert p in lines[0], res.output


def test_bad_results_places_exit_2_with_one_line(tmp_path_factory, tmp_path):
    camp = campaign(tmp_path_factory)
    card = str(camp.cards_dir / "lattice_small.yaml")
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    res = cli.invoke(app, ["run", card, "--out", str(a_file)])
    one_line_error(res, str(a_file), "is not a directory")
    assert a_file.read_text() == "x"
    res = cli.invoke(app, ["run", card, "--out", "/proc/thermodem-results"])
    one_line_error(res, "/proc/thermodem-results")
    root = camp.copy(tmp_path / "r1")
    shutil.rmtree(root / "lattice_small" / "tasks")
    (root / "lattice_small" / "tasks").write_text("")
    res = cli.invoke(app, ["run", card, "--out", str(root)])
    one_line_error(res, str(root / "lattice_small" / "tasks"), "is not a directory")
    root = camp.copy(tmp_path / "r2")
    (root / "lattice_small" / ".lock").unlink()
    (root / "lattice_small" / ".lock").mkdir()
    res = cli.invoke(app, ["run", card, "--out", str(root)])
    one_line_error(res, str(root / "lattice_small" / ".lock"), "is not a file")


# ---------------------------------------------------------------------- (11) overhead per task
def test_summaries_are_written_at_an_interval_not_after_every_task(regular, tmp_path, monkeypatch):
    card, ref = regular
    written = []
    real = cp.write_summary
    monkeypatch.setattr(cp, "SUMMARY_INTERVAL_S", 1e9)
    monkeypatch.setattr(cp, "write_summary", lambda *a: written.append(1) or real(*a))
    outcome = rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert len(outcome.executed) == 30 and len(written) == 1  # 30 tasks, one write: the end
    assert numbers(rows_of(tmp_path / card.name)) == numbers(rows_of(ref))
    written.clear()
    monkeypatch.setattr(cp, "SUMMARY_INTERVAL_S", 0.0)  # as often as the cost bound allows
    shutil.rmtree(tmp_path / card.name)
    rn.run([(card, "regular.yaml")], out=tmp_path, workers=1)
    assert 1 < len(written) <= 31


def test_the_queue_hands_out_tasks_as_the_full_rescan_did(regular):
    """Compression before heating, plan order within a kind, children once their parent is done."""
    from thermodem.runner.schedule import TaskQueue

    card, _ = regular
    tasks = rn.plan(card)
    q = TaskQueue({t.key: t for t in tasks}, [t.key for t in tasks])
    q.start()
    first = [q.pop() for _ in range(6)]
    assert first == [t.key for t in tasks if t.kind == "lattice"] and q.pop() is None
    for k in reversed(first):
        q.mark_done(k)
    rest = [q.pop() for _ in range(24)]
    assert rest == [t.key for t in tasks if t.kind == "heat"] and q.pop() is None


# ------------------------------------------------------------------- (13) unreachable scheduler
def test_an_unreachable_scheduler_fails_fast_and_leaves_nothing(tmp_path_factory, tmp_path):
    pytest.importorskip("distributed")
    camp = campaign(tmp_path_factory)
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "results"
    t0 = time.monotonic()
    res = cli.invoke(
        app,
        [
            "run",
            str(camp.cards_dir / "lattice_small.yaml"),
            "--out",
            str(out),
            "--scheduler",
            f"tcp://127.0.0.1:{port}",
        ],
    )
    assert time.monotonic() - t0 < 10.0
    one_line_error(res, f"cannot reach the Dask scheduler at tcp://127.0.0.1:{port}")
    assert not out.exists()
