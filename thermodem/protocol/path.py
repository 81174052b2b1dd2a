"""One segment of a temperature path (issue 23): the packing goes from T_start to T_end.

A path (``card.path.PathCard``) is a sequence of temperatures T_1, T_2, ... relative to T_0, the
temperature of the compressed p_T state; segment k takes the state segment k-1 left from T_{k-1}
to T_k (T_0 = 0). Every radius is ``radius0 (1 + alpha T)`` from the reference radius, never
compounded, so a return to T = 0 restores the radii bit for bit. Mass never changes.

How the temperature is applied (``path.application``):

- ``step``: the radii jump to T_end (the Fix of heat.py), then the boundary's stage relaxes;
- ``ramp``: T moves at ``path.ramp_rate`` [K per second of simulated time] while the particles
  move: after every time step the radii are set to T(t) = T_start + rate (t - t_start)
  (``Engine.set_radii``, which re-evaluates the forces at the new radii), until T reaches T_end
  exactly; then the stage relaxes as after a step. T(t) is a function of the state's own clock,
  so a ramp resumed from a checkpoint carries on from where it was.

The two boundaries (``path.boundary``):

- ``fixed_cell`` (constant volume, as the paper): Release dynamics (the release card's damping and
  tolerances, friction ``mu``) until the stress settles (heat.release_loop). A cooled cell whose
  contacts all open stops at once with p = 0 and ``contacts_open``; the next heating re-makes the
  contacts at the positions the particles were left at. A Release that does not settle in
  ``release.max_steps`` ends with ``converged: False`` and a warning (never a hang, never NaN).
- ``constant_stress``: the servo of compress.compress_to holds the isotropic stress at p_T (the
  measured stress of the p_T state) while and after the radii change, to the compression card's
  equilibrium tolerances; the volume follows. ``eps_v = V/V_T - 1`` (expansion positive).

Lattices (``lattice=True``; fcc, sc): exact answers, no dynamics. A perfect lattice under isotropic
load carries no unbalanced force, so Release has nothing to move: the fixed cell is its Fix state.
At constant stress the cell and every centre are scaled by (1 + alpha T_end)/(1 + alpha T_start),
so every length of the lattice is (1 + alpha T) times that of the p_T state: overlaps scale with
R, the stress (eq. 4 with Hertz, eq. 5) is unchanged and eps_v is the similarity value
(theory.similarity_strain) to round-off.

References in each row: ``p_eq14_kPa`` is eq. (14) applied to the segment from the state it starts
in (theory.segment_stress; None at constant stress or from a start with no contact); ``eps_v_
similarity`` is (1 + alpha T_end)^3 - 1. Displacements are measured against the start positions
mapped affinely into the end cell (in a fixed cell: the plain displacement), minimum image.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np

from thermodem import theory
from thermodem.dem.cell import minimum_image_array
from thermodem.dem.engine import Engine, EngineError
from thermodem.dem.state import ContactHistory, State
from thermodem.protocol.api import Checkpoint, Progress, StageResult
from thermodem.protocol.compress import (
    compress_to,
    damping_of,
    engine_for,
    kinetic_ratio,
    observables,
)
from thermodem.protocol.heat import _pairs, release_criterion, release_loop

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard
    from thermodem.card.path import PathCard


class Ramp:
    """The radii of a ramp T_start -> T_end at ``rate`` [K/s] from the state's time ``t_start``
    [s]: ``advance(eng, n)`` takes n time steps, setting the radii to T(t) after each until T
    reaches T_end; it returns True once the ramp is over (the steps after that are plain)."""

    def __init__(
        self, radius0: np.ndarray, alpha: float, T_start: float, T_end: float, rate: float,
        t_start: float,
    ) -> None:  # fmt: skip
        self.radius0 = radius0
        self.alpha = alpha
        self.T_start, self.T_end = float(T_start), float(T_end)
        self.rate = math.copysign(float(rate), self.T_end - self.T_start)
        self.t_start = float(t_start)

    def temperature(self, t: float) -> float:
        """T(t) [K], clipped at T_end (reached exactly)."""
        T = self.T_start + self.rate * (t - self.t_start)
        return min(T, self.T_end) if self.rate > 0 else max(T, self.T_end)

    def radii(self, T: float) -> np.ndarray:
        return self.radius0 * (1.0 + self.alpha * T)  # eq. (7), from the reference radius

    def done(self, eng: Engine) -> bool:
        return self.temperature(eng.state.time) == self.T_end

    def advance(self, eng: Engine, n: int) -> bool:
        k = 0
        while k < n and not self.done(eng):
            eng.run(1)
            eng.set_radii(self.radii(self.temperature(eng.state.time)))
            k += 1
        if k < n:
            eng.run(n - k)
        return self.done(eng)


def segment(
    state: State,
    history: ContactHistory | None,
    *,
    T_start_K: float,
    T_end_K: float,
    path: PathCard,
    card: ExperimentCard,
    p_T_measured: float,
    volume_T: float,
    mu: float,
    lattice: bool = False,
    progress: Progress | None = None,
    stage: str = "segment",
    checkpoint: Checkpoint | None = None,
) -> StageResult:
    """Take ``state`` from ``T_start_K`` to ``T_end_K`` (relative to T_0) as ``path`` says.

    ``p_T_measured`` [Pa] and ``volume_T`` [m^3] are the stress and cell volume of the p_T state
    (the references of dp and eps_v); ``mu`` is the friction during the segment; ``lattice``
    marks a perfect fcc/sc lattice (exact answers, no dynamics). With ``checkpoint`` the
    segment's dynamics save themselves and resume bit for bit (heat() pattern)."""
    t0 = time.perf_counter()
    alpha = card.material.alpha_per_K
    for name, T in (("T_start_K", T_start_K), ("T_end_K", T_end_K)):
        if not abs(alpha * T) < 1:
            raise EngineError(f"{name} = {T:g}: |alpha*T| >= 1, the radii would vanish")
    st = state.copy()
    eng = engine_for(st, history, mu, card, damping_of(card.release.damping))
    m0 = eng.measure()
    start = {"pairs": _pairs(eng), "x": st.x.copy(), "box": st.box.copy(), "m": m0}
    T_end = float(T_end_K)
    if lattice:
        eng, extra = _lattice(eng, path, alpha, T_start_K, T_end), {}
        m = eng.measure()
        steps, converged, criterion = 0, True, "exact: a perfect lattice (no dynamics)"
    elif path.boundary == "fixed_cell":
        eng, m, steps, converged, extra = _fixed_cell(
            eng, m0, path, card, alpha, T_start_K, T_end, mu, stage, progress, checkpoint, t0
        )
        criterion = release_criterion(card)
    else:
        eng, m, steps, converged, extra = _constant_stress(
            eng, st, history, path, card, alpha, T_start_K, T_end, p_T_measured, mu, stage,
            progress, checkpoint,
        )  # fmt: skip
        criterion = servo_criterion(card)
    obs = _row(eng, m, start, path, card, alpha, T_start_K, T_end, p_T_measured, volume_T)
    obs.update(steps=steps, converged=converged, criterion=criterion)
    obs["wall_s"] = extra.pop("elapsed", 0.0) + time.perf_counter() - t0
    warnings = list(eng.warnings)
    if not converged:
        warnings.append(f"{stage}: did not converge in {card.release.max_steps} steps")
    if warnings:
        obs["warnings"] = "; ".join(warnings)
    return StageResult(eng.state, eng.history(), obs, extra)


def _fixed_cell(eng, m0, path, card, alpha, T_start, T_end, mu, stage, progress, checkpoint, t0):
    """Step or ramp in a fixed cell, then Release (heat.release_loop)."""
    st = eng.state
    drive = None
    if path.application == "step":
        eng.set_radii(st.radius0 * (1.0 + alpha * T_end))  # eq. (7)
        m = eng.measure()
    else:
        rate = path.ramp_rate(alpha, card.compression.max_strain_rate_per_s)
        drive = Ramp(st.radius0, alpha, T_start, T_end, rate, st.time)
        m = m0
    r = release_loop(eng, m, card, mu, stage, progress, checkpoint, t0, drive, strict=False)
    extra = {"stage_history": r.hist.finish(), "elapsed": r.elapsed}
    return r.engine, r.m, r.engine.steps - r.steps0, r.converged, extra


def _constant_stress(
    eng, st, history, path, card, alpha, T_start, T_end, p_T, mu, stage, progress, checkpoint
):
    """Step or ramp under the servo of compress.compress_to, holding p at p_T."""
    drive = None
    if path.application == "step":
        st.radius[:] = st.radius0 * (1.0 + alpha * T_end)  # eq. (7); the servo's engine sees it
    else:
        rate = path.ramp_rate(alpha, card.compression.max_strain_rate_per_s)
        drive = Ramp(st.radius0, alpha, T_start, T_end, rate, st.time)
    t_c = time.perf_counter()
    res, eng = compress_to(
        st, history, p_T, mu, card, card.compression.max_strain_rate_per_s, stage, progress,
        checkpoint=checkpoint, drive=drive,
    )  # fmt: skip
    earlier = res.observables["wall_s"] - (time.perf_counter() - t_c)  # of resumed sessions
    extra = {"stage_history": res.extra["stage_history"], "elapsed": max(earlier, 0.0)}
    return eng, eng.measure(), int(res.observables["steps"]), True, extra


def servo_criterion(card: ExperimentCard) -> str:
    """The constant-stress segment's equilibrium criterion, in words (compress_to's)."""
    comp = card.compression
    return (
        f"|p - p_T|/p_T < {comp.stress_tolerance:g}, ufr < {comp.unbalanced_force_tolerance:g}, "
        f"{comp.kinetic_energy_criterion} KE/E < {comp.kinetic_energy_ratio_tolerance:g}, "
        f"{comp.consecutive_checks} checks in a row"
    )


def _lattice(eng: Engine, path, alpha: float, T_start: float, T_end: float) -> Engine:
    """A perfect lattice at T_end: radii set; at constant stress every length scaled."""
    st = eng.state
    if path.boundary == "constant_stress":
        f = (1.0 + alpha * T_end) / (1.0 + alpha * T_start)
        x, box = st.x * f, st.box * f
        st = State(
            x=x, radius0=st.radius0, box=box, material=st.material,
            density_scale=st.density_scale, radius=st.radius0 * (1.0 + alpha * T_end),
            time=st.time, step=st.step,
        )  # fmt: skip
        return Engine(st, None, mu=eng.mu, damping=eng.damping, skin=eng.skin,
                      dt_factor=eng.dt_factor, threads=eng.threads)  # fmt: skip
    eng.set_radii(st.radius0 * (1.0 + alpha * T_end))
    return eng


def _row(eng, m, start, path, card, alpha, T_start, T_end, p_T, volume_T) -> dict:
    """The segment's observables (contract: cycles-contract.md)."""
    st = eng.state
    m0 = start["m"]
    after = _pairs(eng)
    d = st.x - start["x"] * (st.box / start["box"])
    d = minimum_image_array(d, st.box)
    disp = np.sqrt(np.sum(d * d, axis=1))
    eq14 = None
    if path.boundary == "fixed_cell" and m0["n_contacts"] > 0 and m0["Z"] > 0:
        hs = theory.segment_stress(
            max(m0["p"], 0.0), m0["void_ratio"], m0["Z"], T_start, T_end, st.material.M, alpha
        )
        eq14 = float(hs.p_Pa) / 1e3
    obs = observables(m)
    obs.update(
        kind="segment",
        boundary=path.boundary,
        application=path.application,
        T_start_K=float(T_start),
        T_end_K=float(T_end),
        dT_K=float(T_end) - float(T_start),
        p_T_kPa=p_T / 1e3,
        dp_kPa=(m["p"] - p_T) / 1e3,
        p_start_kPa=m0["p"] / 1e3,
        new_contacts=int(np.setdiff1d(after, start["pairs"], assume_unique=True).size),
        lost_contacts=int(np.setdiff1d(start["pairs"], after, assume_unique=True).size),
        contacts_open=m["n_contacts"] == 0,
        eps_v=(st.volume - volume_T) / volume_T,
        eps_v_similarity=float(theory.similarity_strain(alpha, T_end)),
        volume_m3=st.volume,
        p_eq14_kPa=eq14,
        mean_displacement_m=float(disp.mean()),
        max_displacement_m=float(disp.max()),
        ke_ratio=_finite(kinetic_ratio(m, card.compression.kinetic_energy_criterion)),
    )
    return obs


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None
