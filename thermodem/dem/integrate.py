"""Velocity Verlet for translation and rotation, with damping, as two fused particle passes.

A step is: kick (half) + drift [``kick_drift``], pair forces [contact.pair_forces], gather of
the pair forces in a fixed order + kick (half) [``gather_kick``]. Velocities are fluctuations
about the affine flow of the cell: the drift maps x -> x (1 + eps_dot dt) + v dt and the cell
edges by the same factor.

Damping models (dimensionless coefficient c, both vanish at equilibrium):
- ``LOCAL`` (Cundall non-viscous, as YADE/PFC): F_i <- F_i - c |F_i| sign(v_i), per component.
- ``VISCOUS`` (mass-proportional): F <- F - 2 c m w0 v, with w0 = sqrt(k_mean/m_mean) the natural
  frequency of the mean contact, so c is a fraction of critical damping; unlike local damping it
  also stops rattlers (particles with no contact force).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from thermodem.dem.cell import shift_into
from thermodem.dem.contact import pair_forces
from thermodem.dem.neighbors import max_displacement_sq

NONE, LOCAL, VISCOUS = 0, 1, 2
DAMPING_MODELS = {"none": NONE, "local": LOCAL, "viscous": VISCOUS}


@njit(cache=True, inline="always")
def _damped(f, v, model, c, scale):
    if model == LOCAL:
        if v > 0.0:
            return f - c * abs(f)
        if v < 0.0:
            return f + c * abs(f)
        return f
    if model == VISCOUS:
        return f - 2.0 * c * scale * v
    return f


@njit(cache=True, parallel=True)
def kick_drift(
    x, v, omega, F, T, box, edot, inv_m, inv_I, mass, inertia, r, dt, model, c, w0, rotate
):
    """First half kick with the stored forces, then the drift (affine + fluctuation)."""
    h = 0.5 * dt
    for p in prange(x.shape[0]):
        sm = mass[p] * w0
        for a in range(3):
            v[p, a] += h * _damped(F[p, a], v[p, a], model, c, sm) * inv_m[p]
        if rotate:
            si = inertia[p] * w0
            for a in range(3):
                omega[p, a] += h * _damped(T[p, a], omega[p, a], model, c, si) * inv_I[p]
        for a in range(3):
            f = 1.0 + edot[a] * dt
            x[p, a] = shift_into(x[p, a] * f + v[p, a] * dt, box[a] * f)


@njit(cache=True, parallel=True)
def gather_kick(
    v,
    omega,
    F,
    T,
    gptr,
    gidx,
    gsgn,
    pf,
    pt,
    r,
    inv_m,
    inv_I,
    mass,
    inertia,
    dt,
    model,
    c,
    w0,
    rotate,
    kick,
):
    """Sum each particle's pair forces in ascending pair order (bitwise reproducible on any
    number of threads), store the net force/torque, then the second half kick."""
    h = 0.5 * dt
    for p in prange(v.shape[0]):
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        for e in range(gptr[p], gptr[p + 1]):
            k = gidx[e]
            sg = gsgn[e]  # +1: p is the pair's i, -1: its j (no branch in the hot loop)
            f0 += sg * pf[k, 0]
            f1 += sg * pf[k, 1]
            f2 += sg * pf[k, 2]
            if rotate:
                t0 += pt[k, 0]
                t1 += pt[k, 1]
                t2 += pt[k, 2]
        F[p, 0] = f0
        F[p, 1] = f1
        F[p, 2] = f2
        if rotate:
            T[p, 0] = r[p] * t0
            T[p, 1] = r[p] * t1
            T[p, 2] = r[p] * t2
        if kick:
            sm = mass[p] * w0
            for a in range(3):
                v[p, a] += h * _damped(F[p, a], v[p, a], model, c, sm) * inv_m[p]
            if rotate:
                si = inertia[p] * w0
                for a in range(3):
                    omega[p, a] += h * _damped(T[p, a], omega[p, a], model, c, si) * inv_I[p]


@njit(cache=True)
def run_steps(
    nsteps,
    x,
    v,
    omega,
    F,
    T,
    r,
    box,
    edot,
    x_ref,
    box_ref,
    pi,
    pj,
    gptr,
    gidx,
    gsgn,
    ft,
    pf,
    pt,
    pkn,
    inv_m,
    inv_I,
    mass,
    inertia,
    E_star,
    G_star,
    mu,
    dt,
    model,
    c,
    w0,
    damp_n,
    damp_t,
    skin_budget,
    cutoff,
):
    """Advance up to ``nsteps`` steps. Returns the number of steps completed; it stops early,
    after a drift and *before* that step's forces, when a pair outside the neighbour list could
    have closed (the caller, ``Engine.run``, rebuilds the list and computes that step's forces)."""
    rotate = mu >= 0.0
    for s in range(nsteps):
        kick_drift(
            x,
            v,
            omega,
            F,
            T,
            box,
            edot,
            inv_m,
            inv_I,
            mass,
            inertia,
            r,
            dt,
            model,
            c,
            w0,
            rotate,
        )
        strain = 0.0
        for a in range(3):
            box[a] *= 1.0 + edot[a] * dt
            e = abs(box[a] / box_ref[a] - 1.0)
            strain = max(strain, e)
        md = np.sqrt(max_displacement_sq(x, x_ref, box, box_ref))
        if 2.0 * md + strain * cutoff >= skin_budget:
            return s + 1, True
        pair_forces(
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
        gather_kick(
            v,
            omega,
            F,
            T,
            gptr,
            gidx,
            gsgn,
            pf,
            pt,
            r,
            inv_m,
            inv_I,
            mass,
            inertia,
            dt,
            model,
            c,
            w0,
            rotate,
            True,
        )
    return nsteps, False
