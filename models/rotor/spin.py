"""Rotor spin as a state: speed and angle integrated with the polar inertia.

With ``spin="free"`` a rotor component has the states ``spin_angle`` (theta)
and ``spin_speed`` (Omega = theta'), driven by the torques on the rotor (contact
friction torques at the stations plus a drive torque). The unbalance couples
the spin to the lateral motion. The equations are Lagrange's for the kinetic
energy of the eccentric masses (each mass centre ``e`` off the journal axis at
the angle ``phi = theta + beta``)::

    T = 1/2 q'^T M q' + theta' b(phi)^T q' + 1/2 J theta'^2
    V = 1/2 q^T K q + g g_y^T q + g U(phi)

with ``b = sum me_k (-sin phi_k, cos phi_k)`` projected on the coordinates
(``me`` = mass times eccentricity, distributed or point), ``U = sum me_k sin phi_k``
the height of the eccentric masses and ``J`` the polar inertia about the
journal axis. They give::

    M q'' + b theta''  = f(q, q') + theta'^2 w(phi)            w = -db/dphi
    b^T q'' + J theta'' = Q - g dU/dphi

so ``theta'' = (Q - g dU/dphi - b^T M^-1 R) / (J - b^T M^-1 b)`` with ``R`` the
right-hand side of the lateral equation, and ``q'' = M^-1 (R - b theta'')``.
At constant speed (``theta'' = 0``) the lateral equation is exactly the
prescribed-speed model (unbalance force ``me Omega^2 [cos, sin]``). The
gyroscopic term ``Omega G q'`` (``G`` skew) does no work, so ``T + V`` changes
only by the work of the station forces and torques and the damping: the
energy outputs of the free-spin rotors close that balance.

Example
-------
>>> from rotorcosim.models.rotor.table1 import table1_rotor
>>> round(spin_polar_inertia(table1_rotor()) * 1e4, 4)
3.6562
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Sequence

import casadi as ca

from ..component import ComponentError
from .model import RotorModel

__all__ = ["SpinModel", "SPIN_MODELS", "check_spin", "spin_polar_inertia", "SpinTerms",
           "rigid_spin_terms", "fe_spin_terms"]

SpinModel = Literal["constant", "free"]
SPIN_MODELS: tuple[str, ...] = ("constant", "free")


def check_spin(name: str, spin: str) -> None:
    """Raise a one-line error unless ``spin`` is ``"constant"`` or ``"free"``."""
    if spin not in SPIN_MODELS:
        raise ComponentError(f"{name}: spin: expected one of {SPIN_MODELS}, found {spin!r}")


def spin_polar_inertia(rotor: RotorModel) -> float:
    """Polar inertia (kg m^2) of the rotor about its axis: shaft sections plus disks.

    A shaft element of length ``l`` has ``rho l (pi/2)(R_o^4 - R_i^4) = 2 rho I l``.
    """
    shaft = sum(2.0 * el.material.density * el.second_moment * el.length for el in rotor.elements)
    return float(shaft + sum(d.polar_inertia for d in rotor.disks))


@dataclass(frozen=True)
class SpinTerms:
    """Accelerations and energies of a free-spin rotor (CasADi expressions).

    ``acc``: lateral accelerations; ``alpha``: spin acceleration ``theta''``;
    ``kinetic``: ``T`` of the module docstring; ``unbalance_potential``: ``g U``.
    """

    acc: object
    alpha: object
    kinetic: object
    unbalance_potential: object


def rigid_spin_terms(*, mass, eccentricity, phase, gravity, polar_inertia, fx, fy, torque,
                     vx, vy, angle, speed) -> SpinTerms:
    """Free-spin terms of the single-plane rigid rotor (coordinates ``x``, ``y``).

    ``fx``, ``fy`` are the summed station forces and ``torque`` the summed torques.
    """
    phi = angle + phase
    c, s = ca.cos(phi), ca.sin(phi)
    me = mass * eccentricity
    ax0 = (fx + me * speed**2 * c) / mass
    ay0 = (fy + me * speed**2 * s) / mass - gravity
    # b = me (-s, c); b^T M^-1 R = b . a0; b^T M^-1 b = me^2 / m
    alpha = ((torque - gravity * me * c - me * (-s * ax0 + c * ay0))
             / (polar_inertia - me * eccentricity))
    ax = ax0 + eccentricity * s * alpha
    ay = ay0 - eccentricity * c * alpha
    kinetic = (0.5 * mass * (vx * vx + vy * vy) + speed * me * (-s * vx + c * vy)
               + 0.5 * polar_inertia * speed**2)
    return SpinTerms(acc=(ax, ay), alpha=alpha, kinetic=kinetic,
                     unbalance_potential=gravity * me * s)


def fe_spin_terms(*, acc0, dq, angle, speed, torque, gravity, polar_inertia, total_mass,
                  eccentricity, phase, body_x, body_y, minv_body_x, minv_body_y,
                  points: Sequence[tuple], mass_matrix) -> SpinTerms:
    """Free-spin terms of an FE rotor in generalized coordinates.

    Parameters
    ----------
    acc0:
        ``M^-1 R``: lateral accelerations at zero spin acceleration (MX column).
    body_x, body_y:
        ``T^T M_R [1; 0]`` and ``T^T M_R [0; 1]`` (numpy), the mass-weighted rigid
        translations; ``minv_body_*`` the same premultiplied by ``M^-1``.
    points:
        ``(me, phase, e_x, e_y, M^-1 e_x, M^-1 e_y)`` per point unbalance
        (``e_*`` the projected unit loads at its node).
    mass_matrix:
        ``M`` of the coordinates (numpy).
    """
    DM = ca.DM
    phi = angle + phase
    c, s = ca.cos(phi), ca.sin(phi)
    b_raw = eccentricity * (-s * DM(body_x) + c * DM(body_y))
    mb = eccentricity * (-s * DM(minv_body_x) + c * DM(minv_body_y))
    grav = gravity * eccentricity * total_mass * c
    pot = gravity * eccentricity * total_mass * s
    for me, ph, ex, ey, mex, mey in points:
        ck, sk = ca.cos(angle + ph), ca.sin(angle + ph)
        b_raw = b_raw + me * (-sk * DM(ex) + ck * DM(ey))
        mb = mb + me * (-sk * DM(mex) + ck * DM(mey))
        grav = grav + gravity * me * ck
        pot = pot + gravity * me * sk
    alpha = (torque - grav - ca.dot(b_raw, acc0)) / (polar_inertia - ca.dot(b_raw, mb))
    acc = acc0 - mb * alpha
    kinetic = (0.5 * ca.dot(dq, DM(mass_matrix) @ dq) + speed * ca.dot(b_raw, dq)
               + 0.5 * polar_inertia * speed**2)
    return SpinTerms(acc=acc, alpha=alpha, kinetic=kinetic, unbalance_potential=pot)
