"""Sample preparation (sections 3.1-3.2): initial packings and servo-controlled isotropic compression.

Servo law (dimensionally sound; NOTES.md): under an affine strain eps of each axis a contact's
branch shortens by eps*l, so the packing's tangent stiffness is dp/deps = (1/(3V)) sum_c k_n l^2.
Every check interval the cell is given the strain rate that would close the fraction ``servo_gain``
of the stress error over the next interval, Δeps = gain (p_target - p) / (dp/deps), capped by the
stage's maximum strain rate; in the gas phase (no contacts) the cap alone drives the cell.

Regular lattices need no dynamics: under isotropic stress a perfect lattice deforms affinely, so
the spacing for p_T follows exactly from eqs. (4)-(5) (``packing.lattice_state_for_pressure``).

Longer than ~500 lines on purpose: ``compress_to`` is one loop whose state (streaks, the gas
speed-up, the reached stress, the stage history) is checkpointed and restored as a whole, so a
killed stage resumes bit for bit; split, that state would have to cross function boundaries.
The inertial-number estimates beside it read the same card fields.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING

import numpy as np

from thermodem.dem.engine import Damping, Engine, EngineError
from thermodem.dem.state import ContactHistory, State
from thermodem.protocol.api import Checkpoint, Drive, Progress, StageResult
from thermodem.protocol.history import StageHistory

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard, SampleCard


QUASI_STATIC_I = 1e-3  # inertial numbers below this are the quasi-static regime (GDR MiDi)


def inertial_number(rate: float, diameter: float, rho_s: float, p: float) -> float:
    """I = |eps_dot| d sqrt(rho s / p) of a compression at ``rate`` [1/s] under ``p`` [Pa]."""
    return abs(rate) * diameter * math.sqrt(rho_s / p)


def scaling_for_inertial_number(
    i: float, rate: float, diameter: float, rho: float, p: float
) -> float:
    """The density scaling s at which `inertial_number` (rate, diameter, rho s, p) equals ``i``:
    s = (I / (|eps_dot| d))^2 p / rho, its inverse."""
    return (i / (abs(rate) * diameter)) ** 2 * p / rho


def particle_density(sample: SampleCard, card: ExperimentCard) -> float:
    """The particles' density [kg/m^3]: the material's, or a mixture's solid-volume mean."""
    mix = getattr(sample.packing, "mixture", None)
    return card.material.density_kg_m3 if mix is None else mix.mean_density()


def approach_inertial_number(sample: SampleCard, card: ExperimentCard) -> float:
    """I of the approach at its rate cap, at the approach stress, with its density scaling."""
    comp = card.compression
    return inertial_number(
        comp.approach_max_strain_rate_per_s * card.numerics.strain_rate_multiplier,
        2.0 * sample.packing.radius_m,
        particle_density(sample, card) * approach_scaling(card),
        comp.approach_kPa * 1e3,
    )


def _stage_rate(card: ExperimentCard) -> float:
    """The p_T stages' strain-rate cap [1/s]."""
    return card.compression.max_strain_rate_per_s * card.numerics.strain_rate_multiplier


def _stage_start(card: ExperimentCard, p_T: float) -> float:
    """The stress the p_T stage starts from [Pa]: the previous target (or the approach's)."""
    comp = card.compression
    below = [p for p in [comp.approach_kPa * 1e3, *comp.p_T_Pa] if p < p_T]
    return max(below) if below else p_T


# the gas speed-up keeps impact overlaps below this fraction of R*: a binary collision's outcome
# then differs from the hard-sphere limit by ~1e-3 of the impact speed (~0.3 overlap/R*, test_engine)
SPEEDUP_OVERLAP = 3e-3


def engine_for(
    state: State,
    history: ContactHistory | None,
    mu: float,
    card: ExperimentCard,
    damping: Damping | None = None,
) -> Engine:
    """An engine for ``state`` with the card's numerics (skin, time-step factor, threads)."""
    return Engine(state, history, mu=mu, damping=damping, **engine_numerics(state, card))


def engine_numerics(state: State, card: ExperimentCard) -> dict:
    """The card's engine settings for ``state``: skin [m], time-step factor, threads."""
    num = card.numerics
    return {
        "skin": num.skin_diameters * 2 * float(np.mean(state.radius0)),
        "dt_factor": num.timestep_factor,
        "threads": num.threads,
    }


def damping_of(card_damping) -> Damping:
    return Damping(model=card_damping.model, coefficient=card_damping.coefficient)


def initial_state(sample: SampleCard, card: ExperimentCard) -> State:
    """The sample before compression: a touching lattice or a random gas (section 3.1)."""
    from thermodem import packing

    mat = card.material.to_material()
    pk = sample.packing
    radius = pk.radius_m
    if pk.kind in ("fcc", "sc"):
        st = packing.lattice(pk.kind, pk.cells, radius, material=mat)
    else:
        st = packing.random_packing(
            radius,
            pk.initial_void_ratio,
            pk.seed,
            n_particles=pk.n_particles,
            box_side=None if pk.box_side_mm is None else pk.box_side_mm * 1e-3,
            radius_spread=pk.radius_spread,
            material=mat,
            sizes=pk.sizes,
            mixture=pk.mixture,
        )
    st.density_scale = approach_scaling(card)
    return st


def approach_scaling(card: ExperimentCard) -> float:
    """The density scaling of the approach stage (numerics.approach_density_scaling)."""
    num = card.numerics
    return (
        num.density_scaling
        if num.approach_density_scaling is None
        else num.approach_density_scaling
    )


def stage_scaling(card: ExperimentCard, sample: SampleCard, p_T: float) -> float:
    """The density scaling of the p_T stage [p_T in Pa]: numerics.density_scaling, lowered so that
    the stage's inertial number at its rate cap and starting stress (the previous target) stays
    under numerics.stage_max_inertial_number."""
    num = card.numerics
    s = num.density_scaling
    if num.stage_max_inertial_number is None:
        return s
    s_I = scaling_for_inertial_number(
        num.stage_max_inertial_number,
        _stage_rate(card),
        2.0 * sample.packing.radius_m,
        particle_density(sample, card),
        _stage_start(card, p_T),
    )
    return max(1.0, min(s, s_I))


def rescale_density(state: State, scale: float) -> State:
    """``state`` with density scaling ``scale``: the same path at the new time scale, so
    velocities and angular velocities are multiplied by sqrt(old / new) (kinetic energy kept)."""
    if state.density_scale != scale:
        f = math.sqrt(state.density_scale / scale)
        state.v *= f
        state.omega *= f
        state.density_scale = scale
    return state


def lattice_stage(sample: SampleCard, card: ExperimentCard, p_T: float) -> StageResult:
    """A perfect lattice at the exact spacing for p_T [Pa]: no dynamics (the scene needs none)."""
    from thermodem import packing

    t0 = time.perf_counter()
    mat = card.material.to_material()
    pk = sample.packing
    st = packing.lattice_state_for_pressure(pk.kind, pk.cells, pk.radius_m, p_T, mat)
    st.density_scale = card.numerics.density_scaling
    eng = engine_for(st, None, 0.0, card)
    obs = observables(eng.measure())
    obs.update(
        stage_target_kPa=p_T / 1e3,
        steps=0,
        wall_s=time.perf_counter() - t0,
        method="exact lattice spacing",
    )
    return StageResult(st, ContactHistory.empty(), obs)


def observables(m: dict) -> dict:
    """The scalar record of a measurement, in the paper's units (kPa)."""
    return {
        "p_kPa": m["p"] / 1e3,
        "p_kinetic_kPa": m["p_kinetic"] / 1e3,
        "e": m["void_ratio"],
        "Z": m["Z"],
        "Z_mech": m["Z_mech"],
        "rattler_fraction": m["rattler_fraction"],
        "n_contacts": m["n_contacts"],
        "unbalanced_force_ratio": m["unbalanced_force_ratio"],
        "kinetic_energy_J": m["kinetic_energy"],
        "elastic_energy_J": m["elastic_energy"],
        "max_overlap_ratio": m["max_overlap_ratio"],
        "sigma_kPa": (m["sigma"] / 1e3).tolist(),
    }


def kinetic_ratio(m: dict, which: str) -> float:
    """Kinetic / elastic energy of the loaded particles (two or more contacts) of a measurement:
    ``which`` is 'translational', 'rotational' or 'total'; inf with no elastic energy."""
    if which not in ("translational", "rotational", "total"):
        raise ValueError(f"kinetic energy {which!r}: 'translational', 'rotational' or 'total'")
    if not m["elastic_energy"] > 0:
        return math.inf
    ke = 0.0
    if which != "rotational":
        ke += m["kinetic_energy_loaded_translational"]
    if which != "translational":
        ke += m["kinetic_energy_loaded_rotational"]
    return ke / m["elastic_energy"]


def expected_overlap(p: float, radius: float, M: float, e: float = 0.7, Z: float = 4.0) -> float:
    """Mean overlap at stress p from eq. (11), for the time step before contacts exist."""
    return radius * (3.0 * math.sqrt(2.0) * math.pi / M * (1.0 + e) / Z * max(p, 1.0)) ** (2 / 3)


def speedup_start(speedup: float, state: State, rate: float) -> float:
    """The gas speed-up's starting lambda: ``speedup``, lowered so that impacts stay
    hard-sphere-like, i.e. the Hertz impact overlap at the affine closing speed of neighbours,
    lambda x ``rate`` x d, at most SPEEDUP_OVERLAP R* (overlap ~ v^(4/5))."""
    if speedup <= 1.0:
        return float(speedup)
    r_star = 0.5 * float(np.mean(state.radius0))
    v1 = rate * 4.0 * r_star
    m_star = 0.5 * float(np.mean(state.mass))
    m_soft = state.M_bounds[0]  # the softest species overlaps most
    d1 = (15.0 * m_star * v1 * v1 / (16.0 * m_soft * math.sqrt(r_star))) ** 0.4
    return max(1.0, min(float(speedup), (SPEEDUP_OVERLAP * r_star / d1) ** 1.25))


def compress_to(
    state: State,
    history: ContactHistory | None,
    p_target: float,
    mu: float,
    card: ExperimentCard,
    max_strain_rate: float,
    stage: str,
    progress: Progress | None = None,
    tolerance_factor: float = 1.0,
    checkpoint: Checkpoint | None = None,
    undamped_until_reached: bool = False,
    speedup: float = 1.0,
    speedup_fraction: float = 0.1,
    speedup_min: float = 1.0,
    drive: Drive | None = None,
) -> tuple[StageResult, Engine]:
    """Servo the cell to the isotropic stress ``p_target`` [Pa] and hold it until equilibrium:
    |p - p_target|/p_target, the unbalanced-force ratio and the kinetic/elastic energy ratio all
    under the card's tolerances for ``consecutive_checks`` checks in a row. With
    ``undamped_until_reached`` the cell is first compressed at the rate cap with no damping
    until p first reaches ``p_target``, and the card's damping starts then (section 3.2). With
    ``checkpoint`` the stage saves itself every ``checkpoint.interval_s`` and continues from a
    saved file.

    ``speedup`` > 1 rescales time in the gas (``gas_speedup_max``): the cell is compressed
    lambda times the rate cap with velocities lambda times those of the same path at the cap,
    lambda = min(speedup, sqrt(speedup_fraction p_target / p_1)) with p_1 the gas's stress
    (contact + kinetic) brought back to lambda = 1, never rising; at each fall of lambda the
    velocities are scaled by the ratio and the time step is lambda^(-1/5) times the unscaled
    one (a Hertz impact lambda times faster is that much shorter). For binary Hertz-Mindlin
    collisions this is a change of scale, exact but for the turn of the contact normal during
    an impact (~0.3 overlap/R*, test_engine; overlaps are kept below SPEEDUP_OVERLAP R*, ~2e-3
    at the defaults); the stage cannot end, nor
    its damping start, before lambda is 1.

    ``speedup_min`` < 1 (``numerics.approach_max_inertial_number``, with
    ``undamped_until_reached``) lets lambda fall on below 1, down to ``speedup_min``, as the
    gas's stress rises: where the gas jams it is compressed that much slower with velocities
    that much smaller (with contacts, the same dimensionless path as density scaling
    lambda^2 s: the same inertial number, the same steps per contact period; the time step
    is not enlarged). Damping starts, and lambda is 1 again, when p first reaches
    ``p_target`` at ``speedup_min``.

    ``drive`` (a temperature ramp, protocol.path.Ramp) takes each interval's steps in place of
    ``eng.run``; the stage cannot end before ``drive.done``."""
    comp = card.compression
    num = card.numerics
    t0 = time.perf_counter()
    saved = checkpoint.load() if checkpoint is not None else None
    ok_streak = 0
    reached = not undamped_until_reached
    reached_at = None  # (steps, e) when the undamped compression first reached p_target
    best = None
    last = None
    i_max = 0.0  # largest I = eps_dot d sqrt(rho s / p) once the load is carried (and reached)
    elapsed = 0.0  # wall time of earlier sessions of this stage
    cap = max_strain_rate * num.strain_rate_multiplier
    lam = lam_start = speedup_start(speedup, state, cap)  # time rescaling of the gas (1 = off)
    lam_min = min(1.0, float(speedup_min)) if undamped_until_reached else 1.0
    speedup_steps = 0  # steps taken with lam > 1
    slow_steps = 0  # steps taken with lam < 1 (approach_max_inertial_number)
    if saved is None:
        eng = engine_for(state, history, mu, card, damping_of(comp.damping))
        steps0 = eng.steps
    else:
        eng = Engine.restore(
            saved,
            state.species_materials,
            mu,
            damping_of(comp.damping),
            **engine_numerics(state, card),
        )
        ok_streak, steps0 = int(saved["loop_ints"][0]), int(saved["loop_ints"][1])
        if saved["loop_reached"].size:
            reached_at = (int(saved["loop_reached"][0]), float(saved["loop_reached"][1]))
            reached = True
        i_max, elapsed = float(saved["loop_floats"][0]), float(saved["loop_floats"][1])
        if saved["loop_floats"].size > 2:
            lam, speedup_steps = float(saved["loop_floats"][2]), int(saved["loop_ints"][2])
        if saved["loop_ints"].size > 3:
            slow_steps = int(saved["loop_ints"][3])
        if saved["loop_last"].size:
            last = (float(saved["loop_last"][0]), float(saved["loop_last"][1]))
    damped = eng.damping
    if not reached:
        eng.damping = Damping("none", 0.0)
    state = eng.state
    saved_at = time.perf_counter()
    radius = float(np.mean(state.radius0))
    d_est = expected_overlap(p_target, radius, state.M_bounds[1])  # the stiffest: the least dt
    n_check = num.check_interval_steps
    rho_s = state.mean_density * state.density_scale
    diameter = 2.0 * radius
    hist = StageHistory(n_check, stage, "compression")  # records only (protocol.history)
    if saved is not None:
        hist = StageHistory.restore(saved, n_check, stage, "compression")
    while True:
        if checkpoint is not None and time.perf_counter() - saved_at >= checkpoint.interval_s:
            checkpoint.save(
                {
                    **eng.checkpoint(),
                    "loop_ints": np.array([ok_streak, steps0, speedup_steps, slow_steps]),
                    "loop_reached": np.array(reached_at if reached_at is not None else []),
                    "loop_floats": np.array([i_max, elapsed + time.perf_counter() - t0, lam]),
                    "loop_last": np.array(last if last is not None else []),
                    **hist.arrays(),
                }
            )
            saved_at = time.perf_counter()
        m = eng.measure()
        p = m["p"]
        if lam > lam_min and (lam > 1.0 or not reached):
            p1 = (p + m["p_kinetic"]) / (lam * lam)  # the gas's stress on the path at lam = 1
            new = lam
            if p1 > 0.0:
                new = min(lam, max(lam_min, math.sqrt(speedup_fraction * p_target / p1)))
            if m["max_overlap_ratio"] > 2.0 * SPEEDUP_OVERLAP:  # faster impacts than foreseen
                new = min(
                    new, max(lam_min, lam * (SPEEDUP_OVERLAP / m["max_overlap_ratio"]) ** 1.25)
                )
            if p >= p_target:
                new = lam_min
            if new < lam:
                eng.scale_velocities(new / lam)
                lam = new
                m = eng.measure()
                p = m["p"]
        if not reached and lam == lam_min and p >= p_target:
            reached = True
            reached_at = (eng.steps - steps0, m["void_ratio"])
            lam = 1.0
            eng.damping = damped  # damping is activated while p is held (section 3.2)
        err = p_target - p
        rel = abs(err) / p_target
        ke_ratio = kinetic_ratio(m, comp.kinetic_energy_criterion)
        good = (
            reached
            and lam == 1.0
            and (drive is None or drive.done(eng))
            and rel < comp.stress_tolerance * tolerance_factor
            and m["unbalanced_force_ratio"] < comp.unbalanced_force_tolerance * tolerance_factor
            and ke_ratio < comp.kinetic_energy_ratio_tolerance * tolerance_factor
        )
        ok_streak = ok_streak + 1 if good else 0
        hist.record(m, state, -float(eng.edot[0]), p_target)
        if progress is not None:
            progress(
                {
                    "stage": stage,
                    "p_kPa": p / 1e3,
                    "target_kPa": p_target / 1e3,
                    "e": m["void_ratio"],
                    "Z": m["Z"],
                    "ufr": m["unbalanced_force_ratio"],
                    "steps": eng.steps - steps0,
                    "strain_rate": -float(eng.edot[0]),
                    "ke_ratio": ke_ratio,
                    "speedup": lam,
                }
            )
        if ok_streak >= comp.consecutive_checks:
            best = m
            break
        if eng.steps - steps0 > comp.max_steps_per_stage:
            raise EngineError(
                f"{stage}: no equilibrium after {comp.max_steps_per_stage} steps "
                f"(p = {p / 1e3:.4g} kPa, target {p_target / 1e3:.4g} kPa, "
                f"ufr = {m['unbalanced_force_ratio']:.2e}); raise "
                "compression.max_steps_per_stage or loosen the tolerances"
            )
        dt = eng.update_dt(None if m["n_contacts"] > 0.5 * state.n else d_est)
        if lam > 1.0:
            # impacts lam times faster are lam^(1/5) shorter (Hertz): the same steps per
            # collision as on the path at lam = 1, so the sped-up run is that path rescaled
            eng.dt = dt = dt * lam**-0.2
        k = m["stiffness_dp_deps"]
        # A packing that still rearranges is far softer than its contacts: when compressing
        # towards the target from below, use the secant stiffness dp/deps seen over the last
        # interval, bounded by the contact stiffness (above) and servo_secant_floor of it
        # (below), so the servo does not crawl. Above the target (expanding) the full contact
        # stiffness keeps the step small: a large expansion would un-jam the packing.
        if err > 0.0 and last is not None and last[1] > 0.0:
            k_sec = (p - last[0]) / last[1]
            k = min(k, max(k_sec, comp.servo_secant_floor * k))
        # Below 10 % of the target the packing is a gas or barely jammed: its instantaneous
        # collision stiffness says nothing about the strain still needed, so the cap drives;
        # so it does until p first reaches the target in an undamped approach.
        if reached and k > 0.0 and p > 0.1 * p_target:
            rate = comp.servo_gain * err / k / (n_check * dt)
        else:
            rate = cap * lam
        rate = max(-cap * lam, min(cap * lam, rate))
        if reached and p > 0.1 * p_target:  # a loaded packing (an undamped gas is not one)
            i_max = max(i_max, inertial_number(rate, diameter, rho_s, p))
        eng.set_strain_rate(-rate)  # positive rate compresses
        if drive is None:
            eng.run(n_check)
        else:
            drive.advance(eng, n_check)
        if lam > 1.0:
            speedup_steps += n_check
        elif lam < 1.0:
            slow_steps += n_check
        last = (p, rate * n_check * dt)  # stress before, compressive strain applied
    eng.set_strain_rate(0.0)
    obs = observables(best)
    obs.update(
        stage_target_kPa=p_target / 1e3,
        steps=eng.steps - steps0,
        wall_s=elapsed + time.perf_counter() - t0,
        dt_s=eng.dt,
        mu=mu,
        stress_error=abs(best["p"] - p_target) / p_target,
        ke_ratio=kinetic_ratio(best, comp.kinetic_energy_criterion),
        ke_ratio_rotational=kinetic_ratio(best, "rotational"),
        rebuilds=eng.rebuilds,
        density_scaling=state.density_scale,
        method="servo",
    )
    if speedup > 1.0:
        obs["gas_speedup_max"] = float(speedup)
        obs["gas_speedup_start"] = lam_start  # after the impact-overlap cap
        obs["gas_speedup_steps"] = speedup_steps
    if lam_min < 1.0:
        obs["gas_speedup_min"] = lam_min
        obs["gas_slow_steps"] = slow_steps
    if undamped_until_reached:
        obs["undamped_steps"] = reached_at[0]
        obs["e_when_reached"] = reached_at[1]
    obs["inertial_number_max"] = i_max  # measured; the undamped approach: once p >= p_target
    if eng.warnings:
        obs["warnings"] = "; ".join(eng.warnings)
    return StageResult(state, eng.history(), obs, {"stage_history": hist.finish()}), eng


def implied_inertial_numbers(card: ExperimentCard, sample: SampleCard) -> list[tuple[str, float]]:
    """(phase, I) of each loaded compression phase of a random sample, a priori: I = rate x d x
    sqrt(rho s / p) at the phase's rate cap and reference stress (the approach stress for the
    approach's jamming and hold, the previous target for a p_T stage), with its density scaling."""
    d = 2.0 * sample.packing.radius_m
    rho = particle_density(sample, card)
    i_hold = approach_inertial_number(sample, card)
    out = []
    if card.compression.approach_damping_from == "reached":
        out.append(("approach: jamming", i_hold * approach_speedup_min(sample, card)))
    out.append(("approach: damped hold", i_hold))
    for p in card.compression.p_T_Pa:
        rho_s = rho * stage_scaling(card, sample, p)
        i = inertial_number(_stage_rate(card), d, rho_s, _stage_start(card, p))
        out.append((f"{p / 1e3:g} kPa", i))
    return out


def inertial_warnings(card: ExperimentCard) -> list[str]:
    """Warnings for the loaded compression phases of the card's random samples that depart from
    the quasi-static range (a-priori I > QUASI_STATIC_I) where the user can act, one per phase;
    each says what to change. Not warned: the damped hold of an approach that jams under its cap
    (``approach_damping_from: reached``; the hold starts jammed, its I at the rate cap is
    deliberate and measured), and a phase whose cap the card sets to null (the card leaves that
    phase uncapped on purpose: the sensitivity studies). docs/numerics.md, 'The quasi-static
    warnings'."""
    seen: dict[tuple[str, float, str], list[str]] = {}
    for sample in card.samples:
        if sample.packing.kind != "random":
            continue
        for phase, i in implied_inertial_numbers(card, sample):
            hint = _inertial_hint(card, sample, phase) if i > QUASI_STATIC_I else None
            if hint is not None:
                seen.setdefault((phase, round(i, 12), hint), []).append(sample.name)
    return [
        f"{', '.join(names)}: {phase}: inertial number at the rate cap I = {i:.3g} > "
        f"{QUASI_STATIC_I:g}, beyond the quasi-static range: {hint} "
        "(docs/numerics.md, 'The quasi-static warnings')"
        for (phase, i, hint), names in seen.items()
    ]


def _inertial_hint(card: ExperimentCard, sample: SampleCard, phase: str) -> str | None:
    """What the user can change to bring ``phase`` (a name of implied_inertial_numbers) back to
    the quasi-static range; None where the departure is deliberate (inertial_warnings)."""
    num = card.numerics
    if phase == "approach: damped hold":
        if card.compression.approach_damping_from == "reached":
            return None  # starts jammed (under approach_max_inertial_number): deliberate
        return (
            "the approach is damped from the start, so the gas jams at this I; lower "
            "compression.approach_max_strain_rate_per_s or numerics.approach_density_scaling, "
            "or set compression.approach_damping_from: reached"
        )
    if phase == "approach: jamming":
        if num.approach_max_inertial_number is None:
            return None  # the card leaves the jamming uncapped on purpose
        return (
            f"lower numerics.approach_max_inertial_number (here {num.approach_max_inertial_number:g}"
            f") to {QUASI_STATIC_I:g} or less (default 3e-4)"
        )
    if num.stage_max_inertial_number is None:
        return None  # the card leaves its p_T stages uncapped on purpose
    if num.stage_max_inertial_number > QUASI_STATIC_I:
        return (
            f"lower numerics.stage_max_inertial_number (here {num.stage_max_inertial_number:g}) "
            f"to {QUASI_STATIC_I:g} or less (default 3e-4)"
        )
    return (
        "the stage's rate cap exceeds it even at density scaling 1; lower "
        "compression.max_strain_rate_per_s or numerics.strain_rate_multiplier"
    )


def compress_chain(
    sample: SampleCard,
    card: ExperimentCard,
    progress: Progress | None = None,
):
    """Yield (p_T [Pa], StageResult) for each p_T of the card in ascending order, each stage
    continuing from the previous one (1 kPa -> 10 -> 100 -> 1000 kPa)."""
    comp = card.compression
    targets = [p * 1e3 for p in comp.p_T_kPa]
    if sample.packing.kind in ("fcc", "sc"):
        for p in targets:
            yield p, lattice_stage(sample, card, p)
        return
    res = approach(sample, card, progress)
    for p in targets:
        res = compress_stage(res.state.copy(), res.history, p, sample, card, progress)
        yield p, res


def approach(
    sample: SampleCard,
    card: ExperimentCard,
    progress: Progress | None = None,
    checkpoint: Checkpoint | None = None,
):
    """From the random gas to the approach stress (1 kPa in the paper) at the approach rate."""
    comp = card.compression
    res, _ = compress_to(
        initial_state(sample, card),
        None,
        comp.approach_kPa * 1e3,
        sample.mu_compression,
        card,
        comp.approach_max_strain_rate_per_s,
        f"{sample.name}: approach",
        progress,
        tolerance_factor=comp.approach_tolerance_factor,
        checkpoint=checkpoint,
        undamped_until_reached=comp.approach_damping_from == "reached",
        speedup=comp.gas_speedup_max,
        speedup_fraction=comp.gas_speedup_pressure_fraction,
        speedup_min=approach_speedup_min(sample, card),
    )
    return res


def approach_speedup_min(sample: SampleCard, card: ExperimentCard) -> float:
    """The floor of the gas time rescaling lambda in the undamped approach
    (numerics.approach_max_inertial_number): lambda x the rate cap gives that inertial number
    I = lambda eps_dot d sqrt(rho s / p_a) at the approach stress; 1 when unset or above."""
    i_max = card.numerics.approach_max_inertial_number
    if i_max is None:
        return 1.0
    return min(1.0, i_max / approach_inertial_number(sample, card))


def compress_stage(
    state: State,
    history: ContactHistory,
    p_T: float,
    sample: SampleCard,
    card: ExperimentCard,
    progress: Progress | None = None,
    checkpoint: Checkpoint | None = None,
) -> StageResult:
    """One p_T stage from the previous stage's state. A fresh engine per stage, so a stage run
    from a snapshot gives the same bits as one run straight through."""
    state = rescale_density(state, stage_scaling(card, sample, p_T))
    res, _ = compress_to(
        state,
        history,
        p_T,
        sample.mu_compression,
        card,
        card.compression.max_strain_rate_per_s,
        f"{sample.name}: {p_T / 1e3:g} kPa",
        progress,
        checkpoint=checkpoint,
    )
    return res
