"""Heating by radius expansion with the cell fixed (section 3.3): the Fix and Release cases.

Every radius becomes R_T (1 + alpha dT), computed from the reference radius (never compounded);
mass is unchanged (heating conserves mass). With a material's ``temperature_dependence`` the radius
is R_T (1 + eps), eps the integral of alpha(T) from T_0 to T_0 + dT, and the contacts take G and nu
at T_0 + dT (card/thermal.py). *Fix*: positions held, forces evaluated once at the new
radii, no time integration. *Release*: particles move with the release friction and damping until
the stress converges.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from thermodem.dem.cell import minimum_image_array
from thermodem.dem.engine import Engine, EngineError
from thermodem.dem.state import ContactHistory, State
from thermodem.protocol.api import Checkpoint, Drive, Progress, StageResult
from thermodem.protocol.compress import (
    damping_of,
    engine_for,
    engine_numerics,
    kinetic_ratio,
    observables,
)
from thermodem.protocol.history import StageHistory

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def _pairs(eng: Engine) -> np.ndarray:
    c = eng.contacts()
    return c["i"] * eng.state.n + c["j"]


def heat(
    state: State,
    history: ContactHistory | None,
    dT: float,
    mode: str,
    card: ExperimentCard,
    p_T_measured: float,
    mu_compression: float = 0.0,
    progress: Progress | None = None,
    stage: str = "heat",
    checkpoint: Checkpoint | None = None,
) -> StageResult:
    """Heat a compressed sample by ``dT`` [K]; ``mode`` is "fix" or "release".

    ``p_T_measured`` [Pa] is the sample's measured stress before heating: Δp is taken from it.
    With ``checkpoint`` a Release saves itself every ``checkpoint.interval_s`` (at a window's
    end) and continues from a saved file bit for bit; the Fix part is recomputed (no dynamics)."""
    if mode not in ("fix", "release"):
        raise ValueError(f"mode {mode!r}: one of 'fix', 'release'")
    t0 = time.perf_counter()
    st = state.copy()
    mat = card.material
    if st.mixed:  # a mixture: each species its own alpha dT (eq. 7)
        eps = np.array([m.alpha for m in st.materials]) * dT
    else:
        eps = mat.thermal_strain(dT)  # alpha dT (eq. 7), or the integral of a tabled alpha(T)
    worst = float(np.max(np.abs(eps)))
    if worst >= 1:
        raise EngineError(f"|thermal strain| = {worst:.3g} >= 1: the radii would vanish")
    if mat.temperature_dependent:  # the contacts' G and nu at T_0 + dT (card/thermal.py)
        st.material = mat.to_material(dT)
    eng = engine_for(st, history, mu_compression, card, damping_of(card.release.damping))
    before = _pairs(eng)
    eng.set_radii(st.thermal_radius(eps))  # eq. (7), from the reference radius
    m = eng.measure()
    after = _pairs(eng)
    new = int(np.setdiff1d(after, before, assume_unique=True).size)
    lost = int(np.setdiff1d(before, after, assume_unique=True).size)
    obs = observables(m)
    obs.update(
        mode="fix",
        dT_K=dT,
        p_T_kPa=p_T_measured / 1e3,
        dp_kPa=(m["p"] - p_T_measured) / 1e3,
        new_contacts=new,
        lost_contacts=lost,
        steps=0,
        contacts_open=m["n_contacts"] == 0,
    )
    if mode == "fix":
        obs["wall_s"] = time.perf_counter() - t0
        if eng.warnings:
            obs["warnings"] = "; ".join(eng.warnings)
        return StageResult(st, eng.history(), obs)

    # ---------------------------------------------------------------- Release
    rel = card.release
    p_fix = m["p"]
    r = release_loop(eng, m, card, rel.mu, stage, progress, checkpoint, t0)
    eng, m, st = r.engine, r.m, r.engine.state
    steps0, x0, elapsed, hist = r.steps0, r.x0, r.elapsed, r.hist
    d = st.x - x0
    d = minimum_image_array(d, st.box)
    disp = np.sqrt(np.sum(d * d, axis=1))
    obs = observables(m)
    obs.update(
        mode="release",
        dT_K=dT,
        p_T_kPa=p_T_measured / 1e3,
        dp_kPa=(m["p"] - p_T_measured) / 1e3,
        p_fix_kPa=p_fix / 1e3,
        steps=eng.steps - steps0,
        mean_displacement_m=float(disp.mean()),
        max_displacement_m=float(disp.max()),
        contacts_open=m["n_contacts"] == 0,
        criterion=release_criterion(card),
        # None when every contact opened (no elastic energy to compare with)
        ke_ratio=_finite(kinetic_ratio(m, card.compression.kinetic_energy_criterion)),
        ke_ratio_rotational=_finite(kinetic_ratio(m, "rotational")),
        wall_s=elapsed + time.perf_counter() - t0,
    )
    if eng.warnings:
        obs["warnings"] = "; ".join(eng.warnings)
    return StageResult(st, eng.history(), obs, {"stage_history": hist.finish()})


def release_criterion(card: ExperimentCard) -> str:
    """The Release's convergence criterion, in words (the stage rows' ``criterion``)."""
    rel = card.release
    return (
        f"|dp|/p < {rel.p_rel_change_tolerance:g} per {rel.window_steps} "
        f"steps, ufr < {rel.unbalanced_force_tolerance:g}, "
        f"{card.compression.kinetic_energy_criterion} KE/E < "
        f"{card.compression.kinetic_energy_ratio_tolerance:g}"
    )


@dataclass
class Released:
    """Where `release_loop` left the engine: its last measurement ``m``, the positions ``x0``
    the Release started from, the step count ``steps0`` at its start, the wall time of earlier
    sessions (a resumed checkpoint), the recorded series, and whether it converged."""

    engine: Engine
    m: dict
    x0: np.ndarray
    steps0: int
    elapsed: float
    hist: StageHistory
    converged: bool


def release_loop(
    eng: Engine,
    m: dict,
    card: ExperimentCard,
    mu: float,
    stage: str,
    progress: Progress | None = None,
    checkpoint: Checkpoint | None = None,
    t0: float | None = None,
    drive: Drive | None = None,
    strict: bool = True,
) -> Released:
    """Release dynamics (the card's release damping and tolerances, friction ``mu``) from the
    engine's current state, ``m`` its measurement, until the stress converges or every contact
    is open. With ``checkpoint`` it saves itself every ``checkpoint.interval_s`` (at a window's
    end) and continues from a saved file bit for bit. ``drive`` (a temperature ramp,
    protocol.path.Ramp), if given, takes each window's steps in place of ``eng.run``; the loop
    cannot converge before ``drive.done``. After
    ``release.max_steps`` steps the loop raises EngineError (``strict``) or stops unconverged."""
    rel = card.release
    t0 = time.perf_counter() if t0 is None else t0
    done = drive is None or drive.done(eng)
    converged = done and m["n_contacts"] == 0
    saved = checkpoint.load() if checkpoint is not None and not converged else None
    elapsed = 0.0  # wall time of earlier sessions of this Release
    hist = StageHistory(rel.window_steps, stage, "release")  # records only (protocol.history)
    st = eng.state
    if saved is None:
        hist.record(m, st, 0.0, math.nan)  # the state the Release starts from
        eng.mu = mu
        x0 = st.x.copy()
        eng.update_dt()
        p_prev = m["p"]
        steps0 = eng.steps
    else:
        eng = Engine.restore(
            saved, st.species_materials, mu, damping_of(rel.damping), **engine_numerics(st, card)
        )
        st = eng.state
        x0 = np.array(saved["release_x0"])
        p_prev, elapsed = (float(v) for v in saved["release_floats"])
        steps0 = int(saved["release_ints"][0])
        hist = StageHistory.restore(saved, rel.window_steps, stage, "release")
    saved_at = time.perf_counter()
    while not converged:
        if checkpoint is not None and time.perf_counter() - saved_at >= checkpoint.interval_s:
            checkpoint.save(
                {
                    **eng.checkpoint(),
                    "release_x0": x0,
                    "release_floats": np.array([p_prev, elapsed + time.perf_counter() - t0]),
                    "release_ints": np.array([steps0]),
                    **hist.arrays(),
                }
            )
            saved_at = time.perf_counter()
        if drive is None:
            eng.run(rel.window_steps)
        else:
            done = drive.advance(eng, rel.window_steps)
        eng.update_dt()
        m = eng.measure()
        hist.record(m, st, 0.0, math.nan)
        p = m["p"]
        change = abs(p - p_prev) / max(abs(p), 1e-300)
        ke_ratio = kinetic_ratio(m, card.compression.kinetic_energy_criterion)
        converged = done and (
            (
                change < rel.p_rel_change_tolerance
                and m["unbalanced_force_ratio"] < rel.unbalanced_force_tolerance
                and ke_ratio < card.compression.kinetic_energy_ratio_tolerance
            )
            or m["n_contacts"] == 0
        )
        if progress is not None:
            progress(
                {
                    "stage": stage,
                    "p_kPa": p / 1e3,
                    "change": change,
                    "ufr": m["unbalanced_force_ratio"],
                    "steps": eng.steps - steps0,
                }
            )
        p_prev = p
        if not converged and eng.steps - steps0 >= rel.max_steps:
            if not strict:
                break
            raise EngineError(
                f"{stage}: Release did not converge in {rel.max_steps} steps (relative change "
                f"{change:.2e} per window, ufr {m['unbalanced_force_ratio']:.2e}); raise "
                "release.max_steps or loosen release tolerances"
            )
    return Released(eng, m, x0, steps0, elapsed, hist, converged)
