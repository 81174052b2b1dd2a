"""The host-ceiling probe of `thermodem bench` (`thermodem.bench.ceiling`) times the engine's real
pair pass: each private copy sums the engine's forces and torques (to rounding), and the bench
reports the ceiling beside the speed-up."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from thermodem.bench.ceiling import Ceiling
from thermodem.dem.engine import Damping, Engine


@pytest.mark.parametrize("block_pairs", [None, 32])
def test_private_passes_compute_the_engines_forces(dense_frictional, monkeypatch, block_pairs):
    """Each thread's private accumulator, with its slot rows added (in block order, as the
    particle pass does), holds its number of passes times the engine's forces and torques to
    1e-12 of the largest contact force, with the list as one block and as 16 (slots in use):
    the stored tangential forces are only rotated (dt = 0), so every pass repeats the same
    contacts' work (they stay the engine's to rounding; a rotation repeated is not bitwise
    idempotent, so neither are the forces)."""
    from thermodem.dem import neighbors

    if block_pairs is not None:
        monkeypatch.setattr(neighbors, "BLOCK_PAIRS", block_pairs)
    _, stages = dense_frictional
    res = stages[-1][1]
    st = res.state.copy()
    st.v[:] = np.random.default_rng(5).normal(scale=1e-6, size=st.v.shape)
    eng = Engine(st, res.history, mu=0.35, damping=Damping("none", 0.0), threads=1)
    eng.run(200)
    eng.evaluate()  # forces at the current configuration, dt = 0
    nt = min(2, numba.config.NUMBA_NUM_THREADS)
    ceiling = Ceiling(eng, nt)  # its first pass (thread 0, from the constructor)
    ceiling.run(nt, 1)  # one more on every thread
    times = ceiling.run(nt, 2)
    assert times.shape == (nt,) and np.all(times > 0.0)
    ft, acc, _, _ = ceiling._private
    n = st.n
    for t in range(nt):
        passes = 4 if t == 0 else 3  # acc was never cleared: a multiple of one pass's sums
        a = acc[t].reshape(-1, 6).copy()
        for e in range(eng.rrow.size):
            a[eng.rpart[e]] += a[eng.rrow[e]]
        np.testing.assert_allclose(
            a[:n, :3], passes * eng.F, rtol=0, atol=1e-12 * np.abs(eng.pf).max()
        )
        np.testing.assert_allclose(
            a[:n, 3:], passes * eng.T, rtol=0, atol=1e-12 * np.abs(eng.pf).max() * st.radius.max()
        )
        np.testing.assert_allclose(ft[t].reshape(-1, 3), eng.ft, rtol=1e-12, atol=0)
    assert nt == 1 or ceiling.ratio(reps=2, pairs=1) > 0.0
    with pytest.raises(ValueError, match=r"threads = \d+: the probe holds copies"):
        ceiling.run(nt + 1, 1)


def test_bench_quotes_the_ceiling_beside_the_speed_up(monkeypatch):
    """`thermodem bench` on the committed standard state, two short rounds: each round carries
    the host's ceiling, the summary quotes its median and the median of the per-round ratios
    (speed-up / ceiling), and the fastest-round walls hold walls only."""
    import statistics
    from pathlib import Path

    from thermodem import bench

    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 threads")
    path = Path(__file__).resolve().parents[1] / bench.STANDARD
    assert path.exists()  # committed: never prepared here
    load = bench.standard_state
    monkeypatch.setattr(bench, "standard_state", lambda log=print: load(path, log))
    lines = []
    out = bench.main(steps=20, threads=[1, 2], jit=False, repeats=2, log=lines.append)
    rounds = out["rounds"]
    assert len(rounds) == 2 and all(r["ceiling_2"] > 0.0 for r in rounds)
    assert out["host_ceiling"] == pytest.approx(statistics.median(r["ceiling_2"] for r in rounds))
    eff = [r["thermodem_1"] / r["thermodem_2"] / r["ceiling_2"] for r in rounds]
    assert out["speedup_over_ceiling"] == pytest.approx(statistics.median(eff))
    assert set(out["fastest"]["walls_s"]) == {"thermodem_1", "thermodem_2"}
    assert any("host ceiling" in s for s in lines)
    assert out["runs"][0]["pairs"] == out["runs"][1]["pairs"] > 20000  # the 5093-sphere state


def test_bench_names_the_host_it_measured_on():
    """Every timing is quoted with its CPU: bench.json carries the model, its family/model/stepping
    and the core count, read from the machine itself."""
    import os

    from thermodem.bench import host_info

    h = host_info()
    assert h["logical_cores"] == os.cpu_count()
    assert isinstance(h["cpu"], str) and h["cpu"]
    if os.path.exists("/proc/cpuinfo"):
        from pathlib import Path

        first = Path("/proc/cpuinfo").read_text().split("\n\n")[0]
        assert f"model name\t: {h['cpu']}" in first
        assert h["cpu_family_model_stepping"][0] is not None
