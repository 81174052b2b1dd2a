"""Reading H5MD snapshots, validated: thermodem's own and those of other writers.

:func:`read_snapshot` returns (State, ContactHistory, observables, parameters) and checks every
field it uses against the layout in :mod:`thermodem.snapshot`: required groups, SI unit attributes,
shapes, floating dtypes, finite values, a fully periodic orthorhombic box, radii and positions that
fit the cell, masses consistent with the density. Foreign files need only ``/h5md``, a particles
group (``all``, or the only one) with ``box``, ``position`` and ``radius`` (or ``radius0``); of a
multi-frame trajectory the last frame is taken. :class:`_Reader` holds the validating accessors;
each part of the file (box, particle elements, parameters, contacts, observables) has one reader.
:func:`read_contacts` hands back the raw ``/contacts`` arrays for analysis. Both check the
file's checksum before they parse it (:mod:`thermodem.snapshot.integrity`).
"""

from __future__ import annotations

import json
from typing import Any

import h5py
import numpy as np

from thermodem.dem.state import ContactHistory, Material, State
from thermodem.snapshot.integrity import check_checksum, corrupt, open_h5
from thermodem.snapshot.validate import (
    PARTICLE_UNITS,
    UNIT_ALIASES,
    PathLike,
    SnapshotError,
    attr_str,
    check_radii_box,
    validate_positions,
)

# what h5py raises reading a damaged file (SnapshotError, a ValueError, is raised on purpose)
_H5PY_READ_ERRORS = (OSError, RuntimeError, KeyError)


class _Reader:
    """Validating accessors over an open H5MD file; every failure names the field."""

    def __init__(self, path: PathLike, f: h5py.File) -> None:
        self.path = path
        self.f = f

    def fail(self, where: str, message: str) -> SnapshotError:
        return SnapshotError(self.path, where, message)

    def node(self, where: str, kind: type | None = None) -> Any:
        if where not in self.f:
            raise self.fail(where, "required group or dataset is missing")
        obj = self.f[where]
        if kind is not None and not isinstance(obj, kind):
            raise self.fail(where, f"expected an HDF5 {kind.__name__.lower()}")
        return obj

    def check_unit(self, ds: h5py.Dataset, where: str, expected: set[str]) -> None:
        unit = ds.attrs.get("unit")
        if unit is None:
            raise self.fail(
                where, f"no 'unit' attribute (expected {' or '.join(sorted(expected))})"
            )
        if isinstance(unit, np.ndarray):
            unit = unit.reshape(-1)[0] if unit.size == 1 else unit.tolist()
        unit = attr_str(unit)
        if unit not in expected:
            raise self.fail(
                where, f"unit {unit!r} is not the SI unit {' or '.join(sorted(expected))}"
            )

    def float_array(self, ds: h5py.Dataset, where: str) -> np.ndarray:
        if ds.dtype.kind != "f":
            raise self.fail(where, f"dtype {ds.dtype} is not floating point")
        arr = np.asarray(ds[()], dtype=np.float64)
        if not np.all(np.isfinite(arr)):
            bad = np.argwhere(~np.isfinite(arr))[0]
            raise self.fail(where, f"non-finite value at index {tuple(int(b) for b in bad)}")
        return arr

    def scalar(self, where: str, unit: set[str] | None = None) -> float:
        """A floating-point scalar dataset (with the SI ``unit`` when one is given)."""
        ds = self.node(where, h5py.Dataset)
        if unit is not None:
            self.check_unit(ds, where, unit)
        arr = self.float_array(ds, where)
        if arr.shape != ():
            raise self.fail(where, f"must be a scalar, got shape {arr.shape}")
        return float(arr)

    def element(
        self, group: h5py.Group, name: str, where: str, units: set[str] | None
    ) -> tuple[np.ndarray, int | None, float | None]:
        """The last frame of an H5MD element (time-dependent group or time-independent dataset):
        (value, step, time)."""
        obj = group[name]
        if isinstance(obj, h5py.Dataset):
            if units is not None:
                self.check_unit(obj, where, units)
            return self.float_array(obj, where), None, None
        if "value" not in obj:
            raise self.fail(f"{where}/value", "time-dependent element has no 'value' dataset")
        vds = obj["value"]
        if units is not None:
            self.check_unit(vds, f"{where}/value", units)
        if vds.ndim < 1 or vds.shape[0] < 1:
            raise self.fail(f"{where}/value", f"no frame in a value of shape {vds.shape}")
        step, time = self._step_time(obj, where, vds.shape[0])
        if vds.dtype.kind != "f":
            raise self.fail(f"{where}/value", f"dtype {vds.dtype} is not floating point")
        arr = np.asarray(vds[-1], dtype=np.float64)
        if not np.all(np.isfinite(arr)):
            bad = np.argwhere(~np.isfinite(arr))[0]
            raise self.fail(f"{where}/value", f"non-finite value at {tuple(int(b) for b in bad)}")
        return arr, step, time

    def _step_time(
        self, obj: h5py.Group, where: str, nframes: int
    ) -> tuple[int | None, float | None]:
        """The last (step, time) of a time-dependent element (None where absent)."""
        step = time = None
        if "step" in obj:
            sds = obj["step"]
            if sds.dtype.kind not in "iu" or sds.shape != (nframes,):
                raise self.fail(f"{where}/step", f"must be {nframes} integers, got {sds.shape}")
            step = int(sds[-1])
        if "time" in obj:
            tds = obj["time"]
            if "unit" in tds.attrs:
                self.check_unit(tds, f"{where}/time", {"s"})
            if tds.dtype.kind not in "iuf" or tds.shape != (nframes,):
                raise self.fail(f"{where}/time", f"must be {nframes} numbers, got {tds.shape}")
            time = float(tds[-1])
        return step, time


def _read_material(r: _Reader, fallback: Material) -> Material:
    if "parameters/material" not in r.f:
        return fallback
    r.node("parameters/material", h5py.Group)
    spec = {"G": {"Pa"}, "nu": None, "density": {"kg m-3"}, "alpha": {"K-1", "1/K"}}
    vals = {name: r.scalar(f"parameters/material/{name}", unit) for name, unit in spec.items()}
    return _physical(r, "parameters/material", vals)


def _physical(r: _Reader, where: str, vals: dict[str, float]) -> Material:
    """The Material of ``vals`` (G, nu, density, alpha), refused unless G > 0, density > 0 and
    -1 < nu < 0.5."""
    if not (vals["G"] > 0 and vals["density"] > 0 and -1.0 < vals["nu"] < 0.5):
        raise r.fail(where, f"unphysical material {vals}")
    return Material(**vals)


def _read_species(r: _Reader, base: str, n: int) -> tuple[np.ndarray | None, tuple | None]:
    """A mixture's particle species and per-species materials, or (None, None)."""
    where = f"{base}/species"
    if where not in r.f:
        return None, None
    ds = r.node(where, h5py.Dataset)
    sp = np.asarray(ds[()])
    if sp.shape != (n,) or sp.dtype.kind not in "iu":
        raise r.fail(where, f"shape {sp.shape} of {sp.dtype}, expected ({n},) integers")
    if "parameters/species" not in r.f:
        raise r.fail("parameters/species", "particles have species but no species materials")
    r.node("parameters/species", h5py.Group)
    cols = {}
    for name, unit in (("G", {"Pa"}), ("nu", None), ("density", {"kg m-3"}), ("alpha", {"K-1"})):
        w = f"parameters/species/{name}"
        d = r.node(w, h5py.Dataset)
        if unit is not None:
            r.check_unit(d, w, unit)
        cols[name] = r.float_array(d, w).reshape(-1)
    ns = cols["G"].size
    if any(c.size != ns for c in cols.values()) or ns < 1:
        raise r.fail("parameters/species", "G, nu, density, alpha differ in length")
    if n and (sp.min() < 0 or sp.max() >= ns):
        raise r.fail(where, f"species index outside [0, {ns})")
    mats = tuple(
        _physical(r, "parameters/species", {k: float(c[q]) for k, c in cols.items()})
        for q in range(ns)
    )
    return sp.astype(np.int64), mats


def read_snapshot(
    path: PathLike, material: Material | None = None, *, require_checksum: bool = False
) -> tuple[State, ContactHistory, dict[str, Any], dict[str, Any]]:
    """Read and validate an H5MD snapshot: (State, ContactHistory, observables, parameters).

    Works on files not written by thermodem too: it needs ``/h5md``, a particles group (``all``,
    or the only one) with a fully periodic orthorhombic ``box``, ``position`` and ``radius`` (or
    ``radius0``); velocity, angular_velocity, mass, ``/parameters`` and ``/contacts`` are optional.
    Of a multi-frame trajectory the last frame is taken. ``material`` is used only when the file
    has no ``/parameters/material`` (default: the paper's glass beads).

    The checksum written with the file is checked first (:mod:`thermodem.snapshot.integrity`):
    a mismatch raises SnapshotChecksumError; a file without one (written before checksums, or by
    another program) reads unless ``require_checksum``. A truncated or unreadable file raises
    SnapshotError.
    """
    with open_h5(path) as f:
        check_checksum(path, f, require=require_checksum)
        try:
            return _read_snapshot(
                _Reader(path, f), material if material is not None else Material()
            )
        except _H5PY_READ_ERRORS as exc:  # a damaged file without a checksum
            raise corrupt(path, exc) from None


def _check_h5md_version(r: _Reader) -> None:
    h5md = r.node("h5md", h5py.Group)
    version = h5md.attrs.get("version")
    if version is None:
        raise r.fail("h5md", "no 'version' attribute (not an H5MD file)")
    version = np.asarray(version).reshape(-1)
    if version.size != 2 or int(version[0]) != 1:
        raise r.fail("h5md", f"unsupported H5MD version {version.tolist()} (need 1.x)")


def _particles_base(r: _Reader) -> str:
    """The path of the particles group read: ``particles/all``, or the only one."""
    particles = r.node("particles", h5py.Group)
    if "all" in particles:
        gname = "all"
    elif len(particles) == 1:
        gname = next(iter(particles))
    else:
        raise r.fail("particles", f"no 'all' group and several candidates: {sorted(particles)}")
    return f"particles/{gname}"


def _read_box(r: _Reader, base: str) -> tuple[np.ndarray, int | None]:
    """(edges (3,), step of the last frame) of a fully periodic orthorhombic box."""
    box_g = r.node(f"{base}/box", h5py.Group)
    dim = box_g.attrs.get("dimension")
    if dim is None or int(np.asarray(dim).reshape(-1)[0]) != 3:
        raise r.fail(f"{base}/box", f"dimension must be 3, got {dim!r}")
    boundary = box_g.attrs.get("boundary")
    bl = [] if boundary is None else [attr_str(b) for b in np.asarray(boundary).reshape(-1)]
    if bl != ["periodic"] * 3:
        raise r.fail(f"{base}/box", f"boundary must be periodic in 3 dimensions, got {bl}")
    if "edges" not in box_g:
        raise r.fail(f"{base}/box/edges", "required group or dataset is missing")
    edges, box_step, _ = r.element(box_g, "edges", f"{base}/box/edges", {"m"})
    if edges.shape == (3, 3):
        if np.any(edges[~np.eye(3, dtype=bool)] != 0.0):
            raise r.fail(f"{base}/box/edges", "triclinic cell not supported (orthorhombic only)")
        edges = np.diag(edges).copy()
    if edges.shape != (3,):
        raise r.fail(f"{base}/box/edges", f"shape {edges.shape}, expected (3,)")
    return edges, box_step


def _read_particles(r: _Reader, base: str, box: np.ndarray, box_step: int | None) -> dict[str, Any]:
    """The per-particle elements (x, v, omega, radius, radius0, mass; absent ones None) and the
    (step, time) of the position's last frame, validated against the box."""
    pg = r.node(base, h5py.Group)
    if "position" not in pg:
        raise r.fail(f"{base}/position", "required group or dataset is missing")
    x, step, time = r.element(pg, "position", f"{base}/position", {"m"})
    if x.ndim != 2 or x.shape[1] != 3:
        raise r.fail(f"{base}/position", f"shape {x.shape}, expected (N, 3)")
    n = x.shape[0]
    if box_step is not None and step is not None and box_step != step:
        raise r.fail(f"{base}/box/edges", f"last frame at step {box_step}, position at {step}")

    def optional(name: str, shape: tuple[int, ...]) -> np.ndarray | None:
        if name not in pg:
            return None
        where = f"{base}/{name}"
        units = UNIT_ALIASES.get(name, {PARTICLE_UNITS[name]})
        arr, st, _ = r.element(pg, name, where, units)
        if arr.shape != shape:
            raise r.fail(where, f"shape {arr.shape}, expected {shape}")
        if st is not None and step is not None and st != step:
            raise r.fail(where, f"last frame at step {st}, position at {step}")
        return arr

    v = optional("velocity", (n, 3))
    omega = optional("angular_velocity", (n, 3))
    radius = optional("radius", (n,))
    radius0 = optional("radius0", (n,))
    mass = optional("mass", (n,))
    if radius is None and radius0 is None:
        raise r.fail(f"{base}/radius", "required: neither 'radius' nor 'radius0' is present")
    radius = radius0 if radius is None else radius
    radius0 = radius if radius0 is None else radius0
    check_radii_box(r.path, f"{base}/radius", radius, box)
    check_radii_box(r.path, f"{base}/radius0", radius0, box)
    x = validate_positions(r.path, f"{base}/position/value", x, box)
    names = ("x", "v", "omega", "radius", "radius0", "mass", "step", "time")
    return dict(zip(names, (x, v, omega, radius, radius0, mass, step, time), strict=True))


def _read_parameters(r: _Reader, info: dict[str, Any]) -> dict[str, Any]:
    """``/parameters``: the card (returned); the density scale, time and step go into ``info``."""
    parameters: dict[str, Any] = {}
    if "parameters" not in r.f:
        return parameters
    par = r.node("parameters", h5py.Group)
    if "card_json" in par:
        ds = r.node("parameters/card_json", h5py.Dataset)
        raw = ds[()]
        try:
            text = raw.decode("utf-8") if isinstance(raw, bytes) else str(raw)
            parameters = json.loads(text)
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise r.fail("parameters/card_json", f"not valid UTF-8 JSON ({exc})") from None
        if not isinstance(parameters, dict):
            raise r.fail("parameters/card_json", "must hold a JSON object")
    if "density_scale" in par:
        arr = r.float_array(r.node("parameters/density_scale", h5py.Dataset), "density_scale")
        if arr.shape != () or not arr > 0:
            raise r.fail("parameters/density_scale", f"must be a positive scalar, got {arr}")
        info["density_scale"] = float(arr)
    if "time" in par:
        info["time"] = r.scalar("parameters/time", {"s"})
    if "step" in par:
        ds = r.node("parameters/step", h5py.Dataset)
        if ds.dtype.kind not in "iu" or ds.shape != ():
            raise r.fail("parameters/step", "must be a scalar integer")
        info["step"] = int(ds[()])
    return parameters


def _read_snapshot(
    r: _Reader, material_fallback: Material
) -> tuple[State, ContactHistory, dict[str, Any], dict[str, Any]]:
    _check_h5md_version(r)
    base = _particles_base(r)
    box, box_step = _read_box(r, base)
    pt = _read_particles(r, base, box, box_step)
    material = _read_material(r, material_fallback)
    n, radius0, mass = pt["x"].shape[0], pt["radius0"], pt["mass"]
    species, materials = _read_species(r, base, n)
    info: dict[str, Any] = {
        "density_scale": None,
        "time": pt["time"] if pt["time"] is not None else 0.0,
        "step": pt["step"] if pt["step"] is not None else 0,
    }
    parameters = _read_parameters(r, info)
    density_scale = info["density_scale"]
    if density_scale is None:
        if mass is not None:  # foreign file: infer the density scale from the masses
            rho = material.density if materials is None else materials[int(species[0])].density
            s = mass / (rho * (4.0 / 3.0) * np.pi * radius0**3)
            density_scale = float(s[0]) if n else 1.0
        else:
            density_scale = 1.0

    state = State(
        x=pt["x"],
        radius0=radius0,
        box=box,
        material=material,
        density_scale=density_scale,
        v=pt["v"],
        omega=pt["omega"],
        radius=pt["radius"],
        time=info["time"],
        step=info["step"],
        species=species,
        materials=materials,
    )
    if mass is not None and n:
        rel = np.abs(mass / state.mass - 1.0)
        if not np.all(rel <= 1e-12):
            p = int(np.argmax(rel))
            raise r.fail(
                f"{base}/mass",
                f"mass of particle {p} ({mass[p]!r} kg) disagrees with density_scale * density * "
                f"4/3 pi radius0^3 = {state.mass[p]!r} kg",
            )

    history = _read_history(r, n)
    observables = _read_observables(r)
    return state, history, observables, parameters


def _read_history(r: _Reader, n: int) -> ContactHistory:
    if "contacts" not in r.f:
        return ContactHistory.empty()
    r.node("contacts", h5py.Group)
    arrays = {}
    for name in ("i", "j"):
        ds = r.node(f"contacts/{name}", h5py.Dataset)
        if ds.dtype.kind not in "iu" or ds.ndim != 1:
            raise r.fail(
                f"contacts/{name}", f"must be a 1-d integer array, got {ds.dtype}{ds.shape}"
            )
        arrays[name] = np.asarray(ds[()], dtype=np.int64)
    k = arrays["i"].shape[0]
    if arrays["j"].shape != (k,):
        raise r.fail("contacts/j", f"shape {arrays['j'].shape}, expected ({k},) like contacts/i")
    ds = r.node("contacts/ft", h5py.Dataset)
    r.check_unit(ds, "contacts/ft", {"N"})
    ft = r.float_array(ds, "contacts/ft")
    if ft.shape != (k, 3):
        raise r.fail("contacts/ft", f"shape {ft.shape}, expected ({k}, 3)")
    i, j = arrays["i"], arrays["j"]
    for name, idx in (("i", i), ("j", j)):
        bad = np.flatnonzero((idx < 0) | (idx >= n))
        if bad.size:
            raise r.fail(
                f"contacts/{name}", f"row {int(bad[0])}: index {int(idx[bad[0]])} not in [0, {n})"
            )
    bad = np.flatnonzero(i >= j)
    if bad.size:
        b = int(bad[0])
        raise r.fail("contacts/i", f"row {b}: pair ({int(i[b])}, {int(j[b])}) must have i < j")
    return ContactHistory(i=i, j=j, ft=ft)


def _read_observables(r: _Reader) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if "observables" in r.f:
        og = r.node("observables", h5py.Group)
        for name in og:
            obj = og[name]
            where = f"observables/{name}"
            if isinstance(obj, h5py.Group):
                if "value" not in obj or not isinstance(obj["value"], h5py.Dataset):
                    continue  # nested observable groups (other writers): not ours to interpret
                ds = obj["value"]
                if ds.ndim < 1 or ds.shape[0] < 1:
                    raise r.fail(where, f"no frame in a value of shape {ds.shape}")
                val = ds[-1]
            else:
                ds = obj
                val = ds[()]
            if ds.dtype.kind not in "biuf":
                raise r.fail(where, f"dtype {ds.dtype} is not numeric")
            arr = np.asarray(val)
            out[name] = arr.item() if arr.ndim == 0 else arr
    if "parameters/text_observables" in r.f:
        for name, value in r.f["parameters/text_observables"].attrs.items():
            out[name] = attr_str(value)
    return out


def read_contacts(path: PathLike) -> dict[str, np.ndarray]:
    """All arrays of a snapshot's ``/contacts`` group (i, j, ft and the extras), unvalidated beyond
    dtype: for analysis (the engine restarts from :func:`read_snapshot`'s ContactHistory). The
    checksum is checked as in :func:`read_snapshot`."""
    with open_h5(path) as f:
        check_checksum(path, f)
        if "contacts" not in f:
            return {}
        out = {}
        try:
            for name, ds in f["contacts"].items():
                if not isinstance(ds, h5py.Dataset) or ds.dtype.kind not in "biuf":
                    raise SnapshotError(path, f"contacts/{name}", "not a numeric dataset")
                out[name] = ds[()]
        except _H5PY_READ_ERRORS as exc:
            raise corrupt(path, exc) from None
        return out
