"""`thermodem bench`: engine throughput on the standard dense state, beside LAMMPS if wanted.

The standard state: 5093 glass spheres (R = 0.5 mm, the paper's 20 mm cube at e = 2.0, seed 1),
compressed with the Dense protocol (mu = 0.01) to p = 1000 kPa, then held in a fixed cell with
mu = 0.35 and no damping (so thermodem and LAMMPS do the same work). Prepared once and cached as an
H5MD snapshot. Beside the engine's multi-thread speed-up each round measures the host's ceiling for
it (:mod:`thermodem.bench.ceiling`: the same pair pass on private copies, nothing shared), so a
shortfall can be told apart into the host's and the engine's. This is a benchmark that prints
figures, not a test.

The package is the benchmark's: this module (the timed rounds, the standard state, the JIT times,
LAMMPS beside) and its host-ceiling probe (:mod:`~thermodem.bench.ceiling`). Nothing in a
simulation imports it; it imports the engine (bench -> dem), never the other way.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STANDARD = Path("results") / "bench" / "standard_state.h5"

_JIT_PROBE = """
import time
t0 = time.perf_counter()
import numpy as np
from thermodem import packing
from thermodem.dem.engine import Engine, Damping
st = packing.lattice('fcc', 3, 0.5e-3, spacing=0.999e-3)
for mu in (0.0, 0.35):
    e = Engine(st.copy(), mu=mu, damping=Damping('local', 0.1))
    e.run(10)
    e.measure()
print(time.perf_counter() - t0)
"""


def standard_card():
    from thermodem.card import ExperimentCard

    return ExperimentCard.model_validate(
        {
            "name": "bench",
            "samples": [
                {
                    "name": "dense",
                    "packing": {"kind": "random", "box_side_mm": 20.0, "seed": 1},
                    "mu_compression": 0.01,
                }
            ],
            # damped from the start and the servo's old secant floor, as when the committed
            # standard state was prepared: the benchmark times the same state across versions
            "compression": {
                "p_T_kPa": [1000.0],
                "approach_damping_from": "start",
                "servo_secant_floor": 0.2,
            },
            "heating": {"dT_K": [0.0], "modes": ["fix"]},
            "numerics": {"threads": 1},
        }
    )


def standard_state(path: Path = STANDARD, log=print):
    """(State, ContactHistory) of the standard dense state; prepared and cached on first use."""
    from thermodem.snapshot import read_snapshot, write_snapshot

    if path.exists():
        st, hist, _, _ = read_snapshot(path)
        from thermodem.packing import spatial_order

        order = spatial_order(st)  # as random_packing
        return st.reordered(order), hist.reordered(order)
    from thermodem.protocol.compress import compress_chain

    card = standard_card()
    log(f"preparing the standard state (5093 spheres to 1000 kPa) -> {path}")
    t0 = time.perf_counter()
    res = None
    for _, res in compress_chain(card.samples[0], card):
        pass
    log(
        f"  prepared in {time.perf_counter() - t0:.0f} s: p = {res.observables['p_kPa']:.1f} kPa, "
        f"e = {res.observables['e']:.4f}, Z = {res.observables['Z']:.3f}"
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    write_snapshot(path, res.state, res.history, res.observables, card.model_dump(mode="json"))
    return res.state, res.history


def snapshot_state(path: Path):
    """(State, ContactHistory) of any H5MD snapshot (``bench --state``), in spatial order."""
    from thermodem.packing import spatial_order
    from thermodem.snapshot import read_snapshot

    st, hist, _, _ = read_snapshot(path)
    order = spatial_order(st)
    return st.reordered(order), hist.reordered(order)


def held_engine(state, history, threads: int):
    """An engine on a copy of the standard state as it is timed: held, mu = 0.35, no damping,
    warmed up by 50 steps (kernels from the cache, data in the caches)."""
    from thermodem.dem.engine import Damping, Engine

    eng = Engine(state.copy(), history, mu=0.35, damping=Damping("none", 0.0), threads=threads)
    eng.run(50)
    return eng


def time_engine(state, history, threads: int, steps: int, repeats: int = 3) -> dict:
    """Median wall time of ``steps`` held-state steps (mu = 0.35, no damping) on ``threads``."""
    walls = []
    for _ in range(repeats):
        eng = held_engine(state, history, threads)
        st = eng.state
        r0 = eng.rebuilds
        t0 = time.perf_counter()
        eng.run(steps)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    m = eng.measure()
    return {
        "threads": threads,
        "wall_s": wall,
        "walls_s": walls,
        "steps_per_s": steps / wall,
        "particle_steps_per_s": st.n * steps / wall,
        "rebuilds": eng.rebuilds - r0,
        "pairs": int(eng.pi.size),
        "pair_steps_per_s": int(eng.pi.size) * steps / wall,  # listed pairs x steps
        "contacts": m["n_contacts"],
        "dt_s": eng.dt,
        "skin_m": eng.skin,
        **eng.thread_balance(),  # the last repeat's cuts and thread speeds at its end
    }


def host_ceiling(state, history, threads: int):
    """A `thermodem.bench.ceiling.Ceiling` on the held standard state (mu = 0.35)."""
    from thermodem.bench.ceiling import Ceiling

    return Ceiling(held_engine(state, history, 1), threads)


def jit_times() -> dict:
    """Import + compile + first call of the engine kernels in a fresh interpreter: cold (empty
    Numba cache) and warm (the cache from ``cache=True``)."""
    out = {}
    cold_dir = tempfile.mkdtemp(prefix="thermodem-jit-")
    try:
        for label, env in (
            ("cold", {"NUMBA_CACHE_DIR": cold_dir}),
            ("warm", {"NUMBA_CACHE_DIR": cold_dir}),
        ):
            res = subprocess.run(
                [sys.executable, "-c", _JIT_PROBE],
                capture_output=True,
                text=True,
                env={**os.environ, **env},
                check=True,
            )
            out[label] = float(res.stdout.strip().splitlines()[-1])
    finally:
        shutil.rmtree(cold_dir, ignore_errors=True)
    return out


# newton on: each pair once on a rank, also across the periodic images; the same trajectory as
# newton off to every printed digit, and ~5 % faster on 1 rank (measured here; no change on 2)
LAMMPS_INPUT = """# thermodem bench: the same state, contact law and step in LAMMPS (pair_style granular)
units           si
atom_style      sphere
boundary        p p p
newton          on
comm_modify     vel yes
read_data       {data}
pair_style      granular
# hertz/material E eta_n0 nu; mindlin: k_t from the material, no damping, mu = 0.35
pair_coeff      * * hertz/material {E:.6e} 0.0 {nu} tangential mindlin NULL 0.0 0.35 damping viscoelastic
neighbor        {skin:.6e} bin
neigh_modify    delay 0 every 1 check yes
fix             1 all nve/sphere
timestep        {dt:.6e}
thermo          1000
run             {steps}
"""


def export_lammps(state, directory: Path, dt: float, steps: int, skin: float) -> Path:
    """Write the state as a LAMMPS data file plus an input script timing ``steps`` steps."""
    from thermodem.snapshot import write_lammps_data

    directory.mkdir(parents=True, exist_ok=True)
    data = directory / "standard_state.data"
    write_lammps_data(data, state, scaled_density=True)  # the same masses: the same dynamics
    mat = state.material
    script = directory / "in.bench"
    script.write_text(
        LAMMPS_INPUT.format(
            data=data.name, E=2 * mat.G * (1 + mat.nu), nu=mat.nu, skin=skin, dt=dt, steps=steps
        )
    )
    return script


def run_lammps(script: Path, ranks: int) -> float | None:
    """Loop time [s] of the LAMMPS run, or None if LAMMPS is not installed."""
    lmp = shutil.which("lmp") or shutil.which("lmp_serial")
    if lmp is None:
        return None
    cmd = [lmp, "-in", script.name, "-log", "none", "-screen", "none", "-echo", "none"]
    if ranks > 1:
        mpirun = shutil.which("mpirun")
        if mpirun is None:
            return None
        cmd = [mpirun, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks), *cmd]
    cmd[cmd.index("-screen") + 1] = "lammps.out"
    subprocess.run(cmd, cwd=script.parent, check=True, capture_output=True)
    for line in (script.parent / "lammps.out").read_text().splitlines():
        if line.startswith("Loop time of"):
            return float(line.split()[3])
    return None


def host_info() -> dict:
    """What the figures were measured on: CPU model, logical cores, OS, Python, numpy, Numba."""
    import platform

    import numba
    import numpy

    info = {"model name": platform.processor() or platform.machine()}
    with contextlib.suppress(OSError):  # Linux: the first processor's entries
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if not line.strip():
                break
            key, _, value = line.partition(":")
            info[key.strip()] = value.strip()
    flags = set(info.get("flags", "").split())
    return {
        "cpu": info["model name"],
        # family 25 model 1 is AMD Zen 3 (Milan): the model name alone may not tell the generation
        "cpu_family_model_stepping": [info.get(k) for k in ("cpu family", "model", "stepping")],
        "cache": info.get("cache size"),
        "simd": [f for f in ("avx512f", "avx2", "fma") if f in flags],
        "virtualised": "hypervisor" in flags,
        "logical_cores": os.cpu_count(),
        "os": platform.platform(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "numba": numba.__version__,
    }


def main(
    steps: int = 10000,
    threads: list[int] | None = None,
    lammps: bool = False,
    lammps_dir: Path | None = None,
    jit: bool = True,
    repeats: int = 5,
    log=print,
    state_path: Path | None = None,
) -> dict:
    """Time the engine (and LAMMPS) in ``repeats`` interleaved rounds: on a shared machine the
    load drifts, so every round runs each configuration once, and the figures are medians over
    rounds, the speed-ups medians of the per-round ratios (side by side, same sitting)."""
    import numba

    from thermodem import __version__

    if state_path is None:
        state, history = standard_state(log=log)
    else:
        state, history = snapshot_state(state_path)
        r = state.radius
        log(
            f"state: {state_path} ({state.n} spheres, R {r.min() * 1e3:.4g}-{r.max() * 1e3:.4g} "
            f"mm, {len(state.species_materials)} material(s))"
        )
    threads = threads or sorted({1, numba.config.NUMBA_NUM_THREADS})
    out: dict = {"thermodem": __version__, "n": state.n, "steps": steps, "repeats": repeats}
    out["state"] = "standard" if state_path is None else str(state_path)
    out["host"] = host_info()
    h = out["host"]
    log(
        f"host: {h['cpu']} (family/model/stepping {'/'.join(map(str, h['cpu_family_model_stepping']))}), "
        f"{h['logical_cores']} logical cores"
    )
    out.update(runs=[], rounds=[])
    script = None
    if lammps or lammps_dir:
        tag = "" if state_path is None else f"-{Path(state_path).stem}"
        d = lammps_dir or Path("results") / "bench" / f"lammps{tag}"
        probe = time_engine(state, history, threads[0], 10, repeats=1)  # LAMMPS gets its dt, skin
        script = export_lammps(state, d, probe["dt_s"], steps, probe["skin_m"])
        log(f"LAMMPS data file and input written to {d}")
    configs = [("thermodem", t) for t in threads]
    if lammps and script is not None and (shutil.which("lmp") or shutil.which("lmp_serial")):
        configs += [("lammps", 1), ("lammps", 2)]
    last: dict = {}
    ceiling = host_ceiling(state, history, threads[-1]) if threads[-1] > 1 else None
    for k in range(repeats):
        row = {}
        for code, t in configs:
            if code == "thermodem":
                r = time_engine(state, history, t, steps, repeats=1)
                last[t] = r
                row[f"thermodem_{t}"] = r["wall_s"]
                if ceiling is not None and t == threads[-1]:  # the host's, beside the engine's
                    row[f"ceiling_{t}"] = ceiling.ratio()
            else:
                loop = run_lammps(script, t)
                if loop is not None:
                    row[f"lammps_{t}"] = loop
        out["rounds"].append(row)
        cuts = [
            f"{t} threads: blocks {'|'.join(map(str, last[t]['block_cut']))}, particles "
            f"{'|'.join(map(str, last[t]['particle_cut']))}, speeds "
            + "/".join(f"{v:.2f}" for v in last[t]["thread_speed"])
            for t in threads
            if t > 1
        ]
        log(
            f"round {k + 1}/{repeats}: "
            + ", ".join(f"{c} {w:.2f} s" for c, w in row.items() if not c.startswith("ceiling"))
            + (f" ({'; '.join(cuts)})" if cuts else "")
            + (f"; host ceiling {row[f'ceiling_{threads[-1]}']:.2f}x" if ceiling else "")
        )

    def median_of(key):
        vals = [r[key] for r in out["rounds"] if key in r]
        return statistics.median(vals) if vals else None

    def ratio(num, den):  # speed of num relative to den, per round
        vals = [r[den] / r[num] for r in out["rounds"] if num in r and den in r]
        return statistics.median(vals) if vals else None

    for t in threads:
        wall = median_of(f"thermodem_{t}")
        r = {**last[t], "wall_s": wall, "walls_s": [x[f"thermodem_{t}"] for x in out["rounds"]]}
        r.update(
            steps_per_s=steps / wall,
            particle_steps_per_s=state.n * steps / wall,
            pair_steps_per_s=r["pairs"] * steps / wall,
        )
        out["runs"].append(r)
        log(
            f"thermodem {t} thread(s): {r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s, "
            f"{r['steps_per_s']:.0f} steps/s, {r['pairs'] * steps / wall / 1e6:.2f} M pair-steps/s, "
            f"rebuilds {r['rebuilds']}, pairs {r['pairs']}, contacts {r['contacts']} (median of "
            f"{repeats} rounds)"
        )
    compared = []  # (num, den) of the thermodem ratios quoted, for the fastest rounds below
    if len(threads) > 1:
        compared.append((f"thermodem_{threads[-1]}", f"thermodem_{threads[0]}"))
        out["speedup_threads"] = ratio(*compared[-1])
        log(f"  {threads[-1]}-thread / {threads[0]}-thread speed-up: {out['speedup_threads']:.2f}x")
    ckey = f"ceiling_{threads[-1]}"
    if ceiling is not None and threads[0] == 1:
        # per round: the engine's speed-up over the host's for nothing shared, then the median
        eff = [
            r["thermodem_1"] / r[f"thermodem_{threads[-1]}"] / r[ckey]
            for r in out["rounds"]
            if ckey in r
        ]
        out["host_ceiling"] = median_of(ckey)
        out["speedup_over_ceiling"] = statistics.median(eff)
        log(
            f"  host ceiling: {threads[-1]} threads each running the whole pair pass on private "
            f"copies do {out['host_ceiling']:.2f}x the work a second of one (the most any split could "
            f"reach here); the engine's speed-up is {out['speedup_over_ceiling']:.2f} of it"
        )
    for ranks in (1, 2):
        wall = median_of(f"lammps_{ranks}")
        if wall is None:
            if lammps:
                log(f"LAMMPS {ranks} rank(s): not available")
            continue
        out[f"lammps_{ranks}"] = wall
        log(
            f"LAMMPS {ranks} rank(s): {state.n * steps / wall / 1e6:.2f} M particle-steps/s "
            f"(median {wall:.2f} s)"
        )
        for t in threads:
            q = ratio(f"thermodem_{t}", f"lammps_{ranks}")
            if q is not None and (t == ranks or t == threads[0]):
                compared.append((f"thermodem_{t}", f"lammps_{ranks}"))
                out[f"thermodem_{t}_over_lammps_{ranks}"] = q
                log(f"  thermodem {t} thread(s) / LAMMPS {ranks} rank(s): {q:.2f}x")
    if "lammps_1" in out and "lammps_2" in out:
        out["speedup_lammps_ranks"] = ratio("lammps_2", "lammps_1")
        log(f"  LAMMPS 2-rank / 1-rank speed-up: {out['speedup_lammps_ranks']:.2f}x")
    # the fastest round of each configuration: another tenant's load only ever adds time, so on a
    # contended host the minima estimate each code's own speed better than the medians do
    walls = [key for key in out["rounds"][0] if not key.startswith("ceiling")]
    best = {key: min(r[key] for r in out["rounds"] if key in r) for key in walls}
    out["fastest"] = {"walls_s": best}
    shown = []
    for num, den in compared:
        if num in best and den in best:
            out["fastest"][f"{num}_over_{den}"] = best[den] / best[num]
            shown.append(f"{num} / {den} {best[den] / best[num]:.2f}x")
    if shown:
        log("  fastest rounds: " + ", ".join(shown))
    if jit:
        out["jit"] = jit_times()
        log(
            f"JIT (import + compile + first call): cold {out['jit']['cold']:.1f} s, "
            f"warm {out['jit']['warm']:.1f} s"
        )
    return out
