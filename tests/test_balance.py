"""The threads' cut of the pair blocks (`thermodem.dem.balance`): it follows the measured
speeds, holds still for small differences, and never changes a result."""

from __future__ import annotations

import numpy as np
import pytest

from thermodem.dem import balance
from thermodem.dem.engine import Damping, Engine


def _state(nt: int, nb: int = 8):
    return np.zeros(nt), np.zeros(1, np.int64), balance.workspace(nt, nb)


@pytest.mark.parametrize(
    ("rate", "expect", "time"),
    [
        ((1.0, 1.0), [0, 4, 8], 4.0),
        ((1.0, 3.0), [0, 2, 8], 2.0),  # the faster thread takes three times the blocks
        ((2.0, 1.0, 1.0), [0, 4, 6, 8], 2.0),
        ((1.0, 1.0, 1.0, 1.0), [0, 2, 4, 6, 8], 2.0),
    ],
)
def test_best_cut_shares_the_blocks_by_speed(rate, expect, time):
    cut = np.zeros(len(rate) + 1, np.int64)
    t = balance.best_cut(np.ones(8), np.array(rate), cut)
    assert list(cut) == expect
    assert t == pytest.approx(time, rel=1e-12)
    assert balance.predicted(np.ones(8), np.array(rate), cut) == pytest.approx(time, rel=1e-12)


def test_best_cut_weighs_uneven_blocks():
    """Blocks of weights 5, 1, 1, 1 on two equal threads: the heavy block alone (5 against 3)."""
    cut = np.zeros(3, np.int64)
    assert balance.best_cut(np.array([5.0, 1.0, 1.0, 1.0]), np.ones(2), cut) == 5.0
    assert list(cut) == [0, 1, 4]


def test_rebalance_moves_toward_the_faster_thread_every_check():
    """Thread 1 three times as fast: after `CHECK` steps the cut gives it 6 of the 8 blocks."""
    rate, tick, work = _state(2)
    cut = balance.even_cut(8, 2)
    w = np.ones(8)
    clk = np.array([3000, 1000], np.int64)  # 4 blocks each: 3000 and 1000 cycles
    moved = [balance.rebalance(tick, cut, clk, w, rate, work) for _ in range(balance.CHECK)]
    assert not any(moved[:-1]) and moved[-1]
    assert list(cut) == [0, 2, 8]
    assert rate[1] / rate[0] == pytest.approx(3.0, rel=1e-12)


def test_rebalance_holds_the_cut_for_a_small_difference():
    """20 % faster thread 1: moving a block (1/8 of the work) would not shorten the step."""
    rate, tick, work = _state(2)
    cut = balance.even_cut(8, 2)
    clk = np.array([1200, 1000], np.int64)
    for _ in range(4 * balance.CHECK):
        assert not balance.rebalance(tick, cut, clk, np.ones(8), rate, work)
    assert list(cut) == [0, 4, 8]


def test_rebalance_without_a_clock_keeps_the_even_cut():
    rate, tick, work = _state(2)
    cut = balance.even_cut(8, 2)
    zero = np.zeros(2, np.int64)
    for _ in range(2 * balance.CHECK):
        assert not balance.rebalance(tick, cut, zero, np.ones(8), rate, work)
    assert list(cut) == [0, 4, 8] and not rate.any()


def test_particle_units_weigh_particles_and_slots():
    rptr = np.array([0, 2, 2, 5] + [5] * 67 + [9], np.int64)  # 71 particles, 9 slot entries
    w = balance.unit_weights(71, rptr)
    assert list(w) == [64.0 + 5.0, 7.0 + 4.0]
    pcut = np.zeros(3, np.int64)
    balance.to_particles(np.array([0, 1, 2]), pcut, 71)
    assert list(pcut) == [0, 64, 71]


def test_the_clock_counts_up():
    from numba import njit

    @njit
    def two():
        a = balance.cycles()
        s = 0.0
        for k in range(100000):
            s += k**0.5
        return a, balance.cycles(), s

    a, b, _ = two()
    if balance._ARCH not in ("x86_64", "amd64", "aarch64", "arm64"):
        pytest.skip("no cycle counter on this CPU: the cut stays even")
    assert b > a > 0


def test_any_cut_gives_the_same_bits(dense_frictional, monkeypatch):
    """A run on 2 threads whose cuts (pair blocks, particle units) are forced to uneven splits
    between its segments (and moved by the balancer within them) ends bit for bit where the
    1-thread run ends."""
    import numba

    from thermodem.dem import neighbors

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 threads")
    monkeypatch.setattr(neighbors, "BLOCK_PAIRS", 32)
    _, stages = dense_frictional
    res = stages[-1][1]
    out = []
    for threads, cuts in ((1, [None]), (2, [[0, 1, 16], [0, 15, 16], [0, 8, 16], [0, 0, 16]])):
        st = res.state.copy()
        st.v[:] = np.random.default_rng(7).normal(scale=1e-6, size=st.v.shape)
        eng = Engine(st, res.history, mu=0.35, damping=Damping("local", 0.1), threads=threads)
        assert eng.nblock == 16
        nu = eng._ucut[-1]
        for q, c in enumerate(cuts * (4 // len(cuts))):
            if c is not None:
                eng._cut[:] = c
                eng._ucut[:] = [0, (nu * (q + 1)) // 5, nu]  # 1/5 .. 4/5 of the particles
                balance.to_particles(eng._ucut, eng._pcut, st.n)
            eng.run(1000)
        out.append((st.x.copy(), st.v.copy(), st.omega.copy(), eng.ft.copy(), eng.measure()["p"]))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for a, b in zip(out[0], out[1], strict=True):
        assert np.array_equal(a, b)
