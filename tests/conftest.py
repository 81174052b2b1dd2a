"""Shared fixtures: small packings made once per session (seconds, not minutes)."""

from __future__ import annotations

import pytest
from cards import small_card


@pytest.fixture(scope="session")
def dense_frictional():
    """(card, StageResult) of a 200-sphere random packing compressed with mu = 0.1 to 10 and
    100 kPa (both stages kept)."""
    from thermodem.protocol.compress import compress_chain

    card = small_card(mu=0.1, p_T_kPa=(10.0, 100.0))
    stages = list(compress_chain(card.samples[0], card))
    return card, stages


@pytest.fixture(scope="session")
def dense_frictionless(dense_frictional):
    """(card, StageResult) of a dense random packing that is stable without friction: the
    100 kPa frictional packing with radii x 1.03 (above frictionless jamming), relaxed with
    mu = 0 under strong local damping until the unbalanced-force ratio is below 1e-7."""
    from thermodem.dem.engine import Damping, Engine
    from thermodem.dem.state import ContactHistory
    from thermodem.protocol.api import StageResult
    from thermodem.protocol.compress import observables

    card, stages = dense_frictional
    st = stages[-1][1].state.copy()
    st.omega[:] = 0.0
    st.v[:] = 0.0
    st.radius0 = st.radius0 * 1.03
    st.radius = st.radius0.copy()
    eng = Engine(st, mu=0.0, damping=Damping("local", 0.7), dt_factor=0.1, threads=1)
    for _ in range(200):
        eng.run(1000)
        m = eng.measure()
        if m["unbalanced_force_ratio"] < 1e-7:
            break
    assert m["unbalanced_force_ratio"] < 1e-7
    st.v[:] = 0.0
    return card, StageResult(st, ContactHistory.empty(), observables(m))


@pytest.fixture(scope="session")
def loose_frictional():
    """(card, StageResult) of the same gas compressed with mu = 0.34 to 100 kPa."""
    from thermodem.protocol.compress import compress_chain

    card = small_card(mu=0.34, p_T_kPa=(10.0, 100.0))
    stages = list(compress_chain(card.samples[0], card))
    return card, stages[-1][1]


@pytest.fixture(scope="session")
def random_100kPa(dense_frictional):
    """(card, StageResult) of the 200-sphere random packing at 100 kPa (mu = 0.1 in
    compression), in the Hertz small-strain range: a realistic packing to analyse."""
    card, stages = dense_frictional
    return card, stages[-1][1]
