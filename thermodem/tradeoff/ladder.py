"""The ladders of the trade-off and their runs: rungs -> one card per rung -> the runner -> rows.

A :class:`Rung` is a setting: numerics overrides on top of the card's own numerics and a
multiplier on the compression tolerances. :data:`LADDER` varies one knob at a time; its first
rung is the reference (the highest fidelity). :func:`timestep_ladder` is a ladder of time-step
factors alone (the reference: the smallest), :func:`size_cards` the sample-size ladder.

Every rung becomes one :class:`~thermodem.card.ExperimentCard` (:func:`rung_card`) holding k
realisations of the chosen sample, the same sample with RSA seeds seed, seed + 1, ...,
seed + k - 1 (seed: the card's), one p_T, one dT, modes Fix and Release. All the rungs' cards go
through the runner together (:func:`run_cards`): their tasks are spread over the cores (or a Dask
cluster), cached in ``OUT/runs/<condition>/<rung>/``, resumed after a kill; a rerun with a larger
k computes only the new seeds. :func:`realisations` reads each seed's values back from the
summary rows: e_T, Z_T (the p_T stage), Fix and Release dp and their eq. (14) differences, and
the wall time (the sum of its four tasks' ``wall_s``).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from thermodem.card import PRESETS

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard, SampleCard

TOLERANCES = ("stress_tolerance", "unbalanced_force_tolerance", "kinetic_energy_ratio_tolerance")

# what each realisation records (besides seed and wall_s), with the row it comes from
QUANTITIES = (
    "e",
    "Z",
    "dp_fix_kPa",
    "dp_release_kPa",
    "difference_fix_percent",
    "difference_release_percent",
)


@dataclass(frozen=True)
class Rung:
    """One setting: numerics overrides on the card's numerics, compression tolerances x a factor."""

    label: str
    numerics: dict[str, Any] = field(default_factory=dict)
    tolerance_multiplier: float = 1.0

    @property
    def slug(self) -> str:
        """The rung's folder name: its label in lower case, runs of other characters as '-'."""
        return re.sub(r"[^a-z0-9.]+", "-", self.label.lower()).strip("-.") or "rung"


_FAST = PRESETS["fast"]
LADDER: list[Rung] = [
    Rung(
        "reference: s=1e4, dt 0.1, tol/3", {"density_scaling": 1e4, "timestep_factor": 0.1}, 1 / 3
    ),
    Rung("s=1e4", {"density_scaling": 1e4}),
    Rung("s=1e5 (default)", {"density_scaling": 1e5}),
    Rung("s=1e6", {"density_scaling": 1e6}),
    Rung("dt factor 0.05", {"density_scaling": 1e5, "timestep_factor": 0.05}),
    Rung("dt factor 0.35", {"density_scaling": 1e5, "timestep_factor": 0.35}),
    Rung("dt factor 0.5", {"density_scaling": 1e5, "timestep_factor": 0.5}),
    Rung("rate x3", {"density_scaling": 1e5, "strain_rate_multiplier": 3.0}),
    Rung("tolerances x10", {"density_scaling": 1e5}, 10.0),
    Rung(f"dt factor {_FAST['timestep_factor']:g} (fast preset)", dict(_FAST)),
    Rung("fast preset + tolerances x10", dict(_FAST), 10.0),
    Rung("s=1e6, dt 0.35", {"density_scaling": 1e6, "timestep_factor": 0.35}),
    Rung("approach I cap off", {"density_scaling": 1e5, "approach_max_inertial_number": None}),
]


def timestep_ladder(factors: list[float]) -> list[Rung]:
    """Only these time-step factors at the card's other numerics; the smallest is the reference."""
    return [Rung(f"dt factor {f:g}", {"timestep_factor": f}) for f in sorted(set(factors))]


def load_sample(card_path: Path, sample_name: str | None) -> tuple[ExperimentCard, SampleCard]:
    """(card, the named random sample, or the card's first random one); ValueError otherwise."""
    from thermodem.card import load_card

    card = load_card(card_path)
    randoms = [s for s in card.samples if s.packing.kind == "random"]
    if not randoms:
        raise ValueError(f"{card_path}: the trade-off needs a random sample")
    if sample_name is None:
        return card, randoms[0]
    for s in randoms:
        if s.name == sample_name:
            return card, s
    names = ", ".join(s.name for s in randoms)
    raise ValueError(f"{card_path}: no random sample named {sample_name!r} (random: {names})")


def seeds_of(sample: SampleCard, k: int) -> list[int]:
    """The k RSA seeds of the realisations: the sample's seed, seed + 1, ..., seed + k - 1."""
    return [sample.packing.seed + j for j in range(k)]


def rung_card(
    card: ExperimentCard,
    sample: SampleCard,
    rung: Rung,
    seeds: list[int],
    n_particles: int | None,
    p_T_kPa: float,
    dT: float,
) -> ExperimentCard:
    """One card for one rung: the sample once per seed (named ``<sample>.s<seed>``), one p_T, one
    dT, Fix and Release, the rung's numerics and tolerances, one thread per task."""
    from pydantic import ValidationError

    from thermodem.card import ExperimentCard

    data = card.model_dump(mode="json")
    base = sample.model_dump(mode="json")
    if n_particles is not None:
        base["packing"].update(n_particles=n_particles, box_side_mm=None)
    data["name"] = rung.slug
    data["samples"] = [
        {**base, "name": f"{sample.name}.s{seed}", "packing": {**base["packing"], "seed": seed}}
        for seed in seeds
    ]
    comp = data["compression"]
    comp["p_T_kPa"] = [p_T_kPa]
    for k in TOLERANCES:
        comp[k] = min(comp[k] * rung.tolerance_multiplier, 0.1)
    data["heating"] = {**data["heating"], "dT_K": [dT], "modes": ["fix", "release"]}
    data["numerics"] = {**data["numerics"], **rung.numerics, "threads": 1, "preset": None}
    data["output"] = {"directory": "", "snapshots": "none"}  # compression states are kept anyway
    try:
        return ExperimentCard.model_validate(data)
    except ValidationError as exc:  # e.g. an N out of range: the first problem, in one line
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"] if not isinstance(p, int) and p != "random")
        raise ValueError(f"rung {rung.label!r}: {where}: {err['msg']}") from None


def condition_folder(
    out: Path, sample: SampleCard, n_particles: int | None, p_T_kPa: float, dT: float
) -> Path:
    """``OUT/runs/<sample>-n<N>-p<p_T>kPa-dT<dT>K``: the runs of one comparison, a folder a rung."""
    n = "card" if n_particles is None else str(n_particles)
    return Path(out) / "runs" / f"{sample.name}-n{n}-p{p_T_kPa:g}kPa-dT{dT:g}K"


def run_cards(
    cards: list[ExperimentCard],
    root: Path,
    workers: int | None = None,
    scheduler: str | None = None,
    event: Any = None,
) -> Any:
    """Every card through the runner at once (tasks over the cores, cached under ``root``); as
    in ``td.run``, spawned workers do not re-run the calling script."""
    from thermodem.api import _workers_skip_main
    from thermodem.runner import run

    with _workers_skip_main():
        return run([(c, "<tradeoff>") for c in cards], out=root, workers=workers,
                   scheduler=scheduler, event=event)  # fmt: skip


def realisations(
    card: ExperimentCard,
    rows: list[dict[str, Any]],
    kernel_loads: set[str] | frozenset = frozenset(),
) -> list[dict[str, Any]]:
    """One dict per seed of a rung's card, in seed order: seed, complete (all four tasks done),
    wall_s (their sum), steps and particle_steps (time steps of the four, times N),
    ``kernel_load`` (one of its tasks started its worker by loading or compiling the Numba
    kernels: its wall time is not the setting's cost; ``kernel_loads`` holds those tasks' keys)
    and the :data:`QUANTITIES` (missing ones absent)."""
    by_sample: dict[str, dict[str, Any]] = {s.name: {} for s in card.samples}
    for r in rows:
        got = by_sample.get(r["sample"])
        if got is not None:
            got[r["stage"] if r["stage"] != "heat" else r["mode"]] = r
    out = []
    stages = ("approach", "compress", "fix", "release")
    for s in card.samples:
        got = by_sample[s.name]
        rec: dict[str, Any] = {"seed": s.packing.seed, "sample": s.name}
        if "compress" in got:
            rec.update(e=got["compress"]["e"], Z=got["compress"]["Z"])
        for mode in ("fix", "release"):
            if mode in got:
                rec[f"dp_{mode}_kPa"] = got[mode]["dp_kPa"]
                rec[f"difference_{mode}_percent"] = got[mode].get("difference_percent")
        rec["complete"] = all(st in got for st in stages) and all(
            rec.get(q) is not None for q in QUANTITIES
        )
        if rec["complete"]:
            rec["wall_s"] = float(sum(got[st]["wall_s"] or 0.0 for st in stages))
            # the deterministic cost: time steps x spheres, which no host load changes
            rec["steps"] = int(sum(int(got[st].get("steps") or 0) for st in stages))
            rec["particle_steps"] = rec["steps"] * int(got["compress"].get("n_particles") or 0)
            rec["kernel_load"] = any(got[st]["key"] in kernel_loads for st in stages)
        out.append(rec)
    return out


class KernelLoads:
    """The keys of tasks that began their worker by loading or compiling the Numba kernels (the
    runner's ``progress`` event says so), kept in ``<root>/kernel_loads.json`` across runs: such
    a task's wall time holds seconds that are not its setting's. Wraps the run's event."""

    def __init__(self, root: Path, event: Any = None) -> None:
        self.path = Path(root) / "kernel_loads.json"
        self.event = event
        self.keys: set[str] = set()
        if self.path.exists():
            try:
                self.keys = set(json.loads(self.path.read_text()))
            except (OSError, ValueError, TypeError):
                self.keys = set()

    def __call__(self, kind: str, info: dict[str, Any]) -> None:
        if kind == "progress" and info.get("kernels") and "key" in info:
            self.keys.add(info["key"])
        if self.event is not None:
            self.event(kind, info)

    def save(self) -> None:
        from thermodem.runner import atomic_write_json

        self.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_json(self.path, sorted(self.keys))


def failures(card: ExperimentCard, outcome: Any) -> dict[str, str]:
    """Sample name -> the first failure message of its tasks (failed, or skipped after one)."""
    from thermodem.runner import plan

    out: dict[str, str] = {}
    for t in plan(card):
        msg = outcome.failed.get(t.key) or outcome.skip_reasons.get(t.key)
        if msg and t.sample not in out:
            out[t.sample] = f"{t.label}: {msg}"
    return out


def size_rungs(sizes: list[int]) -> list[tuple[int, Rung]]:
    """The sample-size ladder: the card's own numerics at each N (ascending; the reference: the
    largest, last)."""
    return [(n, Rung(f"N = {n}")) for n in sorted(set(sizes))]
