"""Task execution inside a worker: one task's payload in, its new state and observables out.

:func:`execute_task` is the one top-level (picklable) function that the local process pool and
Dask workers call. It runs the task's protocol stage (approach, compression stage, lattice stage,
heating or a segment of a temperature path) on the parent's (state, contact history) carried by
the payload, builds the contact table written into the snapshot (:func:`_contact_table`) and, for
heating, the reference p_T measured the way the heated state is measured
(:func:`_reference_pressure`); a path's first segment measures that reference and the volume of
the p_T state, and every later segment receives both from its parent's record (:func:`_segment`),
so the whole path is referred to the one p_T state. It hands on the
stage's history (:func:`_series`: what ``protocol.history`` recorded, as the snapshot's
``TimeSeries``). It writes nothing but an optional stage checkpoint: the main process writes
every result.

The worker-process context lives here too: the progress queue, the pool's shared count of running
tasks and the core count set by the pool initializer (``executors._worker_init``),
:class:`_Throttled`, which forwards a stage's progress to the main process at most every
``PROGRESS_INTERVAL_S``, and the notice that a task starts by loading or compiling the Numba
kernels (:func:`kernel_state`).
"""

from __future__ import annotations

import contextlib
import os
import socket
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard, SampleCard

_WORKER_QUEUE: Any = None  # progress queue of a local pool worker (set by set_worker_context)
PROGRESS_INTERVAL_S = 0.5


_WORKER_RUNNING: Any = None  # shared count of the pool's running tasks (set by set_worker_context)
_WORKER_CORES = 1


def set_worker_context(progress_queue: Any, running: Any, cores: int) -> None:
    """A local pool worker's progress queue, shared running-task count and core count."""
    global _WORKER_QUEUE, _WORKER_RUNNING, _WORKER_CORES
    _WORKER_QUEUE = progress_queue
    _WORKER_RUNNING = running
    _WORKER_CORES = max(1, int(cores))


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


def kernel_state() -> str | None:
    """None once this process has run the engine's step kernel; before: 'loading' (it is in the
    Numba cache) or 'compiling' (a cold cache: no index of it in ``numba.config.CACHE_DIR``,
    which thermodem.dem keys by the source)."""
    import sys

    from thermodem.dem import integrate  # (imports numba; thermodem.dem sets its cache directory)

    if integrate.run_steps.signatures:
        return None
    cache_dir = sys.modules["numba"].config.CACHE_DIR
    cache = Path(cache_dir) if cache_dir else None
    warm = cache is not None and any(cache.rglob("integrate.run_steps-*.nbi"))
    return "loading" if warm else "compiling"


def _kernel_notice(sink: Any, key: str) -> None:
    """Tell the main process that this task starts by loading or compiling the kernels."""
    with contextlib.suppress(Exception):  # a notice must never break a task
        state = kernel_state()
        if state is not None:
            sink.put((key, {"kernels": state}))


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


def _series(res: Any) -> Any:
    """The stage's recorded history as a snapshot TimeSeries (None: a stage without dynamics)."""
    hist = res.extra.get("stage_history")
    if hist is None:
        return None
    from thermodem.protocol.history import QUANTITIES
    from thermodem.snapshot.series import TimeSeries

    values = hist.series()
    step, time = values.pop("step"), values.pop("time")
    return TimeSeries(step, time, values, {k: QUANTITIES[k] for k in values}, hist.attrs())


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
    if sink is not None:
        _kernel_notice(sink, payload["key"])
    card = payload["card"]
    sample = _find_sample(card, payload["sample"])
    kind = payload["kind"]
    p_ref = volume_T = None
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
    elif kind == "segment":
        res, p_ref, volume_T = _segment(payload, card, sample, progress, ckpt)
        mu_end = card.release.mu
    else:  # pragma: no cover - plan() makes only these kinds
        raise ValueError(f"unknown task kind {kind!r}")
    history, contacts = _contact_table(res.state, res.history, mu_end, card)
    if ckpt is not None:
        ckpt.clear()  # the result supersedes it (a loss before the snapshot only costs time)
    out = {
        "key": payload["key"],
        "observables": dict(res.observables),
        "state": res.state,
        "history": history,
        "contacts": contacts,
        "series": _series(res),
        "p_T_ref_Pa": p_ref,
        "n_particles": int(res.state.n),
        "wall_s": time.perf_counter() - t0,
        "host": socket.gethostname(),
        "pid": os.getpid(),
    }
    if volume_T is not None:
        out["volume_T_m3"] = volume_T
    return out


def _segment(
    payload: dict[str, Any], card: ExperimentCard, sample: SampleCard, progress: Any, ckpt: Any
) -> tuple[Any, float, float]:
    """Run one segment of a temperature path: (StageResult, p_T [Pa], V_T [m^3]). The reference
    (p_T, V_T) is the p_T state's: measured here for the first segment (its parent is that
    state), carried from the parent's record for every later one (``payload["reference"]``)."""
    from thermodem.protocol.path import segment

    state, history = payload["state"], payload["history"]
    ref = payload.get("reference")
    if ref is None:
        p_ref = _reference_pressure(state, history, card, sample.mu_compression)
        volume_T = float(state.volume)
    else:
        p_ref, volume_T = float(ref[0]), float(ref[1])
    path = next(p for p in card.paths if p.name == payload["path"])
    res = segment(
        state,
        history,
        T_start_K=payload["T_start_K"],
        T_end_K=payload["T_end_K"],
        path=path,
        card=card,
        p_T_measured=p_ref,
        volume_T=volume_T,
        mu=card.release.mu,
        lattice=sample.packing.kind in ("fcc", "sc"),
        progress=progress,
        stage=payload["label"],
        checkpoint=ckpt,
    )
    return res, p_ref, volume_T
