"""Particle state of a periodic sphere packing: structure-of-arrays, float64, SI units."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Material:
    """Elastic and thermal properties of the (single) particle material, SI units."""

    G: float = 29.0e9  # shear modulus [Pa]            (Table 1)
    nu: float = 0.20  # Poisson's ratio [-]             (Table 1)
    density: float = 2700.0  # [kg/m^3]                (Table 1)
    alpha: float = 9.0e-6  # linear expansion [1/K]    (Table 1)

    @property
    def M(self) -> float:
        """Material variable M = G/(1-nu) (eq. 12), equal to the Hertz E* of like spheres."""
        return self.G / (1.0 - self.nu)

    @property
    def G_star(self) -> float:
        """Mindlin effective shear modulus G* = G/(2(2-nu)) of like spheres."""
        return self.G / (2.0 * (2.0 - self.nu))


def pair_moduli(G_i, nu_i, G_j, nu_j):
    """Hertz E* and Mindlin G* of a contact between spheres of two materials (shear moduli
    G [Pa], Poisson's ratios nu; numpy-broadcast):

        1/E* = (1 - nu_i)/(2 G_i) + (1 - nu_j)/(2 G_j)     (= (1-nu_i^2)/E_i + (1-nu_j^2)/E_j)
        1/G* = (2 - nu_i)/G_i + (2 - nu_j)/G_j             (= 2(2-nu_i)(1+nu_i)/E_i + ...)

    For like material E* = G/(1-nu) = M (eq. 12) and G* = G/(2(2-nu)), as `Material`'s."""
    E = 1.0 / ((1.0 - nu_i) / (2.0 * G_i) + (1.0 - nu_j) / (2.0 * G_j))
    Gs = 1.0 / ((2.0 - nu_i) / G_i + (2.0 - nu_j) / G_j)
    return E, Gs


@dataclass
class State:
    """Positions, velocities and radii of N spheres in a periodic orthorhombic cell.

    Velocities are *fluctuations* about the affine flow of the cell (v_total = v + eps_dot * x), so
    the cell's own motion does not appear in the kinetic energy or the kinetic stress.
    Mass is fixed from the reference radius ``radius0`` (heating conserves mass); ``radius`` is the
    current radius. ``density_scale`` multiplies the physical density in every mass.

    A mixture of materials gives ``materials`` (one `Material` per species) and ``species`` (each
    particle's index into it); every contact then has its own E*, G* (`pair_moduli`) and every
    particle its species' density. Without them the sample is of one material, ``material``, and
    ``species`` is all zeros. With them ``material`` is ``materials[0]`` (the reference: a
    mixture's physics never reads it; estimates of time scale use `stiffest` and ``mass``).
    """

    x: np.ndarray  # (N, 3) positions in [0, L)
    radius0: np.ndarray  # (N,) reference radius R_T [m]
    box: np.ndarray  # (3,) cell edge lengths [m]
    material: Material = field(default_factory=Material)
    density_scale: float = 1.0
    v: np.ndarray | None = None  # (N, 3) fluctuation velocity [m/s]
    omega: np.ndarray | None = None  # (N, 3) angular velocity [rad/s]
    radius: np.ndarray | None = None  # (N,) current radius [m]
    time: float = 0.0
    step: int = 0
    species: np.ndarray | None = None  # (N,) int64 index into ``materials``
    materials: tuple[Material, ...] | None = None  # one per species (a mixture), else None

    def __post_init__(self) -> None:
        self.x = np.ascontiguousarray(self.x, dtype=np.float64)
        self.radius0 = np.ascontiguousarray(self.radius0, dtype=np.float64)
        self.box = np.ascontiguousarray(self.box, dtype=np.float64)
        n = self.x.shape[0]
        if self.x.shape != (n, 3) or self.radius0.shape != (n,) or self.box.shape != (3,):
            raise ValueError(
                f"State: shapes x {self.x.shape}, radius0 {self.radius0.shape}, box {self.box.shape}"
            )
        if self.v is None:
            self.v = np.zeros((n, 3))
        if self.omega is None:
            self.omega = np.zeros((n, 3))
        if self.radius is None:
            self.radius = self.radius0.copy()
        self.v = np.ascontiguousarray(self.v, dtype=np.float64)
        self.omega = np.ascontiguousarray(self.omega, dtype=np.float64)
        self.radius = np.ascontiguousarray(self.radius, dtype=np.float64)
        if self.species is None:
            self.species = np.zeros(n, np.int64)
        self.species = np.ascontiguousarray(self.species, dtype=np.int64)
        if self.materials is not None:
            self.materials = tuple(self.materials)
            if len(self.materials) == 1:  # one species is one material
                self.material, self.materials = self.materials[0], None
            else:
                self.material = self.materials[0]
        ns = 1 if self.materials is None else len(self.materials)
        if self.species.shape != (n,) or (
            n and (self.species.min() < 0 or self.species.max() >= ns)
        ):
            raise ValueError(f"State: species must be (N,) indices in [0, {ns})")
        self.x %= self.box  # wrap into the primary cell
        self.x[self.x >= self.box] = 0.0  # x = -tiny gives (-tiny) % L == L: that is 0

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def volume(self) -> float:
        return float(np.prod(self.box))

    @property
    def mixed(self) -> bool:
        """Whether the particles are of more than one material."""
        return self.materials is not None

    @property
    def species_materials(self) -> tuple[Material, ...]:
        """One `Material` per species: ``materials``, or ``(material,)``."""
        return self.materials if self.materials is not None else (self.material,)

    @property
    def density(self) -> float | np.ndarray:
        """Each particle's density [kg/m^3] (a scalar for one material)."""
        if self.materials is None:
            return self.material.density
        return np.array([m.density for m in self.materials])[self.species]

    @property
    def mean_density(self) -> float:
        """The particles' solid-volume mean density [kg/m^3] (the material's for one)."""
        if self.materials is None:
            return self.material.density
        v = self.radius0**3
        return float(np.sum(self.density * v) / np.sum(v))

    @property
    def M_bounds(self) -> tuple[float, float]:
        """(softest, stiffest) M = G/(1-nu) of the species (eq. 12; one material: M twice)."""
        ms = [m.M for m in self.species_materials]
        return min(ms), max(ms)

    @property
    def mass(self) -> np.ndarray:
        """Particle masses [kg], from the reference radius and the scaled density."""
        return self.density_scale * self.density * (4.0 / 3.0) * np.pi * self.radius0**3

    def moduli(self) -> np.ndarray:
        """The contact constants per species pair, shape (S, S, 3): (4/3) E*, 2 E*, 8 G*, the
        prefactors of F_n, k_n and k_t (contact.py); like pairs take `Material.M` and
        `Material.G_star` exactly, unlike ones `pair_moduli`."""
        mats = self.species_materials
        ns = len(mats)
        out = np.empty((ns, ns, 3))
        for a, ma in enumerate(mats):
            for b, mb in enumerate(mats):
                if a == b:
                    e, g = ma.M, ma.G_star
                else:
                    e, g = pair_moduli(ma.G, ma.nu, mb.G, mb.nu)
                out[a, b] = ((4.0 / 3.0) * e, 2.0 * e, 8.0 * g)
        return out

    def thermal_radius(self, strain) -> np.ndarray:
        """Radii after a thermal strain ``strain`` (a scalar, or one per species): R_T (1 + eps)."""
        eps = np.asarray(strain, dtype=np.float64)
        if eps.ndim:
            eps = eps[self.species]
        return self.radius0 * (1.0 + eps)

    @property
    def inertia(self) -> np.ndarray:
        """Moments of inertia of solid spheres, 2/5 m R^2, from the reference radius."""
        return 0.4 * self.mass * self.radius0**2

    def solid_volume(self) -> float:
        """Volume of the spheres at their current radii (overlaps not subtracted)."""
        return float((4.0 / 3.0) * np.pi * np.sum(self.radius**3))

    def void_ratio(self) -> float:
        """e = V_void / V_solid, from the current radii (eq. 3's e)."""
        vs = self.solid_volume()
        return (self.volume - vs) / vs

    def reordered(self, order: np.ndarray) -> State:
        """A copy with particle k of the new state = particle ``order[k]`` of this one."""
        order = np.asarray(order, dtype=np.int64)
        new = self.copy()
        for name in ("x", "radius0", "v", "omega", "radius", "species"):
            setattr(new, name, np.ascontiguousarray(getattr(self, name)[order]))
        return new

    def copy(self) -> State:
        return State(
            x=self.x.copy(),
            radius0=self.radius0.copy(),
            box=self.box.copy(),
            material=Material(**vars(self.material)),
            density_scale=self.density_scale,
            v=self.v.copy(),
            omega=self.omega.copy(),
            radius=self.radius.copy(),
            time=self.time,
            step=self.step,
            species=self.species.copy(),
            materials=None
            if self.materials is None
            else tuple(Material(**vars(m)) for m in self.materials),
        )


@dataclass
class ContactHistory:
    """Tangential contact history carried between runs: pair (i, j) with i < j and the stored
    tangential force on i from j [N] (incremental Mindlin, rotated into the current tangent plane).
    Needed to continue a frictional run bit-for-bit from a snapshot."""

    i: np.ndarray  # (K,) int64
    j: np.ndarray  # (K,) int64
    ft: np.ndarray  # (K, 3) float64

    @staticmethod
    def empty() -> ContactHistory:
        return ContactHistory(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 3)))

    def __len__(self) -> int:
        return int(self.i.shape[0])

    def reordered(self, order: np.ndarray) -> ContactHistory:
        """The history of `State.reordered(order)`: labels mapped, pairs kept as i < j."""
        order = np.asarray(order, dtype=np.int64)
        new_label = np.empty_like(order)
        new_label[order] = np.arange(order.size)
        i, j = new_label[self.i], new_label[self.j]
        swap = i > j
        ft = np.where(swap[:, None], -self.ft, self.ft)  # the force on the lower label
        return ContactHistory(np.where(swap, j, i), np.where(swap, i, j), np.ascontiguousarray(ft))
