"""Simplified Hertz–Mindlin contact with Coulomb friction, one pair at a time.

For like material E* = G/(1-nu) = M (eq. 12) and R* = Ri Rj/(Ri+Rj):
  F_n = 4/3 E* sqrt(R*) delta^{3/2}     (eq. 5 for equal spheres: 2*sqrt(2)/3 M R^{1/2} delta^{3/2})
  k_n = 2 E* sqrt(R* delta),  k_t = 8 G* sqrt(R* delta),  G* = G/(2(2-nu))   (Mindlin)
The tangential *force* is stored and incremented (dF_t = k_t v_t dt), rotated into the current
tangent plane every step, and capped at mu F_n: a change of overlap (heating!) changes k_t but
never rescales the stored force.

Per pair k (i < j) the kernel writes the force on i from j, ``pf[k]``, and n x F_t, ``pt[k]``
(the torque on either particle is its lever arm times it). Pairs are independent, so the
``prange`` over pairs is race free and gives the same bits on any thread count.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from thermodem.dem.cell import chunk_bounds, chunks, minimum_image


@njit(cache=True, parallel=True)
def pair_forces(
    x, v, omega, r, box, edot, pi, pj, ft, pf, pt, pkn, E_star, G_star, mu, dt, damp_n, damp_t, mass
):
    """Forces of every listed pair; ``mu < 0`` selects the frictionless kernel (no tangential
    history, no torques). ``damp_n``/``damp_t`` are contact dashpot ratios of critical damping.
    ``pkn[k]`` receives the normal tangent stiffness (0 when open)."""
    nchunk = chunks(pi.shape[0])
    for c in prange(nchunk):
        lo, hi = chunk_bounds(c, nchunk, pi.shape[0])
        pair_range(
            lo,
            hi,
            x,
            v,
            omega,
            r,
            box,
            edot,
            pi,
            pj,
            ft,
            pf,
            pt,
            pkn,
            E_star,
            G_star,
            mu,
            dt,
            damp_n,
            damp_t,
            mass,
        )


@njit(cache=True)
def pair_range(
    lo,
    hi,
    x,
    v,
    omega,
    r,
    box,
    edot,
    pi,
    pj,
    ft,
    pf,
    pt,
    pkn,
    E_star,
    G_star,
    mu,
    dt,
    damp_n,
    damp_t,
    mass,
):
    """Pairs lo..hi-1, serially (a plain loop: LLVM optimises it far better than a prange body)."""
    frictional = mu >= 0.0
    for k in range(lo, hi):
        i = pi[k]
        j = pj[k]
        d0 = minimum_image(x[j, 0] - x[i, 0], box[0])
        d1 = minimum_image(x[j, 1] - x[i, 1], box[1])
        d2 = minimum_image(x[j, 2] - x[i, 2], box[2])
        dist2 = d0 * d0 + d1 * d1 + d2 * d2
        rs = r[i] + r[j]
        if dist2 >= rs * rs:
            pf[k, 0] = 0.0
            pf[k, 1] = 0.0
            pf[k, 2] = 0.0
            pkn[k] = 0.0
            if frictional:
                ft[k, 0] = 0.0
                ft[k, 1] = 0.0
                ft[k, 2] = 0.0
                pt[k, 0] = 0.0
                pt[k, 1] = 0.0
                pt[k, 2] = 0.0
            continue
        dist = np.sqrt(dist2)
        n0 = d0 / dist
        n1 = d1 / dist
        n2 = d2 / dist
        delta = rs - dist
        a = np.sqrt(r[i] * r[j] / rs * delta)  # contact radius sqrt(R* delta)
        fn = (4.0 / 3.0) * E_star * a * delta  # eq. (5)
        kn = 2.0 * E_star * a
        pkn[k] = kn
        # velocity of j relative to i: fluctuations + affine flow across the branch
        vr0 = v[j, 0] - v[i, 0] + edot[0] * d0
        vr1 = v[j, 1] - v[i, 1] + edot[1] * d1
        vr2 = v[j, 2] - v[i, 2] + edot[2] * d2
        if frictional:
            w0 = r[i] * omega[i, 0] + r[j] * omega[j, 0]
            w1 = r[i] * omega[i, 1] + r[j] * omega[j, 1]
            w2 = r[i] * omega[i, 2] + r[j] * omega[j, 2]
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
                new = s0 * s0 + s1 * s1 + s2 * s2
                if new > 0.0:
                    sc = np.sqrt(old / new)
                    s0 *= sc
                    s1 *= sc
                    s2 *= sc
            kt = 8.0 * G_star * a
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
            pt[k, 0] = n1 * s2 - n2 * s1
            pt[k, 1] = n2 * s0 - n0 * s2
            pt[k, 2] = n0 * s1 - n1 * s0
        pf[k, 0] = f0
        pf[k, 1] = f1
        pf[k, 2] = f2
