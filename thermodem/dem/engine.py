"""The DEM engine: a `State` plus its neighbour list, contact history and forces.

Python orchestrates (rebuilds, time step, measurements); Numba kernels do every per-particle and
per-pair loop. The engine models only what is asked of it: ``mu == 0`` runs the frictionless
kernel (no tangential history, no rotations); ``evaluate()`` computes forces at the current
configuration with no time integration at all (the Fix case).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from thermodem.dem import neighbors as nb
from thermodem.dem.balance import even_cut, to_particles, unit_weights, workspace
from thermodem.dem.cell import minimum_image_array
from thermodem.dem.contact import pair_forces_stored
from thermodem.dem.integrate import DAMPING_MODELS, particle_pass, run_steps
from thermodem.dem.measure import contact_sums, coordination
from thermodem.dem.state import ContactHistory, State

_POLICY = None  # () -> thread count, asked before every run when Engine.threads is None


def set_thread_policy(policy) -> None:
    """Let a process (a runner worker) choose the thread count of engines created without one:
    ``policy()`` is asked before every ``run``/``evaluate`` call (None: leave numba's setting).
    Safe at any point of a run: the kernels give the same bits on any thread count."""
    global _POLICY
    _POLICY = policy


class EngineError(RuntimeError):
    """A run that cannot go on (unstable time step, bad input); the message names the remedy."""


@dataclass
class Damping:
    model: str = "local"  # none | local | viscous (see integrate.py)
    coefficient: float = 0.1
    contact_normal: float = 0.0  # dashpot ratio of critical damping, normal
    contact_tangential: float = 0.0  # dashpot ratio of critical damping, tangential


# A Hertz contact is a small-strain theory; past this overlap/R* the result carries a warning,
# past ten times it the run stops (a time step far too large, or a blow-up).
HERTZ_OVERLAP_WARN = 0.05
OVERLAP_ABORT = 0.5


class Engine:
    """Periodic Hertz–Mindlin DEM of one `State`.

    Parameters: ``mu`` Coulomb friction (0 = frictionless kernel); ``damping``; ``skin`` the
    Verlet skin [m] (default 0.1 mean diameter); ``dt_factor`` the safety factor on
    sqrt(m_min / k_max); ``threads`` Numba threads (None = all).
    """

    def __init__(
        self,
        state: State,
        history: ContactHistory | None = None,
        mu: float = 0.0,
        damping: Damping | None = None,
        skin: float | None = None,
        dt_factor: float = 0.2,
        threads: int | None = None,
        general_kernel: bool = False,
    ) -> None:
        if mu < 0 or not math.isfinite(mu):
            raise EngineError(f"mu = {mu}: friction must be a finite number >= 0")
        if not 0.0 < dt_factor <= 1.0:
            raise EngineError(f"dt_factor = {dt_factor}: must be in (0, 1]")
        self.state = state
        self.damping = damping or Damping()
        if self.damping.model not in DAMPING_MODELS:
            raise EngineError(
                f"damping model {self.damping.model!r}: one of {list(DAMPING_MODELS)}"
            )
        self.threads = threads
        # general_kernel=True runs the frictional kernel even at mu = 0 (tangential history,
        # rotations): only to test and time the frictionless specialisation against it.
        self.general_kernel = bool(general_kernel)
        self.mu = float(mu)
        self.dt_factor = float(dt_factor)
        self.mod = state.moduli()  # (4/3) E*, 2 E*, 8 G* per species pair (contact.py)
        self.sp = state.species.view(np.uint64)
        # the stiffest pair's E*: the time step's bound (the only E* of one material)
        self.E_star = float(self.mod[..., 1].max()) / 2.0
        self.skin = float(skin) if skin is not None else 0.2 * float(np.mean(state.radius0))
        self.edot = np.zeros(3)
        self._set_mass()
        n = state.n
        self.acc = np.zeros((n, 6))  # force | torque per particle, then the slots (_layout)
        self._cut = None  # the threads' blocks (balance.py), sized by _balance_state
        self.rebuilds = 0
        self.omega0 = 0.0  # natural frequency of the mean contact, for viscous damping
        self.steps = 0
        self.warnings: list[str] = []
        self._build(history)
        self.evaluate()
        self.update_dt()

    # ----------------------------------------------------------------- set-up
    def _set_mass(self) -> None:
        s = self.state
        self.mass = s.mass
        self.inertia = s.inertia
        self.inv_m = 1.0 / self.mass
        self.inv_I = 1.0 / self.inertia

    @property
    def frictional(self) -> bool:
        return self.mu > 0.0 or self.general_kernel

    @property
    def _mu_kernel(self) -> float:
        return self.mu if self.frictional else -1.0  # < 0 selects the frictionless kernel

    def _threads(self):
        n = self.threads if self.threads is not None else (_POLICY() if _POLICY else None)
        if n is not None:
            numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))

    def _build(self, history: ContactHistory | None = None) -> None:
        s = self.state
        old = None
        if history is not None and len(history):
            old = _history_csr(history, s.n)
        elif hasattr(self, "ptr"):
            old = (self.ptr, self._csr(self.pj), self._csr(self.ft))
        self.ptr, pi, pj = nb.build_half_list(s.x, s.radius, s.box, self.skin)
        k = pj.shape[0]
        if old is not None:
            ft = nb.transfer_history(old[0], old[1], old[2], self.ptr, pj)
        else:
            ft = np.zeros((k, 3))
        # the pair arrays are kept in the force pass's order: CSR rows cut into blocks, each
        # block's contacts first (see neighbors.closed_first); self.perm maps it to CSR order
        jt = self._layout(pj)
        self.perm = nb.closed_first(self.bk, s.x, s.radius, s.box, pi, pj)
        self.pi, self.pj, self.ft = pi[self.perm], pj[self.perm], ft[self.perm]
        self.jt = jt[self.perm]
        self.pf = np.zeros((k, 3))
        self.pkn = np.zeros(k)
        self.x_ref = s.x.copy()
        self.box_ref = s.box.copy()
        self.r_ref = s.radius.copy()
        self.cutoff = 2.0 * float(s.radius.max()) + self.skin
        self.rebuilds += 1

    def _csr(self, a: np.ndarray) -> np.ndarray:
        """A per-pair array in the force pass's order, back in CSR order."""
        out = np.empty_like(a)
        out[self.perm] = a
        return out

    def _layout(self, pj_csr: np.ndarray) -> np.ndarray:
        """The pair blocks and cross-block slots (see contact.py) of the list whose j column in
        CSR order is ``pj_csr``; the accumulator's rows (particles, then slots; the particles'
        forces and torques are kept); returns each pair's j row ``jt``, in CSR order."""
        n = self.state.n
        self.nblock = nb.block_count(pj_csr.shape[0])
        self.bp, self.bk, self.bs, jrow, self.rptr, self.rrow, self.rpart = nb.block_layout(
            n, self.ptr, pj_csr, self.nblock
        )
        acc = np.zeros((n + int(self.bs[-1]), 6))
        acc[:n] = self.acc[:n]
        self.acc = acc
        self._weight = np.diff(self.bk).astype(np.float64)  # balance.py: pairs per block
        self._pweight = unit_weights(n, self.rptr)  # and per unit of the particle pass
        return jrow

    def _balance_state(self):
        """The threads' cuts and what the balancer knows (`balance.py`): the pair blocks' cut
        (kept while the thread and block counts stay) and the particle pass's (kept while the
        thread count stays); the measured thread rates survive list rebuilds."""
        nt = numba.get_num_threads()
        new_threads = self._cut is None or self._cut.shape[0] != nt + 1
        if new_threads:
            self._rate = np.zeros(nt)
            self._tick = np.zeros(1, np.int64)
            self._clk = np.zeros((2, nt), np.int64)
            self._dmax = np.zeros(nt)
            nunit = self._pweight.shape[0]
            self._ucut = even_cut(nunit, nt)
            self._pcut = np.empty(nt + 1, np.int64)
            to_particles(self._ucut, self._pcut, self.state.n)
            self._prate = np.zeros(nt)
            self._ptick = np.zeros(1, np.int64)
            self._pwork = workspace(nt, nunit)
        if new_threads or self._cut[-1] != self.nblock:
            self._cut = even_cut(self.nblock, nt)
            self._work = workspace(nt, self.nblock)
        return (
            self._cut, self._clk, self._weight, self._rate, self._tick, self._work, self._ucut,
            self._pcut, self._pweight, self._prate, self._ptick, self._pwork,
        )  # fmt: skip

    def thread_balance(self) -> dict:
        """The threads' current cuts (pair blocks, particles) and each thread's measured
        pair-pass speed relative to the fastest (`balance.py`; all 0 where the CPU has no
        clock), as plain lists (for the bench's records)."""
        self._balance_state()
        top = max(float(self._rate.max()), 1e-300)
        return {
            "block_cut": [int(c) for c in self._cut],
            "particle_cut": [int(c) for c in self._pcut],
            "thread_speed": [round(float(r) / top, 3) for r in self._rate],
        }

    @property
    def F(self) -> np.ndarray:
        """Net contact force on each particle [N] (a view of the accumulator)."""
        return self.acc[: self.state.n, :3]

    @F.setter
    def F(self, value) -> None:
        self.acc[: self.state.n, :3] = value

    @property
    def T(self) -> np.ndarray:
        """Net contact torque on each particle [N m] (a view of the accumulator)."""
        return self.acc[: self.state.n, 3:]

    @T.setter
    def T(self, value) -> None:
        self.acc[: self.state.n, 3:] = value

    def _unsigned(self):
        """The index arrays the kernels read, as unsigned views (see contact.py)."""
        u = np.uint64
        return self.pi.view(u), self.pj.view(u), self.jt.view(u), self.bk.view(u)

    def _slots(self):
        """The slot entries (CSR by particle: bounds, accumulator rows, particles), unsigned."""
        u = np.uint64
        return self.rptr.view(u), self.rrow.view(u), self.rpart.view(u)

    def _skin_budget(self) -> float:
        growth = float(np.max(self.state.radius - self.r_ref))
        return self.skin - 2.0 * max(growth, 0.0)

    def set_radii(self, radius: np.ndarray) -> None:
        """Change every radius (heating); the list is rebuilt if the growth can close the skin.
        Mass is unchanged (heating conserves mass)."""
        radius = np.ascontiguousarray(radius, dtype=np.float64)
        if radius.shape != self.state.radius.shape or not np.all(radius > 0):
            raise EngineError("set_radii: radii must be positive, one per particle")
        self.state.radius[:] = radius
        if self._skin_budget() <= 0.25 * self.skin:
            self._build()
        self.evaluate()

    def set_strain_rate(self, edot) -> None:
        """Homogeneous strain rate of the cell per axis [1/s] (negative compresses)."""
        self.edot[:] = edot

    def scale_velocities(self, factor: float) -> None:
        """Multiply every velocity (fluctuation about the affine flow) and angular velocity by
        ``factor``: a change of time scale of the trajectory (the gas speed-up, compress.py)."""
        if not (factor > 0.0 and math.isfinite(factor)):
            raise EngineError(f"scale_velocities: factor {factor} must be finite and > 0")
        self.state.v *= factor
        self.state.omega *= factor

    # ----------------------------------------------------------------- time step
    def critical_dt(self, overlap: float | None = None) -> float:
        """sqrt(m_min / k_max), k_max the Hertz tangent stiffness 2 E* sqrt(R* delta) at the
        largest current overlap (or ``overlap`` if given and larger)."""
        s = self.state
        dmax = float(self._max_overlap())
        if overlap is not None:
            dmax = max(dmax, overlap)
        rstar = 0.5 * float(s.radius.max())
        if dmax <= 0.0:
            dmax = 1e-6 * rstar
        k = 2.0 * self.E_star * math.sqrt(rstar * dmax)
        return math.sqrt(float(self.mass.min()) / k)

    def _max_overlap(self) -> float:
        if self.pkn.size == 0:
            return 0.0
        if self.state.mixed:  # each pair's own 2 E*
            sp = self.state.species
            a = float(np.max(self.pkn / self.mod[sp[self.pi], sp[self.pj], 1]))
        else:
            a = self.pkn.max() / (2.0 * self.E_star)  # contact radius sqrt(R* delta)
        rstar = 0.5 * float(self.state.radius.max())
        return a * a / rstar

    def update_dt(self, overlap: float | None = None) -> float:
        """Time step from the current stiffest contact, and the viscous-damping frequency
        w0 = sqrt(k_mean / m_mean) from the mean contact (or ``overlap`` before contacts exist)."""
        self.dt = self.dt_factor * self.critical_dt(overlap)
        closed = self.pkn[self.pkn > 0.0]
        if closed.size:
            k = float(closed.mean())
        else:
            dref = overlap if overlap is not None else 1e-6 * float(self.state.radius.mean())
            k = 2.0 * self.E_star * math.sqrt(0.5 * float(self.state.radius.mean()) * dref)
        self.omega0 = math.sqrt(k / float(self.mass.mean()))
        return self.dt

    # ----------------------------------------------------------------- dynamics
    def _forces(self, dt: float, damp_n: float, damp_t: float, kick: bool) -> None:
        """Pair forces at the current configuration, summed per particle, per-pair forces
        stored; with ``kick`` the second half kick of a step of length ``dt`` follows."""
        s = self.state
        d = self.damping
        pi, pj, jt, bk = self._unsigned()
        cut, clk = self._balance_state()[:2]
        pair_forces_stored(
            self.bp, bk, self.bs, s.x, s.v, s.omega, s.radius, s.box, self.edot, pi, pj, jt,
            self.ft, self.acc, self.pf, self.pkn, self.sp, self.mod, self._mu_kernel, dt,
            damp_n, damp_t, self.mass, cut, clk,
        )  # fmt: skip
        particle_pass(
            s.x, s.v, s.omega, self.acc, s.box, self.edot, self.x_ref, self.box_ref,
            *self._slots(), self.inv_m, self.inv_I, self.mass, self.inertia, dt,
            DAMPING_MODELS[d.model], d.coefficient, self.omega0, self.frictional, True, kick,
            False, self._dmax, self._pcut, clk,
        )  # fmt: skip

    def evaluate(self) -> None:
        """Forces at the current configuration, no integration (tangential history is only
        rotated into the current tangent plane)."""
        self._threads()
        self._forces(0.0, 0.0, 0.0, False)

    def run(self, nsteps: int) -> None:
        """Advance ``nsteps`` velocity-Verlet steps at the current dt and strain rate."""
        self._threads()
        s = self.state
        d = self.damping
        model = DAMPING_MODELS[d.model]
        left = int(nsteps)
        while left > 0:
            pi, pj, jt, bk = self._unsigned()
            done, rebuild = run_steps(
                left, s.x, s.v, s.omega, self.acc, s.radius, s.box, self.edot,
                self.x_ref, self.box_ref, pi, pj, self.bp, bk, self.bs,
                jt, *self._slots(), self.ft, self.pf, self.pkn,
                self.inv_m, self.inv_I, self.mass, self.inertia, self.sp, self.mod,
                self._mu_kernel, self.dt, model, d.coefficient, self.omega0, d.contact_normal,
                d.contact_tangential, self._skin_budget(), self.cutoff, *self._balance_state(),
            )  # fmt: skip
            left -= done
            self.steps += done
            s.step += done
            s.time += done * self.dt
            if rebuild:  # the step has drifted; its forces need the new list
                self._check_sane()
                self._build()
                self._forces(self.dt, d.contact_normal, d.contact_tangential, True)
        self._check_sane()

    def _check_sane(self) -> None:
        s = self.state
        inside = np.all((s.x >= 0.0) & (s.x < s.box))  # false if a particle jumped > 1 cell
        if not (inside and np.all(np.isfinite(s.v))):
            raise EngineError(
                f"non-finite or runaway positions or velocities after step {s.step}: the time step "
                f"{self.dt:.3e} s is unstable; lower numerics.timestep_factor (now {self.dt_factor})"
            )
        rmax = self._max_overlap() / (0.5 * float(s.radius.max()))
        if rmax > OVERLAP_ABORT:
            raise EngineError(
                f"overlap/R* = {rmax:.3f} > {OVERLAP_ABORT} at step {s.step}: the time step "
                f"{self.dt:.3e} s is unstable or the strain rate too high; lower "
                f"numerics.timestep_factor (now {self.dt_factor}) or the strain rate"
            )

    # ----------------------------------------------------------------- measurements
    def measure(self) -> dict:
        """Stress tensor (contact and kinetic parts), p, e, Z, energies, unbalanced force."""
        s = self.state
        sv, nc, ncont, un, ut, fsum, kl2, dmax = contact_sums(
            s.x,
            s.radius,
            s.box,
            self.pi,
            self.pj,
            self.pf,
            self.ft,
            self.sp,
            self.mod,
            self.frictional,
        )
        vol = s.volume
        sigma = sv / vol
        m = self.mass
        sig_kin = np.einsum("p,pa,pb->ab", m, s.v, s.v) / vol
        ke_t = 0.5 * m * np.sum(s.v**2, axis=1)
        ke_r = 0.5 * self.inertia * np.sum(s.omega**2, axis=1)
        ke = float(ke_t.sum() + ke_r.sum())
        z, zm, rattlers = coordination(nc)
        loaded = nc >= 2
        fnet = np.sqrt(np.sum(self.F**2, axis=1))
        ufr = float(np.mean(fnet)) / (fsum / ncont) if ncont else 0.0
        if dmax > HERTZ_OVERLAP_WARN:
            msg = (
                f"max overlap/R* = {dmax:.3g} exceeds the Hertz small-strain range "
                f"({HERTZ_OVERLAP_WARN}); results are outside the model's validity"
            )
            if msg not in self.warnings:
                self.warnings.append(msg)
        return {
            "p": float(np.trace(sigma)) / 3.0,
            "sigma": sigma,
            "sigma_kinetic": sig_kin,
            "p_kinetic": float(np.trace(sig_kin)) / 3.0,
            "void_ratio": s.void_ratio(),
            "n_contacts": int(ncont),
            "Z": z,
            "Z_mech": zm,
            "rattler_fraction": rattlers,
            "contacts_per_particle": nc,
            "unbalanced_force_ratio": ufr,
            "kinetic_energy": ke,
            # of the particles that carry load (two or more contacts; rattlers excluded)
            "kinetic_energy_loaded_translational": float(ke_t[loaded].sum()),
            "kinetic_energy_loaded_rotational": float(ke_r[loaded].sum()),
            "elastic_energy": un + ut,
            "elastic_energy_normal": un,
            "stiffness_dp_deps": kl2 / (3.0 * vol),  # dp/d(eps) under an affine strain eps
            "max_overlap_ratio": float(dmax),
            "mean_contact_force": fsum / ncont if ncont else 0.0,
        }

    # ----------------------------------------------------------------- checkpoints
    _ARRAYS = (
        "F", "T", "edot", "ptr", "perm", "pi", "pj", "ft", "pf", "pkn", "x_ref", "box_ref", "r_ref",
    )  # fmt: skip
    _SCALARS = ("dt", "omega0", "steps", "rebuilds", "cutoff")

    def checkpoint(self) -> dict[str, np.ndarray]:
        """Everything the next step depends on, as arrays (for ``np.savez``): the state, the
        neighbour list with its reference positions, forces, tangential history, time step.
        `Engine.restore` continues from it bit for bit."""
        s = self.state
        out = {f"engine_{k}": np.array(getattr(self, k)) for k in self._ARRAYS + self._SCALARS}
        for k in ("x", "v", "omega", "radius", "radius0", "box", "species"):
            out[f"state_{k}"] = getattr(s, k).copy()
        out["state_scalars"] = np.array([s.time, s.step, s.density_scale])
        return out

    @classmethod
    def restore(cls, data, material, mu: float, damping: Damping | None = None, **kwargs) -> Engine:
        """The engine of a `checkpoint` (``data``: that dict or an ``np.load`` of it);
        ``material`` a `Material`, or one per species for a mixture."""
        t, step, scale = (float(v) for v in data["state_scalars"])
        mats = tuple(material) if isinstance(material, (tuple, list)) else None
        species = data.get("state_species")
        st = State(
            x=data["state_x"], radius0=data["state_radius0"], box=data["state_box"],
            material=mats[0] if mats else material, density_scale=scale, v=data["state_v"],
            omega=data["state_omega"], radius=data["state_radius"], time=t, step=int(step),
            species=species, materials=mats,
        )  # fmt: skip
        eng = cls(st, None, mu=mu, damping=damping, **kwargs)
        for k in cls._ARRAYS:
            setattr(eng, k, np.array(data[f"engine_{k}"]))
        for k in cls._SCALARS:
            v = data[f"engine_{k}"].item()
            setattr(eng, k, int(v) if k in ("steps", "rebuilds") else float(v))
        eng.jt = eng._layout(eng._csr(eng.pj))[eng.perm]
        return eng

    def history(self) -> ContactHistory:
        """The pairs in contact with their stored tangential force (for snapshots)."""
        if not self.frictional:
            return ContactHistory.empty()
        keep = np.any(self.ft != 0.0, axis=1)
        return ContactHistory(self.pi[keep].copy(), self.pj[keep].copy(), self.ft[keep].copy())

    def contacts(self) -> dict[str, np.ndarray]:
        """Per-contact arrays (i, j, overlap, normal force, force on i, branch) for snapshots."""
        s = self.state
        d = s.x[self.pj] - s.x[self.pi]
        d = minimum_image_array(d, s.box)
        dist = np.sqrt(np.sum(d * d, axis=1))
        delta = s.radius[self.pi] + s.radius[self.pj] - dist
        c = delta > 0
        return {
            "i": self.pi[c].copy(),
            "j": self.pj[c].copy(),
            "overlap": delta[c],
            "force_on_i": self.pf[c].copy(),
            "branch": d[c],
        }


def _history_csr(h: ContactHistory, n: int):
    """A ContactHistory as a CSR half list (rows sorted by j) for `transfer_history`."""
    i = np.asarray(h.i, np.int64)
    j = np.asarray(h.j, np.int64)
    lo = np.minimum(i, j)
    hi = np.maximum(i, j)
    ft = np.where((i <= j)[:, None], h.ft, -h.ft)  # stored as the force on the lower index
    order = np.lexsort((hi, lo))
    lo, hi, ft = lo[order], hi[order], np.ascontiguousarray(ft[order])
    ptr = np.zeros(n + 1, np.int64)
    np.add.at(ptr, lo + 1, 1)
    ptr = np.cumsum(ptr)
    return ptr, hi, ft
