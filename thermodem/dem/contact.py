"""Simplified Hertz–Mindlin contact with Coulomb friction, accumulated per particle in one pass.

For like material E* = G/(1-nu) = M (eq. 12) and R* = Ri Rj/(Ri+Rj):
  F_n = 4/3 E* sqrt(R*) delta^{3/2}     (eq. 5 for equal spheres: 2*sqrt(2)/3 M R^{1/2} delta^{3/2})
  k_n = 2 E* sqrt(R* delta),  k_t = 8 G* sqrt(R* delta),  G* = G/(2(2-nu))   (Mindlin)
The tangential *force* is stored and incremented (dF_t = k_t v_t dt), rotated into the current
tangent plane every step, and capped at mu F_n: a change of overlap (heating!) changes k_t but
never rescales the stored force.

Deterministic parallelism without a per-pair force array: the pairs (CSR by i) are cut into a
fixed number of *blocks* of consecutive rows (`neighbors.block_layout`; the number depends on the
list, never on the thread count). A block owns its rows' particles and adds their forces in place;
a force on a particle owned by a later block goes to that block's private slot, and the slots are
added after the pass in block order (`integrate.particle_pass`). Every particle's sum thus has one
fixed order, so 1 and N threads give the same bits. With particles in spatial (Morton) order
(`packing.spatial_order`) most pairs stay inside a block.

Floating point: ``fastmath`` is limited to contraction (FMA), reciprocal and signed-zero
freedoms: results are bitwise reproducible on one machine and any thread count; CPUs with and
without FMA can differ in the last bits.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from thermodem.dem.cell import minimum_image

FASTMATH = {"contract", "arcp", "nsz"}
TINY_TURN = 1e-12  # (n . F_t)^2 / |F_t|^2 below which the rotated force keeps its projection


@njit(cache=True, inline="always")
def _add3(a, row, col, u0, u1, u2):
    a[row, col] += u0
    a[row, col + 1] += u1
    a[row, col + 2] += u2


@njit(cache=True, parallel=True)
def pair_forces(
    bp, bk, bs, x, v, omega, r, box, edot, pi, pj, jslot, ft, F, T, buf, pf, pkn,
    E_star, G_star, mu, dt, damp_n, damp_t, mass, store,
):  # fmt: skip
    """Forces of every listed pair, block by block: block b owns particles bp[b]..bp[b+1]-1, pairs
    bk[b]..bk[b+1]-1 and slots bs[b]..bs[b+1]-1 of ``buf`` (N_slot x 6: force, torque). ``mu < 0``
    selects the frictionless kernel (no tangential history, no torques). ``damp_n``/``damp_t``
    are contact dashpot ratios of critical damping. With ``store`` the force on i of each pair
    goes to ``pf[k]`` and its normal tangent stiffness to ``pkn[k]`` (0 when open), for the
    measurements; the time-stepping loop stores only on its last step."""
    for b in prange(bp.shape[0] - 1):
        for p in range(bp[b], bp[b + 1]):
            for a in range(3):
                F[p, a] = 0.0
                T[p, a] = 0.0
        for s in range(bs[b], bs[b + 1]):
            for a in range(6):
                buf[s, a] = 0.0
        pair_block(
            bk[b], bk[b + 1], x, v, omega, r, box, edot, pi, pj, jslot, ft, F, T, buf, pf, pkn,
            E_star, G_star, mu, dt, damp_n, damp_t, mass, store,
        )  # fmt: skip


@njit(cache=True, fastmath=FASTMATH)
def pair_block(
    lo, hi, x, v, omega, r, box, edot, pi, pj, jslot, ft, F, T, buf, pf, pkn,
    E_star, G_star, mu, dt, damp_n, damp_t, mass, store,
):  # fmt: skip
    """Pairs lo..hi-1 of one block, serially (a plain loop: LLVM optimises it far better than a
    prange body); i is always owned by the block, j when ``jslot[k] < 0``."""
    frictional = mu >= 0.0
    # loop invariants as scalars: the loop writes arrays, so LLVM cannot hoist array reads
    L0 = box[0]
    L1 = box[1]
    L2 = box[2]
    e0 = edot[0]
    e1 = edot[1]
    e2 = edot[2]
    fn_c = (4.0 / 3.0) * E_star
    kn_c = 2.0 * E_star
    kt_c = 8.0 * G_star
    for k in range(lo, hi):
        i = pi[k]
        j = pj[k]
        d0 = minimum_image(x[j, 0] - x[i, 0], L0)
        d1 = minimum_image(x[j, 1] - x[i, 1], L1)
        d2 = minimum_image(x[j, 2] - x[i, 2], L2)
        dist2 = d0 * d0 + d1 * d1 + d2 * d2
        ri = r[i]
        rj = r[j]
        rs = ri + rj
        if dist2 >= rs * rs:
            if store:
                pf[k, 0] = 0.0
                pf[k, 1] = 0.0
                pf[k, 2] = 0.0
                pkn[k] = 0.0
            if frictional:
                ft[k, 0] = 0.0
                ft[k, 1] = 0.0
                ft[k, 2] = 0.0
            continue
        dist = np.sqrt(dist2)
        inv = 1.0 / (dist * rs)  # one division for both 1/dist and 1/(Ri+Rj)
        idist = rs * inv
        n0 = d0 * idist
        n1 = d1 * idist
        n2 = d2 * idist
        delta = rs - dist
        a = np.sqrt(ri * rj * (dist * inv) * delta)  # contact radius sqrt(R* delta)
        fn = fn_c * a * delta  # eq. (5)
        kn = kn_c * a
        # velocity of j relative to i: fluctuations + affine flow across the branch
        vr0 = v[j, 0] - v[i, 0] + e0 * d0
        vr1 = v[j, 1] - v[i, 1] + e1 * d1
        vr2 = v[j, 2] - v[i, 2] + e2 * d2
        if frictional:
            w0 = ri * omega[i, 0] + rj * omega[j, 0]
            w1 = ri * omega[i, 1] + rj * omega[j, 1]
            w2 = ri * omega[i, 2] + rj * omega[j, 2]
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
            s0 = ft[k, 0]
            s1 = ft[k, 1]
            s2 = ft[k, 2]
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
            ft[k, 0] = s0
            ft[k, 1] = s1
            ft[k, 2] = s2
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
            _add3(T, i, 0, ri * t0, ri * t1, ri * t2)
        _add3(F, i, 0, f0, f1, f2)
        sl = jslot[k]
        if sl < 0:  # j is this block's: in place
            _add3(F, j, 0, -f0, -f1, -f2)
            if frictional:
                _add3(T, j, 0, rj * t0, rj * t1, rj * t2)
        else:  # j belongs to a later block: its slot
            _add3(buf, sl, 0, -f0, -f1, -f2)
            if frictional:
                _add3(buf, sl, 3, rj * t0, rj * t1, rj * t2)
        if store:
            pf[k, 0] = f0
            pf[k, 1] = f1
            pf[k, 2] = f2
            pkn[k] = kn
