"""One run under its folder locks: the merged task graph, from what is on disk to every task done.

A :class:`_Campaign` (made by :func:`thermodem.runner.loop.run`)

1. plans each card and merges the plans into one graph of :class:`_Node` (a task shared by two
   cards is computed once and written into both folders), writing ``provenance.json`` (status
   ``running``) and ``card.yaml`` first, so a folder is recognisably ours even if killed there;
2. finds what is complete already in any of the run's folders (``cached``), copying it into the
   other folders that need it (``copied``); a compression state whose record is there but whose
   snapshot is missing or does not read back is computed again (one warning line);
3. schedules the rest (:class:`~thermodem.runner.schedule.TaskQueue`): a task is submitted once
   its parent is done, at most ``capacity`` in flight; each result is written as it arrives
   (snapshot, then the record: the commit marker). A parent snapshot that cannot be read when a
   child needs it is computed again from its own parent, once, before that child;
4. rewrites the summaries, and ``index.csv`` (:mod:`.index`), every ``SUMMARY_INTERVAL_S``
   (longer when writing them takes long, so their cost per task does not grow with the run) and
   at the end; the records on disk, not the summaries, are what a rerun after ``kill -9``
   resumes from;
5. finishes: ``provenance.json`` with status ``complete`` or ``incomplete`` and the wall times.

A full disk (ENOSPC, EDQUOT) stops the run: nothing more is started, the running tasks are ended,
and the outcome carries one failure naming the folder and about how much space the rest needs
(atomic writes leave every file whole). Warnings (a snapshot or checkpoint found corrupt, tasks
that could not run) go to the ``thermodem.runner`` logger, one line each, and to the outcome.
"""

from __future__ import annotations

import contextlib
import errno
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from thermodem._atomic import DiskFullError, is_disk_full
from thermodem.runner import executors as _ex
from thermodem.runner import store as _st
from thermodem.runner.graph import Task, plan
from thermodem.runner.index import index_rows, write_index
from thermodem.runner.schedule import DONE, TaskQueue
from thermodem.runner.summary import summary_rows, write_summary
from thermodem.runner.worker import _find_sample

if TYPE_CHECKING:
    from collections.abc import Callable

    from thermodem.card import ExperimentCard

log = logging.getLogger("thermodem.runner")

SUMMARY_INTERVAL_S = 10.0  # summaries rewritten at most this often while tasks finish
_SUMMARY_COST_FACTOR = 10  # ... and at most 1/10 of the time goes into writing them


@dataclass
class _Node:
    task: Task
    cards: list[tuple[ExperimentCard, Path]] = field(default_factory=list)  # (card, folder)
    record: dict[str, Any] | None = None


@dataclass
class RunOutcome:
    """What a run did: ``executed`` keys computed now, ``copied`` from another folder of the same
    run, ``cached`` found complete; ``failed`` key -> message (a full disk: the folder -> its
    message); ``skipped`` the keys not run, ``skip_reasons`` key -> why; per card its folder and
    rows; ``warnings`` the lines logged."""

    folders: dict[str, Path]
    rows: dict[str, list[dict[str, Any]]]
    executed: list[str] = field(default_factory=list)
    copied: list[str] = field(default_factory=list)
    cached: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)
    skip_reasons: dict[str, str] = field(default_factory=dict)
    labels: dict[str, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    wall_s: float = 0.0


_DISK_FULL = "not run: the disk is full"


class _ParentUnreadable(Exception):
    """No folder of the run holds a readable snapshot of a task's parent."""


def _need_snapshot(task: Task, card: ExperimentCard) -> bool:
    return task.writes_snapshot_always or _st._wants_heated_snapshot(card)


class _Campaign:
    """One run's state under the folder locks: the merged task graph, what runs, the outcome."""

    def __init__(
        self,
        cards: list[tuple[ExperimentCard, str]],
        folders: dict[str, Path],
        executor: Any,
        emit: Callable[[str, dict[str, Any]], None],
        started: str,
        t_start: float,
    ) -> None:
        self.cards = cards
        self.folders = folders
        self.executor = executor
        self.emit = emit
        self.started = started
        self.t_start = t_start
        self.ex_info = executor.describe()
        self.plans: dict[str, list[Task]] = {}
        self.previous: dict[str, list[dict[str, Any]]] = {}  # provenance: the earlier runs
        self.nodes: dict[str, _Node] = {}
        self.order: list[str] = []
        self.queue = TaskQueue({}, [])
        self.running: dict[Any, str] = {}  # future -> key
        self.reopened: set[str] = set()  # tasks computed again this run (a bad snapshot)
        self.input_cache: tuple[str, Any, Any] | None = None  # (key, state, history)
        self.next_summary = time.monotonic() + SUMMARY_INTERVAL_S
        self.disk_full = False
        self.outcome = RunOutcome(folders=dict(folders), rows={})

    def run(self) -> RunOutcome:
        try:
            self.prepare()
            self.find_done()
            self.emit_plan()
            if self.queue.leftover():
                self.schedule()
            self.write_summaries()
        except OSError as exc:
            if not is_disk_full(exc):
                raise
            self.stop_disk_full(exc)
        self.report_not_run()
        self.finish()
        return self.outcome

    def warn(self, message: str) -> None:
        self.outcome.warnings.append(message)
        log.warning(message)

    def done(self, key: str) -> bool:
        return self.queue.status.get(key) == DONE

    # ---- 1. plans, folders, the merged graph
    def prepare(self) -> None:
        for card, _src in self.cards:
            tasks = plan(card)
            self.plans[card.name] = tasks
            for t in tasks:
                if t.key not in self.nodes:
                    self.nodes[t.key] = _Node(t)
                    self.order.append(t.key)
                self.nodes[t.key].cards.append((card, self.folders[card.name]))
        self.outcome.labels = {k: self.nodes[k].task.label for k in self.order}
        self.queue = TaskQueue({k: n.task for k, n in self.nodes.items()}, self.order)
        for card, src in self.cards:
            folder = self.folders[card.name]
            tasks = self.plans[card.name]
            # provenance first: a folder with it is recognisably ours, even if killed right here;
            # the runs before this one are kept in it (a resume must not erase the computing run)
            self.previous[card.name] = _st.previous_runs(folder / "provenance.json")
            _st.atomic_write_json(
                folder / "provenance.json",
                _st._provenance(
                    card,
                    src,
                    tasks,
                    {},
                    self.ex_info,
                    self.started,
                    "running",
                    0.0,
                    self.previous[card.name],
                ),
            )
            _st.atomic_write_text(folder / "card.yaml", _st._card_yaml(card, src))
            tasks_dir = folder / "tasks"
            tasks_dir.mkdir(exist_ok=True)
            for tmp in [*tasks_dir.glob(".*.tmp"), *folder.glob(".*.tmp")]:
                with contextlib.suppress(OSError):  # left by a killed run; we hold the lock
                    tmp.unlink()

    # ---- 2. what is complete already (anywhere in this run's folders)
    def find_done(self) -> None:
        for key in self.order:
            node = self.nodes[key]
            found = None
            for card, folder in node.cards:
                rec = self._complete_in(folder, node.task, card)
                if rec is not None:
                    found = (folder, rec)
                    break
            if found is not None:
                self._adopt(node, *found)
        self.queue.start()

    def _complete_in(self, folder: Path, task: Task, card: ExperimentCard) -> dict | None:
        """The task's record if complete in ``folder``; a compression state's snapshot (the
        input of later tasks) must read back, and a missing or unreadable one is warned of."""
        rec, problem = _st._load_record(
            folder, task, _need_snapshot(task, card), verify=task.writes_snapshot_always
        )
        if problem is not None:
            self.warn(problem)
        return rec

    def _adopt(self, node: _Node, src_folder: Path, rec: dict[str, Any]) -> None:
        """A task complete in ``src_folder``: copy it into the run's other folders that need it,
        and mark it done (unless a snapshot to copy is missing: then it is computed)."""
        key = node.task.key
        copied = False
        for card, folder in node.cards:
            if folder == src_folder:
                continue
            if self._complete_in(folder, node.task, card) is None:
                snap = _st._snapshot_path(src_folder, key)
                if _need_snapshot(node.task, card):
                    if not snap.exists():
                        return  # cannot copy what is not there: compute it
                    _st._copy_atomic(snap, _st._snapshot_path(folder, key))
                _st._copy_atomic(_st._record_path(src_folder, key), _st._record_path(folder, key))
                copied = True
        node.record = rec
        self.queue.mark_done(key)
        (self.outcome.copied if copied else self.outcome.cached).append(key)
        self.emit("copied" if copied else "cached", {"key": key, "label": node.task.label})

    def compute_rows(self) -> None:
        recs = {k: n.record for k, n in self.nodes.items() if n.record is not None}
        for card, _src in self.cards:
            self.outcome.rows[card.name] = summary_rows(card, self.plans[card.name], recs)

    def emit_plan(self) -> None:
        """The ``plan`` event: every task, those done (wall time, steps) and the capacity."""
        done = {
            k: (n.record.get("wall_s"), (n.record.get("observables") or {}).get("steps"))
            for k, n in self.nodes.items()
            if n.record is not None
        }
        tasks = [self.nodes[k].task for k in self.order]
        self.emit("plan", {"tasks": tasks, "done": done, "capacity": self.executor.capacity})

    def write_summaries(self) -> None:
        """summary.json/.csv and index.csv (each task's file and status) of every card."""
        self.compute_rows()
        recs = {k: n.record for k, n in self.nodes.items() if n.record is not None}
        running, o = set(self.running.values()), self.outcome
        for card, _src in self.cards:
            folder, tasks = self.folders[card.name], self.plans[card.name]
            write_summary(folder, card, self.outcome.rows[card.name])
            write_index(folder, index_rows(card, tasks, recs, running, o.failed, o.skipped))

    def maybe_write_summaries(self) -> None:
        """The summaries at a steady pace while tasks finish (see the module docstring)."""
        now = time.monotonic()
        if now < self.next_summary:
            return
        self.write_summaries()
        took = time.monotonic() - now
        self.next_summary = now + max(SUMMARY_INTERVAL_S, _SUMMARY_COST_FACTOR * took)

    # ---- 3. schedule: submit tasks whose parent is done; at most `capacity` in flight
    def schedule(self) -> None:
        while True:
            self.submit_ready()  # tries every ready task until `capacity` are running
            if not self.running:
                break
            self.executor.wait(list(self.running), timeout=0.25)
            for key, info in self.executor.progress():
                label = self.outcome.labels.get(key, key)
                self.emit("progress", {"key": key, "label": label, **info})
            for fut in [f for f in self.running if f.done()]:
                self.collect(self.running.pop(fut), fut)

    def submit_ready(self) -> None:
        while len(self.running) < self.executor.capacity:
            key = self.queue.pop()
            if key is None:
                return
            task = self.nodes[key].task
            try:
                pl = self.payload(key)
            except _ParentUnreadable as exc:
                self.parent_unreadable(key, str(exc))
                continue
            except Exception as exc:  # noqa: BLE001 - any other trouble preparing the task
                self.fail(key, f"{type(exc).__name__}: {exc}")
                continue
            fut = self.executor.submit(pl)
            self.running[fut] = key
            self.emit("start", {"key": key, "label": task.label, "task": task})

    def parent_unreadable(self, key: str, why: str) -> None:
        """The parent of ``key`` is done but no snapshot of it reads back: compute it again
        from its own parent (once a run), then ``key``."""
        parent = self.nodes[key].task.parent
        assert parent is not None
        if parent in self.reopened:  # computed again this run and still unreadable: give up
            self.fail(key, f"SnapshotError: {why}")
            return
        self.reopened.add(parent)
        self.warn(f"{why}: computing {self.nodes[parent].task.label} again from its parent")
        self.nodes[parent].record = None
        for done_list in (self.outcome.cached, self.outcome.copied):
            if parent in done_list:
                done_list.remove(parent)
        self.queue.reopen(parent)
        self.queue.requeue(key)

    def fail(self, key: str, message: str) -> None:
        self.outcome.failed[key] = message
        self.emit("failed", {"key": key, "label": self.nodes[key].task.label, "error": message})
        for k in self.queue.failed(key):
            self.outcome.skipped.append(k)
            self.outcome.skip_reasons[k] = self.queue.reasons[k]

    def payload(self, key: str) -> dict[str, Any]:
        """What the worker needs: the task, its card, its parent's state read from disk."""
        node = self.nodes[key]
        t = node.task
        card, folder0 = node.cards[0]
        n_est = _ex._estimated_particles(_find_sample(card, t.sample))
        pl: dict[str, Any] = {
            "key": key,
            "kind": t.kind,
            "label": t.label,
            "card": card,
            "sample": t.sample,
            "p_T_kPa": t.p_T_kPa,
            "dT_K": t.dT_K,
            "mode": t.mode,
            "threads": self.executor.threads_for(n_est),
            # large local tasks share the cores dynamically (see execute_task)
            "share_cores": getattr(self.executor, "share_cores", False) and _ex.is_large(n_est),
        }
        if isinstance(self.executor, _ex._LocalExecutor) and (
            t.kind in ("approach", "compress", "segment")
            or (t.kind == "heat" and t.mode == "release")
        ):
            pl["checkpoint"] = str(folder0 / "tasks" / f"{key}.partial.npz")  # same filesystem
            self.check_checkpoint(Path(pl["checkpoint"]))
        if t.parent is not None:
            pl["state"], pl["history"] = self.parent_input(t.parent, card)
        if t.kind == "segment":
            pl.update(path=t.path, T_start_K=t.T_start_K, T_end_K=t.T_end_K)
            pl["reference"] = self.segment_reference(t)
        return pl

    def segment_reference(self, t: Task) -> tuple[float, float] | None:
        """(p_T [Pa], V_T [m^3]) of the p_T state a segment's path starts from, from its parent
        segment's record (None for a first segment: the worker measures them)."""
        parent = self.nodes[t.parent or ""]
        if parent.task.kind != "segment":
            return None
        rec = parent.record or {}
        return float(rec["p_T_ref_Pa"]), float(rec["volume_T_m3"])

    def check_checkpoint(self, path: Path) -> None:
        """A corrupt checkpoint is removed with a warning: the stage starts afresh."""
        if path.exists():
            from thermodem.protocol.api import Checkpoint

            ck = Checkpoint(path, "")
            ck.load()
            if ck.problem:
                self.warn(ck.problem)

    def parent_input(self, parent: str, card: ExperimentCard) -> tuple[Any, Any]:
        """The parent's (state, history) as read from its snapshot in one of the run's folders
        (the last one read is kept for its next child; each payload gets its own copy)."""
        from thermodem.dem.state import ContactHistory
        from thermodem.snapshot import SnapshotError, read_snapshot

        if self.input_cache is None or self.input_cache[0] != parent:
            problems = []
            for _c, folder in self.nodes[parent].cards:
                path = _st._snapshot_path(folder, parent)
                if not path.exists():
                    problems.append(f"snapshot {path} is missing")
                    continue
                try:
                    state, history, _obs, _par = read_snapshot(
                        path, material=card.material.to_material()
                    )
                except (SnapshotError, OSError) as exc:
                    problems.append(f"snapshot {path} is unreadable ({exc})")
                    continue
                self.input_cache = (parent, state, history)
                break
            else:
                raise _ParentUnreadable("; ".join(problems))
        _key, state, h = self.input_cache
        return state.copy(), ContactHistory(h.i.copy(), h.j.copy(), h.ft.copy())

    def collect(self, key: str, fut: Any) -> None:
        """A finished future: write its result, or record its failure."""
        task = self.nodes[key].task
        try:
            result = fut.result()
            self.complete(key, result)
        except Exception as exc:
            if is_disk_full(exc):
                raise _disk_full_error(exc) from exc
            self.fail(key, f"{type(exc).__name__}: {exc}")
            return
        self.outcome.executed.append(key)
        self.maybe_write_summaries()
        self.emit(
            "done",
            {
                "key": key,
                "label": task.label,
                "task": task,
                "observables": result["observables"],
                "wall_s": result["wall_s"],
            },
        )

    def complete(self, key: str, result: dict[str, Any]) -> None:
        """Write a result into every folder of the task: snapshot first, the record last."""
        from thermodem.snapshot.particles import snapshot_particles

        node = self.nodes[key]
        record = _st._record(node.task, result)
        particles = None  # per-particle stress, Z, rattlers: computed once, for the first snapshot
        for card, folder in node.cards:
            keep = _need_snapshot(node.task, card)
            if keep and particles is None:
                particles = snapshot_particles(
                    result["state"], result["history"], result["contacts"]
                )
            _st._write_result(folder, card, node.task, record, result, particles if keep else None)
        node.record = record
        if self.input_cache is not None and self.input_cache[0] == key:
            self.input_cache = None
        self.queue.mark_done(key)

    # ---- 4. the end: what did not run, a full disk, provenance with the final status
    def report_not_run(self) -> None:
        """Every task that did not run is in ``skipped`` with its reason, and said (one line a
        cause; a full disk is said once, as the failure)."""
        for k in self.queue.leftover():  # none, unless the graph above has a gap
            self.queue.skip(k, "not run: its input never became available")
            self.outcome.skipped.append(k)
            self.outcome.skip_reasons[k] = self.queue.reasons[k]
        by_reason: dict[str, list[str]] = {}
        for k in self.outcome.skipped:
            by_reason.setdefault(self.outcome.skip_reasons.get(k, "not run"), []).append(k)
        for reason, keys in by_reason.items():
            if reason == _DISK_FULL:
                continue
            labels = [self.nodes[k].task.label for k in keys]
            more = f" and {len(labels) - 10} more" if len(labels) > 10 else ""
            self.warn(f"{reason}: {len(keys)} task(s): {'; '.join(labels[:10])}{more}")

    def stop_disk_full(self, exc: OSError) -> None:
        """Stop everything; one failure naming the folder, the space free and needed."""
        self.disk_full = True
        self.executor.close(abort=True)
        self.running.clear()
        for k in self.queue.leftover():
            self.queue.skip(k, _DISK_FULL)
            self.outcome.skipped.append(k)
            self.outcome.skip_reasons[k] = _DISK_FULL
        folder = self.folder_of(exc.filename)
        need = self.bytes_left(folder)
        free = _st._free_bytes(folder if folder.exists() else folder.parent)
        code = errno.errorcode.get(exc.errno or errno.ENOSPC, "ENOSPC")
        self.outcome.failed[str(folder)] = (
            f"no space left to write {exc.filename or folder} ({code}): the rest of this run "
            f"needs about {_st._mib(need)} free there, "
            f"{_st._mib(free) if free is not None else 'an unknown amount'} is; free some space "
            "(or use another --out) and run again: the finished tasks are kept"
        )
        self.compute_rows()

    def folder_of(self, filename: Any) -> Path:
        """The run's results folder that holds ``filename`` (else the first)."""
        path = Path(str(filename)) if filename else None
        for folder in self.folders.values():
            if path is not None and (path == folder or folder in path.parents):
                return folder
        return next(iter(self.folders.values()))

    def bytes_left(self, folder: Path) -> int:
        """About how many bytes the tasks not done yet will write into ``folder``."""
        total = 0
        for key in self.order:
            node = self.nodes[key]
            for card, f in node.cards:
                if f != folder:
                    continue
                total += _st.ROW_BYTES
                if not self.done(key):
                    total += _st.RECORD_BYTES
                    if _need_snapshot(node.task, card):
                        n = _ex._estimated_particles(_find_sample(card, node.task.sample))
                        total += _st._snapshot_bytes(n)
        return total + 64 * 1024  # provenance.json, card.yaml

    def finish(self) -> None:
        outcome = self.outcome
        outcome.wall_s = time.perf_counter() - self.t_start
        recs = {k: n.record for k, n in self.nodes.items() if n.record is not None}
        for card, src in self.cards:
            tasks = self.plans[card.name]
            complete = all(t.key in recs for t in tasks)
            status = "complete" if complete else "incomplete"
            prov = _st._provenance(
                card, src, tasks, recs, self.ex_info, self.started, status, outcome.wall_s,
                self.previous.get(card.name),
            )  # fmt: skip
            try:
                _st.atomic_write_json(self.folders[card.name] / "provenance.json", prov)
            except OSError as exc:
                if not is_disk_full(exc):
                    raise
                if not self.disk_full:
                    self.stop_disk_full(exc)


def _disk_full_error(exc: BaseException) -> DiskFullError:
    """A worker's or library's disk-full error as a DiskFullError naming its file."""
    if isinstance(exc, DiskFullError):
        return exc
    code = getattr(exc, "errno", None) or errno.ENOSPC
    return DiskFullError(code, str(exc), getattr(exc, "filename", None))
