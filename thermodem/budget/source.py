"""Loading the packing that ``predict --from`` budgets: a thermodem snapshot or a LAMMPS data file.

:func:`load` tells the two apart (HDF5 or gzip magic bytes, else the extension), reads the file
through :mod:`thermodem.snapshot` (imported here, lazily: it brings h5py) and settles the material
the budget uses -- the snapshot's own, or a named one from :mod:`thermodem.predict`, with single
properties overridden -- recording where it came from in the :class:`Source`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

from thermodem.budget.steps import BudgetError
from thermodem.dem.state import Material, State

# = thermodem.snapshot.validate's, not imported from there: thermodem.snapshot brings h5py
_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
_GZIP_MAGIC = b"\x1f\x8b"


@dataclass
class Source:
    """A packing read from a file, with the material the budget uses and where it came from."""

    path: str
    format: str  # "h5md" | "lammps-data"
    state: State
    material: Material
    material_name: str
    material_origin: str  # "file" | "options" | "file + options"
    recorded: dict[str, Any] = field(default_factory=dict)  # observables stored in the file


def _is_hdf5(path: str) -> bool:
    """By the magic bytes: HDF5, or gzip (a compressed LAMMPS data file) whatever the name; by
    the extension otherwise (a damaged snapshot then gets the snapshot reader's message)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError:
        return False
    if head.startswith(_GZIP_MAGIC):
        return False
    return head == _HDF5_MAGIC or os.path.splitext(path)[1].lower() in (".h5", ".hdf5", ".h5md")


def load(
    path: str | os.PathLike[str],
    material: str | None = None,
    G_GPa: float | None = None,
    nu: float | None = None,
    alpha: float | None = None,
) -> Source:
    """Read a thermodem H5MD snapshot or a LAMMPS data file (``atom_style sphere``, SI units;
    plain or gzip-compressed, told by the magic bytes).

    The material: a snapshot's own (``/parameters/material``) unless ``material`` names one;
    a LAMMPS data file carries none, so ``material`` (default glass, Table 1). ``G_GPa``, ``nu``,
    ``alpha`` override single properties either way. Bad files raise
    :class:`thermodem.snapshot.SnapshotError` naming the file and the field or line."""
    from thermodem import predict as pr
    from thermodem import snapshot

    p = os.fspath(path)
    if not os.path.exists(p):
        raise snapshot.SnapshotError(p, "file", "does not exist")
    if os.path.isdir(p):
        raise snapshot.SnapshotError(p, "file", "is a directory, not a snapshot or data file")
    custom = {"G_GPa": G_GPa, "nu": nu, "alpha_per_K": alpha}
    overrides = {k: v for k, v in custom.items() if v is not None}
    if _is_hdf5(p):
        sentinel = Material()
        state, _history, recorded, _params = snapshot.read_snapshot(p, material=sentinel)
        fmt = "h5md"
        from_file = state.material is not sentinel
    else:
        state = snapshot.read_lammps_data(p)
        fmt, recorded, from_file = "lammps-data", {}, False
    if state.mixed:
        return _mixture_source(p, fmt, state, recorded, material, overrides)
    if from_file and material is None:
        m = state.material
        spec = pr.MaterialSpec(
            name="from the snapshot", G_GPa=m.G / 1e9, nu=m.nu, alpha_per_K=m.alpha
        )
        base = Material(G=m.G, nu=m.nu, density=m.density, alpha=m.alpha)
        origin = "file"
    else:
        spec = pr.material(material, None, None, None)
        base = Material(
            G=spec.G_GPa * 1e9, nu=spec.nu, density=state.material.density, alpha=spec.alpha_per_K
        )
        origin = "options"
    if overrides:
        from thermodem.materials import label

        was = {k: getattr(spec, k) for k in custom}
        name = label(spec.name, was, overrides, tuple(custom))
        spec = pr.MaterialSpec(name=name, **{**was, **overrides})
        base = Material(
            G=spec.G_GPa * 1e9 if G_GPa is not None else base.G,
            nu=spec.nu,
            density=base.density,
            alpha=spec.alpha_per_K,
        )
        origin = "file + options" if origin == "file" else "options"
    _ = spec.M_Pa  # validates G > 0 and -1 < nu < 0.5 (ValueError in the CLI's units)
    if not math.isfinite(base.alpha):
        raise BudgetError(f"alpha = {base.alpha!r} 1/K must be finite")
    state.material = base
    return Source(
        path=p,
        format=fmt,
        state=state,
        material=base,
        material_name=spec.name,
        material_origin=origin,
        recorded=recorded,
    )


def _mixture_source(p, fmt, state, recorded, material, overrides) -> Source:
    """A mixture's snapshot: its species' materials come from the file, never from options."""
    if material is not None or overrides:
        given = ["--material"] * (material is not None) + [f"--{k}" for k in overrides]
        raise BudgetError(
            f"{p} is a mixture of {len(state.materials)} materials (its species' G, nu, alpha "
            f"are in the file): drop {', '.join(given)}"
        )
    return Source(
        path=p,
        format=fmt,
        state=state,
        material=state.material,
        material_name=f"mixture of {len(state.materials)} species, from the snapshot",
        material_origin="file",
        recorded=recorded,
    )
