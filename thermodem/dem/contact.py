"""Simplified Hertz–Mindlin contact with Coulomb friction, accumulated per particle in one pass.

For like material E* = G/(1-nu) = M (eq. 12) and R* = Ri Rj/(Ri+Rj):
  F_n = 4/3 E* sqrt(R*) delta^{3/2}     (eq. 5 for equal spheres: 2*sqrt(2)/3 M R^{1/2} delta^{3/2})
  k_n = 2 E* sqrt(R* delta),  k_t = 8 G* sqrt(R* delta),  G* = G/(2(2-nu))   (Mindlin)
The tangential *force* is stored and incremented (dF_t = k_t v_t dt), rotated into the current
tangent plane every step, and capped at mu F_n: a change of overlap (heating!) changes k_t but
never rescales the stored force.

The constants (4/3) E*, 2 E*, 8 G* come as a table ``mod`` over species pairs (S, S, 3:
`State.moduli`) with each particle's species ``sp``. One material (S = 1): the loop reads the
table once, before it, exactly as scalars (the same bits and speed as before species existed). A
mixture: each contact reads its pair's row; unlike spheres take E* and G* from
`state.pair_moduli` (Hertz and Mindlin for two materials).

Deterministic parallelism without a per-pair force array: the pairs (CSR by i) are cut into a
fixed number of *blocks* of consecutive rows (`neighbors.block_layout`; the number depends on the
list, never on the thread count). A block owns its rows' particles and adds their forces in place;
a force on a particle owned by a later block goes to that block's private slot, and the slots are
added after the pass in block order (`integrate.particle_pass`). Every particle's sum thus has one
fixed order, so 1 and N threads give the same bits. With particles in spatial (Morton) order
(`packing.spatial_order`) most pairs stay inside a block. Particles and slots are rows of one
accumulator ``acc`` (N + N_slot rows of force and torque): each pair's j adds to its row
``jt[k]`` (j itself, or N + its slot) with no branch on which (a coin toss per pair: the branch
cost 11 % of the pass on the standard state).

Indices (pair ends, targets, pair bounds) reach the kernels as unsigned views of the int64
arrays: a signed index makes Numba test it for a negative (wrap-around) value at every access
(unsigned: pair pass 474 -> 380 us on the standard state, 1 thread, same bits).

Floating point: ``fastmath`` is limited to contraction (FMA), reciprocal and signed-zero
freedoms: results are bitwise reproducible on one machine and any thread count; CPUs with and
without FMA can differ in the last bits.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from thermodem.dem.balance import cycles
from thermodem.dem.cell import minimum_image

FASTMATH = {"contract", "arcp", "nsz"}
U1, U2, U3, U4, U5, U6 = (np.uint64(q) for q in range(1, 7))  # unsigned offsets (see above)
TINY_TURN = 1e-12  # (n . F_t)^2 / |F_t|^2 below which the rotated force keeps its projection


@njit(cache=True, inline="always")
def _add6(a, row, f0, f1, f2, t0, t1, t2):
    a[row] += f0
    a[row + U1] += f1
    a[row + U2] += f2
    a[row + U3] += t0
    a[row + U4] += t1
    a[row + U5] += t2


@njit(cache=True, parallel=True)
def pair_forces(
    bp, bk, bs, x, v, omega, r, box, edot, pi, pj, jt, ft, acc, pf, pkn,
    sp, mod, mu, dt, damp_n, damp_t, mass, store, cut, clk,
):  # fmt: skip
    """Forces of every listed pair, block by block: block b owns particles bp[b]..bp[b+1]-1
    (rows of ``acc``, N + N_slot x 6: force, torque), pairs bk[b]..bk[b+1]-1 and slot rows
    N + bs[b]..N + bs[b+1]-1. ``pi``, ``pj``, ``jt`` (j's row) and ``bk`` are unsigned. ``mu < 0``
    selects the frictionless kernel (no tangential history, no torques). ``damp_n``/``damp_t``
    are contact dashpot ratios of critical damping. With ``store`` the force on i of each pair
    goes to ``pf[k]`` and its normal tangent stiffness to ``pkn[k]`` (0 when open), for the
    measurements; the time-stepping loop stores only on its last step. ``store`` is passed as a
    literal (`pair_forces_stored`, `integrate.run_steps`), so each case is compiled without the
    other's branches (~3 % faster pass without store). Thread t computes blocks
    ``cut[t]..cut[t+1]-1`` (`balance`: any cut gives the same bits) and writes the cycles it
    took to ``clk[0, t]``."""
    n = x.shape[0]
    for t in prange(cut.shape[0] - 1):
        c0 = cycles()
        for b in range(cut[t], cut[t + 1]):
            for p in range(bp[b], bp[b + 1]):
                for a in range(6):
                    acc[p, a] = 0.0
            for s in range(n + bs[b], n + bs[b + 1]):
                for a in range(6):
                    acc[s, a] = 0.0
            pair_block(
                bk[b], bk[b + 1], x.reshape(-1), v.reshape(-1), omega.reshape(-1), r, box, edot,
                pi, pj, jt, ft.reshape(-1), acc.reshape(-1), pf.reshape(-1), pkn, sp, mod,
                mu, dt, damp_n, damp_t, mass, store,
            )  # fmt: skip
        clk[0, t] = cycles() - c0


@njit(cache=True)
def pair_forces_stored(
    bp, bk, bs, x, v, omega, r, box, edot, pi, pj, jt, ft, acc, pf, pkn,
    sp, mod, mu, dt, damp_n, damp_t, mass, cut, clk,
):  # fmt: skip
    """`pair_forces` with ``store`` (for calls from Python): the literal flag selects the same
    compiled kernel as the stepping loop's last step (``store`` is a compile-time constant)."""
    pair_forces(
        bp, bk, bs, x, v, omega, r, box, edot, pi, pj, jt, ft, acc, pf, pkn,
        sp, mod, mu, dt, damp_n, damp_t, mass, True, cut, clk,
    )  # fmt: skip


@njit(cache=True, inline="always")
def _geometry(k, x, r, pi, pj, L0, L1, L2):
    """Pair k's ends, branch vector (minimum image), radii, whether it is in contact and, if so,
    its unit normal, contact radius sqrt(R* delta) and overlap delta."""
    i = pi[k]
    j = pj[k]
    i3 = U3 * i
    j3 = U3 * j
    d0 = minimum_image(x[j3] - x[i3], L0)
    d1 = minimum_image(x[j3 + U1] - x[i3 + U1], L1)
    d2 = minimum_image(x[j3 + U2] - x[i3 + U2], L2)
    dist2 = d0 * d0 + d1 * d1 + d2 * d2
    ri = r[i]
    rj = r[j]
    rs = ri + rj
    closed = dist2 < rs * rs
    n0 = 0.0
    n1 = 0.0
    n2 = 0.0
    a = 0.0
    delta = 0.0
    if closed:
        dist = np.sqrt(dist2)
        inv = 1.0 / (dist * rs)  # one division for both 1/dist and 1/(Ri+Rj)
        idist = rs * inv
        n0 = d0 * idist
        n1 = d1 * idist
        n2 = d2 * idist
        delta = rs - dist
        a = np.sqrt(ri * rj * (dist * inv) * delta)  # contact radius sqrt(R* delta)
    return i, j, closed, d0, d1, d2, ri, rj, n0, n1, n2, a, delta


@njit(cache=True, fastmath=FASTMATH)
def pair_block(
    lo, hi, x, v, omega, r, box, edot, pi, pj, jt, ft, acc, pf, pkn,
    sp, mod, mu, dt, damp_n, damp_t, mass, store,
):  # fmt: skip
    """Pairs lo..hi-1 of one block, serially (a plain loop: LLVM optimises it far better than a
    prange body); i is always owned by the block, j's row ``jt[k]`` is its own or a slot. The
    per-particle and per-pair arrays come flat (``x[3 * i + a]``, ``acc[6 * row + a]``): a 2-D
    index multiplies by a run-time stride and keeps it in a register (flat: 2-4 % faster, same
    bits).

    Software-pipelined: the loop computes the next pair's geometry (two square roots and a
    division in a chain) before this pair's tangential work, so the out-of-order core overlaps
    the two; alone, a contact's chain of dependent operations is longer than the core's window
    holds (pass 341 against 379 us on the standard state, 1 thread, the same bits)."""
    frictional = mu >= 0.0
    # loop invariants as scalars: the loop writes arrays, so LLVM cannot hoist array reads
    L0 = box[0]
    L1 = box[1]
    L2 = box[2]
    e0 = edot[0]
    e1 = edot[1]
    e2 = edot[2]
    ns = mod.shape[0]
    mixed = ns > 1
    fn_c = mod[0, 0, 0]  # (4/3) E*
    kn_c = mod[0, 0, 1]  # 2 E*
    kt_c = mod[0, 0, 2]  # 8 G*
    if lo >= hi:
        return
    g = _geometry(lo, x, r, pi, pj, L0, L1, L2)
    for k in range(lo, hi):
        i, j, closed, d0, d1, d2, ri, rj, n0, n1, n2, a, delta = g
        if k + U1 < hi:  # the next pair's geometry, issued before this pair's forces
            g = _geometry(k + U1, x, r, pi, pj, L0, L1, L2)
        k3 = U3 * k
        if not closed:
            if store:
                pf[k3] = 0.0
                pf[k3 + U1] = 0.0
                pf[k3 + U2] = 0.0
                pkn[k] = 0.0
            if frictional:
                ft[k3] = 0.0
                ft[k3 + U1] = 0.0
                ft[k3 + U2] = 0.0
            continue
        i3 = U3 * i
        j3 = U3 * j
        if mixed:  # a mixture: this species pair's constants (one material: the hoisted ones)
            si = sp[i]
            sj = sp[j]
            fn_c = mod[si, sj, 0]
            kn_c = mod[si, sj, 1]
            kt_c = mod[si, sj, 2]
        fn = fn_c * a * delta  # eq. (5)
        kn = kn_c * a
        # velocity of j relative to i: fluctuations + affine flow across the branch
        vr0 = v[j3] - v[i3] + e0 * d0
        vr1 = v[j3 + U1] - v[i3 + U1] + e1 * d1
        vr2 = v[j3 + U2] - v[i3 + U2] + e2 * d2
        if frictional:
            w0 = ri * omega[i3] + rj * omega[j3]
            w1 = ri * omega[i3 + U1] + rj * omega[j3 + U1]
            w2 = ri * omega[i3 + U2] + rj * omega[j3 + U2]
            vr0 -= w1 * n2 - w2 * n1
            vr1 -= w2 * n0 - w0 * n2
            vr2 -= w0 * n1 - w1 * n0
        vn = vr0 * n0 + vr1 * n1 + vr2 * n2
        fnt = fn
        if damp_n > 0.0:
            mstar = mass[i] * mass[j] / (mass[i] + mass[j])
            fnt = fn - 2.0 * damp_n * np.sqrt(mstar * kn) * vn
        f0 = -fnt * n0
        f1 = -fnt * n1
        f2 = -fnt * n2
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        if frictional:
            vt0 = vr0 - vn * n0
            vt1 = vr1 - vn * n1
            vt2 = vr2 - vn * n2
            # rotate the stored force into the current tangent plane, keeping its magnitude
            s0 = ft[k3]
            s1 = ft[k3 + U1]
            s2 = ft[k3 + U2]
            old = s0 * s0 + s1 * s1 + s2 * s2
            if old > 0.0:
                sn = s0 * n0 + s1 * n1 + s2 * n2
                s0 -= sn * n0
                s1 -= sn * n1
                s2 -= sn * n2
                # restore the magnitude unless the turn is below 1e-6 rad (sin^2 < TINY_TURN):
                # then the loss is < 5e-13 relative, and no division is spent on it
                if sn * sn > TINY_TURN * old:
                    new = s0 * s0 + s1 * s1 + s2 * s2
                    sc = np.sqrt(old / new) if new > 0.0 else 1.0
                    s0 *= sc
                    s1 *= sc
                    s2 *= sc
            kt = kt_c * a
            s0 += kt * vt0 * dt
            s1 += kt * vt1 * dt
            s2 += kt * vt2 * dt
            cap = mu * fn
            mag2 = s0 * s0 + s1 * s1 + s2 * s2
            if mag2 > cap * cap:  # Coulomb slip
                sc = cap / np.sqrt(mag2)
                s0 *= sc
                s1 *= sc
                s2 *= sc
            ft[k3] = s0
            ft[k3 + U1] = s1
            ft[k3 + U2] = s2
            if damp_t > 0.0:
                mstar = mass[i] * mass[j] / (mass[i] + mass[j])
                ct = 2.0 * damp_t * np.sqrt(mstar * kt)
                s0 += ct * vt0
                s1 += ct * vt1
                s2 += ct * vt2
            f0 += s0
            f1 += s1
            f2 += s2
            t0 = n1 * s2 - n2 * s1  # n x F_t: torque per unit lever arm, the same on i and j
            t1 = n2 * s0 - n0 * s2
            t2 = n0 * s1 - n1 * s0
        _add6(acc, U6 * i, f0, f1, f2, ri * t0, ri * t1, ri * t2)
        _add6(acc, U6 * jt[k], -f0, -f1, -f2, rj * t0, rj * t1, rj * t2)
        if store:
            pf[k3] = f0
            pf[k3 + U1] = f1
            pf[k3 + U2] = f2
            pkn[k] = kn
