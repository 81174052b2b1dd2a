"""The task graph: what a card asks to compute, as tasks with content-addressed keys.

A card expands into tasks (:func:`plan`):

* per random sample a chain ``approach -> p_T1 -> p_T2 ...``, each stage continuing from the
  snapshot of the one before (``protocol.compress.approach`` / ``compress_stage``);
* per lattice sample one independent task per p_T (``protocol.compress.lattice_stage``);
* per p_T snapshot one heating task per dT x mode (``protocol.heat.heat``);
* per p_T snapshot and temperature path a chain of segment tasks (``protocol.path.segment``),
  each the next's parent: segment k takes the state segment k-1 left from T_{k-1} to T_k.

A task's key is the sha256 of exactly the card fields that determine its result, its parent's key
and thermodem's major.minor version (:func:`task_key`, :func:`version_tag`); the name of a sample
is not part of it, nor ``numerics.threads`` (the kernels give the same bits on any thread count),
nor ``numerics.checkpoint_interval_s`` (a resumed stage gives the same bits). The ``*_spec``
helpers cut those execution-only fields out of the card. This module computes nothing and touches
no file. A segment's key hashes the path up to that segment (its temperatures T_1..T_k), its
boundary, application and resolved ramp rate, the release settings (friction included) and, for
a constant-stress path, the compression servo's settings; not the path's name, and not the
temperatures after it (so a later change leaves the earlier segments cached).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import thermodem

if TYPE_CHECKING:
    from thermodem.card import ExperimentCard, SampleCard
    from thermodem.card.path import PathCard


def version_tag(version: str | None = None) -> str:
    """thermodem's major.minor (``0.1`` for 0.1.3): results of equal tags are compatible."""
    parts = (version or thermodem.__version__).split(".")
    return ".".join(parts[:2])


@dataclass
class Task:
    """One unit of work. ``kind``: approach | compress | lattice | heat | segment."""

    key: str
    kind: str
    label: str
    spec: dict[str, Any]  # exactly what the key hashes
    card_name: str
    sample: str
    p_T_kPa: float | None = None  # target stress of the compression stage (None: approach)
    dT_K: float | None = None
    mode: str | None = None
    parent: str | None = None
    path: str | None = None  # segment: the path's name
    segment: int | None = None  # segment: its number on the path, 1-based
    T_start_K: float | None = None  # segment: T_{k-1} - T_0
    T_end_K: float | None = None  # segment: T_k - T_0

    @property
    def writes_snapshot_always(self) -> bool:
        """Compression states are the inputs of later tasks: their snapshots are always kept."""
        return self.kind != "heat"

    def describe(self) -> dict[str, Any]:
        out = {
            "key": self.key,
            "kind": self.kind,
            "label": self.label,
            "card": self.card_name,
            "sample": self.sample,
            "p_T_target_kPa": self.p_T_kPa,
            "dT_K": self.dT_K,
            "mode": self.mode,
            "parent": self.parent,
            "spec": self.spec,
        }
        if self.kind == "segment":
            out.update(path=self.path, segment=self.segment, T_start_K=self.T_start_K)
            out["T_end_K"] = self.T_end_K
        return out


def task_key(spec: dict[str, Any]) -> str:
    """sha256 of the canonical JSON of ``spec`` (sorted keys, no whitespace)."""
    text = json.dumps(spec, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _numerics_spec(card: ExperimentCard) -> dict[str, Any]:
    num = card.numerics.model_dump(mode="json")
    num.pop("threads", None)  # execution only: same bits on any thread count
    num.pop("checkpoint_interval_s", None)  # execution only: a resumed stage gives the same bits
    return num


def _sample_spec(sample: SampleCard) -> dict[str, Any]:
    s = sample.model_dump(mode="json")
    s.pop("name", None)  # a name does not change the physics
    return s


def _compression_spec(card: ExperimentCard) -> dict[str, Any]:
    comp = card.compression.model_dump(mode="json")
    comp.pop("p_T_kPa", None)  # each stage carries its own target (and its parent)
    return comp


def _fmt_kPa(p: float) -> str:
    return f"{p:g} kPa"


def plan(card: ExperimentCard) -> list[Task]:
    """The card's tasks in a topological order (every parent before its children)."""
    shared = {
        "thermodem": version_tag(),
        "material": card.material.model_dump(mode="json"),
        "numerics": _numerics_spec(card),
    }
    out: list[Task] = []
    for sample in card.samples:
        if sample.packing.kind in ("fcc", "sc"):
            stages = _lattice_stages(card, sample, shared)
            out.extend(stages)
        else:
            approach, stages = _compression_chain(card, sample, shared)
            out.append(approach)
            out.extend(stages)
        for st in stages:
            if card.heating is not None:
                out.extend(_heat_tasks(card, st))
            for path in card.paths:
                out.extend(_segment_tasks(card, st, path))
    return out


def _lattice_stages(card: ExperimentCard, sample: SampleCard, shared: dict[str, Any]) -> list[Task]:
    """One independent lattice task per p_T (no parent)."""
    stages: list[Task] = []
    for p in card.compression.p_T_kPa:
        spec = {
            "kind": "lattice",
            "thermodem": shared["thermodem"],
            "material": shared["material"],
            "sample": _sample_spec(sample),
            "numerics": shared["numerics"],
            "p_T_kPa": p,
        }
        stages.append(
            Task(
                task_key(spec),
                "lattice",
                f"{sample.name}: {_fmt_kPa(p)} (lattice)",
                spec,
                card.name,
                sample.name,
                p_T_kPa=p,
            )
        )
    return stages


def _compression_chain(
    card: ExperimentCard, sample: SampleCard, shared: dict[str, Any]
) -> tuple[Task, list[Task]]:
    """The random sample's approach and its chain of compression stages, each the next's parent."""
    sspec = _sample_spec(sample)
    compression = _compression_spec(card)
    spec = {
        "kind": "approach",
        "thermodem": shared["thermodem"],
        "material": shared["material"],
        "sample": sspec,
        "compression": compression,
        "numerics": shared["numerics"],
    }
    approach = Task(
        task_key(spec),
        "approach",
        f"{sample.name}: approach {_fmt_kPa(card.compression.approach_kPa)}",
        spec,
        card.name,
        sample.name,
    )
    parent = approach
    stages: list[Task] = []
    for p in card.compression.p_T_kPa:
        spec = {
            "kind": "compress",
            "thermodem": shared["thermodem"],
            "parent": parent.key,
            "material": shared["material"],
            "sample": sspec,
            "compression": compression,
            "numerics": shared["numerics"],
            "p_T_kPa": p,
        }
        t = Task(
            task_key(spec),
            "compress",
            f"{sample.name}: {_fmt_kPa(p)}",
            spec,
            card.name,
            sample.name,
            p_T_kPa=p,
            parent=parent.key,
        )
        stages.append(t)
        parent = t
    return approach, stages


def _heat_tasks(card: ExperimentCard, st: Task) -> list[Task]:
    """One heating task per dT x mode from the compressed state of stage ``st``."""
    assert card.heating is not None
    release = card.release.model_dump(mode="json")
    out: list[Task] = []
    for dT in card.heating.dT_K:
        for mode in card.heating.modes:
            spec = {
                "kind": "heat",
                "thermodem": version_tag(),
                "parent": st.key,
                "dT_K": dT,
                "mode": mode,
                # Fix builds its engine with the release damping (it changes the
                # unbalanced-force ratio reported, not p); Release uses all of it
                "release_damping": release["damping"],
            }
            if mode == "release":
                spec["release"] = release
                spec["kinetic_energy_ratio_tolerance"] = (
                    card.compression.kinetic_energy_ratio_tolerance
                )
                spec["kinetic_energy_criterion"] = card.compression.kinetic_energy_criterion
            out.append(
                Task(
                    task_key(spec),
                    "heat",
                    f"{st.label.removesuffix(' (lattice)')}, dT {dT:g} K {mode}",
                    spec,
                    card.name,
                    st.sample,
                    p_T_kPa=st.p_T_kPa,
                    dT_K=dT,
                    mode=mode,
                    parent=st.key,
                )
            )
    return out


def _segment_spec(card: ExperimentCard, path: PathCard) -> dict[str, Any]:
    """What every segment of ``path`` shares in its key (besides its parent and temperatures)."""
    spec: dict[str, Any] = {
        "kind": "segment",
        "thermodem": version_tag(),
        "boundary": path.boundary,
        "application": path.application,
        "release": card.release.model_dump(mode="json"),  # dynamics and friction of a segment
        "kinetic_energy_ratio_tolerance": card.compression.kinetic_energy_ratio_tolerance,
        "kinetic_energy_criterion": card.compression.kinetic_energy_criterion,
    }
    if path.application == "ramp":
        rate = path.ramp_rate(card.material.alpha_per_K, card.compression.max_strain_rate_per_s)
        spec["ramp_rate_K_per_s"] = rate
    if path.boundary == "constant_stress":
        spec["compression"] = _compression_spec(card)  # the servo that holds p_T
    return spec


def _segment_tasks(card: ExperimentCard, st: Task, path: PathCard) -> list[Task]:
    """The chain of segment tasks of ``path`` from the p_T state of stage ``st``."""
    shared = _segment_spec(card, path)
    temps = path.temperatures()
    where = st.label.removesuffix(" (lattice)")
    out: list[Task] = []
    parent = st.key
    for k, T_end in enumerate(temps):
        T_start = temps[k - 1] if k else 0.0
        spec = {**shared, "parent": parent, "temperatures_K": temps[: k + 1]}
        t = Task(
            task_key(spec),
            "segment",
            f"{where}, path {path.name} {k + 1}/{len(temps)}: {T_start:+g} -> {T_end:+g} K",
            spec,
            card.name,
            st.sample,
            p_T_kPa=st.p_T_kPa,
            dT_K=T_end - T_start,
            parent=parent,
            path=path.name,
            segment=k + 1,
            T_start_K=T_start,
            T_end_K=T_end,
        )
        out.append(t)
        parent = t.key
    return out
