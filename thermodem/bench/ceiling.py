"""What the host gives this workload on more threads when nothing is shared: its parallel ceiling.

Every thread evaluates the *whole* pair pass of the same state into its own private force,
tangential-force and per-pair arrays, ``reps`` times, with no barrier between passes; the
positions, velocities and the list are only read, so after the first pass no cache line moves
between cores. The threads thus run the engine's own instruction mix on its own data footprint
with none of the costs a split of the work adds (the boundary's cache lines, barriers,
imbalance). Each thread times its own passes; thread t taking T_t for the passes one thread alone
does in T_1, the ceiling sum_t T_1 / T_t is what any split of this work into ``nt`` threads could
reach in that sitting, balanced to the threads' speeds as `thermodem.dem.balance` does. On a
dedicated machine it is ~nt; on a shared host it drops when another tenant uses the core's other
hardware thread, or the package lowers its clock with more cores busy.

``dt = 0``: the tangential forces are only rotated, never incremented, so every pass does the
same work (the same contacts stick or slip on every pass and every thread). A benchmark tool
(`thermodem bench`), never part of a simulation.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit, prange

from thermodem.dem.balance import cycles
from thermodem.dem.contact import pair_block


@njit(cache=True, parallel=True)
def _private_passes(
    nt, reps, hi, x, v, omega, r, box, edot, pi, pj, jt, ft, acc, pf, pkn, sp, mod, mu,
    mass, clk,
):  # fmt: skip
    for t in prange(nt):
        c0 = cycles()
        for _ in range(reps):
            pair_block(
                np.uint64(0), hi, x, v, omega, r, box, edot, pi, pj, jt, ft[t], acc[t], pf[t],
                pkn[t], sp, mod, mu, 0.0, 0.0, 0.0, mass, False,
            )  # fmt: skip
        clk[t] = cycles() - c0


class Ceiling:
    """The pair pass of ``engine`` (a `thermodem.dem.engine.Engine`) repeated on private copies,
    on 1 and on ``nt`` threads at once."""

    def __init__(self, engine, nt: int) -> None:
        s = engine.state
        self.nt = nt
        pi, pj, jt, bk = engine._unsigned()
        k = pi.shape[0]
        self._shared = (
            bk[-1], s.x.reshape(-1), s.v.reshape(-1), s.omega.reshape(-1), s.radius, s.box,
            engine.edot, pi, pj, jt,
        )  # fmt: skip
        self._private = (
            np.tile(engine.ft.reshape(-1), (nt, 1)),
            np.zeros((nt, engine.acc.size)),
            np.zeros((nt, 3 * k)),
            np.zeros((nt, k)),
        )
        self._law = (engine.sp, engine.mod, engine._mu_kernel, engine.mass)
        self.run(1, 1)  # compile (or load from the cache) before anything is timed

    def run(self, threads: int, reps: int) -> np.ndarray:
        """Time [s] each of ``threads`` threads took for ``reps`` passes, all running at once
        (from the cycle counter; without one, every thread gets the wall time)."""
        import numba

        if not 1 <= threads <= self.nt:
            raise ValueError(f"threads = {threads}: the probe holds copies for 1..{self.nt}")
        old = numba.get_num_threads()
        numba.set_num_threads(threads)
        clk = np.zeros(threads, np.int64)
        try:
            t0 = time.perf_counter()
            _private_passes(threads, reps, *self._shared, *self._private, *self._law, clk)
            wall = time.perf_counter() - t0
        finally:
            numba.set_num_threads(old)
        if clk.max() <= 0:
            return np.full(threads, wall)
        return clk / clk.max() * wall  # the slowest thread ends the region

    def ratio(self, reps: int = 100, pairs: int = 3) -> float:
        """The ceiling: the work per second of ``nt`` threads, each at its own pace, over that of
        one thread (sum over the threads of T_1 / T_t), the median of ``pairs`` back-to-back
        timings. With the threads at equal pace it is nt T_1 / T_nt; where one CPU is slower,
        it counts what a split balanced to the threads' speeds (`thermodem.dem.balance`) could
        reach."""
        vals = []
        for _ in range(pairs):
            t1 = self.run(1, reps)[0]
            tn = self.run(self.nt, reps)
            vals.append(float(np.sum(t1 / tn)))
        return float(np.median(vals))
