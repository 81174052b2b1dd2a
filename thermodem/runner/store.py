"""The results store: one folder per card, its layout, its lock, and how files get into it.

Results folder layout::

    card.yaml            the card as run (every default filled in)
    provenance.json      versions, host, seeds, numerics, wall times, date
    summary.json/.csv    every measured quantity, one row per (sample, stage)
    tasks/<key>.h5       H5MD snapshot of each compression stage (and heated states)
    tasks/<key>.json     the task's record: description + observables
    index.csv            which tasks/<key> file is which task, and its status (runner.index)

A task is *done* when ``tasks/<key>.json`` exists (:func:`_load_record`; the record is written
after the snapshot, so it is the commit marker). Only the main process writes, every file through
a temporary file + ``os.replace`` (:func:`atomic_write_json`, :func:`_copy_atomic`), so a run killed
at any point leaves old or whole files. :func:`results_folder` maps a card to its folder (never
outside its root), :func:`_check_folder` refuses a folder that is not a compatible results folder,
:class:`FolderLock` is the ``fcntl.flock`` on ``.lock`` that keeps two runs out of one folder, and
:func:`_provenance` says which code, host and executor made the results.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import os
import platform
import socket
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import thermodem
from thermodem._atomic import DiskFullError, atomic_write_bytes, is_disk_full
from thermodem.runner.errors import RunnerError
from thermodem.runner.graph import Task, version_tag

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard

RESULTS_FORMAT = 1  # layout version of a results folder (provenance.json, records, summaries)
LOCK_NAME = ".lock"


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


_FILES = ("provenance.json", "card.yaml", "summary.json", "summary.csv")


def _check_folder(folder: Path) -> None:
    """Refuse (RunnerError, nothing touched) a folder that is not a compatible results folder,
    or one that cannot be created or written."""
    if not folder.exists():
        _check_creatable(folder)
        return
    if not folder.is_dir():
        raise RunnerError(f"{folder} exists and is not a directory")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise RunnerError(f"{folder} is not writable: choose another --out or output.directory")
    _check_entry(folder / LOCK_NAME, file=True, role="the run's lock")
    prov = folder / "provenance.json"
    entries = [p.name for p in folder.iterdir() if p.name != LOCK_NAME]
    if not prov.exists():
        if entries:
            raise RunnerError(
                f"{folder} is not empty and has no provenance.json: not a thermodem results "
                "folder; choose another --out or output.directory"
            )
        return
    for name in _FILES:
        _check_entry(folder / name, file=True, role=f"the run's {name}")
    _check_entry(folder / "tasks", file=False, role="the folder of the task results")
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


def _check_entry(path: Path, file: bool, role: str) -> None:
    """An existing entry of a results folder must be a file (or a directory) as the run uses it."""
    if not path.exists() and not path.is_symlink():
        return
    if file and not path.is_file():
        raise RunnerError(f"{path} is not a file but must be ({role}): remove or rename it")
    if not file and not path.is_dir():
        raise RunnerError(f"{path} is not a directory but must be ({role}): remove or rename it")


def _check_creatable(folder: Path) -> None:
    """The nearest existing ancestor of a folder to be made must be a writable directory."""
    anc = folder.parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise RunnerError(f"cannot create {folder}: {anc} exists and is not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise RunnerError(f"cannot create {folder}: {anc} is not writable")


def _make_folder(folder: Path) -> None:
    """``mkdir -p`` the results folder; an OS refusal is a RunnerError, a full disk re-raised."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        if is_disk_full(exc):
            raise DiskFullError(exc.errno, exc.strerror, str(folder)) from exc
        raise RunnerError(
            f"cannot create the results folder {folder}: {exc.strerror or exc}"
        ) from None


class FolderLock:
    """An exclusive ``fcntl.flock`` on ``<folder>/.lock``; released when the process ends."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.path = folder / LOCK_NAME
        self.fd: int | None = None

    def acquire(self) -> None:
        import fcntl

        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise RunnerError(
                f"cannot open the lock file {self.path} ({exc.strerror or exc}): it must be a "
                "writable file"
            ) from None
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
        with contextlib.suppress(OSError):  # who holds it: information only (a full disk)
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


def _load_record(
    folder: Path, task: Task, need_snapshot: bool, verify: bool = False
) -> tuple[dict[str, Any] | None, str | None]:
    """(the task's record, None) if the task is complete in ``folder`` (record + snapshot if
    needed; ``verify``: the snapshot also reads back), else (None, why not when a record exists
    but its snapshot is missing or unreadable: worth a warning)."""
    rec_p = _record_path(folder, task.key)
    if not rec_p.exists():
        return None, None
    try:
        rec = _read_json(rec_p)
    except (OSError, ValueError):
        return None, None  # unreadable (cannot happen with atomic writes): recompute
    if rec.get("key") != task.key or version_tag(str(rec.get("thermodem", ""))) != version_tag():
        return None, None
    if need_snapshot:
        snap = _snapshot_path(folder, task.key)
        expected = rec.get("snapshot_file_sha256") if verify else None
        problem = (
            _snapshot_problem(snap, expected) if verify else (None if snap.exists() else "missing")
        )
        if problem is not None:
            return None, f"snapshot {snap} of {task.label} is {problem}: computing it again"
    return rec, None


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
    previous: list[dict[str, Any]] | None = None,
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
        "previous_runs": previous or [],
    }


MAX_PREVIOUS_RUNS = 50  # the run history a provenance.json keeps (newest last)
_RUN_FIELDS = ("started", "finished", "status", "run_wall_s", "thermodem_version", "host",
               "executor")  # fmt: skip


def previous_runs(path: Path) -> list[dict[str, Any]]:
    """The runs before this one, from the ``provenance.json`` at ``path`` (its own run last):
    each run's start, end, status, wall time, version, host and executor. A resume rewrites the
    file; the history keeps what the computing runs were (empty for a new or unreadable file;
    a run killed while "running" is kept with that status)."""
    try:
        old = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    if not isinstance(old, dict) or "started" not in old:
        return []
    runs = [r for r in old.get("previous_runs", []) if isinstance(r, dict)]
    runs.append({k: old.get(k) for k in _RUN_FIELDS})
    return runs[-MAX_PREVIOUS_RUNS:]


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


# ---- a task's result: its record and snapshot
def _record(task: Task, result: dict[str, Any]) -> dict[str, Any]:
    """The record of a computed task (``tasks/<key>.json``, without its snapshot entry); a
    segment's also holds ``volume_T_m3``, the volume of the p_T state its path starts from."""
    rec = {
        "thermodem": thermodem.__version__,
        "results_format": RESULTS_FORMAT,
        "key": task.key,
        "task": task.describe(),
        "observables": result["observables"],
        "p_T_ref_Pa": result["p_T_ref_Pa"],
        "n_particles": result["n_particles"],
        "wall_s": result["wall_s"],
        "host": result["host"],
        "finished": _now(),
        "snapshot": None,
    }
    if "volume_T_m3" in result:
        rec["volume_T_m3"] = result["volume_T_m3"]
    return rec


def _write_result(
    folder: Path,
    card: ExperimentCard,
    task: Task,
    record: dict[str, Any],
    result: dict[str, Any],
    particles: dict[str, Any] | None,
) -> None:
    """The task's snapshot (if kept: ``particles``, its per-particle arrays, given; only when the
    disk has room for it) and then its record, the commit marker, into ``folder``."""
    from thermodem.snapshot import write_snapshot

    rec = dict(record)
    if particles is not None:
        path = _snapshot_path(folder, task.key)
        series = result.get("series")  # the stage's history (None: a stage without dynamics)
        size = SNAPSHOT_BASE_BYTES + _arrays_bytes(
            result["state"], result["history"], result["contacts"], particles, series,
            getattr(series, "values", None),
        )  # fmt: skip
        _ensure_room(path, size + RECORD_BYTES)
        obs = {
            k: v
            for k, v in result["observables"].items()
            if v is not None and isinstance(v, (int, float, str, list, bool))
        }
        write_snapshot(
            path,
            result["state"],
            result["history"],
            obs,
            {"card": card.model_dump(mode="json"), "task": task.describe()},
            contacts=result["contacts"],
            units={"force_on_i": "N", "in_contact": "1"},
            particles=particles,
            series=series,
        )
        rec["snapshot"] = f"tasks/{task.key}.h5"
        rec["snapshot_file_sha256"] = _file_sha256(path)
    atomic_write_json(_record_path(folder, task.key), rec)  # the commit marker, last


# ---- snapshots as inputs, and room for what is still to be written
SNAPSHOT_BASE_BYTES = 128 * 1024  # an HDF5 snapshot's metadata, card and observables
SNAPSHOT_BYTES_PER_PARTICLE = 800  # state and per-particle arrays + about three contacts each
RECORD_BYTES = 4096  # tasks/<key>.json
ROW_BYTES = 5 * 1024  # one summary row in summary.json + summary.csv, old and new side by side


def _file_sha256(path: Path) -> str:
    """The SHA-256 of a file's bytes (hex)."""
    with open(path, "rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def _snapshot_problem(path: Path, file_sha256: str | None = None) -> str | None:
    """Why the snapshot at ``path`` cannot be a task's input (missing, unreadable), or None.

    ``file_sha256``, the hash of the file's bytes recorded when it was written: a file that still
    has exactly those bytes is the file that was written then, and is not read again: hashing a
    1 MB snapshot took 2 ms where checking its ~200 HDF5 objects took 54 ms and reading it back
    100 ms (N = 1000, both cores busy; 2000 snapshots in a cycle study). Any other file (or a
    record written before this hash) is read back in full, checksum included."""
    from thermodem.snapshot import SnapshotError, read_snapshot

    if not path.exists():
        return "missing"
    if file_sha256 is not None:
        with contextlib.suppress(OSError):
            if _file_sha256(path) == file_sha256:
                return None
    try:
        read_snapshot(path)
    except (SnapshotError, OSError) as exc:
        return f"unreadable ({exc})"
    return None


def _snapshot_bytes(n_particles: int) -> int:
    """About how large a snapshot of ``n_particles`` spheres is on disk (an overestimate)."""
    return SNAPSHOT_BASE_BYTES + SNAPSHOT_BYTES_PER_PARTICLE * int(n_particles)


def _arrays_bytes(*objs: Any) -> int:
    """The bytes of the numpy arrays in ``objs`` (dicts, dataclass-like objects, arrays)."""
    import numpy as np

    total = 0
    for obj in objs:
        values = obj.values() if isinstance(obj, dict) else getattr(obj, "__dict__", {}).values()
        if isinstance(obj, np.ndarray):
            values = [obj]
        total += sum(v.nbytes for v in values if isinstance(v, np.ndarray))
    return total


def _free_bytes(folder: Path) -> int | None:
    """Bytes free for an unprivileged writer on the file system of ``folder`` (None: unknown)."""
    try:
        st = os.statvfs(folder)
    except (OSError, AttributeError):
        return None
    return int(st.f_bavail) * int(st.f_frsize)


def _ensure_room(path: Path, need: int) -> None:
    """DiskFullError before writing ``need`` bytes to ``path`` when the disk has less free: HDF5
    is not asked to write into a full disk (it leaves h5py in a state that can crash the run)."""
    free = _free_bytes(path.parent)
    if free is not None and free < need:
        import errno

        raise DiskFullError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))


def _mib(n: float) -> str:
    return f"{n / 2**20:.1f} MiB"
