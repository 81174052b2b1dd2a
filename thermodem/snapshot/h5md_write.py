"""Writing a thermodem snapshot: one frame of a State as H5MD 1.1, atomically.

:func:`write_snapshot` first validates everything it is given (contact history shapes, per-contact
extras aligned with it, numeric observables, a JSON-serialisable card, a state the readers would
accept) and only then writes, through :func:`thermodem._atomic.atomic_write`, so a reader sees the
old file or the whole new one. The layout is described in :mod:`thermodem.snapshot`; each group is
written by one helper (header, particles, observables, parameters, contacts), in that order, and
last the checksum of it all (the root attribute ``thermodem_checksum``; the scheme is in
:mod:`thermodem.snapshot.integrity`), which every reader checks.
A stage's history (``series``, a :class:`~thermodem.snapshot.series.TimeSeries`) goes under
``/observables/history`` as H5MD 1.1 time-dependent elements, one per quantity sharing ``step`` and
``time`` (:mod:`thermodem.snapshot.series` says why there), beside the end-state observables,
which stay one-frame elements ``/observables/<name>``.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import h5py
import numpy as np

import thermodem
from thermodem._atomic import atomic_write
from thermodem.dem.state import ContactHistory, State
from thermodem.snapshot.integrity import stamp
from thermodem.snapshot.series import TimeSeries, write_series
from thermodem.snapshot.validate import (
    PARTICLE_UNITS,
    PathLike,
    unit_for,
    validate_state_for_write,
)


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


MATERIAL_UNITS = (("G", "Pa"), ("nu", None), ("density", "kg m-3"), ("alpha", "K-1"))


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


def _checked_history(
    history: ContactHistory, contacts: dict[str, np.ndarray] | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """(i, j, ft, extras) of the contact history, shapes and dtypes checked."""
    k = len(history)
    hi = np.asarray(history.i)
    hj = np.asarray(history.j)
    hft = np.asarray(history.ft, dtype=np.float64)
    if hi.shape != (k,) or hj.shape != (k,) or hft.shape != (k, 3):
        raise ValueError(
            f"write_snapshot: contact history shapes i {hi.shape}, j {hj.shape}, ft {hft.shape}"
        )
    if hi.dtype.kind not in "iu" or hj.dtype.kind not in "iu":
        raise ValueError("write_snapshot: contact indices must be integers")
    extras = _aligned_arrays("contact", contacts, ("i", "j", "ft"), k, f"history contacts K = {k}")
    return hi, hj, hft, extras


def _aligned_arrays(
    kind: str, arrays: dict[str, Any] | None, reserved: Any, length: int, what: str
) -> dict[str, np.ndarray]:
    """Extra per-``kind`` arrays: names not ``reserved``, numeric, leading dimension ``length``
    (``what`` names that count in the error)."""
    extras: dict[str, np.ndarray] = {}
    for name, value in (arrays or {}).items():
        if name in reserved or "/" in name or not name:
            raise ValueError(f"write_snapshot: {kind} array name {name!r} is reserved or invalid")
        arr = _numeric_array(f"{kind}s[{name!r}]", value)
        if arr.ndim == 0 or arr.shape[0] != length:
            raise ValueError(
                f"write_snapshot: {kind}s[{name!r}] has shape {arr.shape}; its leading dimension "
                f"must be the number of {what}"
            )
        extras[name] = arr
    return extras


def _split_observables(observables: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """(numeric, text) observables; names checked."""
    numeric_obs: dict[str, np.ndarray] = {}
    text_obs: dict[str, str] = {}
    for name, value in observables.items():
        if "/" in name or not name:
            raise ValueError(f"write_snapshot: observable name {name!r} is invalid")
        if isinstance(value, str):
            text_obs[name] = value
        else:
            numeric_obs[name] = _numeric_array(f"observable {name!r}", value)
    return numeric_obs, text_obs


def _write_header(f: h5py.File, author: str) -> None:
    h5md = f.create_group("h5md")
    h5md.attrs["version"] = np.array([1, 1], dtype=np.int32)
    h5md.create_group("author").attrs["name"] = author
    creator = h5md.create_group("creator")
    creator.attrs["name"] = "thermodem"
    creator.attrs["version"] = thermodem.__version__


def _write_particles(f: h5py.File, state: State, step: int, time: float) -> None:
    part = f.create_group("particles/all")
    box = part.create_group("box")
    box.attrs["dimension"] = np.int32(3)
    box.attrs["boundary"] = ["periodic", "periodic", "periodic"]
    _time_element(box, "edges", state.box, step, time, "m")
    for name, value in (
        ("position", state.x),
        ("velocity", state.v),
        ("angular_velocity", state.omega),
        ("radius", state.radius),
        ("radius0", state.radius0),
        ("mass", state.mass),
    ):
        _time_element(part, name, value, step, time, PARTICLE_UNITS[name])
    if state.mixed:  # H5MD's species: each particle's index into /parameters/species
        part.create_dataset("species", data=state.species.astype(np.int64))


def _write_parameters(
    f: h5py.File, state: State, time: float, card_bytes: bytes, text_obs: dict[str, str]
) -> None:
    mat = state.material
    par = f.create_group("parameters")
    par.create_dataset(
        "card_json", data=card_bytes, dtype=h5py.string_dtype("utf-8", len(card_bytes))
    )
    _scalar(par, "density_scale", np.float64(state.density_scale))
    _scalar(par, "time", np.float64(time), "s")
    _scalar(par, "step", np.int64(state.step))
    mg = par.create_group("material")
    for name, unit in MATERIAL_UNITS:
        _scalar(mg, name, np.float64(getattr(mat, name)), unit)
    if state.mixed:  # one row per species (material above: species 0's)
        sg = par.create_group("species")
        for name, unit in MATERIAL_UNITS:
            _scalar(sg, name, np.array([getattr(m, name) for m in state.materials]), unit)
    tg = par.create_group("text_observables")
    for name, value in text_obs.items():
        tg.attrs[name] = value


def _write_contacts(
    f: h5py.File,
    hi: np.ndarray,
    hj: np.ndarray,
    hft: np.ndarray,
    extras: dict[str, np.ndarray],
    units: dict[str, str],
) -> None:
    cg = f.create_group("contacts")
    cg.attrs["description"] = "tangential contact history: pair (i, j), i < j, ft on i from j"
    cg.create_dataset("i", data=hi.astype(np.int64))
    cg.create_dataset("j", data=hj.astype(np.int64))
    _scalar(cg, "ft", hft, "N")
    for name, arr in extras.items():
        _scalar(cg, name, arr, units.get(name, unit_for(name)))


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
    particles: dict[str, np.ndarray] | None = None,
    series: TimeSeries | None = None,
) -> None:
    """Write one frame of ``state`` (+ contact history, observables, the card) as H5MD 1.1, atomically.

    ``observables``: numbers and numeric arrays go to ``/observables/<name>`` (unit attribute from
    ``units`` or inferred from the name: p/stress -> Pa, ``*_kPa`` -> kPa, energies -> J, ...);
    strings to ``/parameters/text_observables``. ``parameters`` (the card) must be
    JSON-serialisable. ``contacts``: extra per-contact arrays aligned with ``history`` (leading
    dimension K = len(history)), e.g. overlap, fn, branch. ``particles``: extra per-particle
    arrays (leading dimension N), written as elements of ``/particles/all`` beside the position,
    e.g. stress, coordination, rattler. ``step`` defaults to ``state.step``.
    The file carries a checksum of its content (``thermodem_checksum``), checked on read.
    ``series``: the stage's history, written under ``/observables/history`` (one time-dependent
    element per quantity; :mod:`thermodem.snapshot.series`).
    """
    units = dict(units or {})
    h5md_step = int(state.step if step is None else step)
    time = float(state.time)
    # ---- validate everything before touching the disk
    hi, hj, hft, extras = _checked_history(history, contacts)
    numeric_obs, text_obs = _split_observables(observables)
    reserved = (*PARTICLE_UNITS, "box")
    particle_extras = _aligned_arrays(
        "particle", particles, reserved, state.n, f"particles N = {state.n}"
    )
    card_json = json.dumps(parameters, default=_json_default, ensure_ascii=False, sort_keys=False)
    card_bytes = card_json.encode("utf-8")
    if series is not None:
        series.check(path)
        if "history" in numeric_obs:
            raise ValueError("write_snapshot: observable 'history' clashes with the series group")

    def write(tmp: str) -> None:
        with h5py.File(tmp, "w-") as f:
            _write_header(f, author)
            _write_particles(f, state, h5md_step, time)
            for name, arr in particle_extras.items():
                unit = units.get(name, unit_for(name))
                _time_element(f["particles/all"], name, arr, h5md_step, time, unit)
            obs = f.create_group("observables")
            for name, arr in numeric_obs.items():
                _time_element(obs, name, arr, h5md_step, time, units.get(name, unit_for(name)))
            if series is not None:
                write_series(f, series)
            _write_parameters(f, state, time, card_bytes, text_obs)
            _write_contacts(f, hi, hj, hft, extras, units)
            stamp(f)  # last: the checksum of all the above (thermodem.snapshot.integrity)

    validate_state_for_write(path, state)
    atomic_write(path, write)
