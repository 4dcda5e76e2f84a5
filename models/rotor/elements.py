"""Finite elements of a lateral rotor model: shaft, disk, point mass, bearing, unbalance.

Coordinates and signs (both planes use the same convention, paper eq 31)
------------------------------------------------------------------------
The shaft axis is ``z``; ``x`` is horizontal and ``y`` vertical (up). At each
node the x-z plane carries ``(x, theta)`` and the y-z plane ``(y, phi)`` where
the angles are *slopes* of the deflected axis: ``theta = dx/dz`` and
``phi = dy/dz`` (for a Timoshenko element: the cross-section rotation that
equals the slope when shear vanishes). In terms of rotations about the
axes, ``theta`` is the rotation about ``+y`` and ``phi`` the rotation about
``-x``. With this choice the element matrices of the two planes are identical
and the paper's bend vector ``e_j = [d_j; -i d_j]`` (eq 36–37) applies to both
planes with the same ``d_j``.

Gyroscopic coupling: a disk spinning at ``Omega`` about ``+z`` (from ``x``
toward ``y``, the sense in which the unbalance force ``[cos, sin](Omega t)``
turns) has, from ``dH/dt = M`` with ``H = Ip Omega n + Id n x dn/dt``,
``n = (theta, phi, 1)``::

    Id theta'' + Ip Omega phi'   = M_theta
    Id phi''   - Ip Omega theta' = M_phi

so the speed-normalised gyroscopic matrix of eq 30 is
``I_R = [[0, J], [-J, 0]]`` in ``r = [r_x; r_y]`` ordering, ``J`` symmetric
(disk ``Ip`` and shaft polar rotary inertia). Forward whirl (same sense as the
spin) is then stiffened by speed and backward whirl softened.

Element DOF order within a plane: ``[w1, psi1, w2, psi2]``.

Example
-------
>>> from rotorcosim.models.rotor.elements import ShaftElement
>>> from rotorcosim.models.rotor.materials import STEEL
>>> e = ShaftElement(0.1, 0.015, material=STEEL)
>>> e.stiffness().shape
(4, 4)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..component import ComponentError
from .materials import Material

__all__ = [
    "unbalance_force",
    "ShaftElement",
    "Disk",
    "PointMass",
    "Bearing",
    "Unbalance",
    "RigidSupport",
    "cowper_shear_coefficient",
]

# 4-point Gauss-Legendre rule on [0, 1]: exact for the degree-6 integrands here.
_GX, _GW = np.polynomial.legendre.leggauss(4)
_GX = 0.5 * (_GX + 1.0)
_GW = 0.5 * _GW


def _finite(name, value, *, what, minimum=None, strict=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ComponentError(f"{what}: {name}: expected a real number, found {value!r}") from None
    if not math.isfinite(v):
        raise ComponentError(f"{what}: {name}: expected a finite value, found {v}")
    if minimum is not None and (v <= minimum if strict else v < minimum):
        op = ">" if strict else ">="
        raise ComponentError(f"{what}: {name}: expected a value {op} {minimum}, found {v}")
    return v


def cowper_shear_coefficient(poisson_ratio: float, radius_ratio: float = 0.0) -> float:
    """Cowper (1966) shear coefficient of a hollow circular section.

    ``kappa = 6 (1+nu)(1+m^2)^2 / ((7+6 nu)(1+m^2)^2 + (20+12 nu) m^2)`` with
    ``m = inner / outer radius``; ``6(1+nu)/(7+6nu)`` for a solid section.

    Example
    -------
    >>> round(cowper_shear_coefficient(0.3), 4)
    0.8864
    """
    nu, m2 = float(poisson_ratio), float(radius_ratio) ** 2
    a = (1.0 + m2) ** 2
    return 6.0 * (1.0 + nu) * a / ((7.0 + 6.0 * nu) * a + (20.0 + 12.0 * nu) * m2)


@dataclass(frozen=True)
class ShaftElement:
    """Uniform hollow or solid circular Timoshenko shaft element.

    Parameters
    ----------
    length, outer_radius, inner_radius:
        Geometry in m (``inner_radius = 0`` for a solid section).
    material:
        :class:`~rotorcosim.models.rotor.materials.Material`.
    shear:
        Include shear deformation (Timoshenko); ``False`` gives the
        Euler–Bernoulli stiffness.
    rotary_inertia:
        Include the rotary inertia of the cross-sections in the mass matrix;
        ``False`` (with ``shear=False``) gives the classical Euler–Bernoulli beam.

    The matrices use the interdependent interpolation that solves the static
    Timoshenko equations exactly (shear parameter
    ``Phi = 12 E I / (kappa G A l^2)``), integrated by Gauss quadrature.
    """

    length: float
    outer_radius: float
    inner_radius: float = 0.0
    material: Material | None = None
    shear: bool = True
    rotary_inertia: bool = True

    def __post_init__(self):
        what = "shaft element"
        _finite("length", self.length, what=what, minimum=0.0, strict=True)
        ro = _finite("outer_radius", self.outer_radius, what=what, minimum=0.0, strict=True)
        ri = _finite("inner_radius", self.inner_radius, what=what, minimum=0.0)
        if ri >= ro:
            raise ComponentError(f"{what}: inner_radius: expected a value < outer_radius {ro}, "
                                 f"found {ri}")
        if not isinstance(self.material, Material):
            raise ComponentError(f"{what}: material: expected a Material, found {self.material!r}")

    # -- section properties ------------------------------------------------
    @property
    def area(self) -> float:
        return math.pi * (self.outer_radius**2 - self.inner_radius**2)

    @property
    def second_moment(self) -> float:
        """Diametral second moment of area ``I`` (m^4)."""
        return math.pi * (self.outer_radius**4 - self.inner_radius**4) / 4.0

    @property
    def mass(self) -> float:
        return self.material.density * self.area * self.length

    @property
    def shear_coefficient(self) -> float:
        return cowper_shear_coefficient(self.material.poisson_ratio,
                                        self.inner_radius / self.outer_radius)

    @property
    def shear_parameter(self) -> float:
        """``Phi = 12 E I / (kappa G A l^2)``; zero when ``shear`` is off."""
        if not self.shear:
            return 0.0
        E, G = self.material.youngs_modulus, self.material.shear_modulus
        return 12.0 * E * self.second_moment / (
            self.shear_coefficient * G * self.area * self.length**2)

    # -- interpolation -----------------------------------------------------
    def shape_functions(self, xi):
        """Translation ``N``, rotation ``P`` and their z-derivatives at ``xi in [0, 1]``."""
        xi = np.atleast_1d(np.asarray(xi, float))
        l, ph = self.length, self.shear_parameter
        d = 1.0 + ph
        x2, x3 = xi**2, xi**3
        one = np.ones_like(xi)
        N = np.stack([
            (1 - 3 * x2 + 2 * x3 + ph * (1 - xi)) / d,
            l * (xi - 2 * x2 + x3 + 0.5 * ph * (xi - x2)) / d,
            (3 * x2 - 2 * x3 + ph * xi) / d,
            l * (-x2 + x3 - 0.5 * ph * (xi - x2)) / d,
        ], axis=-1)
        dN = np.stack([
            (-6 * xi + 6 * x2 - ph * one) / (l * d),
            (1 - 4 * xi + 3 * x2 + 0.5 * ph * (1 - 2 * xi)) / d,
            (6 * xi - 6 * x2 + ph * one) / (l * d),
            (-2 * xi + 3 * x2 - 0.5 * ph * (1 - 2 * xi)) / d,
        ], axis=-1)
        P = np.stack([
            6 * (x2 - xi) / (l * d),
            (1 - 4 * xi + 3 * x2 + ph * (1 - xi)) / d,
            -6 * (x2 - xi) / (l * d),
            (-2 * xi + 3 * x2 + ph * xi) / d,
        ], axis=-1)
        dP = np.stack([
            6 * (2 * xi - one) / (l**2 * d),
            (-4 * one + 6 * xi - ph * one) / (l * d),
            -6 * (2 * xi - one) / (l**2 * d),
            (-2 * one + 6 * xi + ph * one) / (l * d),
        ], axis=-1)
        return N, dN, P, dP

    def _integrate(self, a, b):
        N, dN, P, dP = self.shape_functions(_GX)
        table = {"N": N, "dN": dN, "P": P, "dP": dP, "S": dN - P}
        A, B = table[a], table[b]
        return self.length * np.einsum("q,qi,qj->ij", _GW, A, B)

    # -- matrices ----------------------------------------------------------
    def stiffness(self) -> np.ndarray:
        """Bending (+ shear) stiffness matrix, 4x4."""
        E, G = self.material.youngs_modulus, self.material.shear_modulus
        K = E * self.second_moment * self._integrate("dP", "dP")
        if self.shear:
            K = K + self.shear_coefficient * G * self.area * self._integrate("S", "S")
        return 0.5 * (K + K.T)

    def mass_matrix(self) -> np.ndarray:
        """Consistent mass matrix (translational + rotary inertia), 4x4."""
        rho = self.material.density
        M = rho * self.area * self._integrate("N", "N")
        if self.rotary_inertia:
            M = M + rho * self.second_moment * self._integrate("P", "P")
        return 0.5 * (M + M.T)

    def polar_inertia_matrix(self) -> np.ndarray:
        """``J`` block of the gyroscopic matrix: ``rho * (2 I) * int P^T P dz``, 4x4."""
        M = self.material.density * 2.0 * self.second_moment * self._integrate("P", "P")
        return 0.5 * (M + M.T)


@dataclass(frozen=True)
class Disk:
    """Rigid disk at a node: mass (kg), polar and diametral inertia (kg m^2).

    Example
    -------
    >>> d = Disk.from_geometry(0, outer_radius=0.2, width=0.08, density=7810.0)
    >>> round(d.mass, 2)
    78.51
    """

    node: int
    mass: float
    polar_inertia: float
    diametral_inertia: float

    def __post_init__(self):
        what = f"disk at node {self.node}"
        for name in ("mass", "polar_inertia", "diametral_inertia"):
            _finite(name, getattr(self, name), what=what, minimum=0.0)

    @classmethod
    def from_geometry(cls, node: int, *, outer_radius: float, width: float, density: float,
                      inner_radius: float = 0.0) -> "Disk":
        """Uniform annular disk: ``Ip = m (ro^2 + ri^2) / 2``, ``Id = Ip / 2 + m w^2 / 12``."""
        m = density * math.pi * (outer_radius**2 - inner_radius**2) * width
        ip = 0.5 * m * (outer_radius**2 + inner_radius**2)
        return cls(node, m, ip, 0.5 * ip + m * width**2 / 12.0)


@dataclass(frozen=True)
class PointMass:
    """Translational mass (kg) at a node (no rotary inertia)."""

    node: int
    mass: float

    def __post_init__(self):
        _finite("mass", self.mass, what=f"point mass at node {self.node}", minimum=0.0)


@dataclass(frozen=True)
class Bearing:
    """Linear bearing/support between a rotor node and ground.

    The force on the rotor is ``-[[kxx, kxy], [kyx, kyy]] [x, y] -
    [[cxx, cxy], [cyx, cyy]] [vx, vy]`` (N/m, N s/m).
    """

    node: int
    kxx: float = 0.0
    kyy: float = 0.0
    kxy: float = 0.0
    kyx: float = 0.0
    cxx: float = 0.0
    cyy: float = 0.0
    cxy: float = 0.0
    cyx: float = 0.0

    def __post_init__(self):
        what = f"bearing at node {self.node}"
        for name in ("kxx", "kyy", "cxx", "cyy"):
            _finite(name, getattr(self, name), what=what, minimum=0.0)
        for name in ("kxy", "kyx", "cxy", "cyx"):
            _finite(name, getattr(self, name), what=what)

    @classmethod
    def isotropic(cls, node: int, stiffness: float, damping: float = 0.0) -> "Bearing":
        return cls(node, kxx=stiffness, kyy=stiffness, cxx=damping, cyy=damping)

    @property
    def stiffness_matrix(self) -> np.ndarray:
        return np.array([[self.kxx, self.kxy], [self.kyx, self.kyy]], float)

    @property
    def damping_matrix(self) -> np.ndarray:
        return np.array([[self.cxx, self.cxy], [self.cyx, self.cyy]], float)


@dataclass(frozen=True)
class Unbalance:
    """Point unbalance ``mass_eccentricity`` (kg m) at a node, ``phase`` (rad).

    Force on the rotor: ``me Omega^2 [cos(Omega t + phase), sin(Omega t + phase)]``.
    """

    node: int
    mass_eccentricity: float
    phase: float = 0.0

    def __post_init__(self):
        what = f"unbalance at node {self.node}"
        _finite("mass_eccentricity", self.mass_eccentricity, what=what, minimum=0.0)
        _finite("phase", self.phase, what=what)


def unbalance_force(mass_eccentricity, speed, angle):
    """Unbalance force on the rotor, ``me Omega^2 (cos angle, sin angle)`` (N).

    ``angle`` is ``Omega t + phase``; with ``angle = phase`` the result is the
    constant force in the frame rotating with the rotor. Floats or CasADi
    expressions.

    Example
    -------
    >>> [round(float(f), 6) for f in unbalance_force(1e-3, 100.0, 0.0)]
    [10.0, 0.0]
    """
    import casadi as ca

    f = mass_eccentricity * speed * speed
    return f * ca.cos(angle), f * ca.sin(angle)


@dataclass(frozen=True)
class RigidSupport:
    """Ideal constraint at a node: translations (x and y) and/or slopes fixed.

    ``RigidSupport(n)`` is a pin, ``fix_rotation=True`` a clamp, and
    ``fix_translation=False, fix_rotation=True`` holds only the tilt (used for
    the single-plane rigid rotor).
    """

    node: int
    fix_rotation: bool = False
    fix_translation: bool = True

    def __post_init__(self):
        if not (self.fix_rotation or self.fix_translation):
            raise ComponentError(f"support at node {self.node}: expected at least one of "
                                 "fix_translation, fix_rotation")
