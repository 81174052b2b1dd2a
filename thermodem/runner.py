"""The runner: cards -> task graph -> executor -> snapshots, records and summaries on disk.

A card expands into tasks (:func:`plan`):

* per random sample a chain ``approach -> p_T1 -> p_T2 ...``, each stage continuing from the
  snapshot of the one before (``protocol.compress.approach`` / ``compress_stage``);
* per lattice sample one independent task per p_T (``protocol.compress.lattice_stage``);
* per p_T snapshot one heating task per dT x mode (``protocol.heat.heat``).

A task's key is the sha256 of exactly the card fields that determine its result, its parent's key
and thermodem's major.minor version (:func:`task_key`); the name of a sample is not part of it,
nor ``numerics.threads`` (the kernels give the same bits on any thread count). A task is *done*
when ``tasks/<key>.json`` exists in the results folder (the record is written after the snapshot,
so it is the commit marker); a done task is never recomputed.

Every task reads its input from its parent's snapshot on disk, also in an uninterrupted run, so a
run resumed after ``kill -9`` computes exactly what an uninterrupted run computes. Only the main
process writes (temporary file + ``os.replace``); workers compute and return arrays. A results
folder is guarded by an ``fcntl.flock`` lock (``.lock``).

Results folder layout::

    card.yaml            the card as run (every default filled in)
    provenance.json      versions, host, seeds, numerics, wall times, date
    summary.json/.csv    every measured quantity, one row per (sample, stage)
    tasks/<key>.h5       H5MD snapshot of each compression stage (and heated states)
    tasks/<key>.json     the task's record: description + observables

Executors: a local ``ProcessPoolExecutor`` (spawn) or a Dask distributed cluster
(``scheduler="tcp://host:port"``, the ``thermodem[cluster]`` extra); the same top-level
:func:`execute_task` runs in both.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import os
import platform
import queue as _queue
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import thermodem
from thermodem._atomic import atomic_write_bytes

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard, SampleCard

__all__ = [
    "RESULTS_FORMAT",
    "RunOutcome",
    "RunnerError",
    "Task",
    "execute_task",
    "plan",
    "results_folder",
    "run",
    "summary_rows",
    "task_key",
    "version_tag",
]

RESULTS_FORMAT = 1  # layout version of a results folder (provenance.json, records, summaries)
LOCK_NAME = ".lock"
EXIT_PROBLEM = 2


class RunnerError(Exception):
    """A run cannot start (bad folder, lock held, incompatible results); ``exit_code`` 2."""

    exit_code = EXIT_PROBLEM


def version_tag(version: str | None = None) -> str:
    """thermodem's major.minor (``0.1`` for 0.1.3): results of equal tags are compatible."""
    parts = (version or thermodem.__version__).split(".")
    return ".".join(parts[:2])


# --------------------------------------------------------------------------------------------------
# atomic files
# --------------------------------------------------------------------------------------------------


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: Path, obj: Any) -> None:
    text = json.dumps(obj, indent=1, default=_json_default, allow_nan=True) + "\n"
    atomic_write_text(path, text)


def _read_json(path: Path) -> Any:
    return json.loads(Path(path).read_text(encoding="utf-8"))


# --------------------------------------------------------------------------------------------------
# the task graph
# --------------------------------------------------------------------------------------------------


@dataclass
class Task:
    """One unit of work. ``kind``: approach | compress | lattice | heat."""

    key: str
    kind: str
    label: str
    spec: dict[str, Any]  # exactly what the key hashes
    card_name: str
    sample: str
    p_T_kPa: float | None = None  # target stress of the compression stage (None: approach)
    dT_K: float | None = None
    mode: str | None = None
    parent: str | None = None

    @property
    def writes_snapshot_always(self) -> bool:
        """Compression states are the inputs of later tasks: their snapshots are always kept."""
        return self.kind != "heat"

    def describe(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "kind": self.kind,
            "label": self.label,
            "card": self.card_name,
            "sample": self.sample,
            "p_T_target_kPa": self.p_T_kPa,
            "dT_K": self.dT_K,
            "mode": self.mode,
            "parent": self.parent,
            "spec": self.spec,
        }


def task_key(spec: dict[str, Any]) -> str:
    """sha256 of the canonical JSON of ``spec`` (sorted keys, no whitespace)."""
    text = json.dumps(spec, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _numerics_spec(card: ExperimentCard) -> dict[str, Any]:
    num = card.numerics.model_dump(mode="json")
    num.pop("threads", None)  # execution only: same bits on any thread count
    num.pop("checkpoint_interval_s", None)  # execution only: a resumed stage gives the same bits
    return num


def _sample_spec(sample: SampleCard) -> dict[str, Any]:
    s = sample.model_dump(mode="json")
    s.pop("name", None)  # a name does not change the physics
    return s


def _compression_spec(card: ExperimentCard) -> dict[str, Any]:
    comp = card.compression.model_dump(mode="json")
    comp.pop("p_T_kPa", None)  # each stage carries its own target (and its parent)
    return comp


def _fmt_kPa(p: float) -> str:
    return f"{p:g} kPa"


def plan(card: ExperimentCard) -> list[Task]:
    """The card's tasks in a topological order (every parent before its children)."""
    tag = version_tag()
    material = card.material.model_dump(mode="json")
    numerics = _numerics_spec(card)
    compression = _compression_spec(card)
    release = card.release.model_dump(mode="json")
    out: list[Task] = []
    for sample in card.samples:
        stages: list[Task] = []
        sspec = _sample_spec(sample)
        if sample.packing.kind in ("fcc", "sc"):
            for p in card.compression.p_T_kPa:
                spec = {
                    "kind": "lattice",
                    "thermodem": tag,
                    "material": material,
                    "sample": sspec,
                    "numerics": numerics,
                    "p_T_kPa": p,
                }
                stages.append(
                    Task(
                        task_key(spec),
                        "lattice",
                        f"{sample.name}: {_fmt_kPa(p)} (lattice)",
                        spec,
                        card.name,
                        sample.name,
                        p_T_kPa=p,
                    )
                )
            out.extend(stages)
        else:
            spec = {
                "kind": "approach",
                "thermodem": tag,
                "material": material,
                "sample": sspec,
                "compression": compression,
                "numerics": numerics,
            }
            parent = Task(
                task_key(spec),
                "approach",
                f"{sample.name}: approach {_fmt_kPa(card.compression.approach_kPa)}",
                spec,
                card.name,
                sample.name,
            )
            out.append(parent)
            for p in card.compression.p_T_kPa:
                spec = {
                    "kind": "compress",
                    "thermodem": tag,
                    "parent": parent.key,
                    "material": material,
                    "sample": sspec,
                    "compression": compression,
                    "numerics": numerics,
                    "p_T_kPa": p,
                }
                t = Task(
                    task_key(spec),
                    "compress",
                    f"{sample.name}: {_fmt_kPa(p)}",
                    spec,
                    card.name,
                    sample.name,
                    p_T_kPa=p,
                    parent=parent.key,
                )
                stages.append(t)
                out.append(t)
                parent = t
        for st in stages:
            for dT in card.heating.dT_K:
                for mode in card.heating.modes:
                    spec = {
                        "kind": "heat",
                        "thermodem": tag,
                        "parent": st.key,
                        "dT_K": dT,
                        "mode": mode,
                        # Fix builds its engine with the release damping (it changes the
                        # unbalanced-force ratio reported, not p); Release uses all of it
                        "release_damping": release["damping"],
                    }
                    if mode == "release":
                        spec["release"] = release
                        spec["kinetic_energy_ratio_tolerance"] = (
                            card.compression.kinetic_energy_ratio_tolerance
                        )
                        spec["kinetic_energy_criterion"] = card.compression.kinetic_energy_criterion
                    out.append(
                        Task(
                            task_key(spec),
                            "heat",
                            f"{st.label.removesuffix(' (lattice)')}, dT {dT:g} K {mode}",
                            spec,
                            card.name,
                            sample.name,
                            p_T_kPa=st.p_T_kPa,
                            dT_K=dT,
                            mode=mode,
                            parent=st.key,
                        )
                    )
    return out


# --------------------------------------------------------------------------------------------------
# the worker side
# --------------------------------------------------------------------------------------------------

_WORKER_QUEUE: Any = None  # progress queue of a local pool worker (set by _worker_init)
PROGRESS_INTERVAL_S = 0.5


_WORKER_RUNNING: Any = None  # shared count of the pool's running tasks (set by _worker_init)
_WORKER_CORES = 1


def _worker_init(
    threads: int | None, progress_queue: Any, parent_pid: int, running: Any = None, cores: int = 1
) -> None:
    """Local pool worker: numba threads, the progress queue, and a watchdog that ends the worker
    when the run that started it dies (``kill -9``), so no orphan keeps computing."""
    global _WORKER_QUEUE, _WORKER_RUNNING, _WORKER_CORES
    _WORKER_QUEUE = progress_queue
    _WORKER_RUNNING = running
    _WORKER_CORES = max(1, int(cores))
    if threads:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))

    def watchdog() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent_pid:
                os._exit(3)

    threading.Thread(target=watchdog, name="thermodem-watchdog", daemon=True).start()


class _Throttled:
    """Progress callback for the protocol stages: forwards at most every PROGRESS_INTERVAL_S."""

    def __init__(self, sink: Any, key: str) -> None:
        self.sink = sink
        self.key = key
        self.last = 0.0

    def __call__(self, info: dict[str, Any]) -> None:
        now = time.monotonic()
        if now - self.last < PROGRESS_INTERVAL_S:
            return
        self.last = now
        msg = {k: v for k, v in info.items() if isinstance(v, (int, float, str))}
        with contextlib.suppress(Exception):  # progress must never break a task
            self.sink.put((self.key, msg))


def _find_sample(card: ExperimentCard, name: str) -> SampleCard:
    for s in card.samples:
        if s.name == name:
            return s
    raise KeyError(name)  # pragma: no cover - plan() only names samples of the card


def _engine_for(state: Any, history: Any, mu: float, card: ExperimentCard, damping: Any = None):
    from thermodem.protocol.compress import engine_for

    return engine_for(state, history, mu, card, damping)


def _reference_pressure(state: Any, history: Any, card: ExperimentCard, mu: float) -> float:
    """p_T [Pa] of the compressed state measured the way ``heat`` measures the heated one (a fresh
    engine, radii set to R_T (1 + alpha * 0)), so that dT = 0 gives dp = 0 exactly. It equals the
    compression stage's own final p up to the summation order of the contact sums."""
    from thermodem.protocol.compress import damping_of

    st = state.copy()
    eng = _engine_for(st, history, mu, card, damping_of(card.release.damping))
    eng.set_radii(st.radius0 * (1.0 + card.material.alpha_per_K * 0.0))
    return float(eng.measure()["p"])


def _contact_table(state: Any, history: Any, mu: float, card: ExperimentCard):
    """(history, per-contact arrays) for the snapshot: every pair in contact plus every pair with
    tangential history (ft = 0 where there is none, which restarts exactly like no entry)."""
    import numpy as np

    from thermodem.dem.cell import minimum_image_array
    from thermodem.dem.state import ContactHistory

    eng = _engine_for(state.copy(), history, mu, card)
    c = eng.contacts()
    n = state.n
    hi_, hj_ = np.asarray(history.i, np.int64), np.asarray(history.j, np.int64)
    hft = np.asarray(history.ft, np.float64).reshape(-1, 3)
    swap = hi_ > hj_
    hlo, hhi = np.where(swap, hj_, hi_), np.where(swap, hi_, hj_)
    hft = np.where(swap[:, None], -hft, hft)
    ckeys = c["i"].astype(np.int64) * n + c["j"].astype(np.int64)  # i < j (half list)
    hkeys = hlo * n + hhi
    keys = np.union1d(ckeys, hkeys)
    i, j = keys // n, keys % n
    ft = np.zeros((keys.size, 3))
    ft[np.searchsorted(keys, hkeys)] = hft
    force = np.zeros((keys.size, 3))
    force[np.searchsorted(keys, ckeys)] = c["force_on_i"]
    d = state.x[j] - state.x[i]
    d = minimum_image_array(d, state.box)  # as the engine
    overlap = state.radius[i] + state.radius[j] - np.sqrt(np.sum(d * d, axis=1))
    extras = {
        "overlap": overlap,
        "force_on_i": force,
        "branch": d,
        "in_contact": (overlap > 0.0).astype(np.int8),
    }
    return ContactHistory(i=i, j=j, ft=ft), extras


def execute_task(payload: dict[str, Any], progress_queue: Any = None) -> dict[str, Any]:
    """Run one task (top level and picklable: local pool workers and Dask workers call it).

    ``payload``: the task description, the card, the parent's (state, history) read from its
    snapshot, and the numba thread count. Returns the new state, contact history, per-contact
    arrays and observables; it writes nothing."""
    running = _WORKER_RUNNING if payload.get("share_cores") else None
    if running is None:
        return _execute(payload, progress_queue)
    # A large task takes its share of the cores, re-read before every engine run: when the
    # other workers fall idle (the last long approach of a campaign), it uses their cores too.
    from thermodem.dem import engine

    with running.get_lock():
        running.value += 1
    engine.set_thread_policy(lambda: _WORKER_CORES // max(1, running.value))
    try:
        return _execute(payload, progress_queue)
    finally:
        engine.set_thread_policy(None)
        with running.get_lock():
            running.value -= 1


def _execute(payload: dict[str, Any], progress_queue: Any) -> dict[str, Any]:
    t0 = time.perf_counter()
    threads = payload.get("threads")
    if threads and payload["card"].numerics.threads is None:
        import numba

        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))
    sink = progress_queue if progress_queue is not None else _WORKER_QUEUE
    progress = _Throttled(sink, payload["key"]) if sink is not None else None
    card = payload["card"]
    sample = _find_sample(card, payload["sample"])
    kind = payload["kind"]
    p_ref = None
    from thermodem.protocol import compress as cp

    ckpt = None
    if payload.get("checkpoint") and card.numerics.checkpoint_interval_s > 0:
        from thermodem import __version__
        from thermodem.protocol.api import Checkpoint

        ckpt = Checkpoint(
            Path(payload["checkpoint"]),
            f"{payload['key']} thermodem {__version__}",
            card.numerics.checkpoint_interval_s,
        )
    if kind == "approach":
        res = cp.approach(sample, card, progress, ckpt)
        mu_end = sample.mu_compression
    elif kind == "compress":
        res = cp.compress_stage(
            payload["state"], payload["history"], payload["p_T_kPa"] * 1e3, sample, card, progress,
            ckpt,
        )  # fmt: skip
        mu_end = sample.mu_compression
    elif kind == "lattice":
        res = cp.lattice_stage(sample, card, payload["p_T_kPa"] * 1e3)
        mu_end = 0.0
    elif kind == "heat":
        from thermodem.protocol.heat import heat

        mu = sample.mu_compression
        p_ref = _reference_pressure(payload["state"], payload["history"], card, mu)
        res = heat(
            payload["state"],
            payload["history"],
            payload["dT_K"],
            payload["mode"],
            card,
            p_ref,
            mu,
            progress,
            payload["label"],
            ckpt,
        )
        mu_end = card.release.mu if payload["mode"] == "release" else mu
    else:  # pragma: no cover - plan() makes only these kinds
        raise ValueError(f"unknown task kind {kind!r}")
    history, contacts = _contact_table(res.state, res.history, mu_end, card)
    if ckpt is not None:
        ckpt.clear()  # the result supersedes it (a loss before the snapshot only costs time)
    return {
        "key": payload["key"],
        "observables": dict(res.observables),
        "state": res.state,
        "history": history,
        "contacts": contacts,
        "p_T_ref_Pa": p_ref,
        "n_particles": int(res.state.n),
        "wall_s": time.perf_counter() - t0,
        "host": socket.gethostname(),
        "pid": os.getpid(),
    }


# --------------------------------------------------------------------------------------------------
# results folders
# --------------------------------------------------------------------------------------------------


def results_folder(card: ExperimentCard, out: Path | None = None, base: Path | None = None) -> Path:
    """Where a card's results go: ``<base>/results/<name>`` (or ``<base>/<output.directory>``);
    with ``out``: ``<out>/<name>`` (or ``<out>/<output.directory>``). The folder must stay inside
    its root (symbolic links included)."""
    if out is not None:
        root = Path(out)
        rel = Path(card.output.directory) if card.output.directory else Path(card.name)
    else:
        root = Path(base) if base is not None else Path.cwd()
        rel = card.output_directory
    if rel.is_absolute() or ".." in rel.parts:
        raise RunnerError(f"{card.name}: output directory {str(rel)!r} must be relative, no '..'")
    root_r = root.resolve()
    folder = (root_r / rel).resolve()
    if folder != root_r and root_r not in folder.parents:
        raise RunnerError(
            f"{card.name}: output directory {str(rel)!r} resolves to {folder}, outside {root_r}"
        )
    if folder == root_r:
        raise RunnerError(f"{card.name}: the output directory may not be the results root itself")
    return folder


def _check_folder(folder: Path) -> None:
    """Refuse (RunnerError, nothing touched) a folder that is not a compatible results folder."""
    if not folder.exists():
        return
    if not folder.is_dir():
        raise RunnerError(f"{folder} exists and is not a directory")
    prov = folder / "provenance.json"
    entries = [p.name for p in folder.iterdir() if p.name != LOCK_NAME]
    if not prov.exists():
        if entries:
            raise RunnerError(
                f"{folder} is not empty and has no provenance.json: not a thermodem results "
                "folder; choose another --out or output.directory"
            )
        return
    try:
        meta = _read_json(prov)
        fmt = meta["results_format"]
        version = str(meta["thermodem_version"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise RunnerError(f"{prov}: unreadable provenance ({exc}); not touching {folder}") from None
    if fmt != RESULTS_FORMAT or version_tag(version) != version_tag():
        raise RunnerError(
            f"{folder} was written by thermodem {version} (results format {fmt}); this is "
            f"thermodem {thermodem.__version__} (format {RESULTS_FORMAT}), and results of "
            f"different major.minor versions are not compatible. Nothing was touched: move the "
            f"folder away, or run with --out elsewhere"
        )


class FolderLock:
    """An exclusive ``fcntl.flock`` on ``<folder>/.lock``; released when the process ends."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.path = folder / LOCK_NAME
        self.fd: int | None = None

    def acquire(self) -> None:
        import fcntl

        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip()
            except OSError:
                holder = ""
            os.close(fd)
            who = f" ({holder})" if holder else ""
            raise RunnerError(
                f"{self.folder} is in use by another thermodem run{who}; wait for it to finish "
                "(or stop it) and run again"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
        self.fd = fd

    def release(self) -> None:
        if self.fd is not None:
            import fcntl

            with contextlib.suppress(OSError):
                fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


def _record_path(folder: Path, key: str) -> Path:
    return folder / "tasks" / f"{key}.json"


def _snapshot_path(folder: Path, key: str) -> Path:
    return folder / "tasks" / f"{key}.h5"


def _wants_heated_snapshot(card: ExperimentCard) -> bool:
    return card.output.snapshots in ("all", "final")


def _load_record(folder: Path, task: Task, need_snapshot: bool) -> dict[str, Any] | None:
    """The task's record if the task is complete in ``folder`` (record + snapshot if needed)."""
    rec_p = _record_path(folder, task.key)
    if not rec_p.exists():
        return None
    if need_snapshot and not _snapshot_path(folder, task.key).exists():
        return None
    try:
        rec = _read_json(rec_p)
    except (OSError, ValueError):
        return None  # unreadable (cannot happen with atomic writes): recompute
    if rec.get("key") != task.key or version_tag(str(rec.get("thermodem", ""))) != version_tag():
        return None
    return rec


# --------------------------------------------------------------------------------------------------
# summaries
# --------------------------------------------------------------------------------------------------

_AXES = "xyz"


def _flatten(obs: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in obs.items():
        if k == "sigma_kPa" and isinstance(v, list):
            for a in range(3):
                for b in range(3):
                    out[f"sigma_{_AXES[a]}{_AXES[b]}_kPa"] = v[a][b]
        else:
            out[k] = v
    return out


def summary_rows(
    card: ExperimentCard, tasks: list[Task], records: dict[str, dict[str, Any]]
) -> list[dict[str, Any]]:
    """One row per (sample, stage) of the card with a record: every observable, and for heating
    rows the analytical eq. (14) value from the sample's measured p_T, e_T, Z_T and the difference
    (dp_analytical - dp_DEM) / dp_DEM [%] with dp_DEM = p_heated - p_T measured."""
    from thermodem import theory

    M = float(theory.material_variable(card.material.G_GPa * 1e9, card.material.nu))  # eq. (12)
    alpha = card.material.alpha_per_K
    kinds = {s.name: s.packing.kind for s in card.samples}
    rows: list[dict[str, Any]] = []
    for t in tasks:
        rec = records.get(t.key)
        if rec is None:
            continue
        obs = rec["observables"]
        row: dict[str, Any] = {
            "card": card.name,
            "sample": t.sample,
            "packing": kinds[t.sample],
            "stage": t.kind,
            "p_T_target_kPa": t.p_T_kPa,
            "dT_K": t.dT_K,
            "mode": t.mode,
            "n_particles": rec.get("n_particles"),
        }
        row.update(_flatten(obs))
        if t.kind == "heat":
            parent = records.get(t.parent or "")
            p_T = rec["p_T_ref_Pa"]
            row["p_T_Pa"] = p_T
            row["p_T_kPa"] = p_T / 1e3
            if parent is not None:
                e_T = parent["observables"]["e"]
                Z_T = parent["observables"]["Z"]
                row["e_T"] = e_T
                row["Z_T"] = Z_T
                row["p_T_stage_kPa"] = parent["observables"]["p_kPa"]
                pred = theory.predict(
                    p_T, t.dT_K, M, float(theory.packing_variable(e_T, Z_T)), alpha
                )  # eq. (14) from the measured state
                row["p_analytical_kPa"] = float(pred.p_Pa) / 1e3
                row["dp_analytical_kPa"] = float(pred.dp_Pa) / 1e3
                dp = obs["dp_kPa"]
                row["difference_percent"] = (
                    (row["dp_analytical_kPa"] - dp) / dp * 100.0 if dp != 0 else None
                )
        row["wall_s"] = rec.get("wall_s")
        row["key"] = t.key
        row["parent"] = t.parent
        rows.append(row)
    return rows


_FIRST_COLUMNS = [
    "card",
    "sample",
    "packing",
    "stage",
    "p_T_target_kPa",
    "dT_K",
    "mode",
    "n_particles",
    "p_kPa",
    "e",
    "Z",
    "Z_mech",
    "p_T_kPa",
    "e_T",
    "Z_T",
    "dp_kPa",
    "p_analytical_kPa",
    "dp_analytical_kPa",
    "difference_percent",
]


def _csv_value(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)  # exact round trip
    return str(v)


def write_summary(folder: Path, card: ExperimentCard, rows: list[dict[str, Any]]) -> None:
    import csv
    import io

    cols = [c for c in _FIRST_COLUMNS if any(c in r for r in rows)]
    rest = sorted({k for r in rows for k in r} - set(cols) - {"wall_s", "key", "parent"})
    cols += rest + ["wall_s", "key", "parent"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_csv_value(r.get(c)) for c in cols])
    atomic_write_json(
        folder / "summary.json",
        {
            "card": card.name,
            "thermodem": thermodem.__version__,
            "results_format": RESULTS_FORMAT,
            "units": {
                "stress": "kPa (p_T_Pa: Pa)",
                "temperature": "K",
                "time": "s",
                "difference_percent": "(dp_analytical - dp_DEM) / dp_DEM * 100",
            },
            "columns": cols,
            "rows": rows,
        },
    )
    atomic_write_text(folder / "summary.csv", buf.getvalue())


# --------------------------------------------------------------------------------------------------
# executors
# --------------------------------------------------------------------------------------------------


# Below this many particles a task runs its numba kernels on one thread: the parallel regions of
# a 150-sphere packing cost more in synchronisation than they gain (measured here: 30x slower on
# a loaded 2-core machine with 2 threads). Thread count does not change the bits.
SMALL_SAMPLE = 2000


def _estimated_particles(sample: SampleCard) -> int:
    pk = sample.packing
    if pk.kind in ("fcc", "sc"):
        return pk.n_particles
    if pk.n_particles is not None:
        return pk.n_particles
    vol = (pk.box_side_mm * 1e-3) ** 3
    return int(
        vol / (1.0 + pk.initial_void_ratio) / (4.0 / 3.0 * 3.141592653589793 * pk.radius_m**3)
    )


class _LocalExecutor:
    """concurrent.futures.ProcessPoolExecutor with spawn workers, created on first submit."""

    def __init__(self, workers: int, threads: int, cores: int | None = None) -> None:
        self.workers = workers
        self.threads = threads
        self.cores = cores or os.cpu_count() or 1
        self.pool = None
        self.queue = None
        self.capacity = workers
        self.share_cores = True

    def _start(self) -> None:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        ctx = mp.get_context("spawn")
        self.queue = ctx.Queue()
        self.running = ctx.Value("i", 0)
        self.pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=ctx,
            initializer=_worker_init,
            initargs=(self.threads, self.queue, os.getpid(), self.running, self.cores),
        )

    def threads_for(self, n_particles: int) -> int:
        return 1 if n_particles < SMALL_SAMPLE else self.threads

    def submit(self, payload: dict[str, Any]):
        if self.pool is None:
            self._start()
        return self.pool.submit(execute_task, payload)

    def progress(self) -> list[tuple[str, dict[str, Any]]]:
        out = []
        if self.queue is None:
            return out
        while True:
            try:
                out.append(self.queue.get_nowait())
            except (_queue.Empty, OSError, EOFError, ValueError):
                return out

    def wait(self, futures: list, timeout: float) -> None:
        from concurrent.futures import FIRST_COMPLETED, wait

        wait(futures, timeout=timeout, return_when=FIRST_COMPLETED)

    def close(self, abort: bool = False) -> None:
        """Shut the pool down; ``abort`` (Ctrl-C, an error) also ends running workers at once:
        their tasks are lost, never half-written (only the main process writes)."""
        if self.pool is not None:
            if abort:
                for proc in list(getattr(self.pool, "_processes", {}).values()):
                    with contextlib.suppress(Exception):
                        proc.terminate()
            self.pool.shutdown(wait=True, cancel_futures=True)
            self.pool = None
        if self.queue is not None:
            self.queue.close()
            self.queue = None

    def describe(self) -> dict[str, Any]:
        return {
            "executor": "local process pool (spawn)",
            "workers": self.workers,
            "numba_threads_per_worker": self.threads,
            "large_tasks_share_idle_cores": self.share_cores,
        }


class _DaskExecutor:
    """The same task function on a Dask distributed cluster (``thermodem[cluster]``)."""

    def __init__(self, address: str, threads: int | None) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise RunnerError(
                "--scheduler needs Dask distributed: pip install 'thermodem[cluster]'"
            ) from None
        try:
            self.client = Client(address, timeout=30, set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise RunnerError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self.address = address
        self.threads = threads
        try:
            self.capacity = max(1, sum(self.client.nthreads().values()))
        except Exception:  # noqa: BLE001 - any scheduler trouble: one task at a time
            self.capacity = 1

    def threads_for(self, n_particles: int) -> int | None:
        return 1 if n_particles < SMALL_SAMPLE else self.threads

    def submit(self, payload: dict[str, Any]):
        return self.client.submit(execute_task, payload, None, pure=False)

    def progress(self) -> list[tuple[str, dict[str, Any]]]:
        return []  # task-level status only on a cluster

    def wait(self, futures: list, timeout: float) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end and not any(f.done() for f in futures):
            time.sleep(0.05)

    def close(self, abort: bool = False) -> None:
        with contextlib.suppress(Exception):
            self.client.close()

    def describe(self) -> dict[str, Any]:
        return {"executor": "dask distributed", "scheduler": self.address}


# --------------------------------------------------------------------------------------------------
# the run
# --------------------------------------------------------------------------------------------------


@dataclass
class _Node:
    task: Task
    cards: list[tuple[ExperimentCard, Path]] = field(default_factory=list)  # (card, folder)
    record: dict[str, Any] | None = None
    done: bool = False


@dataclass
class RunOutcome:
    """What a run did: ``executed`` keys computed now, ``copied`` from another folder of the same
    run, ``cached`` found complete; ``failed`` key -> message; per card its folder and rows."""

    folders: dict[str, Path]
    rows: dict[str, list[dict[str, Any]]]
    executed: list[str] = field(default_factory=list)
    copied: list[str] = field(default_factory=list)
    cached: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)
    labels: dict[str, str] = field(default_factory=dict)
    wall_s: float = 0.0


Event = Callable[[str, dict[str, Any]], None]


def _card_yaml(card: ExperimentCard, source: str) -> str:
    import yaml

    head = (
        f"# The card as run by thermodem {thermodem.__version__} (from {source}); every default "
        "filled in.\n"
    )
    return head + yaml.safe_dump(card.model_dump(mode="json"), sort_keys=False, width=100)


def _provenance(
    card: ExperimentCard,
    source: str,
    tasks: list[Task],
    records: dict[str, dict[str, Any]],
    executor: dict[str, Any],
    started: str,
    status: str,
    wall_s: float,
) -> dict[str, Any]:
    return {
        "results_format": RESULTS_FORMAT,
        "thermodem_version": thermodem.__version__,
        "versions": {
            "thermodem": thermodem.__version__,
            "numpy": _dist_version("numpy"),
            "numba": _dist_version("numba"),
            "h5py": _dist_version("h5py"),
            "pydantic": _dist_version("pydantic"),
            "python": sys.version.split()[0],
        },
        "platform": platform.platform(),
        "host": socket.gethostname(),
        "card": card.name,
        "card_source": source,
        "started": started,
        "finished": _now() if status != "running" else None,
        "status": status,
        "run_wall_s": wall_s,
        "executor": executor,
        "seeds": {s.name: s.packing.seed for s in card.samples if s.packing.kind == "random"},
        "numerics": card.numerics.model_dump(mode="json"),
        "density_scaling": card.numerics.density_scaling,
        "tasks": {
            t.key: {
                "label": t.label,
                "done": t.key in records,
                "wall_s": records.get(t.key, {}).get("wall_s"),
                "host": records.get(t.key, {}).get("host"),
                "finished": records.get(t.key, {}).get("finished"),
            }
            for t in tasks
        },
    }


def _dist_version(name: str) -> str | None:
    """An installed distribution's version, without importing it (numba takes a second)."""
    from importlib import metadata

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:  # pragma: no cover
        return None


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _copy_atomic(src: Path, dst: Path) -> None:
    atomic_write_bytes(dst, src.read_bytes())


def run(
    cards: Iterable[tuple[ExperimentCard, str]],
    out: Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    event: Event | None = None,
    base: Path | None = None,
) -> RunOutcome:
    """Run validated cards ((card, source path) pairs) to completion; see the module docstring.

    ``event(kind, info)`` is called in the main process with kind ``start`` (a task was
    submitted), ``progress`` (a running task's latest progress dict), ``done``, ``cached``,
    ``copied``, ``failed``. Raises :class:`RunnerError` before touching anything when a folder is
    incompatible or locked."""
    t_start = time.perf_counter()
    started = _now()
    cards = list(cards)
    emit = event or (lambda kind, info: None)
    # ---- folders: check everything before touching anything
    folders: dict[str, Path] = {}
    seen: dict[Path, str] = {}
    for card, _src in cards:
        if card.name in folders:
            raise RunnerError(f"two cards are named {card.name!r}: run them separately")
        folder = results_folder(card, out, base)
        if folder in seen:
            raise RunnerError(f"cards {seen[folder]!r} and {card.name!r} both write to {folder}")
        seen[folder] = card.name
        folders[card.name] = folder
    for folder in folders.values():
        _check_folder(folder)
    n_workers = max(1, int(workers) if workers else (os.cpu_count() or 1))
    threads = max(1, (os.cpu_count() or 1) // n_workers)
    locks: list[FolderLock] = []
    executor: _LocalExecutor | _DaskExecutor | None = None
    try:
        for folder in folders.values():
            folder.mkdir(parents=True, exist_ok=True)
            lock = FolderLock(folder)
            lock.acquire()
            locks.append(lock)
            _check_folder(folder)  # again, under the lock
        if scheduler:
            executor = _DaskExecutor(scheduler, None)
        else:
            executor = _LocalExecutor(n_workers, threads)
        outcome = _run_locked(cards, folders, executor, emit, started, t_start)
    except BaseException:
        if executor is not None:
            executor.close(abort=True)
            executor = None
        raise
    finally:
        if executor is not None:
            executor.close()
        for lock in locks:
            lock.release()
    return outcome


def _run_locked(
    cards: list[tuple[ExperimentCard, str]],
    folders: dict[str, Path],
    executor: _LocalExecutor | _DaskExecutor,
    emit: Event,
    started: str,
    t_start: float,
) -> RunOutcome:
    plans: dict[str, list[Task]] = {}
    nodes: dict[str, _Node] = {}
    order: list[str] = []
    outcome = RunOutcome(folders=dict(folders), rows={})
    ex_info = executor.describe()
    for card, src in cards:
        folder = folders[card.name]
        tasks = plan(card)
        plans[card.name] = tasks
        # provenance first: a folder with it is recognisably ours, even if killed right here
        atomic_write_json(
            folder / "provenance.json",
            _provenance(card, src, tasks, {}, ex_info, started, "running", 0.0),
        )
        atomic_write_text(folder / "card.yaml", _card_yaml(card, src))
        tasks_dir = folder / "tasks"
        tasks_dir.mkdir(exist_ok=True)
        for tmp in [*tasks_dir.glob(".*.tmp"), *folder.glob(".*.tmp")]:
            with contextlib.suppress(OSError):  # left by a killed run; we hold the lock
                tmp.unlink()
        for t in tasks:
            if t.key not in nodes:
                nodes[t.key] = _Node(t)
                order.append(t.key)
            nodes[t.key].cards.append((card, folder))
    outcome.labels = {k: nodes[k].task.label for k in order}

    def need_snapshot(task: Task, card: ExperimentCard) -> bool:
        return task.writes_snapshot_always or _wants_heated_snapshot(card)

    # ---- what is complete already (anywhere in this run's folders)
    for key in order:
        node = nodes[key]
        found = None
        for card, folder in node.cards:
            rec = _load_record(folder, node.task, need_snapshot(node.task, card))
            if rec is not None:
                found = (folder, rec)
                break
        if found is None:
            continue
        src_folder, rec = found
        copied = False
        for card, folder in node.cards:
            if folder == src_folder:
                continue
            if _load_record(folder, node.task, need_snapshot(node.task, card)) is None:
                snap = _snapshot_path(src_folder, key)
                if need_snapshot(node.task, card):
                    if not snap.exists():
                        break  # cannot copy what is not there: compute it
                    _copy_atomic(snap, _snapshot_path(folder, key))
                _copy_atomic(_record_path(src_folder, key), _record_path(folder, key))
                copied = True
        else:
            node.record = rec
            node.done = True
            (outcome.copied if copied else outcome.cached).append(key)
            emit("copied" if copied else "cached", {"key": key, "label": node.task.label})

    def write_summaries() -> None:
        for card, _src in cards:
            recs = {k: n.record for k, n in nodes.items() if n.done and n.record is not None}
            rows = summary_rows(card, plans[card.name], recs)
            outcome.rows[card.name] = rows
            write_summary(folders[card.name], card, rows)

    write_summaries()
    pending = [k for k in order if not nodes[k].done]
    if not pending:
        _finish(cards, folders, plans, nodes, ex_info, started, t_start, outcome)
        return outcome

    # ---- schedule: submit tasks whose parent is done; at most `capacity` in flight
    running: dict[Any, str] = {}
    priority = {"approach": 0, "compress": 1, "lattice": 2, "heat": 3}

    def blocked(key: str) -> bool:
        p = nodes[key].task.parent
        return p is not None and (p in outcome.failed or p in outcome.skipped)

    def ready() -> list[str]:
        out = []
        for k in pending:
            n = nodes[k]
            if n.done or k in running.values() or k in outcome.failed or k in outcome.skipped:
                continue
            p = n.task.parent
            if p is None or nodes[p].done:
                out.append(k)
        out.sort(key=lambda k: priority[nodes[k].task.kind])
        return out

    def payload(key: str) -> dict[str, Any]:
        node = nodes[key]
        t = node.task
        card, folder0 = node.cards[0]
        n_est = _estimated_particles(_find_sample(card, t.sample))
        pl: dict[str, Any] = {
            "key": key,
            "kind": t.kind,
            "label": t.label,
            "card": card,
            "sample": t.sample,
            "p_T_kPa": t.p_T_kPa,
            "dT_K": t.dT_K,
            "mode": t.mode,
            "threads": executor.threads_for(n_est),
            # large local tasks share the cores dynamically (see execute_task)
            "share_cores": getattr(executor, "share_cores", False) and n_est >= SMALL_SAMPLE,
        }
        if isinstance(executor, _LocalExecutor) and (
            t.kind in ("approach", "compress") or (t.kind == "heat" and t.mode == "release")
        ):
            pl["checkpoint"] = str(folder0 / "tasks" / f"{key}.partial.npz")  # same filesystem
        if t.parent is not None:
            from thermodem.snapshot import read_snapshot

            parent = nodes[t.parent]
            pfolder = next(f for _c, f in parent.cards if _snapshot_path(f, t.parent).exists())
            state, history, _obs, _par = read_snapshot(
                _snapshot_path(pfolder, t.parent), material=card.material.to_material()
            )
            pl["state"] = state
            pl["history"] = history
        return pl

    def complete(key: str, result: dict[str, Any]) -> None:
        from thermodem.snapshot import write_snapshot

        node = nodes[key]
        t = node.task
        record = {
            "thermodem": thermodem.__version__,
            "results_format": RESULTS_FORMAT,
            "key": key,
            "task": t.describe(),
            "observables": result["observables"],
            "p_T_ref_Pa": result["p_T_ref_Pa"],
            "n_particles": result["n_particles"],
            "wall_s": result["wall_s"],
            "host": result["host"],
            "finished": _now(),
            "snapshot": None,
        }
        obs = {
            k: v
            for k, v in result["observables"].items()
            if v is not None and isinstance(v, (int, float, str, list, bool))
        }
        for card, folder in node.cards:
            rec = dict(record)
            if need_snapshot(t, card):
                write_snapshot(
                    _snapshot_path(folder, key),
                    result["state"],
                    result["history"],
                    obs,
                    {"card": card.model_dump(mode="json"), "task": t.describe()},
                    contacts=result["contacts"],
                    units={"force_on_i": "N", "in_contact": "1"},
                )
                rec["snapshot"] = f"tasks/{key}.h5"
            atomic_write_json(_record_path(folder, key), rec)  # the commit marker, last
        node.record = record
        node.done = True

    while True:
        for k in [k for k in pending if blocked(k) and k not in outcome.skipped]:
            outcome.skipped.append(k)
        free = executor.capacity - len(running)
        for key in ready()[: max(0, free)]:
            try:
                pl = payload(key)
            except Exception as exc:  # noqa: BLE001 - e.g. an unreadable parent snapshot
                outcome.failed[key] = f"{type(exc).__name__}: {exc}"
                emit("failed", {"key": key, "label": nodes[key].task.label, "error": str(exc)})
                continue
            fut = executor.submit(pl)
            running[fut] = key
            emit("start", {"key": key, "label": nodes[key].task.label, "task": nodes[key].task})
        if not running:
            break
        executor.wait(list(running), timeout=0.25)
        for key, info in executor.progress():
            emit("progress", {"key": key, "label": outcome.labels.get(key, key), **info})
        for fut in [f for f in running if f.done()]:
            key = running.pop(fut)
            try:
                result = fut.result()
                complete(key, result)
            except Exception as exc:  # noqa: BLE001 - a failed task must not stop the others
                outcome.failed[key] = f"{type(exc).__name__}: {exc}"
                emit("failed", {"key": key, "label": nodes[key].task.label, "error": str(exc)})
                continue
            outcome.executed.append(key)
            write_summaries()
            emit(
                "done",
                {
                    "key": key,
                    "label": nodes[key].task.label,
                    "task": nodes[key].task,
                    "observables": result["observables"],
                    "wall_s": result["wall_s"],
                },
            )
    write_summaries()
    _finish(cards, folders, plans, nodes, ex_info, started, t_start, outcome)
    return outcome


def _finish(cards, folders, plans, nodes, ex_info, started, t_start, outcome: RunOutcome) -> None:
    outcome.wall_s = time.perf_counter() - t_start
    recs = {k: n.record for k, n in nodes.items() if n.done and n.record is not None}
    for card, src in cards:
        tasks = plans[card.name]
        complete = all(t.key in recs for t in tasks)
        atomic_write_json(
            folders[card.name] / "provenance.json",
            _provenance(
                card,
                src,
                tasks,
                recs,
                ex_info,
                started,
                "complete" if complete else "incomplete",
                outcome.wall_s,
            ),
        )
