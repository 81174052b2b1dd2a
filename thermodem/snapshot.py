"""Snapshots: H5MD 1.1 read/write and LAMMPS data files (``atom_style sphere``).

Layout of a thermodem snapshot (one frame, SI units, no pickles / object dtypes anywhere)::

    /h5md                          attrs version = [1, 1]
        author                     attrs name
        creator                    attrs name = "thermodem", version
    /particles/all
        box                        attrs dimension = 3, boundary = ["periodic"] * 3
            edges/{step,time,value[1][3]}             value unit "m", time unit "s"
        position/{step,time,value[1][N][3]}           "m"
        velocity/{step,time,value[1][N][3]}           "m s-1"  (fluctuation about the affine flow)
        angular_velocity/{step,time,value[1][N][3]}   "s-1"
        radius/{step,time,value[1][N]}                "m"      (current radius)
        radius0/{step,time,value[1][N]}               "m"      (reference radius R_T, sets the mass)
        mass/{step,time,value[1][N]}                  "kg"
    /observables/<name>/{step,time,value[1](...)}     numeric observables (p, e, Z, stress[3][3], ...)
    /parameters
        card_json                  the ``parameters`` dict (the card) as a UTF-8 JSON string
        density_scale, time ("s"), step
        material/{G ("Pa"), nu, density ("kg m-3"), alpha ("K-1")}
        text_observables           attrs: the observables whose value is a string
    /contacts
        i, j (K,) int64, ft (K,3) "N"   the tangential contact history (i < j)
        <extra>                          per-contact arrays passed in ``contacts`` (leading dim K)

Every reader here validates what it reads (also files not written by thermodem) and raises
:class:`SnapshotError` naming the file and the failing field (or line, for LAMMPS data files).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np

import thermodem
from thermodem._atomic import atomic_write
from thermodem.dem.state import ContactHistory, Material, State

__all__ = [
    "SnapshotError",
    "read_contacts",
    "read_lammps_data",
    "read_snapshot",
    "write_lammps_data",
    "write_snapshot",
]

PathLike = str | os.PathLike[str]

POSITION_TOL = 1e-12  # positions may lie within [-tol L, L (1 + tol)) before wrapping


class SnapshotError(ValueError):
    """A snapshot or data file is malformed; the message names the file and the field or line."""

    def __init__(self, path: PathLike, where: str, message: str) -> None:
        self.path = os.fspath(path)
        self.where = where
        super().__init__(f"{self.path}: {where}: {message}")


# --------------------------------------------------------------------------------------------------
# atomic writes
# --------------------------------------------------------------------------------------------------


# --------------------------------------------------------------------------------------------------
# H5MD writing
# --------------------------------------------------------------------------------------------------

# particle elements: name -> (unit, per-particle shape suffix)
_PARTICLE_UNITS = {
    "position": "m",
    "velocity": "m s-1",
    "angular_velocity": "s-1",
    "radius": "m",
    "radius0": "m",
    "mass": "kg",
}
_UNIT_ALIASES = {"angular_velocity": {"s-1", "rad s-1"}}

# units of observables and per-contact arrays, by name (dimensionless when absent)
_NAMED_UNITS = {
    "p": "Pa",
    "p_T": "Pa",
    "pressure": "Pa",
    "stress": "Pa",
    "sigma": "Pa",
    "q": "Pa",
    "overlap": "m",
    "delta": "m",
    "branch": "m",
    "l": "m",
    "fn": "N",
    "ft": "N",
    "f": "N",
    "force": "N",
    "kn": "N m-1",
    "kt": "N m-1",
    "time": "s",
    "wall_s": "s",
}
_SUFFIX_UNITS = {
    "_kPa": "kPa",
    "_MPa": "MPa",
    "_Pa": "Pa",
    "_mm": "mm",
    "_m": "m",
    "_s": "s",
    "_J": "J",
    "_N": "N",
    "_K": "K",
}


def _unit_for(name: str) -> str | None:
    if name in _NAMED_UNITS:
        return _NAMED_UNITS[name]
    for suffix, unit in _SUFFIX_UNITS.items():
        if name.endswith(suffix):
            return unit
    low = name.lower()
    if "energy" in low or low.startswith(("e_kin", "e_el", "ekin", "eel")):
        return "J"
    return None


def _time_element(
    group: h5py.Group, name: str, value: np.ndarray, step: int, time: float, unit: str | None
) -> h5py.Group:
    """An H5MD time-dependent element with one frame: step[1], time[1], value[1][...]."""
    g = group.create_group(name)
    g.create_dataset("step", data=np.array([step], dtype=np.int64))
    t = g.create_dataset("time", data=np.array([time], dtype=np.float64))
    t.attrs["unit"] = "s"
    v = g.create_dataset("value", data=value[None, ...])
    if unit is not None:
        v.attrs["unit"] = unit
    return g


def _scalar(group: h5py.Group, name: str, value: Any, unit: str | None = None) -> None:
    ds = group.create_dataset(name, data=value)
    if unit is not None:
        ds.attrs["unit"] = unit


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (Path, os.PathLike)):
        return os.fspath(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def _numeric_array(name: str, value: Any) -> np.ndarray:
    arr = np.asarray(value)
    if arr.dtype.kind not in "biuf":
        raise ValueError(f"write_snapshot: {name} must be numeric, got dtype {arr.dtype}")
    return arr


def write_snapshot(
    path: PathLike,
    state: State,
    history: ContactHistory,
    observables: dict[str, Any],
    parameters: dict[str, Any],
    contacts: dict[str, np.ndarray] | None = None,
    step: int | None = None,
    *,
    author: str = "thermodem",
    units: dict[str, str] | None = None,
) -> None:
    """Write one frame of ``state`` (+ contact history, observables, the card) as H5MD 1.1, atomically.

    ``observables``: numbers and numeric arrays go to ``/observables/<name>`` (unit attribute from
    ``units`` or inferred from the name: p/stress -> Pa, ``*_kPa`` -> kPa, energies -> J, ...);
    strings to ``/parameters/text_observables``. ``parameters`` (the card) must be
    JSON-serialisable. ``contacts``: extra per-contact arrays aligned with ``history`` (leading
    dimension K = len(history)), e.g. overlap, fn, branch. ``step`` defaults to ``state.step``.
    """
    units = dict(units or {})
    h5md_step = int(state.step if step is None else step)
    time = float(state.time)
    k = len(history)
    # ---- validate everything before touching the disk
    hi = np.asarray(history.i)
    hj = np.asarray(history.j)
    hft = np.asarray(history.ft, dtype=np.float64)
    if hi.shape != (k,) or hj.shape != (k,) or hft.shape != (k, 3):
        raise ValueError(
            f"write_snapshot: contact history shapes i {hi.shape}, j {hj.shape}, ft {hft.shape}"
        )
    if hi.dtype.kind not in "iu" or hj.dtype.kind not in "iu":
        raise ValueError("write_snapshot: contact indices must be integers")
    extras: dict[str, np.ndarray] = {}
    for name, value in (contacts or {}).items():
        if name in ("i", "j", "ft") or "/" in name or not name:
            raise ValueError(f"write_snapshot: contact array name {name!r} is reserved or invalid")
        arr = _numeric_array(f"contacts[{name!r}]", value)
        if arr.ndim == 0 or arr.shape[0] != k:
            raise ValueError(
                f"write_snapshot: contacts[{name!r}] has shape {arr.shape}; its leading dimension "
                f"must be the number of history contacts K = {k}"
            )
        extras[name] = arr
    numeric_obs: dict[str, np.ndarray] = {}
    text_obs: dict[str, str] = {}
    for name, value in observables.items():
        if "/" in name or not name:
            raise ValueError(f"write_snapshot: observable name {name!r} is invalid")
        if isinstance(value, str):
            text_obs[name] = value
        else:
            numeric_obs[name] = _numeric_array(f"observable {name!r}", value)
    card_json = json.dumps(parameters, default=_json_default, ensure_ascii=False, sort_keys=False)
    card_bytes = card_json.encode("utf-8")
    mat = state.material

    def write(tmp: str) -> None:
        with h5py.File(tmp, "w-") as f:
            h5md = f.create_group("h5md")
            h5md.attrs["version"] = np.array([1, 1], dtype=np.int32)
            h5md.create_group("author").attrs["name"] = author
            creator = h5md.create_group("creator")
            creator.attrs["name"] = "thermodem"
            creator.attrs["version"] = thermodem.__version__

            part = f.create_group("particles/all")
            box = part.create_group("box")
            box.attrs["dimension"] = np.int32(3)
            box.attrs["boundary"] = ["periodic", "periodic", "periodic"]
            _time_element(box, "edges", state.box, h5md_step, time, "m")
            for name, value in (
                ("position", state.x),
                ("velocity", state.v),
                ("angular_velocity", state.omega),
                ("radius", state.radius),
                ("radius0", state.radius0),
                ("mass", state.mass),
            ):
                _time_element(part, name, value, h5md_step, time, _PARTICLE_UNITS[name])

            obs = f.create_group("observables")
            for name, arr in numeric_obs.items():
                _time_element(obs, name, arr, h5md_step, time, units.get(name, _unit_for(name)))

            par = f.create_group("parameters")
            par.create_dataset(
                "card_json", data=card_bytes, dtype=h5py.string_dtype("utf-8", len(card_bytes))
            )
            _scalar(par, "density_scale", np.float64(state.density_scale))
            _scalar(par, "time", np.float64(time), "s")
            _scalar(par, "step", np.int64(state.step))
            mg = par.create_group("material")
            _scalar(mg, "G", np.float64(mat.G), "Pa")
            _scalar(mg, "nu", np.float64(mat.nu))
            _scalar(mg, "density", np.float64(mat.density), "kg m-3")
            _scalar(mg, "alpha", np.float64(mat.alpha), "K-1")
            tg = par.create_group("text_observables")
            for name, value in text_obs.items():
                tg.attrs[name] = value

            cg = f.create_group("contacts")
            cg.attrs["description"] = (
                "tangential contact history: pair (i, j), i < j, ft on i from j"
            )
            cg.create_dataset("i", data=hi.astype(np.int64))
            cg.create_dataset("j", data=hj.astype(np.int64))
            _scalar(cg, "ft", hft, "N")
            for name, arr in extras.items():
                _scalar(cg, name, arr, units.get(name, _unit_for(name)))

    _validate_state_for_write(path, state)
    atomic_write(path, write)


def _validate_state_for_write(path: PathLike, state: State) -> None:
    """Refuse to write what the readers would reject (non-finite values, radii <= 0, particles
    outside the cell): a broken state surfaces when it is produced, not when it is reloaded."""
    n = state.n
    for name, arr, shape in (
        ("box", state.box, (3,)),
        ("position", state.x, (n, 3)),
        ("velocity", state.v, (n, 3)),
        ("angular_velocity", state.omega, (n, 3)),
        ("radius", state.radius, (n,)),
        ("radius0", state.radius0, (n,)),
    ):
        if arr.shape != shape:
            raise SnapshotError(path, name, f"shape {arr.shape}, expected {shape}")
        if not np.all(np.isfinite(arr)):
            raise SnapshotError(path, name, "refusing to write non-finite values")
    if not (math.isfinite(state.density_scale) and state.density_scale > 0):
        raise SnapshotError(path, "density_scale", f"must be > 0, got {state.density_scale!r}")
    _check_radii_box(path, "radius", state.radius, state.box)
    _check_radii_box(path, "radius0", state.radius0, state.box)
    _validate_positions(path, "position", state.x, state.box)


# --------------------------------------------------------------------------------------------------
# H5MD reading
# --------------------------------------------------------------------------------------------------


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
        unit = _attr_str(unit)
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
        nframes = vds.shape[0]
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
        if vds.dtype.kind != "f":
            raise self.fail(f"{where}/value", f"dtype {vds.dtype} is not floating point")
        arr = np.asarray(vds[-1], dtype=np.float64)
        if not np.all(np.isfinite(arr)):
            bad = np.argwhere(~np.isfinite(arr))[0]
            raise self.fail(f"{where}/value", f"non-finite value at {tuple(int(b) for b in bad)}")
        return arr, step, time


def _attr_str(value: Any) -> str:
    if isinstance(value, bytes):
        return value.decode()
    return str(value)


def _read_material(r: _Reader, fallback: Material) -> Material:
    if "parameters/material" not in r.f:
        return fallback
    r.node("parameters/material", h5py.Group)
    spec = {"G": {"Pa"}, "nu": None, "density": {"kg m-3"}, "alpha": {"K-1", "1/K"}}
    vals: dict[str, float] = {}
    for name, unit in spec.items():
        where = f"parameters/material/{name}"
        ds = r.node(where, h5py.Dataset)
        if unit is not None:
            r.check_unit(ds, where, unit)
        arr = r.float_array(ds, where)
        if arr.shape != ():
            raise r.fail(where, f"must be a scalar, got shape {arr.shape}")
        vals[name] = float(arr)
    if not (vals["G"] > 0 and vals["density"] > 0 and -1.0 < vals["nu"] < 0.5):
        raise r.fail("parameters/material", f"unphysical material {vals}")
    return Material(**vals)


def _validate_positions(path: PathLike, where: str, x: np.ndarray, box: np.ndarray) -> np.ndarray:
    lo = -POSITION_TOL * box
    hi = box * (1.0 + POSITION_TOL)
    bad = np.argwhere((x < lo) | (x >= hi))
    if bad.size:
        p, a = (int(b) for b in bad[0])
        raise SnapshotError(
            path,
            where,
            f"particle {p} coordinate {a} = {x[p, a]!r} m lies outside the cell [0, {box[a]!r})",
        )
    return _wrap(x, box)


def _wrap(x: np.ndarray, box: np.ndarray) -> np.ndarray:
    w = np.mod(x, box)
    w[w >= box] = 0.0  # tiny negatives round up to exactly L
    return w


def _check_radii_box(path: PathLike, where: str, radius: np.ndarray, box: np.ndarray) -> None:
    if np.any(box <= 0):
        raise SnapshotError(path, "box", f"cell edges must be > 0, got {box.tolist()}")
    if np.any(radius <= 0):
        p = int(np.argmax(radius <= 0))
        raise SnapshotError(path, where, f"radius of particle {p} is {radius[p]!r}; must be > 0")
    if radius.size and float(box.min()) < 4.0 * float(radius.max()):
        raise SnapshotError(
            path,
            "box",
            f"cell edge {float(box.min())!r} m is shorter than two diameters "
            f"({4.0 * float(radius.max())!r} m): the minimum image convention fails",
        )


def read_snapshot(
    path: PathLike, material: Material | None = None
) -> tuple[State, ContactHistory, dict[str, Any], dict[str, Any]]:
    """Read and validate an H5MD snapshot: (State, ContactHistory, observables, parameters).

    Works on files not written by thermodem too: it needs ``/h5md``, a particles group (``all``,
    or the only one) with a fully periodic orthorhombic ``box``, ``position`` and ``radius`` (or
    ``radius0``); velocity, angular_velocity, mass, ``/parameters`` and ``/contacts`` are optional.
    Of a multi-frame trajectory the last frame is taken. ``material`` is used only when the file
    has no ``/parameters/material`` (default: the paper's glass beads).
    """
    try:
        f = h5py.File(path, "r")
    except (OSError, ValueError) as exc:
        raise SnapshotError(path, "file", f"cannot be opened as HDF5 ({exc})") from None
    with f:
        return _read_snapshot(_Reader(path, f), material if material is not None else Material())


def _read_snapshot(
    r: _Reader, material_fallback: Material
) -> tuple[State, ContactHistory, dict[str, Any], dict[str, Any]]:
    f = r.f
    h5md = r.node("h5md", h5py.Group)
    version = h5md.attrs.get("version")
    if version is None:
        raise r.fail("h5md", "no 'version' attribute (not an H5MD file)")
    version = np.asarray(version).reshape(-1)
    if version.size != 2 or int(version[0]) != 1:
        raise r.fail("h5md", f"unsupported H5MD version {version.tolist()} (need 1.x)")

    particles = r.node("particles", h5py.Group)
    if "all" in particles:
        gname = "all"
    elif len(particles) == 1:
        gname = next(iter(particles))
    else:
        raise r.fail("particles", f"no 'all' group and several candidates: {sorted(particles)}")
    base = f"particles/{gname}"
    pg = r.node(base, h5py.Group)

    # ---- box
    box_g = r.node(f"{base}/box", h5py.Group)
    dim = box_g.attrs.get("dimension")
    if dim is None or int(np.asarray(dim).reshape(-1)[0]) != 3:
        raise r.fail(f"{base}/box", f"dimension must be 3, got {dim!r}")
    boundary = box_g.attrs.get("boundary")
    bl = [] if boundary is None else [_attr_str(b) for b in np.asarray(boundary).reshape(-1)]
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
    box = edges

    # ---- per-particle elements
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
        units = _UNIT_ALIASES.get(name, {_PARTICLE_UNITS[name]})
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
    _check_radii_box(r.path, f"{base}/radius", radius, box)
    _check_radii_box(r.path, f"{base}/radius0", radius0, box)
    x = _validate_positions(r.path, f"{base}/position/value", x, box)

    # ---- parameters
    material = _read_material(r, material_fallback)
    parameters: dict[str, Any] = {}
    density_scale: float | None = None
    state_time = time if time is not None else 0.0
    state_step = step if step is not None else 0
    if "parameters" in f:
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
            density_scale = float(arr)
        if "time" in par:
            ds = r.node("parameters/time", h5py.Dataset)
            r.check_unit(ds, "parameters/time", {"s"})
            arr = r.float_array(ds, "parameters/time")
            if arr.shape != ():
                raise r.fail("parameters/time", f"must be a scalar, got shape {arr.shape}")
            state_time = float(arr)
        if "step" in par:
            ds = r.node("parameters/step", h5py.Dataset)
            if ds.dtype.kind not in "iu" or ds.shape != ():
                raise r.fail("parameters/step", "must be a scalar integer")
            state_step = int(ds[()])
    if density_scale is None:
        if mass is not None:  # foreign file: infer the density scale from the masses
            s = mass / (material.density * (4.0 / 3.0) * np.pi * radius0**3)
            density_scale = float(s[0]) if n else 1.0
        else:
            density_scale = 1.0

    state = State(
        x=x,
        radius0=radius0,
        box=box,
        material=material,
        density_scale=density_scale,
        v=v,
        omega=omega,
        radius=radius,
        time=state_time,
        step=state_step,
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
            out[name] = _attr_str(value)
    return out


def read_contacts(path: PathLike) -> dict[str, np.ndarray]:
    """All arrays of a snapshot's ``/contacts`` group (i, j, ft and the extras), unvalidated beyond
    dtype: for analysis (the engine restarts from :func:`read_snapshot`'s ContactHistory)."""
    try:
        f = h5py.File(path, "r")
    except (OSError, ValueError) as exc:
        raise SnapshotError(path, "file", f"cannot be opened as HDF5 ({exc})") from None
    with f:
        if "contacts" not in f:
            return {}
        out = {}
        for name, ds in f["contacts"].items():
            if not isinstance(ds, h5py.Dataset) or ds.dtype.kind not in "biuf":
                raise SnapshotError(path, f"contacts/{name}", "not a numeric dataset")
            out[name] = ds[()]
        return out


# --------------------------------------------------------------------------------------------------
# LAMMPS data files (atom_style sphere)
# --------------------------------------------------------------------------------------------------


def write_lammps_data(path: PathLike, state: State) -> None:
    """Write ``state`` as a LAMMPS data file for ``atom_style sphere`` (``units si``), atomically.

    Box 0..L, one atom type, columns ``id type diameter density x y z ix iy iz`` (image flags 0:
    positions are wrapped) and a ``Velocities`` section ``id vx vy vz wx wy wz``. The diameter is
    the current one (2 R); the density column is the scaled density s*rho, times (R0/R)^3 where
    the radius differs from the reference radius, so that LAMMPS's masses equal ``state.mass``.
    """
    _validate_state_for_write(path, state)
    n = state.n
    dens = state.density_scale * state.material.density
    per_atom = np.full(n, dens)
    grown = state.radius != state.radius0
    per_atom[grown] = dens * (state.radius0[grown] / state.radius[grown]) ** 3
    lines = [
        (
            f"LAMMPS data file written by thermodem {thermodem.__version__} (atom_style sphere, "
            f"units si, step {int(state.step)}, time {float(state.time)!r} s)"
        ),
        "",
        f"{n} atoms",
        "1 atom types",
        "",
    ]
    for a, keys in enumerate(("xlo xhi", "ylo yhi", "zlo zhi")):
        lines.append(f"0.0 {float(state.box[a])!r} {keys}")
    lines += ["", "Atoms # sphere", ""]
    r = repr
    for p in range(n):
        x = state.x[p]
        lines.append(
            f"{p + 1} 1 {r(2.0 * float(state.radius[p]))} {r(float(per_atom[p]))} "
            f"{r(float(x[0]))} {r(float(x[1]))} {r(float(x[2]))} 0 0 0"
        )
    lines += ["", "Velocities", ""]
    for p in range(n):
        v, w = state.v[p], state.omega[p]
        lines.append(
            f"{p + 1} {r(float(v[0]))} {r(float(v[1]))} {r(float(v[2]))} "
            f"{r(float(w[0]))} {r(float(w[1]))} {r(float(w[2]))}"
        )
    text = "\n".join(lines) + "\n"

    def write(tmp: str) -> None:
        with open(tmp, "x", encoding="ascii") as fh:
            fh.write(text)

    atomic_write(path, write)


_TOPOLOGY_COUNTS = ("bonds", "angles", "dihedrals", "impropers", "ellipsoids", "lines", "triangles")
_TOPOLOGY_COUNTS += ("bodies",)
_TYPE_COUNTS = ("bond types", "angle types", "dihedral types", "improper types")


def _num(path: PathLike, lineno: int, token: str, kind: type, what: str) -> Any:
    try:
        value = kind(token)
    except ValueError:
        raise SnapshotError(
            path, f"line {lineno}", f"{what} {token!r} is not a valid {kind.__name__}"
        )
    if kind is float and not math.isfinite(value):
        raise SnapshotError(path, f"line {lineno}", f"{what} {token!r} is not finite")
    return value


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def read_lammps_data(path: PathLike, material: Material | None = None) -> State:
    """Read a LAMMPS data file written for ``atom_style sphere`` (SI units assumed: LAMMPS data files
    carry none) and validate it.

    Atoms lines ``atom-ID atom-type diameter density x y z [ix iy iz]``; an optional ``Velocities``
    section ``atom-ID vx vy vz wx wy wz``. The box must be orthogonal (non-zero ``xy xz yz`` tilts
    are refused) and periodic; its origin is shifted to 0 and coordinates are wrapped into it (as
    LAMMPS remaps periodic atoms on read; image flags only record the unwrapped position, which a
    periodic State does not keep). Particles are ordered by atom-ID; ``radius0 = radius =
    diameter/2``; all densities must agree (one material) and set ``density_scale = density /
    material.density``. Errors raise SnapshotError naming the line.
    """
    material = material if material is not None else Material()
    try:
        with open(path, encoding="utf-8") as fh:
            raw_lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise SnapshotError(path, "file", f"cannot be read ({exc})") from None
    if not raw_lines:
        raise SnapshotError(path, "line 1", "empty file")

    def fail(lineno: int, message: str) -> SnapshotError:
        return SnapshotError(path, f"line {lineno}", message)

    n_atoms: int | None = None
    bounds: dict[int, tuple[float, float]] = {}
    atoms: dict[int, tuple[int, float, float, tuple[float, ...]]] = {}
    velocities: dict[int, tuple[int, tuple[float, ...]]] = {}
    section: str | None = None
    seen_sections: set[str] = set()
    for lineno, raw in enumerate(raw_lines[1:], start=2):  # line 1 is the title
        body, _, comment = raw.partition("#")
        tokens = body.split()
        if not tokens:
            continue
        if not _is_number(tokens[0]):  # a section keyword
            name = " ".join(tokens)
            if name in seen_sections:
                raise fail(lineno, f"section {name!r} appears twice")
            seen_sections.add(name)
            if name == "Atoms":
                style = comment.strip()
                if style and style.split()[0] != "sphere":
                    raise fail(
                        lineno,
                        f"Atoms section is for atom_style {style.split()[0]!r}; only 'sphere' "
                        "(id type diameter density x y z) is supported",
                    )
            elif name in ("Bonds", "Angles", "Dihedrals", "Impropers", "Ellipsoids", "Lines"):
                raise fail(lineno, f"section {name!r} is not supported for spheres")
            section = name
            continue
        if section is None:  # header
            rest = " ".join(tokens[1:])
            if rest == "atoms" and len(tokens) == 2:
                n_atoms = _num(path, lineno, tokens[0], int, "atom count")
                if n_atoms < 1:
                    raise fail(lineno, f"atom count must be >= 1, got {n_atoms}")
            elif rest == "atom types" and len(tokens) == 3:
                _num(path, lineno, tokens[0], int, "atom type count")
            elif len(tokens) == 4 and tokens[2:] in (
                ["xlo", "xhi"],
                ["ylo", "yhi"],
                ["zlo", "zhi"],
            ):
                axis = "xyz".index(tokens[2][0])
                lo = _num(path, lineno, tokens[0], float, f"{tokens[2]}")
                hi = _num(path, lineno, tokens[1], float, f"{tokens[3]}")
                if not hi > lo:
                    raise fail(lineno, f"{tokens[3]} {hi!r} must exceed {tokens[2]} {lo!r}")
                bounds[axis] = (lo, hi)
            elif len(tokens) == 6 and tokens[3:] == ["xy", "xz", "yz"]:
                tilts = [_num(path, lineno, t, float, "tilt factor") for t in tokens[:3]]
                if any(t != 0.0 for t in tilts):
                    raise fail(
                        lineno,
                        f"triclinic box (xy xz yz = {tokens[0]} {tokens[1]} {tokens[2]}) is not "
                        "supported: thermodem needs an orthogonal periodic box",
                    )
            elif rest in _TOPOLOGY_COUNTS or rest in _TYPE_COUNTS:
                if _num(path, lineno, tokens[0], int, rest) != 0:
                    raise fail(lineno, f"{rest} are not supported for atom_style sphere")
            elif rest.startswith("extra ") or rest.endswith(" per atom"):
                pass  # storage hints for bonded styles: irrelevant here
            else:
                raise fail(lineno, f"unrecognised header line {body.strip()!r}")
            continue
        if section == "Atoms":
            if len(tokens) not in (7, 10):
                raise fail(
                    lineno,
                    f"Atoms line has {len(tokens)} columns; atom_style sphere needs 7 "
                    "(id type diameter density x y z) or 10 (with image flags ix iy iz)",
                )
            aid = _num(path, lineno, tokens[0], int, "atom-ID")
            atype = _num(path, lineno, tokens[1], int, "atom-type")
            diameter = _num(path, lineno, tokens[2], float, "diameter")
            density = _num(path, lineno, tokens[3], float, "density")
            pos = tuple(_num(path, lineno, t, float, "coordinate") for t in tokens[4:7])
            for t in tokens[7:]:
                _num(path, lineno, t, int, "image flag")
            if aid in atoms:
                raise fail(lineno, f"atom-ID {aid} repeated (first on line {atoms[aid][0]})")
            if atype < 1:
                raise fail(lineno, f"atom-type must be >= 1, got {atype}")
            if not diameter > 0:
                raise fail(
                    lineno, f"diameter {diameter!r} must be > 0 (point particles unsupported)"
                )
            if not density > 0:
                raise fail(lineno, f"density {density!r} must be > 0")
            atoms[aid] = (lineno, diameter, density, pos)
        elif section == "Velocities":
            if len(tokens) != 7:
                raise fail(
                    lineno,
                    f"Velocities line has {len(tokens)} columns; atom_style sphere needs 7 "
                    "(id vx vy vz wx wy wz)",
                )
            aid = _num(path, lineno, tokens[0], int, "atom-ID")
            vals = tuple(_num(path, lineno, t, float, "velocity") for t in tokens[1:])
            if aid in velocities:
                raise fail(lineno, f"atom-ID {aid} has a second velocity line")
            velocities[aid] = (lineno, vals)
        # other sections (Masses, Pair Coeffs, ...) do not affect a sphere State: skipped

    last = len(raw_lines)
    if n_atoms is None:
        raise fail(last, "header has no 'N atoms' line")
    for axis, key in enumerate(("xlo xhi", "ylo yhi", "zlo zhi")):
        if axis not in bounds:
            raise fail(last, f"header has no '{key}' line")
    if "Atoms" not in seen_sections:
        raise fail(last, "no Atoms section")
    if len(atoms) != n_atoms:
        raise fail(last, f"header declares {n_atoms} atoms, Atoms section has {len(atoms)}")
    for aid, (lineno, _) in velocities.items():
        if aid not in atoms:
            raise fail(lineno, f"velocity for unknown atom-ID {aid}")

    ids = sorted(atoms)
    lo = np.array([bounds[a][0] for a in range(3)])
    box = np.array([bounds[a][1] - bounds[a][0] for a in range(3)])
    x = np.array([atoms[i][3] for i in ids], dtype=np.float64) - lo
    radius = 0.5 * np.array([atoms[i][1] for i in ids], dtype=np.float64)
    dens = np.array([atoms[i][2] for i in ids], dtype=np.float64)
    lines_of = [atoms[i][0] for i in ids]
    mismatch = np.flatnonzero(np.abs(dens / dens[0] - 1.0) > 1e-12)
    if mismatch.size:
        p = int(mismatch[0])
        raise fail(
            lines_of[p],
            f"density {dens[p]!r} differs from {dens[0]!r} (line {lines_of[0]}): thermodem "
            "models a single material",
        )
    rmax = float(radius.max())
    if float(box.min()) < 4.0 * rmax:
        raise fail(
            lines_of[int(np.argmax(radius))],
            f"box edge {float(box.min())!r} is shorter than two diameters ({4 * rmax!r}): "
            "the minimum image convention fails",
        )
    v = np.zeros((len(ids), 3))
    omega = np.zeros((len(ids), 3))
    index = {aid: p for p, aid in enumerate(ids)}
    for aid, (_, vals) in velocities.items():
        v[index[aid]] = vals[:3]
        omega[index[aid]] = vals[3:]
    return State(
        x=_wrap(x, box),
        radius0=radius,
        box=box,
        material=material,
        density_scale=float(dens[0]) / material.density,
        v=v,
        omega=omega,
        radius=radius.copy(),
    )
