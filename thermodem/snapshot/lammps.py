"""LAMMPS data files for ``atom_style sphere`` (``units si``): export of a State, validated import.

:func:`write_lammps_data` writes box 0..L, one atom type, ``Atoms # sphere`` lines ``id type
diameter density x y z ix iy iz`` and a ``Velocities`` section, atomically; the density column is
the physical one unless ``scaled_density`` (thermodem's mass scaling, for the same dynamics in
LAMMPS), and the title line says which. :func:`read_lammps_data` parses such a file (also from
LAMMPS's ``write_data`` or other tools; plain or gzip-compressed) line by line in
:class:`_DataParser` (header, section keywords, Atoms and Velocities lines: one method each),
then checks it as a whole and builds the State (:func:`_assemble`). LAMMPS data files carry no
units: SI is assumed. Every error is a :class:`~thermodem.snapshot.validate.SnapshotError`
naming the line.
"""

from __future__ import annotations

import gzip
import math
import zlib
from typing import Any

import numpy as np

import thermodem
from thermodem._atomic import atomic_write
from thermodem.dem.state import Material, State
from thermodem.snapshot.validate import (
    GZIP_MAGIC,
    HDF5_MAGIC,
    PathLike,
    SnapshotError,
    validate_state_for_write,
    wrap,
)


def write_lammps_data(path: PathLike, state: State, *, scaled_density: bool = False) -> None:
    """Write ``state`` as a LAMMPS data file for ``atom_style sphere`` (``units si``), atomically.

    Box 0..L, one atom type, columns ``id type diameter density x y z ix iy iz`` (image flags 0:
    positions are wrapped) and a ``Velocities`` section ``id vx vy vz wx wy wz``. The diameter is
    the current one (2 R). The density column is the material's physical density rho (LAMMPS's
    masses are the real ones), or with ``scaled_density`` thermodem's scaled density s*rho (its
    masses equal ``state.mass``: the same dynamics at the same time step, as the bench's LAMMPS
    comparison needs); either times (R0/R)^3 where the radius differs from the reference radius,
    so that the mass is set by R0. The title line says which density was written, and s.
    """
    validate_state_for_write(path, state)
    if state.mixed:
        raise SnapshotError(
            path, "species", "a mixture of materials: the LAMMPS export writes one material only"
        )
    n = state.n
    rho = state.material.density
    s = state.density_scale
    dens = s * rho if scaled_density else rho
    per_atom = np.full(n, dens)
    grown = state.radius != state.radius0
    per_atom[grown] = dens * (state.radius0[grown] / state.radius[grown]) ** 3
    if scaled_density:
        said = f"scaled density s*rho = {dens!r} kg/m^3 (density scaling s = {s!r} applied)"
    else:
        said = (
            f"physical density rho = {rho!r} kg/m^3 (thermodem's density scaling {s!r} not applied)"
        )
    lines = [
        (
            f"LAMMPS data file written by thermodem {thermodem.__version__} (atom_style sphere, "
            f"units si, step {int(state.step)}, time {float(state.time)!r} s; density column: "
            f"{said})"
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
_UNSUPPORTED_SECTIONS = ("Bonds", "Angles", "Dihedrals", "Impropers", "Ellipsoids", "Lines")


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


class _DataParser:
    """The line-by-line state of reading one data file: header values, atoms, velocities."""

    def __init__(self, path: PathLike) -> None:
        self.path = path
        self.n_atoms: int | None = None
        self.bounds: dict[int, tuple[float, float]] = {}
        self.atoms: dict[int, tuple[int, float, float, tuple[float, ...]]] = {}
        self.velocities: dict[int, tuple[int, tuple[float, ...]]] = {}
        self.section: str | None = None
        self.seen_sections: set[str] = set()

    def fail(self, lineno: int, message: str) -> SnapshotError:
        return SnapshotError(self.path, f"line {lineno}", message)

    def num(self, lineno: int, token: str, kind: type, what: str) -> Any:
        return _num(self.path, lineno, token, kind, what)

    def line(self, lineno: int, raw: str) -> None:
        body, _, comment = raw.partition("#")
        tokens = body.split()
        if not tokens:
            return
        if not _is_number(tokens[0]):
            self.keyword(lineno, tokens, comment)
        elif self.section is None:
            self.header(lineno, tokens, body)
        elif self.section == "Atoms":
            self.atom(lineno, tokens)
        elif self.section == "Velocities":
            self.velocity(lineno, tokens)
        # other sections (Masses, Pair Coeffs, ...) do not affect a sphere State: skipped

    def keyword(self, lineno: int, tokens: list[str], comment: str) -> None:
        """A section keyword line (``Atoms # sphere``, ``Velocities``, ``Masses``, ...)."""
        name = " ".join(tokens)
        if name in self.seen_sections:
            raise self.fail(lineno, f"section {name!r} appears twice")
        self.seen_sections.add(name)
        if name == "Atoms":
            style = comment.strip()
            if style and style.split()[0] != "sphere":
                raise self.fail(
                    lineno,
                    f"Atoms section is for atom_style {style.split()[0]!r}; only 'sphere' "
                    "(id type diameter density x y z) is supported",
                )
        elif name in _UNSUPPORTED_SECTIONS:
            raise self.fail(lineno, f"section {name!r} is not supported for spheres")
        self.section = name

    def header(self, lineno: int, tokens: list[str], body: str) -> None:
        """A header line before the first section: counts, box bounds, tilt factors."""
        rest = " ".join(tokens[1:])
        if rest == "atoms" and len(tokens) == 2:
            self.n_atoms = self.num(lineno, tokens[0], int, "atom count")
            if self.n_atoms < 1:
                raise self.fail(lineno, f"atom count must be >= 1, got {self.n_atoms}")
        elif rest == "atom types" and len(tokens) == 3:
            self.num(lineno, tokens[0], int, "atom type count")
        elif len(tokens) == 4 and tokens[2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            axis = "xyz".index(tokens[2][0])
            lo = self.num(lineno, tokens[0], float, f"{tokens[2]}")
            hi = self.num(lineno, tokens[1], float, f"{tokens[3]}")
            if not hi > lo:
                raise self.fail(lineno, f"{tokens[3]} {hi!r} must exceed {tokens[2]} {lo!r}")
            self.bounds[axis] = (lo, hi)
        elif len(tokens) == 6 and tokens[3:] == ["xy", "xz", "yz"]:
            tilts = [self.num(lineno, t, float, "tilt factor") for t in tokens[:3]]
            if any(t != 0.0 for t in tilts):
                raise self.fail(
                    lineno,
                    f"triclinic box (xy xz yz = {tokens[0]} {tokens[1]} {tokens[2]}) is not "
                    "supported: thermodem needs an orthogonal periodic box",
                )
        elif rest in _TOPOLOGY_COUNTS or rest in _TYPE_COUNTS:
            if self.num(lineno, tokens[0], int, rest) != 0:
                raise self.fail(lineno, f"{rest} are not supported for atom_style sphere")
        elif rest.startswith("extra ") or rest.endswith(" per atom"):
            pass  # storage hints for bonded styles: irrelevant here
        else:
            raise self.fail(lineno, f"unrecognised header line {body.strip()!r}")

    def atom(self, lineno: int, tokens: list[str]) -> None:
        """``atom-ID atom-type diameter density x y z [ix iy iz]``."""
        if len(tokens) not in (7, 10):
            raise self.fail(
                lineno,
                f"Atoms line has {len(tokens)} columns; atom_style sphere needs 7 "
                "(id type diameter density x y z) or 10 (with image flags ix iy iz)",
            )
        aid = self.num(lineno, tokens[0], int, "atom-ID")
        atype = self.num(lineno, tokens[1], int, "atom-type")
        diameter = self.num(lineno, tokens[2], float, "diameter")
        density = self.num(lineno, tokens[3], float, "density")
        pos = tuple(self.num(lineno, t, float, "coordinate") for t in tokens[4:7])
        for t in tokens[7:]:
            self.num(lineno, t, int, "image flag")
        if aid in self.atoms:
            raise self.fail(lineno, f"atom-ID {aid} repeated (first on line {self.atoms[aid][0]})")
        if atype < 1:
            raise self.fail(lineno, f"atom-type must be >= 1, got {atype}")
        if not diameter > 0:
            raise self.fail(
                lineno, f"diameter {diameter!r} must be > 0 (point particles unsupported)"
            )
        if not density > 0:
            raise self.fail(lineno, f"density {density!r} must be > 0")
        self.atoms[aid] = (lineno, diameter, density, pos)

    def velocity(self, lineno: int, tokens: list[str]) -> None:
        """``atom-ID vx vy vz wx wy wz``."""
        if len(tokens) != 7:
            raise self.fail(
                lineno,
                f"Velocities line has {len(tokens)} columns; atom_style sphere needs 7 "
                "(id vx vy vz wx wy wz)",
            )
        aid = self.num(lineno, tokens[0], int, "atom-ID")
        vals = tuple(self.num(lineno, t, float, "velocity") for t in tokens[1:])
        if aid in self.velocities:
            raise self.fail(lineno, f"atom-ID {aid} has a second velocity line")
        self.velocities[aid] = (lineno, vals)

    def check_complete(self, last: int) -> None:
        """After the last line: the header and the sections agree with each other."""
        if self.n_atoms is None:
            raise self.fail(last, "header has no 'N atoms' line")
        for axis, key in enumerate(("xlo xhi", "ylo yhi", "zlo zhi")):
            if axis not in self.bounds:
                raise self.fail(last, f"header has no '{key}' line")
        if "Atoms" not in self.seen_sections:
            raise self.fail(last, "no Atoms section")
        if len(self.atoms) != self.n_atoms:
            raise self.fail(
                last, f"header declares {self.n_atoms} atoms, Atoms section has {len(self.atoms)}"
            )
        for aid, (lineno, _) in self.velocities.items():
            if aid not in self.atoms:
                raise self.fail(lineno, f"velocity for unknown atom-ID {aid}")


def _assemble(d: _DataParser, material: Material) -> State:
    """The State of a parsed file: atoms by ID, origin at 0, wrapped; one density, a sane box."""
    atoms, bounds = d.atoms, d.bounds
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
        raise d.fail(
            lines_of[p],
            f"density {dens[p]!r} differs from {dens[0]!r} (line {lines_of[0]}): thermodem "
            "models a single material",
        )
    rmax = float(radius.max())
    if float(box.min()) < 4.0 * rmax:
        raise d.fail(
            lines_of[int(np.argmax(radius))],
            f"box edge {float(box.min())!r} is shorter than two diameters ({4 * rmax!r}): "
            "the minimum image convention fails",
        )
    v = np.zeros((len(ids), 3))
    omega = np.zeros((len(ids), 3))
    index = {aid: p for p, aid in enumerate(ids)}
    for aid, (_, vals) in d.velocities.items():
        v[index[aid]] = vals[:3]
        omega[index[aid]] = vals[3:]
    return State(
        x=wrap(x, box),
        radius0=radius,
        box=box,
        material=material,
        density_scale=float(dens[0]) / material.density,
        v=v,
        omega=omega,
        radius=radius.copy(),
    )


def _read_lines(path: PathLike) -> list[str]:
    """The file's lines, decompressed first when it starts with the gzip magic bytes."""
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError as exc:
        raise SnapshotError(path, "file", f"cannot be read ({exc})") from None
    if data.startswith(GZIP_MAGIC):
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as exc:  # BadGzipFile, a truncated stream
            raise SnapshotError(
                path, "file", f"gzip-compressed file cannot be decompressed ({exc})"
            ) from None
    if data.startswith(HDF5_MAGIC):
        raise SnapshotError(
            path, "file", "holds an HDF5 file (a snapshot?), not a LAMMPS data file"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SnapshotError(path, "file", f"cannot be read ({exc})") from None
    return text.splitlines()


def read_lammps_data(path: PathLike, material: Material | None = None) -> State:
    """Read a LAMMPS data file written for ``atom_style sphere`` (SI units assumed: LAMMPS data files
    carry none) and validate it.

    Atoms lines ``atom-ID atom-type diameter density x y z [ix iy iz]``; an optional ``Velocities``
    section ``atom-ID vx vy vz wx wy wz``. The box must be orthogonal (non-zero ``xy xz yz`` tilts
    are refused) and periodic; its origin is shifted to 0 and coordinates are wrapped into it (as
    LAMMPS remaps periodic atoms on read; image flags only record the unwrapped position, which a
    periodic State does not keep). Particles are ordered by atom-ID; ``radius0 = radius =
    diameter/2``; all densities must agree (one material) and set ``density_scale = density /
    material.density`` (1 for a file with the physical density, thermodem's default export).
    A gzip-compressed file (``.data.gz``; told by its magic bytes, whatever its name) is read
    decompressed. Errors raise SnapshotError naming the line.
    """
    material = material if material is not None else Material()
    raw_lines = _read_lines(path)
    if not raw_lines:
        raise SnapshotError(path, "line 1", "empty file")
    parser = _DataParser(path)
    for lineno, raw in enumerate(raw_lines[1:], start=2):  # line 1 is the title
        parser.line(lineno, raw)
    parser.check_complete(len(raw_lines))
    return _assemble(parser, material)
