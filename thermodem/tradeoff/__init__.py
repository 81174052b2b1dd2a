"""`thermodem tradeoff`: what each numerical setting costs and how far it strays, over realisations.

One random sample of a card is prepared (approach -> p_T) and heated (Fix and Release at one dT)
at a ladder of settings, each over k realisations (RSA seeds seed ... seed + k - 1), and each
setting is compared with the highest-fidelity one (the reference): the bias of e_T, Z_T, Fix and
Release dp (in % of the reference mean) and of the eq. (14) differences of Tables 5 and 6 (in
percentage points), each with its 95 % interval and the realisations' own scatter beside it, and
the wall time per realisation. A measurement, not a test. The package, in the order data flows:

* :mod:`~thermodem.tradeoff.ladder`: the rungs (:data:`LADDER`, the time-step ladder, the
  sample-size ladder), one card per rung, the runner, each seed's values read back;
* :mod:`~thermodem.tradeoff.stats`: Student-t quantiles and the paired / Welch intervals (numpy
  only);
* :mod:`~thermodem.tradeoff.analysis`: biases per rung and quantity, ``--target-error``'s pick
  and the card fragment that selects it;
* :mod:`~thermodem.tradeoff.report`: tradeoff.md, tradeoff.json, tradeoff.png.

:func:`main` runs a numerics ladder (the default :data:`LADDER`, or ``timestep_factors``),
:func:`sizes_only` the sample-size ladder; docs/tradeoff.md has the method and the measurements.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from thermodem.tradeoff.analysis import QUANTITIES, Selection, TradeoffError, fragment, select
from thermodem.tradeoff.ladder import LADDER, Rung, timestep_ladder

__all__ = [
    "DEFAULT_K",
    "LADDER",
    "QUANTITIES",
    "Rung",
    "Selection",
    "TradeoffError",
    "fragment",
    "main",
    "select",
    "sizes_only",
    "timestep_ladder",
]

DEFAULT_K = 8  # realisations per rung: t_{0.975,7}/sqrt(8) = 0.84 sd half width (docs/tradeoff.md)


def _run_ladder(
    card: Any,
    sample: Any,
    rungs: list[tuple[int | None, Rung]],
    root: Path,
    k: int,
    p_T_kPa: float,
    dT: float,
    workers: int | None,
    scheduler: str | None,
    event: Any,
) -> list[dict[str, Any]]:
    """Every (N, rung) as a card of k seeds through the runner; a dict per rung with its
    realisations and failed seeds."""
    from thermodem.tradeoff import ladder as ld

    seeds = ld.seeds_of(sample, k)
    cards = [ld.rung_card(card, sample, r, seeds, n, p_T_kPa, dT) for n, r in rungs]
    loads = ld.KernelLoads(root, event)
    outcome = ld.run_cards(cards, root, workers, scheduler, loads)
    loads.save()
    out = []
    for (n, r), c in zip(rungs, cards, strict=True):
        out.append(
            {
                "label": r.label,
                "slug": r.slug,
                "n_particles": n,
                "numerics": r.numerics,
                "tolerance_multiplier": r.tolerance_multiplier,
                "folder": str(outcome.folders[c.name]),
                "realisations": ld.realisations(c, outcome.rows.get(c.name, []), loads.keys),
                "failed": ld.failures(c, outcome),
            }
        )
    return out


def _meta(card_path: Path, sample: Any, n: int | None, p_T_kPa: float, dT: float, k: int,
          design: str) -> dict[str, Any]:  # fmt: skip
    import thermodem
    from thermodem.tradeoff.ladder import seeds_of
    from thermodem.tradeoff.stats import LEVEL

    return {
        "thermodem": thermodem.__version__,
        "card": str(card_path),
        "sample": sample.name,
        "n_particles": n,
        "p_T_kPa": p_T_kPa,
        "dT_K": dT,
        "k": k,
        "seeds": seeds_of(sample, k),
        "design": design,
        "level": LEVEL,
        "wall_s": "sum of the approach, p_T stage, Fix and Release tasks' wall_s (one thread); "
        "kernel_load: a task of it began its worker by loading the Numba kernels (not in the "
        "wall statistics)",
        "units": {"e": "-", "Z": "-", "dp": "kPa", "difference": "% ((dp_eq14 - dp) / dp)",
                  "bias": "% of the reference mean (e, Z, dp); percentage points (difference)"},
    }  # fmt: skip


def _target_lines(
    rungs: list[dict[str, Any]], target: float, compression: dict | None, reference: int = 0
) -> tuple[list[str], dict[str, Any]]:
    """What --target-error found: lines for the log and the .md, and a dict for the .json.
    ``compression``: the card's tolerances (numerics ladder), None for the sample-size ladder."""
    sel = select(rungs, target, reference)
    found = {"target": target, "chosen": sel.chosen["label"] if sel.chosen else None,
             "smallest_target": sel.best_worst, "smallest_target_rung": sel.best_label}  # fmt: skip
    what = "rung" if compression is not None else "N"
    if sel.chosen is None:
        if sel.best_worst is None:
            return [f"Target ±{target:g}: no {what} but the reference completed."], found
        return [
            (
                f"Target ±{target:g} (% / pp): no {what}'s intervals all lie inside it. The "
                f"smallest target any {what} meets is ±{sel.best_worst:.2f} ({sel.best_label}); "
                "only the reference itself meets a smaller one."
            )
        ], found
    r = sel.chosen
    c, ratio = (r.get("cost") or {}).get("mean"), r.get("cost_ratio")
    cost = f"{c:.3g} particle-steps ({ratio:.2f}× fewer) and " if c and ratio else ""
    lines = [
        (
            f"Target ±{target:g} (% / pp): the fastest {what} whose intervals all lie inside it "
            f"is '{r['label']}' ({cost}{r['wall']['mean_s']:.1f} s per realisation, "
            f"{r['speedup']:.1f}× faster than the reference; its largest |bound| "
            f"{r['worst']:.2f}). In a card:"
        ),
        "",
        "```yaml",
        fragment(r, compression)
        if compression is not None
        else f"samples: [{{packing: {{n_particles: {r['n_particles']}}}}}]  # each sample",
        "```",
    ]
    return lines, found


def main(
    card_path: Path,
    sample_name: str | None,
    n_particles: int | None,
    p_T_kPa: float,
    dT: float,
    out: Path,
    k: int = DEFAULT_K,
    timestep_factors: list[float] | None = None,
    target_error: float | None = None,
    ladder: list[Rung] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    event: Any = None,
    log: Any = print,
) -> list[dict[str, Any]]:
    """The numerics ladder (:data:`LADDER`, only ``timestep_factors``, or ``ladder``: its first
    rung the reference) over k realisations, paired by seed, written to
    ``out/tradeoff.{md,json,png}`` (``tradeoff_timestep.*`` for a time-step ladder); the runs
    are cached in ``out/runs/``. Returns the analysed rungs."""
    from thermodem.runner import atomic_write_text
    from thermodem.tradeoff import ladder as ld
    from thermodem.tradeoff import report
    from thermodem.tradeoff.analysis import analyse

    card, sample = ld.load_sample(card_path, sample_name)
    if timestep_factors is not None:
        rungs = ld.timestep_ladder(timestep_factors)
    else:
        rungs = ladder or LADDER
    root = ld.condition_folder(out, sample, n_particles, p_T_kPa, dT)
    rows = _run_ladder(card, sample, [(n_particles, r) for r in rungs], root, k, p_T_kPa, dT,
                       workers, scheduler, event)  # fmt: skip
    analyse(rows, 0, "paired")
    stem = "tradeoff" if timestep_factors is None else "tradeoff_timestep"
    n_text = f"N = {n_particles}" if n_particles else "the card's N"
    meta = _meta(card_path, sample, n_particles, p_T_kPa, dT, k, "paired")
    head = (
        f"Speed against accuracy: {card_path}, sample {sample.name} ({n_text}), p_T "
        f"{p_T_kPa:g} kPa, dT {dT:g} K, k = {k} realisations per rung (seeds "
        f"{sample.packing.seed} to {sample.packing.seed + k - 1}), against the first rung "
        f"(thermodem {meta['thermodem']})."
    )
    md = [head, "", *report.table(rows, 0), "", report.legend("paired")]
    if target_error is not None:
        lines, meta["target_error"] = _target_lines(
            rows, target_error, card.compression.model_dump()
        )
        md += ["", *lines]
    out.mkdir(parents=True, exist_ok=True)
    report.write_json(out / f"{stem}.json", meta, rows)
    atomic_write_text(out / f"{stem}.md", "\n".join(md) + "\n")
    report.pareto(rows, 0, out / f"{stem}.png", f"{sample.name}, {n_text}, k = {k}")
    log("\n".join(md))
    log(f"wrote {out / (stem + '.md')}, {out / (stem + '.json')}, {out / (stem + '.png')}")
    return rows


def sizes_only(
    card_path: Path,
    sample_name: str | None,
    sizes: list[int],
    p_T_kPa: float,
    dT: float,
    out: Path,
    k: int = DEFAULT_K,
    target_error: float | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    event: Any = None,
    log: Any = print,
) -> list[dict[str, Any]]:
    """The sample-size ladder (the card's numerics at each N) over k realisations, each N against
    the largest (Welch: another N is another packing), to ``out/tradeoff_sizes.{md,json,png}``;
    ``target_error``: the smallest-cost N within it of the largest."""
    from thermodem.runner import atomic_write_text
    from thermodem.tradeoff import ladder as ld
    from thermodem.tradeoff import report
    from thermodem.tradeoff.analysis import analyse

    card, sample = ld.load_sample(card_path, sample_name)
    rungs = ld.size_rungs(sizes)
    root = Path(out) / "runs" / f"{sample.name}-sizes-p{p_T_kPa:g}kPa-dT{dT:g}K"
    rows = _run_ladder(card, sample, list(rungs), root, k, p_T_kPa, dT, workers, scheduler, event)
    ref = len(rows) - 1
    analyse(rows, ref, "welch")
    md = [
        (
            f"Sample size: {card_path}, sample {sample.name}, p_T {p_T_kPa:g} kPa, dT {dT:g} "
            f"K, the card's numerics, k = {k} realisations per N (seeds {sample.packing.seed} "
            f"to {sample.packing.seed + k - 1}), against N = {rungs[-1][0]}."
        ),
        "",
        *report.table(rows, ref, first="N"),
        "",
        report.legend("welch"),
    ]
    meta = _meta(card_path, sample, None, p_T_kPa, dT, k, "welch")
    meta["sizes"] = [n for n, _ in rungs]
    if target_error is not None:
        lines, meta["target_error"] = _target_lines(rows, target_error, None, ref)
        md += ["", *lines]
    out.mkdir(parents=True, exist_ok=True)
    report.write_json(out / "tradeoff_sizes.json", meta, rows)
    atomic_write_text(out / "tradeoff_sizes.md", "\n".join(md) + "\n")
    report.pareto(rows, ref, out / "tradeoff_sizes.png", f"{sample.name}, sample size, k = {k}")
    log("\n".join(md))
    return rows
