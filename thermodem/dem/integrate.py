"""Velocity Verlet for translation and rotation, with damping, as one fused particle pass a step.

A step is: pair forces accumulated per particle [contact.pair_forces], then one particle pass
[``particle_pass``]: the cross-block slots added in a fixed order, the second half kick, and
already the next step's first half kick and drift. Velocities are fluctuations
about the affine flow of the cell: the drift maps x -> x (1 + eps_dot dt) + v dt and the cell
edges by the same factor.

Damping models (dimensionless coefficient c, both vanish at equilibrium):
- ``LOCAL`` (Cundall non-viscous, as YADE/PFC): F_i <- F_i - c |F_i| sign(v_i), per component.
- ``VISCOUS`` (mass-proportional): F <- F - 2 c m w0 v, with w0 = sqrt(k_mean/m_mean) the natural
  frequency of the mean contact, so c is a fraction of critical damping; unlike local damping it
  also stops rattlers (particles with no contact force).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from thermodem.dem.balance import cycles, rebalance, to_particles
from thermodem.dem.cell import minimum_image, shift_into
from thermodem.dem.contact import pair_forces

CHUNK = 256  # particles a chunk of the particle pass holds (about; its data stays in L1)

NONE, LOCAL, VISCOUS = 0, 1, 2
DAMPING_MODELS = {"none": NONE, "local": LOCAL, "viscous": VISCOUS}


@njit(cache=True, inline="always")
def _damped(f, v, model, c, scale):
    if model == LOCAL:
        # f - c|f|sign(v) without jumps: the sign of a velocity component is unpredictable, and
        # branching on it made the particle pass 3.8x slower than undamped (175 against 46 us
        # on the standard state; now 78). The same bits as the branches.
        g = f - math.copysign(c * abs(f), v)
        return g if v != 0.0 else f
    if model == VISCOUS:
        return f - 2.0 * c * scale * v
    return f


@njit(cache=True, inline="always")
def _kick(p, v, omega, acc, h, inv_m, inv_I, mass, inertia, model, c, w0, rotate):
    sm = mass[p] * w0
    for a in range(3):
        v[p, a] += h * _damped(acc[p, a], v[p, a], model, c, sm) * inv_m[p]
    if rotate:
        si = inertia[p] * w0
        for a in range(3):
            omega[p, a] += h * _damped(acc[p, 3 + a], omega[p, a], model, c, si) * inv_I[p]


@njit(cache=True, parallel=True)
def particle_pass(
    x, v, omega, acc, box, edot, x_ref, box_ref, rptr, rrow, rpart, inv_m, inv_I, mass, inertia,
    dt, model, c, w0, rotate, close, kick, drift, dmax, pcut, clk,
):  # fmt: skip
    """One pass over the particles doing, in this order, what the step needs of each:
    ``close``: add the forces later blocks left in its slots (rows ``rrow[rptr[p]:rptr[p+1]]``
    of ``acc``, ``rpart[e]`` the particle of entry e: one flat loop over the chunk's entries, no
    loop per particle whose trip count mispredicts; 3.5 us of 61), in block order (the same sum
    on any number of threads), then with ``kick`` the second half kick of the step just
    computed; ``drift``: the first half kick of the next step,
    the drift (affine + fluctuation) and its squared non-affine displacement since the list was
    built, reduced per thread into ``dmax[t]`` (a maximum: the same on any split). Fusing the end
    of one step with the start of the next reads every particle once per step from memory
    instead of four times: each chunk (~`CHUNK` particles, its data in L1) goes through one
    short loop per phase, so every flag is tested once per chunk and each loop stays simple
    (77 -> 61 us undamped, 110 -> 88 local on the standard state against one loop doing all
    phases per particle; the same bits). Thread t integrates particles ``pcut[t]..pcut[t+1]-1``
    (`balance`: any cut gives the same bits) and writes the cycles it took to ``clk[1, t]``."""
    h = 0.5 * dt
    # loop invariants as scalars: the kernel writes arrays, so LLVM cannot hoist array reads
    f0 = 1.0 + edot[0] * dt
    f1 = 1.0 + edot[1] * dt
    f2 = 1.0 + edot[2] * dt
    b0 = box[0] * f0
    b1 = box[1] * f1
    b2 = box[2] * f2
    s0 = b0 / box_ref[0]
    s1 = b1 / box_ref[1]
    s2 = b2 / box_ref[2]
    for t in prange(pcut.shape[0] - 1):
        c0 = cycles()
        m = 0.0
        p0 = pcut[t]
        p1 = pcut[t + 1]
        nc = max(1, (p1 - p0) // CHUNK)
        for ch in range(nc):
            lo = np.uint64(p0 + ch * (p1 - p0) // nc)
            hi = np.uint64(p0 + (ch + 1) * (p1 - p0) // nc)
            if close:
                for e in range(rptr[lo], rptr[hi]):
                    p = rpart[e]
                    s = rrow[e]
                    for a in range(3):
                        acc[p, a] += acc[s, a]
                    if rotate:
                        for a in range(3):
                            acc[p, 3 + a] += acc[s, 3 + a]
                if kick:
                    for p in range(lo, hi):
                        _kick(
                            p, v, omega, acc, h, inv_m, inv_I, mass, inertia, model, c, w0, rotate
                        )
            if drift:
                for p in range(lo, hi):
                    _kick(p, v, omega, acc, h, inv_m, inv_I, mass, inertia, model, c, w0, rotate)
                for p in range(lo, hi):
                    x[p, 0] = shift_into(x[p, 0] * f0 + v[p, 0] * dt, b0)
                    x[p, 1] = shift_into(x[p, 1] * f1 + v[p, 1] * dt, b1)
                    x[p, 2] = shift_into(x[p, 2] * f2 + v[p, 2] * dt, b2)
                    d0 = minimum_image(x[p, 0] - x_ref[p, 0] * s0, b0)
                    d1 = minimum_image(x[p, 1] - x_ref[p, 1] * s1, b1)
                    d2 = minimum_image(x[p, 2] - x_ref[p, 2] * s2, b2)
                    m = max(m, d0 * d0 + d1 * d1 + d2 * d2)
        dmax[t] = m
        clk[1, t] = cycles() - c0


@njit(cache=True)
def run_steps(
    nsteps, x, v, omega, acc, r, box, edot, x_ref, box_ref,
    pi, pj, bp, bk, bs, jt, rptr, rrow, rpart, ft, pf, pkn,
    inv_m, inv_I, mass, inertia, sp, mod, mu, dt, model, c, w0, damp_n, damp_t,
    skin_budget, cutoff, cut, clk, weight, rate, tick, work, ucut, pcut, pweight, prate, ptick,
    pwork,
):  # fmt: skip
    """Advance up to ``nsteps`` steps. Returns the number of steps completed; it stops early,
    after a drift and *before* that step's forces, when a pair outside the neighbour list could
    have closed (the caller, ``Engine.run``, rebuilds the list and computes that step's forces).
    Per-pair forces and stiffnesses (``pf``, ``pkn``) are stored on the last step only. After
    each step the threads' cuts may move toward the faster threads (`balance.rebalance`): of the
    pair blocks (``cut``, ``weight``, ``rate``, ``tick``, ``work``) and of the particle pass's
    units (``ucut``, particle bounds ``pcut``, ``pweight``, ``prate``, ``ptick``, ``pwork``);
    ``clk`` holds each pass's cycles per thread. Never a change of bits."""
    rotate = mu >= 0.0
    # runtime (not literal) booleans: a literal True/False would make Numba compile particle_pass
    # once more per combination (measured: 3 compilations, +9 s of cold JIT)
    yes = nsteps >= 0
    no = not yes
    dmax = np.zeros(cut.shape[0] - 1)
    particle_pass(
        x, v, omega, acc, box, edot, x_ref, box_ref, rptr, rrow, rpart, inv_m, inv_I, mass,
        inertia, dt, model, c, w0, rotate, no, no, yes, dmax, pcut, clk,
    )  # fmt: skip
    for s in range(nsteps):
        strain = 0.0
        for a in range(3):
            box[a] *= 1.0 + edot[a] * dt  # the value particle_pass drifted into
            e = abs(box[a] / box_ref[a] - 1.0)
            strain = max(strain, e)
        md = np.sqrt(dmax.max())
        if 2.0 * md + strain * cutoff >= skin_budget:
            return s + 1, True
        last = s == nsteps - 1
        if last:  # literal flags: two compiled kernels, neither with the other's branches
            pair_forces(
                bp, bk, bs, x, v, omega, r, box, edot, pi, pj, jt, ft, acc, pf, pkn,
                sp, mod, mu, dt, damp_n, damp_t, mass, True, cut, clk,
            )  # fmt: skip
        else:
            pair_forces(
                bp, bk, bs, x, v, omega, r, box, edot, pi, pj, jt, ft, acc, pf, pkn,
                sp, mod, mu, dt, damp_n, damp_t, mass, False, cut, clk,
            )  # fmt: skip
        particle_pass(
            x, v, omega, acc, box, edot, x_ref, box_ref, rptr, rrow, rpart, inv_m, inv_I, mass,
            inertia, dt, model, c, w0, rotate, yes, yes, not last, dmax, pcut, clk,
        )  # fmt: skip
        rebalance(tick, cut, clk[0], weight, rate, work)
        if rebalance(ptick, ucut, clk[1], pweight, prate, pwork):
            to_particles(ucut, pcut, x.shape[0])
    return nsteps, False
