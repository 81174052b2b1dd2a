"""Measurements: Love–Weber stress, coordination, unbalanced force, energies.

sigma = (1/V) sum_c f_c (x) l_c, with f_c the force on j from i and l_c = x_j - x_i (minimum
image): compression positive; p = tr(sigma)/3. Z = 2 N_c / N_p over all particles (the paper's
definition); the mechanical coordination number follows Thornton: (2N_c - N_1)/(N_p - N_0 - N_1).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from thermodem.dem.cell import minimum_image


@njit(cache=True)
def contact_sums(x, r, box, pi, pj, pf, ft, sp, mod, frictional):
    """Serial pass over the pairs. Returns (sigma*V [3x3], contacts per particle, n_contacts,
    normal elastic energy, tangential elastic energy, sum |f_c|, sum k_n l^2, max overlap/R*).
    ``sp``, ``mod``: species and the contact constants per species pair (contact.py)."""
    n = x.shape[0]
    sv = np.zeros((3, 3))
    nc = np.zeros(n, np.int64)
    ncont = 0
    un = 0.0
    ut = 0.0
    fsum = 0.0
    kl2 = 0.0
    dmax = 0.0
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        d = np.empty(3)
        for a in range(3):
            d[a] = minimum_image(x[j, a] - x[i, a], box[a])
        dist = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
        delta = r[i] + r[j] - dist
        if delta <= 0.0:
            continue
        ncont += 1
        nc[i] += 1
        nc[j] += 1
        rstar = r[i] * r[j] / (r[i] + r[j])
        a_c = np.sqrt(rstar * delta)
        q = mod[sp[i], sp[j]]  # (4/3) E*, 2 E*, 8 G* of the pair
        fn = q[0] * a_c * delta
        un += 0.4 * fn * delta  # integral of F_n d(delta)
        if frictional:
            kt = q[2] * a_c
            ut += (ft[k, 0] ** 2 + ft[k, 1] ** 2 + ft[k, 2] ** 2) / (2.0 * kt)
        fm = 0.0
        for a in range(3):
            fm += pf[k, a] * pf[k, a]
            for b in range(3):
                sv[a, b] -= pf[k, a] * d[b]  # force on j is -pf
        fsum += np.sqrt(fm)
        kl2 += q[1] * a_c * dist * dist
        dmax = max(dmax, delta / rstar)
    return sv, nc, ncont, un, ut, fsum, kl2, dmax


def coordination(nc: np.ndarray) -> tuple[float, float, float]:
    """(Z over all particles, mechanical Z (Thornton), rattler fraction (fewer than 2 contacts))."""
    n = nc.shape[0]
    n0 = int(np.sum(nc == 0))
    n1 = int(np.sum(nc == 1))
    total = int(nc.sum())  # = 2 N_c
    z = total / n
    zm = (total - n1) / (n - n0 - n1) if n - n0 - n1 > 0 else 0.0
    return z, zm, (n0 + n1) / n
