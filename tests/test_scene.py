"""Model only what a scene requires: each shortcut gives the same numbers as the general path."""

from __future__ import annotations

import numpy as np
from cards import small_card

from thermodem.dem.engine import Damping, Engine
from thermodem.protocol.heat import heat
from thermodem.runner import plan


def test_frictionless_kernel_equals_general_kernel_bitwise(dense_frictionless):
    """At mu = 0 the specialised kernel (no tangential history, no rotations) gives the same
    bits as the general frictional kernel run at mu = 0."""
    _, res = dense_frictionless
    out = []
    for general in (False, True):
        st = res.state.copy()
        st.v[:] = np.random.default_rng(4).normal(scale=1e-5, size=st.v.shape)
        eng = Engine(st, mu=0.0, damping=Damping("local", 0.1), threads=1, general_kernel=general)
        eng.run(3000)
        out.append((st.x.copy(), st.v.copy(), eng.measure()["p"]))
    assert np.array_equal(out[0][0], out[1][0])
    assert np.array_equal(out[0][1], out[1][1])
    assert out[0][2] == out[1][2]


def test_fix_runs_no_dynamics(dense_frictional):
    card, stages = dense_frictional
    _, res = stages[-1]
    h = heat(res.state, res.history, 10.0, "fix", card, res.observables["p_kPa"] * 1e3, 0.1)
    assert h.observables["steps"] == 0
    assert np.array_equal(h.state.x, res.state.x)  # not a single position moved
    assert np.array_equal(h.state.v, res.state.v)


def test_fix_only_card_plans_no_release_and_lattices_no_dynamics():
    card = small_card().model_copy(deep=True)
    card.heating.modes = ["fix"]
    tasks = plan(card)
    assert tasks and all(t.mode != "release" for t in tasks)
    lattice = small_card().model_copy(deep=True)
    lattice.samples[0] = lattice.samples[0].model_validate(
        {"name": "fcc", "packing": {"kind": "fcc", "cells": 3}, "mu_compression": 0.0}
    )
    kinds = {t.kind for t in plan(lattice)}
    assert "approach" not in kinds and "compress" not in kinds and "lattice" in kinds
