"""The segment stage of a temperature path (issue 23, protocol.path) against exact answers.

Lattices give exact references (to 1e-9); random packings are checked against the similarity
solution within a tolerance derived from the servo's stress tolerance, for contact opening on
cooling, and for bit-for-bit reproducibility (threads, checkpoints)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from cards import Stop, small_card, stop_after

from thermodem import theory
from thermodem.card import ExperimentCard
from thermodem.card.path import PathCard
from thermodem.protocol.api import Checkpoint
from thermodem.protocol.compress import lattice_stage
from thermodem.protocol.path import segment


def lattice_card(kind: str, cells: int = 3) -> ExperimentCard:
    return ExperimentCard.model_validate(
        {
            "name": "lat",
            "samples": [
                {"name": kind, "packing": {"kind": kind, "cells": cells}, "mu_compression": 0.0}
            ],
            "compression": {"p_T_kPa": [100.0]},
            "heating": {"dT_K": [10.0], "modes": ["fix"]},
        }
    )


def run_path(start, card, path, p_T, volume_T, mu, lattice=False, **kw):
    """Every segment of ``path`` from ``start`` (a StageResult): the list of StageResults."""
    out, st, h, T0 = [], start.state, start.history, 0.0
    for T in path.temperatures():
        r = segment(
            st, h, T_start_K=T0, T_end_K=T, path=path, card=card, p_T_measured=p_T,
            volume_T=volume_T, mu=mu, lattice=lattice, **kw,
        )  # fmt: skip
        out.append(r)
        st, h, T0 = r.state, r.history, T
    return out


PATH_T = [30.0, 0.0, -5.0, 0.0, -40.0, 0.0, 50.0, -10.0, 0.0]  # -40 K opens every lattice contact


@pytest.mark.parametrize("kind", ["fcc", "sc"])
@pytest.mark.parametrize("application", ["step", "ramp"])
def test_lattice_fixed_cell_returns_to_p_T_and_follows_eq14(kind, application):
    """A fixed-cell lattice path (heating, cooling, cooling that opens every contact): p is back
    at p_T whenever T = 0 (to 1e-9) and eps_v stays 0; where -40 K opens the contacts p = 0
    with the flag, and the next heating re-makes all of them. Each segment from T = 0 agrees with
    eq. (14) from p_T to 0.1 % (Table 3's accuracy for lattices)."""
    card = lattice_card(kind)
    start = lattice_stage(card.samples[0], card, 100e3)
    p_T, V_T = start.observables["p_kPa"] * 1e3, start.state.volume
    path = PathCard(name="p", temperatures_K=PATH_T, application=application)
    rows = [r.observables for r in run_path(start, card, path, p_T, V_T, 0.35, lattice=True)]
    Z = theory.LATTICES[kind].Z
    for T, o in zip(PATH_T, rows, strict=True):
        assert o["T_end_K"] == T and o["converged"] and o["eps_v"] == 0.0
        if T == 0.0:
            assert abs(o["p_kPa"] * 1e3 - p_T) <= 1e-9 * p_T
            assert o["Z"] == Z
        if T == -40.0:
            assert o["p_kPa"] == 0.0 and o["contacts_open"] and o["Z"] == 0
            assert o["p_eq14_kPa"] == 0.0  # eq. (14) agrees: the mean overlap is gone
    after_open = rows[PATH_T.index(-40.0) + 1]
    assert after_open["new_contacts"] == after_open["n_contacts"] > 0
    from_zero = [o for T0, o in zip([0.0, *PATH_T], rows) if T0 == 0.0 and o["T_end_K"] != -40]
    assert len(from_zero) == 3  # +30, -5, +50
    for o in from_zero:
        assert o["p_kPa"] == pytest.approx(o["p_eq14_kPa"], rel=1e-3)


@pytest.mark.parametrize("kind", ["fcc", "sc"])
def test_lattice_constant_stress_is_the_similarity_solution(kind):
    """At constant stress every length of a lattice grows by (1 + alpha T): eps_v equals
    (1 + alpha T)^3 - 1 to 1e-9 (0 at T = 0) and p stays at p_T to 1e-9, on heating and
    cooling, after any sequence (the scaling is never compounded beyond round-off)."""
    card = lattice_card(kind)
    start = lattice_stage(card.samples[0], card, 100e3)
    p_T, V_T = start.observables["p_kPa"] * 1e3, start.state.volume
    alpha = card.material.alpha_per_K
    path = PathCard(name="p", temperatures_K=PATH_T, boundary="constant_stress")
    for T, r in zip(PATH_T, run_path(start, card, path, p_T, V_T, 0.35, lattice=True), strict=True):
        o = r.observables
        u = alpha * T
        assert o["eps_v_similarity"] == pytest.approx(3 * u + 3 * u * u + u**3, rel=1e-12, abs=0)
        assert abs(o["eps_v"] - o["eps_v_similarity"]) <= 1e-12  # round-off of the volume
        assert abs(o["p_kPa"] * 1e3 - p_T) <= 1e-9 * p_T
        assert o["p_eq14_kPa"] is None and not o["contacts_open"]


def test_release_does_not_move_a_perfect_lattice():
    """The exact shortcut is what the dynamics give: a fixed-cell FCC step run with Release
    dynamics (lattice=False) ends where the no-dynamics answer is, to 1e-9 in p, and a particle
    moves by less than 1e-9 of its radius (there is no unbalanced force to move it)."""
    card = lattice_card("fcc")
    start = lattice_stage(card.samples[0], card, 100e3)
    p_T, V_T = start.observables["p_kPa"] * 1e3, start.state.volume
    path = PathCard(name="p", temperatures_K=[20.0])
    exact = run_path(start, card, path, p_T, V_T, 0.35, lattice=True)[0].observables
    dyn = run_path(start, card, path, p_T, V_T, 0.35)[0].observables
    assert dyn["steps"] > 0 and dyn["converged"]
    assert dyn["p_kPa"] == pytest.approx(exact["p_kPa"], rel=1e-9)
    assert dyn["max_displacement_m"] < 1e-9 * float(start.state.radius0[0])


@pytest.fixture(scope="module")
def frictionless_at_p_T():
    """(card, StageResult) of a 200-sphere frictionless random packing at ~100 kPa, brought to
    equilibrium at T = 0 under constant stress with tolerances 10 x tighter than the tests'
    cards (a 0 -> 0 segment), so that the similarity test starts from rest."""
    from thermodem.protocol.compress import compress_chain

    card = small_card(mu=0.0, p_T_kPa=(100.0,), threads=1)
    comp = card.compression.model_copy(
        update={"stress_tolerance": 2e-4, "unbalanced_force_tolerance": 2e-4}
    )
    card = card.model_copy(update={"compression": comp})
    _, res = list(compress_chain(card.samples[0], card))[-1]
    path = PathCard(name="eq", temperatures_K=[1.0], boundary="constant_stress")
    rest = segment(
        res.state, res.history, T_start_K=0.0, T_end_K=0.0, path=path, card=card,
        p_T_measured=res.observables["p_kPa"] * 1e3, volume_T=res.state.volume, mu=0.0,
    )  # fmt: skip
    return card, rest


@pytest.mark.parametrize("application", ["step", "ramp"])
def test_frictionless_random_packing_follows_the_similarity_solution(
    frictionless_at_p_T, application
):
    """Constant stress, frictionless: eps_v = (1 + alpha T)^3 - 1 within a derived tolerance.

    The servo stops once |p - p_T| < tol p_T (tol = compression.stress_tolerance), at the start
    state and at the end of each segment, so the strain is known up to the strain a stress error
    of 2 tol p_T (both ends) causes. For Hertz contacts F ~ delta^(3/2), so under an affine strain
    eps of each axis dp/p = (3/2) d(delta)/delta = (3/2) d(eps)/eps_c, eps_c = delta/(2R) the
    contact strain: dp/d(eps) = k_aff = (3/2) p/eps_c (measured by the engine,
    `stiffness_dp_deps`, as (1/3V) sum k_n l^2), and eps_v = 3 eps. A random packing is softer
    than affine (non-affine relaxation); we allow a bulk modulus down to half the affine value:

        |eps_v - eps_v_similarity| <= 2 (ends) x 3 (volumetric) x 2 (non-affine) tol p_T / k_aff

    which here is ~4e-7, 3e-4 of the 50 K similarity strain (1.35e-3; measured departures are
    ~5e-8, from step and ramp alike, no contact made or lost): the test fails if the servo holds
    the wrong stress, the radii are compounded, or eps_v is taken from the wrong volume."""
    card, rest = frictionless_at_p_T
    from thermodem.dem.engine import Engine

    p_T, V_T = rest.observables["p_kPa"] * 1e3, rest.state.volume
    k_aff = Engine(rest.state, None).measure()["stiffness_dp_deps"]
    tol = card.compression.stress_tolerance
    bound = 2 * 3 * 2 * tol * p_T / k_aff
    alpha = card.material.alpha_per_K
    eps_c = 1.5 * p_T / k_aff  # the mean contact strain delta/(2R) the bound rests on
    assert 1e-4 < eps_c < 1e-3  # Hertz, small strain: the derivation applies
    temps = [50.0, 0.0, -50.0, 0.0]
    path = PathCard(
        name="cs", temperatures_K=temps, boundary="constant_stress", application=application
    )
    rows = [r.observables for r in run_path(rest, card, path, p_T, V_T, 0.0)]
    for T, o in zip(temps, rows, strict=True):
        assert abs(o["p_kPa"] * 1e3 - p_T) < tol * p_T
        sim = (1.0 + alpha * T) ** 3 - 1.0
        assert abs(o["eps_v"] - sim) <= bound, (T, o["eps_v"], sim, bound)
    assert bound < 0.03 * theory.similarity_strain(alpha, 50.0)


def test_cooling_opens_every_contact_and_reheating_restores_them(random_100kPa):
    """A fixed cell cooled by 200 K (far past the opening point of eq. 14, ~ -60 K here): p = 0,
    Z = 0, contacts_open, every contact lost, no dynamics, no NaN; eq. (14) from the start state
    says open too. Heating back to T = 0 re-makes the contacts at the positions left (every one
    new) and the stress comes back to within 5 % of p_T."""
    card, res = random_100kPa
    card = _with(card, "numerics", threads=1)
    p_T = res.observables["p_kPa"] * 1e3
    path = PathCard(name="cool", temperatures_K=[-200.0, 0.0])
    cold, back = run_path(res, card, path, p_T, res.state.volume, card.release.mu)
    c = cold.observables
    assert c["p_kPa"] == 0.0 and c["Z"] == 0.0 and c["contacts_open"] and c["converged"]
    assert c["lost_contacts"] == res.observables["n_contacts"] and c["steps"] == 0
    assert c["p_eq14_kPa"] == 0.0 and c["dp_kPa"] == pytest.approx(-p_T / 1e3)
    assert all(not (isinstance(v, float) and math.isnan(v)) for v in c.values())
    b = back.observables
    assert not b["contacts_open"] and b["new_contacts"] == b["n_contacts"] > 0
    assert b["p_eq14_kPa"] is None  # no contact at its start: eq. (14) has no state to start from
    assert b["p_kPa"] == pytest.approx(p_T / 1e3, rel=0.05)
    assert b["Z"] > 4.0


def _with(card, section: str, **update):
    return card.model_copy(update={section: getattr(card, section).model_copy(update=update)})


@pytest.mark.parametrize("application", ["step", "ramp"])
def test_one_and_two_threads_give_the_same_bits(random_100kPa, application):
    """A short frictional path (+10 K, back to 0; fixed cell) on 1 and on 2 threads."""
    card, res = random_100kPa
    p_T = res.observables["p_kPa"] * 1e3
    path = PathCard(name="t", temperatures_K=[10.0, 0.0], application=application)
    runs = []
    for threads in (1, 2):
        c = _with(card, "numerics", threads=threads)
        runs.append(run_path(res, c, path, p_T, res.state.volume, c.release.mu))
    for a, b in zip(*runs, strict=True):
        assert np.array_equal(a.state.x, b.state.x) and np.array_equal(a.state.v, b.state.v)
        assert np.array_equal(a.history.ft, b.history.ft)
        assert a.observables["p_kPa"] == b.observables["p_kPa"]
        assert a.observables["steps"] == b.observables["steps"] > 0


@pytest.mark.parametrize("boundary", ["fixed_cell", "constant_stress"])
def test_interrupted_ramp_segment_resumes_bit_for_bit(random_100kPa, tmp_path, boundary):
    """A ramp segment (+20 K), checkpointed at every window/check, interrupted after 2 of them
    and resumed from the file: the same state, history, steps and stress as one run straight
    through, and it went on from the save (not from the start)."""
    card, res = random_100kPa
    card = _with(_with(card, "release", window_steps=200), "numerics", threads=1)
    p_T = res.observables["p_kPa"] * 1e3
    path = PathCard(name="r", temperatures_K=[20.0], application="ramp", boundary=boundary)

    def run(checkpoint=None, progress=None):
        return segment(
            res.state, res.history, T_start_K=0.0, T_end_K=20.0, path=path, card=card,
            p_T_measured=p_T, volume_T=res.state.volume, mu=card.release.mu,
            progress=progress, checkpoint=checkpoint,
        )  # fmt: skip

    ref_calls = []
    ref = run(progress=ref_calls.append)
    assert len(ref_calls) > 3
    ck = Checkpoint(tmp_path / "seg.partial.npz", "task-s", interval_s=0.0)
    with pytest.raises(Stop):
        run(ck, stop_after(2))
    assert ck.load() is not None
    calls = []
    out = run(Checkpoint(ck.path, "task-s", interval_s=1e9), calls.append)
    assert len(calls) < len(ref_calls)  # resumed, not restarted
    o, r = out.observables, ref.observables
    assert o["steps"] == r["steps"] and o["p_kPa"] == r["p_kPa"] and o["eps_v"] == r["eps_v"]
    assert o["max_displacement_m"] == r["max_displacement_m"]
    assert np.array_equal(out.state.x, ref.state.x)
    assert np.array_equal(out.state.v, ref.state.v)
    assert np.array_equal(out.state.radius, ref.state.radius)
    assert np.array_equal(out.history.ft, ref.history.ft)


def test_segment_refuses_radii_that_vanish():
    """|alpha T| >= 1 is refused with the temperature named (no NaN radii)."""
    from thermodem.dem.engine import EngineError

    card = lattice_card("sc")
    start = lattice_stage(card.samples[0], card, 100e3)
    path = PathCard(name="p", temperatures_K=[-1e4])
    bad = _with(card, "material", alpha_per_K=2e-4)
    with pytest.raises(EngineError, match="T_end_K = -10000"):
        run_path(start, bad, path, 100e3, start.state.volume, 0.0, lattice=True)


def test_theory_references_of_a_path():
    """similarity_strain is (1 + alpha T)^3 - 1 (and keeps its digits at tiny alpha T);
    segment_stress from T = 0 is eq. (14) itself, and its radius ratio is exact: a segment A -> 0
    applies 1 + alpha' dT = 1 / (1 + alpha A), so the radii are R_T again; from p_A (the same P)
    the stress comes back to p_T up to eq. (14)'s own approximation (eq. 4 keeps R_T while the
    radius is R_T alpha*, eq. 11 is re-evaluated at p_A: measured 1.1e-3 here); a cooling past the
    opening point gives p = 0 and the flag."""
    a, M, P, p_T = 9e-6, 36.25e9, 8.9, 100e3
    assert theory.similarity_strain(a, 30.0) == pytest.approx((1 + a * 30) ** 3 - 1, rel=1e-12)
    assert theory.similarity_strain(a, -30.0) == pytest.approx((1 - a * 30) ** 3 - 1, rel=1e-12)
    assert theory.similarity_strain(1e-12, 1.0) == pytest.approx(3e-12, rel=1e-11)
    e, Z = 0.35, P * 1.35
    direct = theory.predict(p_T, 30.0, M, theory.packing_variable(e, Z), a)
    seg = theory.segment_stress(p_T, e, Z, 0.0, 30.0, M, a)
    assert seg.p_Pa == direct.p_Pa
    A = 30.0
    assert (1 + a * A) * (1 + a / (1 + a * A) * (0.0 - A)) == pytest.approx(1.0, abs=1e-15)
    back = theory.segment_stress(float(direct.p_Pa), e, Z, A, 0.0, M, a)
    assert float(back.p_Pa) == pytest.approx(p_T, rel=2e-3)
    s = float(theory.mean_overlap(p_T, M, P, 1.0))
    T_open = -s / (2 * a)  # the mean overlap closes at 2 alpha T = -s
    assert theory.segment_stress(p_T, e, Z, 0.0, 1.01 * T_open, M, a).contacts_open
    assert theory.segment_stress(p_T, e, Z, 0.0, 1.01 * T_open, M, a).p_Pa == 0.0
    assert not theory.segment_stress(p_T, e, Z, 0.0, 0.99 * T_open, M, a).contacts_open


def test_a_ramp_takes_its_time_and_ends_on_the_step_radii(random_100kPa):
    """A +10 K fixed-cell ramp at 400 K/s lasts at least 10/400 s of simulated time (the radii
    follow T(t), they do not jump), ends with radii equal bit for bit to the step's (and to
    R_T (1 + 10 alpha)), and relaxes to a converged state in the same cell."""
    card, res = random_100kPa
    card = _with(card, "numerics", threads=1)
    p_T = res.observables["p_kPa"] * 1e3
    out = {}
    for application in ("step", "ramp"):
        path = PathCard(
            name="r", temperatures_K=[10.0], application=application, ramp_rate_K_per_s=400.0
        )
        out[application] = run_path(res, card, path, p_T, res.state.volume, card.release.mu)[0]
    ramp, step = out["ramp"], out["step"]
    alpha = card.material.alpha_per_K
    assert np.array_equal(ramp.state.radius, step.state.radius)
    assert np.array_equal(ramp.state.radius, res.state.radius0 * (1.0 + alpha * 10.0))
    assert ramp.state.time - res.state.time >= 10.0 / 400.0
    assert ramp.observables["converged"] and ramp.observables["eps_v"] == 0.0
    assert ramp.observables["p_kPa"] == pytest.approx(step.observables["p_kPa"], rel=0.05)
