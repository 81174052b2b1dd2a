"""Per-particle quantities of a packing: its contact network, each particle's stress, Z, rattlers.

The cell's Love-Weber stress (:mod:`thermodem.dem.measure`) is sigma = (1/V) sum_c f_c (x) l_c,
with f_c the force on j from i and l_c = x_j - x_i (minimum image): compression positive. Each
contact is shared half and half between its two particles::

    sigma_i = (1/V_i) sum_{c touching i} 1/2 f_c (x) l_c,      V_i = 4/3 pi r_i^3 (current radius)

(the two ends see the same product: (-f_c) (x) (-l_c)), so sum_i V_i sigma_i = V sigma term by
term: the volume-weighted sum of the particle stresses over the cell volume is the cell's stress,
to rounding. The plain mean of sigma_i is not (the particles fill only part of the cell).
Z_i counts the touching pairs (overlap > 0) of particle i, as ``measure.contact_sums`` does, so
mean(Z_i) is the paper's Z; a rattler has fewer than 2 contacts (``measure.coordination``).

The contact network (:class:`ContactNetwork`) is read from a snapshot's contact table: the force
on i and the branch vector the runner stores (``force_on_i``, ``branch``) or, in snapshots
without them (the bench's standard state), the elastic contact force recomputed from the geometry
and the stored tangential history: Hertz F_n = 4/3 E* sqrt(R* delta) delta along the branch plus
the stored f_t. That is the engine's own contact force wherever contacts carry no dashpot (local
damping or none; a viscous contact dashpot is not in a snapshot).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from thermodem.dem.cell import minimum_image_array
from thermodem.dem.state import ContactHistory, State
from thermodem.snapshot.validate import PathLike, SnapshotError

# per-particle datasets the runner adds under /particles/all: name -> unit (None: dimensionless)
PARTICLE_EXTRAS = {"stress": "Pa", "coordination": None, "rattler": None}


@dataclass
class ContactNetwork:
    """The touching pairs of a packing (i < j): force on i from j [N], branch x_j - x_i [m]
    (minimum image), normal force magnitude [N] (positive in compression). ``source`` says
    where the forces came from: 'stored' (the snapshot's force_on_i) or 'recomputed'."""

    i: np.ndarray  # (K,) int64
    j: np.ndarray  # (K,) int64
    force_on_i: np.ndarray  # (K, 3)
    branch: np.ndarray  # (K, 3)
    source: str

    def __len__(self) -> int:
        return int(self.i.shape[0])

    @property
    def normal_force(self) -> np.ndarray:
        """F_n = -f_on_i . n, n = l/|l|: the force pushing the pair apart [N]."""
        dist = np.sqrt(np.sum(self.branch * self.branch, axis=1))
        return -np.sum(self.force_on_i * self.branch, axis=1) / dist


def _geometry(state: State, i: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(branch x_j - x_i with the engine's minimum-image rule, overlap) of the pairs."""
    d = minimum_image_array(state.x[j] - state.x[i], state.box)
    overlap = state.radius[i] + state.radius[j] - np.sqrt(np.sum(d * d, axis=1))
    return d, overlap


def _stored(contacts: dict[str, Any], k: int, name: str) -> np.ndarray | None:
    arr = contacts.get(name)
    if arr is None:
        return None
    arr = np.asarray(arr, dtype=np.float64)
    if arr.shape != (k, 3):
        raise ValueError(f"contacts[{name!r}] has shape {arr.shape}, expected ({k}, 3)")
    return arr


def contact_network(
    state: State, history: ContactHistory, contacts: dict[str, Any] | None = None
) -> ContactNetwork:
    """The touching pairs among ``history``'s pairs, with their forces: ``contacts['force_on_i']``
    where given (aligned with ``history``), else the elastic force recomputed (module docstring)."""
    i = np.asarray(history.i, dtype=np.int64)
    j = np.asarray(history.j, dtype=np.int64)
    k = i.shape[0]
    contacts = contacts or {}
    stored_force = _stored(contacts, k, "force_on_i")
    branch, overlap = _geometry(state, i, j)
    touching = overlap > 0.0
    if stored_force is not None:
        force, source = stored_force, "stored"
        stored_branch = _stored(contacts, k, "branch")
        if stored_branch is not None:
            branch = stored_branch
    else:
        delta = np.where(touching, overlap, 0.0)
        ri, rj = state.radius[i], state.radius[j]
        c43 = state.moduli()[state.species[i], state.species[j], 0]  # (4/3) E* of each pair
        fn = c43 * np.sqrt(ri * rj / (ri + rj) * delta) * delta
        dist = np.sqrt(np.sum(branch * branch, axis=1))
        ft = np.asarray(history.ft, dtype=np.float64).reshape(k, 3)
        force, source = -fn[:, None] * (branch / dist[:, None]) + ft, "recomputed"
    c = np.flatnonzero(touching)
    return ContactNetwork(i[c], j[c], np.ascontiguousarray(force[c]), branch[c], source)


def cell_stress(state: State, net: ContactNetwork) -> np.ndarray:
    """The cell's Love-Weber stress [Pa] of the network: -(1/V) sum f_on_i (x) l (compression +)."""
    return -np.einsum("ka,kb->ab", net.force_on_i, net.branch) / state.volume


def particle_volume(state: State) -> np.ndarray:
    """V_i = 4/3 pi r_i^3 with the current radius [m^3]."""
    return (4.0 / 3.0) * np.pi * state.radius**3


def particle_stress(state: State, net: ContactNetwork) -> np.ndarray:
    """sigma_i (N, 3, 3) [Pa]: each contact's f (x) l shared half and half by its two particles,
    over the particle's volume (module docstring); zero for a particle with no contact."""
    half = -0.5 * np.einsum("ka,kb->kab", net.force_on_i, net.branch)  # 1/2 f_c (x) l_c
    sv = np.zeros((state.n, 3, 3))
    np.add.at(sv, net.i, half)
    np.add.at(sv, net.j, half)
    return sv / particle_volume(state)[:, None, None]


def coordination_numbers(state: State, net: ContactNetwork) -> np.ndarray:
    """Z_i (N,) int64: touching contacts of each particle."""
    return np.bincount(net.i, minlength=state.n) + np.bincount(net.j, minlength=state.n)


def particle_quantities(state: State, net: ContactNetwork) -> dict[str, np.ndarray]:
    """The per-particle datasets of a snapshot (:data:`PARTICLE_EXTRAS`): ``stress`` (N, 3, 3)
    [Pa], ``coordination`` (N,) int64 and ``rattler`` (N,) int8 (1: fewer than 2 contacts)."""
    z = coordination_numbers(state, net)
    return {
        "stress": particle_stress(state, net),
        "coordination": z.astype(np.int64),
        "rattler": (z < 2).astype(np.int8),
    }


def snapshot_particles(
    state: State, history: ContactHistory, contacts: dict[str, Any] | None = None
) -> dict[str, np.ndarray]:
    """:func:`particle_quantities` of the network :func:`contact_network` finds: what the runner
    passes to ``write_snapshot(particles=...)``."""
    return particle_quantities(state, contact_network(state, history, contacts))


def load_network(path: PathLike) -> tuple[State, ContactNetwork, dict[str, Any]]:
    """(State, ContactNetwork, observables) of a snapshot, validated; a malformed contact table
    raises :class:`SnapshotError` naming it."""
    from thermodem.snapshot.h5md_read import read_contacts, read_snapshot

    state, history, observables, _ = read_snapshot(path)
    contacts = read_contacts(path) if len(history) else {}
    try:
        net = contact_network(state, history, contacts)
    except ValueError as exc:
        raise SnapshotError(path, "contacts", str(exc)) from None
    return state, net, observables
