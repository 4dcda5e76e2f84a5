"""Backward whirl by pure rolling of the rotor in the TDB bore: frequency and force (eq 46-47).

Kinematics. The rotor (radius ``R_r``, spin Omega counter-clockwise) rolls on the
TDB bore (radius ``R_b = R_r + c_rb`` when centred) with its centre on the
clearance circle ``|z| = c_rb`` whirling at ``omega`` (rad/s, negative =
backward). The rotor surface at the contact point moves at
``omega c_rb + Omega R_r`` (tangential, counter-clockwise positive); the bore
surface at ``omega_race R_b`` (0 for a non-rotating race). Pure rolling makes
them equal::

    omega = (omega_race R_b - Omega R_r) / c_rb        (= -(R_r / c_rb) Omega, fixed race)

so the whirl is backward and ``R_r / c_rb = 30`` times the speed for Table 1.
Seen from the frame rotating with the rotor (the synchronous frame of Fig. 7),
the whirl frequency is ``omega - Omega = -(R_b / c_rb) Omega`` for a fixed race:
the paper's eq 46 value (31 Omega for Table 1) is this relative frequency, 1
Omega (3 %) above the stationary-frame rolling frequency.

Force. The centripetal force of the whirling rotor is carried by the contact
and the AMB: ``f_c = m_r c_rb omega^2 - k c_rb`` (eq 47 neglects the AMB term
``k c_rb`` and uses ``omega = (R_b / c_rb) Omega``). The unbalance adds a
radial component ``± m_r e Omega^2`` fluctuating at ``Omega - omega``. The AMB
damping resists the whirl with a tangential force ``c |omega| c_rb``, which the
contact must supply by friction: rolling is sustainable while it is below
``mu f_c``.

Example
-------
>>> from rotorcosim.optimization.problem import table1_problem
>>> w = backward_whirl_estimate(table1_problem())
>>> round(w.frequency_ratio, 3), round(w.paper_frequency_ratio, 3)
(-30.0, 31.0)
>>> round(w.contact_force_N / 1e6, 4), round(w.paper_contact_force_N / 1e6, 4)
(1.4625, 1.5616)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..models.component import ComponentError

from .problem import ContactProblem

__all__ = ["BackwardWhirlEstimate", "rolling_whirl_frequency", "backward_whirl_estimate"]


def rolling_whirl_frequency(speed: float, *, rotor_radius: float, clearance: float,
                            race_speed: float = 0.0, bore_radius: float | None = None) -> float:
    """Whirl frequency (rad/s, stationary frame, negative = backward) of pure rolling.

    ``omega = (race_speed R_b - speed R_r) / c_rb`` with ``R_b = R_r + c_rb`` by default.

    Example
    -------
    >>> rolling_whirl_frequency(1000.0, rotor_radius=0.015, clearance=5e-4)
    -30000.0
    """
    if not (rotor_radius > 0 and clearance > 0):
        raise ComponentError(f"rolling_whirl_frequency: expected rotor_radius > 0 and "
                             f"clearance > 0 m, found {rotor_radius}, {clearance}")
    rb = rotor_radius + clearance if bore_radius is None else bore_radius
    return (race_speed * rb - speed * rotor_radius) / clearance


@dataclass(frozen=True)
class BackwardWhirlEstimate:
    """Backward-whirl rolling estimates (SI units).

    Attributes
    ----------
    whirl_frequency_rad_s:
        Rolling whirl frequency in the stationary frame (negative = backward).
    relative_frequency_rad_s:
        The same whirl seen from the frame rotating with the rotor, ``omega - Omega``.
    paper_frequency_rad_s:
        Eq 46, ``(R_b / c_rb) Omega`` (a magnitude).
    frequency_ratio, paper_frequency_ratio:
        ``omega / Omega`` (signed) and ``R_b / c_rb``.
    contact_force_N:
        ``m_r c_rb omega^2``: eq 47 with the rolling frequency.
    paper_contact_force_N:
        Eq 47 as written, ``m_r c_rb (R_b / c_rb)^2 Omega^2``.
    amb_corrected_force_N:
        ``m_r c_rb omega^2 - k c_rb``: the AMB stiffness carries part of the centripetal load.
    unbalance_force_N:
        ``m_r e Omega^2``, the radial fluctuation of the contact force at ``Omega - omega``.
    tangential_force_N:
        AMB damping force against the whirl, ``c |omega| c_rb``, supplied by friction.
    friction_limit_N:
        ``mu`` times the mean contact force (AMB corrected).
    rolling_sustainable:
        ``tangential_force_N <= friction_limit_N``: friction can keep the rotor rolling.
    force_to_unbalance_ratio:
        Mean contact force over the synchronous unbalance force.
    """

    whirl_frequency_rad_s: float
    relative_frequency_rad_s: float
    paper_frequency_rad_s: float
    frequency_ratio: float
    paper_frequency_ratio: float
    contact_force_N: float
    paper_contact_force_N: float
    amb_corrected_force_N: float
    unbalance_force_N: float
    tangential_force_N: float
    friction_limit_N: float
    rolling_sustainable: bool
    force_to_unbalance_ratio: float


def backward_whirl_estimate(problem: ContactProblem, *,
                            race_speed: float = 0.0) -> BackwardWhirlEstimate:
    """Frequency and contact force of a pure-rolling backward whirl (eq 46-47).

    Parameters
    ----------
    problem:
        System data; uses ``R_r``, ``R_b``, ``c_rb``, ``speed``, ``m_r``, ``e``,
        the AMB ``k``/``c`` and ``mu``.
    race_speed:
        Angular speed of the TDB race the rotor rolls on (rad/s), 0 for a fixed race.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> w = backward_whirl_estimate(table1_problem())
    >>> w.rolling_sustainable, round(w.force_to_unbalance_ratio)
    (True, 3000)
    """
    p = problem
    if not math.isfinite(race_speed):
        raise ComponentError(f"backward_whirl_estimate: race_speed: expected a finite value "
                             f"(rad/s), found {race_speed}")
    w = rolling_whirl_frequency(p.speed, rotor_radius=p.R_r, clearance=p.c_rb,
                                race_speed=race_speed, bore_radius=p.R_b)
    w_paper = p.R_b / p.c_rb * p.speed
    f = p.m_r * p.c_rb * w * w
    f_amb = f - p.k_amb * p.c_rb
    tang = p.c_amb * abs(w) * p.c_rb
    limit = p.mu * f_amb
    return BackwardWhirlEstimate(
        whirl_frequency_rad_s=w, relative_frequency_rad_s=w - p.speed,
        paper_frequency_rad_s=w_paper, frequency_ratio=w / p.speed,
        paper_frequency_ratio=p.R_b / p.c_rb, contact_force_N=f,
        paper_contact_force_N=p.m_r * p.c_rb * w_paper**2, amb_corrected_force_N=f_amb,
        unbalance_force_N=p.unbalance_force, tangential_force_N=tang, friction_limit_N=limit,
        rolling_sustainable=bool(tang <= limit), force_to_unbalance_ratio=f_amb / p.unbalance_force)
