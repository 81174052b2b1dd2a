"""The trade-off's output files: the markdown table, the raw JSON and the Pareto figure.

* :func:`table` -- one row per rung: mean wall per realisation +- sd, x faster than the
  reference, and per quantity ``bias [95 % interval]``, ``≈0`` where the interval contains 0,
  and the realisations' own sd (for the reference row: its mean and sd); failed rungs last,
  with the first failure;
* :func:`write_json` -- every realisation's raw values beside the statistics, so the intervals
  can be recomputed by hand;
* :func:`pareto` -- one panel per quantity: mean wall per realisation against the bias with its
  interval as error bars, the reference's own scatter (+-1 sd of one realisation) shaded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from thermodem.tradeoff.analysis import QUANTITIES
from thermodem.tradeoff.stats import LEVEL

_JSON_KEYS = ("label", "slug", "n_particles", "numerics", "tolerance_multiplier", "folder", "cost",
              "cost_ratio",
              "realisations", "failed", "wall", "speedup", "stats", "worst")  # fmt: skip
MARK = "≈0"  # the bias's interval contains 0: not distinguishable from 0


def _cell(st: dict[str, Any]) -> str:
    iv = st["interval"]
    mark = f" {MARK}" if iv["contains_zero"] else ""
    return f"{iv['bias']:+.2f} [{iv['lo']:+.2f}, {iv['hi']:+.2f}]{mark}; sd {st['sd_scaled']:.2f}"


def _ref_cell(st: dict[str, Any]) -> str:
    return f"{st['mean']:.4g}; sd {st['sd_scaled']:.2f} {st['unit']}"


def table(rungs: list[dict[str, Any]], reference: int, first: str = "rung") -> list[str]:
    """The markdown table (lines) of analysed rungs; see the module docstring."""
    head = [f"{q.label} [{q.unit}]" for q in QUANTITIES]
    lines = [
        f"| {first} | k | wall / realisation [s] | × faster | particle-steps / realisation "
        "(× fewer) | " + " | ".join(head) + " |",
        "|---" * (5 + len(head)) + "|",
    ]
    order = [reference] + [i for i in range(len(rungs)) if i != reference]
    for i in order:
        r = rungs[i]
        if "stats" not in r:
            continue
        cells = [(_ref_cell if i == reference else _cell)(r["stats"][q.key]) for q in QUANTITIES]
        label = f"{r['label']} (reference)" if i == reference else r["label"]
        w, k = r["wall"], len(r["realisations"])
        wall = f"{w['mean_s']:.1f} ± {w['sd_s']:.1f}" if w["n"] > 1 else f"{w['mean_s']:.1f}"
        if w["n"] != k:
            wall += f" ({w['n']} timed)"
        c, ratio = r.get("cost") or {}, r.get("cost_ratio")
        cost = "—" if not c.get("mean") else f"{c['mean']:.3g}"
        cost += f" ({ratio:.2f})" if ratio else ""
        lines.append(
            f"| {label} | {k} | {wall} | {r['speedup']:.1f} | {cost} | " + " | ".join(cells) + " |"
        )
    for r in rungs:
        if "stats" in r:
            continue
        failed = r.get("failed") or {}
        msg = next(iter(failed.values()), "incomplete").split(";")[0]
        lines.append(
            f"| {r['label']} | {len(r['realisations'])} | {len(failed)} of "
            f"{len(r['realisations'])} stopped | — | — | {msg} |" + " |" * (len(head) - 1)
        )
    return lines


def legend(design: str) -> str:
    """The sentence under the table: what the cells mean."""
    how = (
        "paired by seed (t on k - 1 dof of the k differences)"
        if design == "paired"
        else "Welch (independent samples, Satterthwaite dof)"
    )
    return (
        f"Cells: bias = mean(rung) - mean(reference) [{100 * LEVEL:.0f} % interval, {how}], "
        f"in % of the reference mean (e_T, Z_T, Δp) or percentage points (the eq. (14) "
        f"differences); {MARK}: the interval contains 0; sd: the realisations' own standard "
        "deviation, in the same unit. Reference row: its mean and sd. Wall time: the sum of a "
        "realisation's four tasks (approach, p_T stage, Fix, Release; one thread each), mean ± "
        "sd over the realisations whose tasks did not start a worker by loading the Numba "
        "kernels ('n timed': how many, when not all); it moves with the host's load. "
        "Particle-steps: the time steps of the four tasks times N, mean per realisation, and "
        "how many times fewer than the reference's: the cost no host load changes (the x axis "
        "of tradeoff.png)."
    )


def write_json(path: Path, meta: dict[str, Any], rungs: list[dict[str, Any]]) -> None:
    """``tradeoff.json``: ``meta`` and each rung with its raw realisations and its statistics."""
    from thermodem.runner import atomic_write_json

    out = [{k: r[k] for k in _JSON_KEYS if k in r} for r in rungs]
    atomic_write_json(path, {**meta, "rungs": out})


def pareto(rungs: list[dict[str, Any]], reference: int, path: Path, title: str) -> None:
    """The Pareto figure (PNG): one panel per quantity; see the module docstring."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = rungs[reference]
    done = [(i, r) for i, r in enumerate(rungs) if "stats" in r]
    steps = all((r.get("cost") or {}).get("mean") for _, r in done)
    xlabel = (  # particle-steps: the cost no host load changes; wall time for older records
        "particle-steps per realisation (time steps × N)"
        if steps
        else "wall time per realisation [s] (one core)"
    )
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), sharex=True)
    for ax, q in zip(axes.flat, QUANTITIES, strict=True):
        band = ref["stats"][q.key]["sd_scaled"]
        ax.axhspan(-band, band, color="0.85", zorder=0, label="reference ±1 sd")
        ax.axhline(0.0, color="0.4", lw=0.8)
        for i, r in done:
            iv = r["stats"][q.key]["interval"]
            x = (r.get("cost") or {}).get("mean") or r["wall"]["mean_s"]
            ax.errorbar(
                x, iv["bias"], yerr=iv["half"], fmt="o" if i != reference else "s", ms=4,
                capsize=3, mfc="white" if iv["contains_zero"] else None,
            )  # fmt: skip
            ax.annotate(r["label"], (x, iv["bias"]), fontsize=6, xytext=(4, 2),
                        textcoords="offset points")  # fmt: skip
        ax.set_xscale("log")
        ax.set_title(q.label, fontsize=9)
        ax.set_ylabel(f"bias [{q.unit}]", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel(xlabel, fontsize=8)
    axes.flat[0].legend(fontsize=7, loc="best")
    fig.suptitle(
        f"{title}: bias with its {100 * LEVEL:.0f} % interval (open: contains 0)", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
