"""`thermodem tradeoff`: what each numerical setting costs and how far it strays.

One random sample of a card is prepared (approach -> p_T) and heated (Fix and Release at one dT)
at a ladder of settings; each result is compared with the highest-fidelity setting (the
reference): errors in e_T, Z_T, Fix dp and Release dp, and the wall time. Settings vary one knob
at a time from the card's own numerics. This is a measurement, not a test.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from thermodem.card import PRESETS

# (label, numerics overrides, compression-tolerance multiplier, strain-rate multiplier)
LADDER: list[tuple[str, dict[str, Any], float]] = [
    ("reference: s=1e4, dt 0.1, tol/3", {"density_scaling": 1e4, "timestep_factor": 0.1}, 1 / 3),
    ("s=1e4", {"density_scaling": 1e4}, 1.0),
    ("s=1e5 (default)", {"density_scaling": 1e5}, 1.0),
    ("s=1e6", {"density_scaling": 1e6}, 1.0),
    ("dt factor 0.05", {"density_scaling": 1e5, "timestep_factor": 0.05}, 1.0),
    ("dt factor 0.35", {"density_scaling": 1e5, "timestep_factor": 0.35}, 1.0),
    ("dt factor 0.5", {"density_scaling": 1e5, "timestep_factor": 0.5}, 1.0),
    ("rate x3", {"density_scaling": 1e5, "strain_rate_multiplier": 3.0}, 1.0),
    ("tolerances x10", {"density_scaling": 1e5}, 10.0),
    (f"dt factor {PRESETS['fast']['timestep_factor']:g} (fast preset)", dict(PRESETS["fast"]), 1.0),
    ("fast preset + tolerances x10", dict(PRESETS["fast"]), 10.0),
    ("s=1e6, dt 0.35", {"density_scaling": 1e6, "timestep_factor": 0.35}, 1.0),
    ("approach I cap off", {"density_scaling": 1e5, "approach_max_inertial_number": None}, 1.0),
]

TOLERANCES = ("stress_tolerance", "unbalanced_force_tolerance", "kinetic_energy_ratio_tolerance")


def variant(card, sample, numerics: dict, tol_mult: float, n_particles: int | None):
    """The card restricted to one sample with the given numerics and tolerances."""
    c = card.model_copy(deep=True)
    s = sample.model_copy(deep=True)
    if n_particles is not None:
        s.packing = s.packing.model_copy(update={"n_particles": n_particles, "box_side_mm": None})
    c.samples = [s]
    c.numerics = c.numerics.model_copy(update={**numerics, "threads": 1})
    c.compression = c.compression.model_copy(
        update={k: min(getattr(c.compression, k) * tol_mult, 0.1) for k in TOLERANCES}
    )
    return c, s


def run_setting(card, sample, p_T: float, dT: float) -> dict:
    """Prepare to p_T [Pa] and heat by dT [K]: wall time and the four measured quantities."""
    from thermodem.protocol.compress import approach, compress_stage
    from thermodem.protocol.heat import heat

    t0 = time.perf_counter()
    res = approach(sample, card)
    res = compress_stage(res.state.copy(), res.history, p_T, sample, card)
    o = res.observables
    p_meas = o["p_kPa"] * 1e3
    fix = heat(res.state, res.history, dT, "fix", card, p_meas, sample.mu_compression)
    rel = heat(res.state, res.history, dT, "release", card, p_meas, sample.mu_compression)
    return {
        "wall_s": time.perf_counter() - t0,
        "steps": o["steps"],
        "e": o["e"],
        "Z": o["Z"],
        "dp_fix_kPa": fix.observables["dp_kPa"],
        "dp_release_kPa": rel.observables["dp_kPa"],
        "release_steps": rel.observables["steps"],
        "inertial_number_max": o.get("inertial_number_max"),
    }


def errors(row: dict, ref: dict) -> dict:
    out = {}
    for k in ("e", "Z", "dp_fix_kPa", "dp_release_kPa"):
        out[f"err_{k}"] = abs(row[k] - ref[k]) / abs(ref[k])
    out["err_max"] = max(out.values())
    return out


def load_sample(card_path: Path, sample_name: str | None):
    """(card, the named random sample, or the card's first random one)."""
    from thermodem.card import load_card

    card = load_card(card_path)
    randoms = [s for s in card.samples if s.packing.kind == "random"]
    if not randoms:
        raise ValueError(f"{card_path}: the trade-off needs a random sample")
    return card, next((s for s in randoms if s.name == sample_name), randoms[0])


def table_row(first: str, r: dict) -> str:
    """One markdown row: wall time, speed-up and the four relative errors of a result."""
    return (
        f"| {first} | {r['wall_s']:.1f} | {r['speedup_vs_reference']:.1f} | "
        f"{100 * r['err_e']:.2f} % | {100 * r['err_Z']:.2f} % | "
        f"{100 * r['err_dp_fix_kPa']:.2f} % | {100 * r['err_dp_release_kPa']:.2f} % |"
    )


def size_ladder(card, sample, sizes: list[int], p_T: float, dT: float, log=print) -> list[dict]:
    """The card's own numerics at each N; errors against the largest N (finite size and
    sample-to-sample scatter together: what a smaller sample costs in fidelity)."""
    rows = []
    for n in sorted(sizes):
        c, s = variant(card, sample, {}, 1.0, n)
        r = run_setting(c, s, p_T, dT)
        r.update(label=f"N = {n}", n_particles=n)
        rows.append(r)
        log(
            f"N = {n:<6d} {r['wall_s']:7.1f} s  e {r['e']:.4f}  Z {r['Z']:.3f}  "
            f"dp fix {r['dp_fix_kPa']:.4f}  dp release {r['dp_release_kPa']:.4f} kPa"
        )
    ref = rows[-1]
    for r in rows:
        r.update(errors(r, ref))
        r["speedup_vs_reference"] = ref["wall_s"] / r["wall_s"]
    return rows


def main(
    card_path: Path,
    sample_name: str | None,
    n_particles: int | None,
    p_T_kPa: float,
    dT: float,
    out: Path,
    log=print,
) -> list[dict]:
    card, sample = load_sample(card_path, sample_name)
    rows: list[dict] = []
    from thermodem.dem.engine import EngineError

    failed: list[dict] = []
    for label, num, tol in LADDER:
        c, s = variant(card, sample, num, tol, n_particles)
        t0 = time.perf_counter()
        try:
            r = run_setting(c, s, p_T_kPa * 1e3, dT)
        except EngineError as exc:  # a setting too aggressive to run is a result too
            failed.append(
                {
                    "label": label,
                    "numerics": num,
                    "wall_s": time.perf_counter() - t0,
                    "error": str(exc),
                }
            )
            log(f"{label:28s} stopped after {failed[-1]['wall_s']:.1f} s: {exc}")
            continue
        r.update(label=label, numerics=num, tolerance_multiplier=tol)
        rows.append(r)
        log(
            f"{label:28s} {r['wall_s']:7.1f} s  e {r['e']:.4f}  Z {r['Z']:.3f}  "
            f"dp fix {r['dp_fix_kPa']:.4f}  dp release {r['dp_release_kPa']:.4f} kPa"
        )
    ref = rows[0]
    for r in rows:
        r.update(errors(r, ref))
        r["speedup_vs_reference"] = ref["wall_s"] / r["wall_s"]
    out.mkdir(parents=True, exist_ok=True)
    (out / "tradeoff.json").write_text(
        json.dumps(
            {
                "card": str(card_path),
                "sample": sample.name,
                "n_particles": n_particles,
                "p_T_kPa": p_T_kPa,
                "dT_K": dT,
                "rows": rows,
                "failed": failed,
            },
            indent=2,
        )
    )
    md = [
        "| setting | wall [s] | × faster | err e_T | err Z_T | err Fix Δp | err Release Δp |",
        "|---|---|---|---|---|---|---|",
    ]
    md += [table_row(r["label"], r) for r in rows]
    for f in failed:
        md.append(
            f"| {f['label']} | stopped after {f['wall_s']:.1f} | — | "
            f"{f['error'].split(';')[0]} | | | |"
        )
    (out / "tradeoff.md").write_text("\n".join(md) + "\n")
    _pareto(rows, out / "tradeoff.png")
    log("\n".join(md))
    log(f"wrote {out / 'tradeoff.md'}, {out / 'tradeoff.json'}, {out / 'tradeoff.png'}")
    return rows


def _pareto(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for r in rows[1:]:
        ax.scatter(r["wall_s"], 100 * max(r["err_max"], 1e-4))
        ax.annotate(
            r["label"],
            (r["wall_s"], 100 * max(r["err_max"], 1e-4)),
            fontsize=7,
            xytext=(4, 2),
            textcoords="offset points",
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time [s] (one core)")
    ax.set_ylabel("largest error vs reference [%] (e_T, Z_T, Fix Δp, Release Δp)")
    ax.set_title(f"Speed against accuracy (reference: {rows[0]['wall_s']:.0f} s)")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def sizes_only(
    card_path: Path,
    sample_name: str | None,
    sizes: list[int],
    p_T_kPa: float,
    dT: float,
    out: Path,
    log=print,
) -> list[dict]:
    """Only the sample-size ladder, written to ``out/tradeoff_sizes.md`` and ``.json``."""
    card, sample = load_sample(card_path, sample_name)
    rows = size_ladder(card, sample, sizes, p_T_kPa * 1e3, dT, log)
    md = [
        (
            f"Sample size ({card_path}, sample {sample.name}, p_T {p_T_kPa:g} kPa, dT {dT:g} K; "
            f"errors against N = {rows[-1]['n_particles']}):"
        ),
        "",
        "| N | wall [s] | × faster | diff e_T | diff Z_T | diff Fix Δp | diff Release Δp |",
        "|---|---|---|---|---|---|---|",
    ]
    md += [table_row(str(r["n_particles"]), r) for r in rows]
    out.mkdir(parents=True, exist_ok=True)
    (out / "tradeoff_sizes.md").write_text("\n".join(md) + "\n")
    (out / "tradeoff_sizes.json").write_text(json.dumps({"rows": rows}, indent=2))
    log("\n".join(md))
    return rows
