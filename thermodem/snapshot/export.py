"""Exporting a snapshot for external viewers: extended XYZ, LAMMPS data / dump (+ contacts), XDMF.

:func:`export` reads a snapshot once (state, contact network, per-particle stress, Z, rattler
flag from :mod:`thermodem.snapshot.particles`) and writes one of :data:`FORMATS`:

- ``extxyz``: one frame of extended XYZ (OVITO, ASE): the box as the periodic ``Lattice``,
  columns species (``X``), pos, radius, velo, omega, coordination, rattler and sigma (9 values,
  row-major, the particle's Love-Weber stress [Pa], compression positive), and for a mixture
  ``material`` (its species, 1, 2, ...). The column for Z is
  called ``coordination`` because ASE reads a ``Z`` column as atomic numbers, and the stress
  ``sigma`` because ASE takes a ``stress`` column for its own per-frame stress.
- ``lammps-data``: :func:`~thermodem.snapshot.lammps.write_lammps_data` (``atom_style sphere``).
- ``lammps-dump``: a LAMMPS text dump of the atoms (``id type radius x y z vx vy vz omegax ...
  i_coordination i_rattler d_sxx d_sxy ... d_szz``: the extra columns carry LAMMPS's prefixes
  for custom per-atom data, which ASE keeps; read_dump, OVITO, ASE) and beside it
  ``<name>.contacts<suffix>``, a ``dump local`` of the contacts labelled BONDS with OVITO's
  columns ``ParticleIdentifiers.1 ParticleIdentifiers.2`` (LAMMPS ids = index + 1; OVITO's
  bond property names), ``normal_force`` [N], ``fx fy fz`` (force on 1 from 2) [N], ``lx ly lz``
  (branch x_2 - x_1, minimum image) [m] and ``overlap`` [m], for OVITO's Load trajectory.
- ``xdmf``: :func:`thermodem.snapshot.xdmf.write_xdmf` (ParaView, meshio).

All numbers are SI and written with ``repr`` (they read back bit for bit). Every output is written
atomically; a bad snapshot raises :class:`~thermodem.snapshot.validate.SnapshotError`, a bad
format or destination :class:`ExportError` (both ValueError, one line naming the cause).
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from thermodem._atomic import atomic_write_bytes
from thermodem.dem.state import State
from thermodem.snapshot.particles import ContactNetwork, load_network, particle_quantities
from thermodem.snapshot.validate import PathLike

FORMATS = {"extxyz": ".extxyz", "lammps-data": ".data", "lammps-dump": ".dump", "xdmf": ".xdmf"}


class ExportError(ValueError):
    """An export cannot be done: unknown format, unwritable destination, unsupported option."""


def companion(path: Path, tag: str, suffix: str | None = None) -> Path:
    """``run.dump`` -> ``run.<tag>.dump`` (``suffix`` replaces the file's own)."""
    return path.with_name(f"{path.stem}.{tag}{path.suffix if suffix is None else suffix}")


def destination(snapshot: PathLike, fmt: str, out: PathLike | None) -> Path:
    """Where an export goes: ``out`` (a file, or a folder for the default name), default the
    snapshot's name with the format's suffix beside it; its folder must exist."""
    if fmt not in FORMATS:
        raise ExportError(f"unknown export format {fmt!r}: one of {', '.join(FORMATS)}")
    snap = Path(snapshot)
    default = snap.with_suffix(FORMATS[fmt]).name
    if out is None:
        path = snap.with_name(default)
    else:
        path = Path(out)
        if path.is_dir():
            path = path / default
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ExportError(f"cannot write {path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ExportError(f"cannot write {path}: folder {parent} is not writable")
    if path.exists() and path.resolve() == snap.resolve():
        raise ExportError(f"cannot write {path}: it is the snapshot itself")
    return path


def _columns(cols: Sequence[np.ndarray]) -> list[str]:
    """Rows of space-separated values; each array's trailing axes become columns; floats as
    repr (round trip), integers as integers, strings as they are."""
    parts: list[list[str]] = []
    for col in cols:
        arr = np.asarray(col)
        flat = arr.reshape(arr.shape[0], -1)
        for k in range(flat.shape[1]):
            c = flat[:, k]
            if c.dtype.kind == "f":
                parts.append([repr(float(v)) for v in c])
            elif c.dtype.kind in "iub":
                parts.append([str(int(v)) for v in c])
            else:
                parts.append([str(v) for v in c])
    return [" ".join(row) for row in zip(*parts, strict=True)]


def _write_text(path: Path, lines: list[str]) -> None:
    try:
        atomic_write_bytes(path, ("\n".join(lines) + "\n").encode("ascii"))
    except OSError as exc:
        raise ExportError(f"cannot write {path}: {exc.strerror or exc}") from None


def extxyz_lines(state: State, q: dict[str, np.ndarray]) -> list[str]:
    """One extended-XYZ frame of ``state`` with the per-particle quantities ``q``."""
    a, b, c = (repr(float(v)) for v in state.box)
    props = (
        "species:S:1:pos:R:3:radius:R:1:velo:R:3:omega:R:3:coordination:I:1:rattler:I:1:sigma:R:9"
    )
    cols = [np.full(state.n, "X"), state.x, state.radius, state.v, state.omega]
    cols += [q["coordination"], q["rattler"], q["stress"]]
    if state.mixed:  # a mixture: each particle's species, 1, 2, ... (ASE needs "X" as species)
        props += ":material:I:1"
        cols.append(state.species + 1)
    header = (
        f'Lattice="{a} 0.0 0.0 0.0 {b} 0.0 0.0 0.0 {c}" Properties={props} pbc="T T T" '
        f"Time={float(state.time)!r} step={int(state.step)} units=SI"
    )
    rows = _columns(cols)
    return [str(state.n), header, *rows]


def _dump_header(state: State, count: str, n: int, item: str, names: str) -> list[str]:
    lines = ["ITEM: TIMESTEP", str(int(state.step)), f"ITEM: NUMBER OF {count}", str(n)]
    lines.append("ITEM: BOX BOUNDS pp pp pp")
    lines += [f"0.0 {float(L)!r}" for L in state.box]
    return [*lines, f"ITEM: {item} {names}"]


EXTRA_COLUMNS = "i_coordination i_rattler"  # LAMMPS's prefixes for custom per-atom data
STRESS_COLUMNS = " ".join(f"d_s{a}{b}" for a in "xyz" for b in "xyz")


def dump_atom_lines(state: State, q: dict[str, np.ndarray]) -> list[str]:
    """A LAMMPS text dump (style custom) of the atoms: ids 1..N, type 1 (a mixture: its species
    + 1)."""
    names = f"id type radius x y z vx vy vz omegax omegay omegaz {EXTRA_COLUMNS} {STRESS_COLUMNS}"
    ids = np.arange(1, state.n + 1)
    rows = _columns(
        [ids, state.species + 1, state.radius, state.x, state.v, state.omega]
        + [q["coordination"], q["rattler"], q["stress"]]
    )
    return _dump_header(state, "ATOMS", state.n, "ATOMS", names) + rows


def dump_local_lines(state: State, net: ContactNetwork) -> list[str]:
    """A LAMMPS ``dump local`` of the contacts, labelled BONDS, with OVITO's column names."""
    names = "ParticleIdentifiers.1 ParticleIdentifiers.2 normal_force fx fy fz lx ly lz overlap"
    dist = np.sqrt(np.sum(net.branch * net.branch, axis=1))
    overlap = state.radius[net.i] + state.radius[net.j] - dist
    rows = _columns([net.i + 1, net.j + 1, net.normal_force, net.force_on_i, net.branch, overlap])
    return _dump_header(state, "BONDS", len(net), "BONDS", names) + rows


def _lammps_data(path: Path, state: State, scaled_density: bool | None) -> None:
    from thermodem.snapshot.lammps import write_lammps_data

    kwargs = {}
    if scaled_density is not None:
        if "scaled_density" not in inspect.signature(write_lammps_data).parameters:
            raise ExportError("--scaled-density: this write_lammps_data writes one density only")
        kwargs["scaled_density"] = scaled_density
    try:
        write_lammps_data(path, state, **kwargs)
    except OSError as exc:
        raise ExportError(f"cannot write {path}: {exc.strerror or exc}") from None


def export(
    snapshot: PathLike,
    fmt: str,
    out: PathLike | None = None,
    *,
    scaled_density: bool | None = None,
) -> list[Path]:
    """Export ``snapshot`` as ``fmt`` (one of :data:`FORMATS`) to ``out`` (default: beside the
    snapshot, its name with the format's suffix). Returns the files written. ``scaled_density``
    (lammps-data only) is passed to ``write_lammps_data`` where it has that option."""
    path = destination(snapshot, fmt, out)
    if scaled_density is not None and fmt != "lammps-data":
        raise ExportError("--scaled-density applies to --format lammps-data only")
    state, net, _ = load_network(snapshot)
    if fmt == "lammps-data":
        _lammps_data(path, state, scaled_density)
        return [path]
    if fmt == "xdmf":
        from thermodem.snapshot.xdmf import write_xdmf

        return write_xdmf(snapshot, path, state, net)
    q = particle_quantities(state, net)
    if fmt == "extxyz":
        _write_text(path, extxyz_lines(state, q))
        return [path]
    contacts = companion(path, "contacts")
    _write_text(path, dump_atom_lines(state, q))
    _write_text(contacts, dump_local_lines(state, net))
    return [path, contacts]
