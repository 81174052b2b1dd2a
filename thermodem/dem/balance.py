"""Which thread computes which pair blocks: a contiguous cut of the blocks, moved toward the
faster threads while a run goes on.

Every block's result is independent of the thread that computes it (contact.py: each block sums
its own particles and slots in a fixed order), so the cut changes only the time, never a bit.
The step's two parallel passes both end at a barrier, so a static even split runs at the pace
of the slowest core. On a shared host one virtual CPU at a time ran at about half speed for
seconds (session 10: 320 against 190 us of busy pair pass for four blocks each); laptops
with performance and efficiency cores are uneven by design. Each thread times its own share
with the cycle counter; every `CHECK` steps the blocks are cut again in proportion to the
measured rates, and the cut moves only if that is predicted to shorten the step by more than
5 % (`HYSTERESIS`; moving a block moves its particles' data between caches once).

The particle pass has its own cut, over units of `PUNIT` particles weighted by their particles
and slot entries, balanced the same way by its own clock. It is not tied to the pair cut: the
blocks hold equal pair counts, not equal particle counts (the first blocks hold the pairs across
the periodic boundary), and the later blocks' particles collect all the slots, so a particle
pass aligned to the blocks ran 3.6 % slower on two threads than one split by particles (session
10). Where a slow CPU moves both cuts they move together, so few particles cross cores.
"""

from __future__ import annotations

import platform

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

CHECK = 16  # steps between two looks at the cut
PUNIT = 64  # particles per unit of the particle pass's cut
SMOOTH = 0.2  # weight of the latest step in each thread's rate (exponential average)
HYSTERESIS = 0.95  # a new cut must be predicted to take less than this fraction of the current

_ARCH = platform.machine().lower()


@intrinsic
def cycles(typingctx):
    """The core's time-stamp counter (x86: rdtsc; AArch64: the virtual counter cntvct_el0),
    an int64 that only grows; 0 on other CPUs, which leaves the even cut in place."""
    sig = types.int64()

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        if _ARCH in ("x86_64", "amd64", "i386", "i686"):
            fn = cgutils.get_or_insert_function(
                builder.module, ir.FunctionType(i64, []), "llvm.readcyclecounter"
            )
            return builder.call(fn, [])
        if _ARCH in ("aarch64", "arm64"):
            asm = ir.InlineAsm(ir.FunctionType(i64, []), "mrs $0, cntvct_el0", "=r", True)
            return builder.call(asm, [])
        return ir.Constant(i64, 0)

    return sig, codegen


def unit_weights(n: int, rptr: np.ndarray) -> np.ndarray:
    """Weight of each `PUNIT`-particle unit of the particle pass: its particles plus the slot
    entries it sums (``rptr``: the slots' CSR bounds by particle)."""
    lo = np.arange(0, n, PUNIT)
    hi = np.minimum(lo + PUNIT, n)
    return ((hi - lo) + (rptr[hi] - rptr[lo])).astype(np.float64)


@njit(cache=True)
def to_particles(ucut, pcut, n):
    """The particle bounds ``pcut`` of a cut ``ucut`` over `PUNIT`-particle units."""
    for t in range(ucut.shape[0]):
        pcut[t] = min(ucut[t] * PUNIT, n)


def even_cut(nblock: int, nthread: int) -> np.ndarray:
    """Blocks of thread t: ``cut[t]..cut[t+1]-1``, as even as whole blocks allow."""
    return np.array([(t * nblock) // nthread for t in range(nthread + 1)], np.int64)


def workspace(nthread: int, nblock: int) -> tuple:
    """The arrays `rebalance` works in (allocated once per run, not in the step loop): a trial
    cut, the blocks' cumulative weights and the DP's tables."""
    return (
        np.zeros(nthread + 1, np.int64),
        np.zeros(nblock + 1),
        np.zeros((nthread + 1, nblock + 1)),
        np.zeros((nthread + 1, nblock + 1), np.int64),
    )


@njit(cache=True)
def best_cut(weight, rate, cut):
    """The contiguous cut of the blocks (``weight`` each) over the threads (``rate`` weight per
    cycle each) with the smallest slowest-thread time, into ``cut``; returns that time."""
    nb = weight.shape[0]
    nt = rate.shape[0]
    cum = np.zeros(nb + 1)
    t_best = np.zeros((nt + 1, nb + 1))
    arg = np.zeros((nt + 1, nb + 1), np.int64)
    return _best_cut(weight, rate, cut, cum, t_best, arg)


@njit(cache=True)
def _best_cut(weight, rate, cut, cum, t_best, arg):
    """`best_cut` in given work arrays (`workspace`)."""
    nb = weight.shape[0]
    nt = rate.shape[0]
    cum[0] = 0.0
    for b in range(nb):
        cum[b + 1] = cum[b] + weight[b]
    # t_best[t, b]: the least slowest time of threads 0..t-1 given blocks 0..b-1
    t_best[:, :] = np.inf
    arg[:, :] = 0
    t_best[0, 0] = 0.0
    for t in range(1, nt + 1):
        for b in range(nb + 1):
            for a in range(b + 1):
                tt = max(t_best[t - 1, a], (cum[b] - cum[a]) / rate[t - 1])
                if tt < t_best[t, b]:
                    t_best[t, b] = tt
                    arg[t, b] = a
    cut[nt] = nb
    for t in range(nt, 0, -1):
        cut[t - 1] = arg[t, cut[t]]
    return t_best[nt, nb]


@njit(cache=True, inline="always")
def _share(weight, cut, t):
    """The weight of thread t's units under ``cut``."""
    w = 0.0
    for b in range(cut[t], cut[t + 1]):
        w += weight[b]
    return w


@njit(cache=True)
def predicted(weight, rate, cut):
    """The slowest thread's time under ``cut`` at the given rates."""
    worst = 0.0
    for t in range(rate.shape[0]):
        worst = max(worst, _share(weight, cut, t) / rate[t])
    return worst


@njit(cache=True)
def rebalance(tick, cut, clk, weight, rate, work):
    """After a step: fold each thread's measured cycles in one pass (``clk[t]``) into its rate,
    and every `CHECK` steps (``tick[0]`` counts them across calls) move ``cut`` (over the units
    of ``weight``) if a better one is predicted.
    ``rate`` starts at 0 (no measurement yet); a thread with no blocks keeps its rate (the
    others' mean until it has one). ``work``: the arrays of `workspace`. Returns whether the
    cut moved."""
    nt = rate.shape[0]
    for t in range(nt):
        c = clk[t]
        w = _share(weight, cut, t)
        if c <= 0 or w <= 0.0:
            continue
        r = w / c
        rate[t] = r if rate[t] <= 0.0 else (1.0 - SMOOTH) * rate[t] + SMOOTH * r
    tick[0] += 1
    if tick[0] % CHECK != 0 or nt < 2:
        return False
    known = 0.0
    count = 0
    for t in range(nt):
        if rate[t] > 0.0:
            known += rate[t]
            count += 1
    if count == 0:  # no clock on this CPU: keep the even cut
        return False
    for t in range(nt):  # a thread without blocks yet: assume the mean rate
        if rate[t] <= 0.0:
            rate[t] = known / count
    trial, cum, t_best, arg = work
    now = predicted(weight, rate, cut)
    if not _best_cut(weight, rate, trial, cum, t_best, arg) < HYSTERESIS * now:
        return False  # (written so that a non-finite prediction keeps the cut too)
    for t in range(nt + 1):
        cut[t] = trial[t]
    return True
