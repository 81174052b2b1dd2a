"""Verlet half neighbour list in CSR form, built with linked cells, and its rebuild criterion.

Allocate and update are separate (jax-md): ``build_half_list`` returns a flat CSR list (freud
style) of pairs i < j whose surfaces are within ``skin``; ``block_layout`` cuts it into blocks
of rows for the deterministic parallel force pass (see contact.py), and ``closed_first`` orders
each block's pairs for it (contacts first);
``transfer_history`` carries the tangential contact history from the old list to the new one.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from thermodem.dem.cell import minimum_image


@njit(cache=True)
def _cell_grid(box: np.ndarray, cutoff: float) -> np.ndarray:
    nc = np.empty(3, np.int64)
    for a in range(3):
        nc[a] = max(1, int(np.floor(box[a] / cutoff)))
    return nc


@njit(cache=True)
def _pair_within(x, r, box, i, j, skin):
    d2 = 0.0
    for a in range(3):
        d = minimum_image(x[j, a] - x[i, a], box[a])
        d2 += d * d
    lim = r[i] + r[j] + skin
    return d2 < lim * lim


@njit(cache=True)
def build_half_list(x: np.ndarray, r: np.ndarray, box: np.ndarray, skin: float):
    """Pairs (i < j) with surface gap below ``skin``: returns (ptr[N+1], pair_i[K], pair_j[K]).

    Linked cells (cell side >= largest pair cutoff) when every axis has >= 3 cells, all pairs
    otherwise; O(N) per build. Rows are sorted by j, so history look-ups can bisect."""
    n = x.shape[0]
    cutoff = 2.0 * r.max() + skin
    nc = _cell_grid(box, cutoff)
    counts = np.zeros(n, np.int64)
    use_cells = nc[0] >= 3 and nc[1] >= 3 and nc[2] >= 3
    if use_cells:
        ncell = nc[0] * nc[1] * nc[2]
        cid = np.empty(n, np.int64)
        cx = np.empty((n, 3), np.int64)
        for i in range(n):
            for a in range(3):
                c = int(np.floor(x[i, a] / box[a] * nc[a]))
                if c >= nc[a]:
                    c = nc[a] - 1
                c = max(c, 0)
                cx[i, a] = c
            cid[i] = (cx[i, 0] * nc[1] + cx[i, 1]) * nc[2] + cx[i, 2]
        # counting sort of particles by cell
        start = np.zeros(ncell + 1, np.int64)
        for i in range(n):
            start[cid[i] + 1] += 1
        for c in range(ncell):
            start[c + 1] += start[c]
        fill = start[:-1].copy()
        order = np.empty(n, np.int64)
        for i in range(n):
            order[fill[cid[i]]] = i
            fill[cid[i]] += 1
        for sweep in range(2):  # 0: count, 1: fill
            if sweep == 1:
                ptr = np.zeros(n + 1, np.int64)
                for i in range(n):
                    ptr[i + 1] = ptr[i] + counts[i]
                pj = np.empty(ptr[n], np.int64)
                pos = ptr[:-1].copy()
            for i in range(n):
                for dx in range(-1, 2):
                    gx = (cx[i, 0] + dx) % nc[0]
                    for dy in range(-1, 2):
                        gy = (cx[i, 1] + dy) % nc[1]
                        for dz in range(-1, 2):
                            gz = (cx[i, 2] + dz) % nc[2]
                            c = (gx * nc[1] + gy) * nc[2] + gz
                            for s in range(start[c], start[c + 1]):
                                j = order[s]
                                if j > i and _pair_within(x, r, box, i, j, skin):
                                    if sweep == 0:
                                        counts[i] += 1
                                    else:
                                        pj[pos[i]] = j
                                        pos[i] += 1
    else:
        for sweep in range(2):
            if sweep == 1:
                ptr = np.zeros(n + 1, np.int64)
                for i in range(n):
                    ptr[i + 1] = ptr[i] + counts[i]
                pj = np.empty(ptr[n], np.int64)
                pos = ptr[:-1].copy()
            for i in range(n):
                for j in range(i + 1, n):
                    if _pair_within(x, r, box, i, j, skin):
                        if sweep == 0:
                            counts[i] += 1
                        else:
                            pj[pos[i]] = j
                            pos[i] += 1
    pi = np.empty(ptr[n], np.int64)
    for i in range(n):
        _sort_row(pj, ptr[i], ptr[i + 1])
        pi[ptr[i] : ptr[i + 1]] = i
    return ptr, pi, pj


@njit(cache=True)
def _sort_row(a: np.ndarray, lo: int, hi: int) -> None:
    """Insertion sort of a[lo:hi] in place: rows hold ~10 neighbours, and np.sort's quicksort
    costs seconds of cold JIT (measured: build_half_list compiles in 3.7 s instead of 7.3 s)."""
    for k in range(lo + 1, hi):
        v = a[k]
        m = k - 1
        while m >= lo and a[m] > v:
            a[m + 1] = a[m]
            m -= 1
        a[m + 1] = v


BLOCK_PAIRS = 2048  # pairs per block at least; the count of blocks is a power of two <= 16


def block_count(npairs: int) -> int:
    """Number of pair blocks for a list of ``npairs``: a function of the list only (never of the
    thread count, so sums are the same on any number of threads); a power of two, so 2, 4, 8 and
    16 threads share the blocks evenly."""
    nb = 1
    while nb < 16 and npairs >= 2 * nb * BLOCK_PAIRS:
        nb *= 2
    return nb


@njit(cache=True)
def block_layout(n: int, ptr: np.ndarray, pj: np.ndarray, nblock: int):
    """Cut the CSR half list into ``nblock`` blocks of whole rows with about equal pair counts.

    Rows are those of the force accumulator: particles 0..N-1, then slot s at row N + s.
    Returns (bp[nb+1] particle bounds, bk[nb+1] pair bounds, bs[nb+1] slot bounds, jrow[K] the
    row pair k adds its j force to (j itself, or N + its slot when a later block owns j),
    rptr[N+1], rrow and rpart: CSR by particle, the slot rows each particle collects after the
    pass, in block order, and the particle of each entry)."""
    npair = pj.shape[0]
    bp = np.empty(nblock + 1, np.int64)
    bp[0] = 0
    p = 0
    for b in range(1, nblock):
        goal = (b * npair) // nblock
        while p < n and ptr[p] < goal:
            p += 1
        bp[b] = p
    bp[nblock] = n
    bk = np.empty(nblock + 1, np.int64)
    for b in range(nblock + 1):
        bk[b] = ptr[bp[b]]
    jrow = pj.copy()  # in-block j: its own row
    mark = np.full(n, -1, np.int64)
    slot_of = np.full(n, -1, np.int64)
    slot_particle = np.empty(npair, np.int64)
    bs = np.zeros(nblock + 1, np.int64)
    ns = 0
    for b in range(nblock):
        for k in range(bk[b], bk[b + 1]):
            j = pj[k]
            if j < bp[b + 1]:
                continue
            if mark[j] != b:
                mark[j] = b
                slot_of[j] = ns
                slot_particle[ns] = j
                ns += 1
            jrow[k] = n + slot_of[j]
        bs[b + 1] = ns
    rptr = np.zeros(n + 1, np.int64)
    for s in range(ns):
        rptr[slot_particle[s] + 1] += 1
    for q in range(n):
        rptr[q + 1] += rptr[q]
    rrow = np.empty(ns, np.int64)
    rpart = np.empty(ns, np.int64)
    pos = rptr[:-1].copy()
    for s in range(ns):  # ascending slots = ascending blocks
        q = slot_particle[s]
        rrow[pos[q]] = n + s
        rpart[pos[q]] = q
        pos[q] += 1
    return bp, bk, bs, jrow, rptr, rrow, rpart


@njit(cache=True)
def closed_first(bk: np.ndarray, x: np.ndarray, r: np.ndarray, box: np.ndarray, pi, pj):
    """Permutation of the pairs that puts, inside every block, the pairs in contact at the build
    first and the open ones after, each in list order. The force pass branches on contact; in
    list order that branch is a coin toss (30 % of the pairs are open on the standard state),
    in this order it mispredicts only where a contact changed since the build: a pair pass of
    494-507 against 562-575 us there (1 thread). A function of the geometry and the blocks
    only, so the same on any number of threads."""
    perm = np.empty(pi.shape[0], np.int64)
    for b in range(bk.shape[0] - 1):
        q = bk[b]
        for sweep in range(2):  # 0: closed pairs, 1: open pairs
            for k in range(bk[b], bk[b + 1]):
                i = pi[k]
                j = pj[k]
                d0 = minimum_image(x[j, 0] - x[i, 0], box[0])
                d1 = minimum_image(x[j, 1] - x[i, 1], box[1])
                d2 = minimum_image(x[j, 2] - x[i, 2], box[2])
                rs = r[i] + r[j]
                closed = d0 * d0 + d1 * d1 + d2 * d2 < rs * rs
                if closed == (sweep == 0):
                    perm[q] = k
                    q += 1
    return perm


@njit(cache=True)
def transfer_history(old_ptr, old_j, old_ft, new_ptr, new_j):
    """Tangential history on the new list: a pair present in both keeps its stored force."""
    n = new_ptr.shape[0] - 1
    ft = np.zeros((new_j.shape[0], 3))
    for i in range(n):
        lo0 = old_ptr[i]
        hi0 = old_ptr[i + 1]
        if hi0 == lo0:
            continue
        for k in range(new_ptr[i], new_ptr[i + 1]):
            j = new_j[k]
            lo = lo0
            hi = hi0
            while lo < hi:  # bisect the sorted old row
                mid = (lo + hi) // 2
                if old_j[mid] < j:
                    lo = mid + 1
                else:
                    hi = mid
            if lo < hi0 and old_j[lo] == j:
                ft[k, 0] = old_ft[lo, 0]
                ft[k, 1] = old_ft[lo, 1]
                ft[k, 2] = old_ft[lo, 2]
    return ft
