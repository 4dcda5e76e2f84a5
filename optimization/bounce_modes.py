"""Bounce contact orbits (paper section 3.2, Fig. 6-7): impulsive rotor/TDB impacts.

Idealized bounce model: between impacts the rotor flies on the linear isotropic
AMB, ``m z'' + c z' + k z = m e Omega^2 exp(i Omega t)`` (``k = m omega_n^2``,
``c = 2 xi omega_n m``), whose flight has a closed form; when ``|z|`` reaches the
clearance ``c_rb`` an impulse reverses the normal velocity with restitution
``r`` and the Coulomb friction impulse ``mu`` times the normal impulse opposes
the slip of the rotor surface (spin ``Omega R_r`` plus the tangential velocity)::

    v_n+ = -r v_n-,        v_t+ = v_t- - mu (1 + r) v_n- sign(v_t- + Omega R_r)

The TDB parameters do not enter (the paper: "the impulsive nature of the
contact force means that the parameters associated with the TDB are not
considered").

Periodic bounce orbits. The equations are autonomous in the frame rotating
with the unbalance, so an orbit that repeats in the (u, v) frame of Fig. 7 is a
fixed point of the impact-to-impact (Poincare) map on the section ``|z| = c_rb``
with coordinates ``(alpha, v_n+, v_t+)``: ``alpha`` the angle of the impact
point from the unbalance (the unbalance leads the impact point by ``-alpha``),
and the stationary-frame normal/tangential velocities after the impact. The
unknowns of the shooting problem are these and the flight time ``tau`` of
each of the ``k`` flights of a loop; the conditions are that each flight ends
on the clearance circle at the next impact point and that the impact law maps
its arrival velocity to the next departure velocity. A loop lasts
``sum(tau)`` (not, in general, a revolution): in the stationary frame the
impact points advance by ``Omega sum(tau)`` per loop. An orbit periodic in
both frames (``sum(tau)`` a whole number of revolutions) needs one condition
more than there are unknowns and is not generic.

Stability: eigenvalues (multipliers) of the linearized Poincare map, from exact
CasADi derivatives with the implicit dependence of the flight time on the
departure state (velocity perturbations at successive contacts, section
3.2); trapped if all lie inside the unit circle.

Validity: the rotor must arrive moving outwards, leave moving inwards, stay
inside the clearance circle during every flight (checked along the flight:
dense samples, then the maxima refined), and keep sliding during the impact.

Structure of single-impact loops (:func:`single_impact_orbits_exact`): seen
from the impact normal the loop conditions are homogeneous linear in the
departure offset, so loops exist only at the roots of a determinant in
``tau`` and come in pairs. For Table 1 (``mu = 0.05``, restitution 0.8 or 0.5)
the only pair needs an outward departure: the impulsive model has no bounce
orbit there. With dry friction ``mu = 0.2`` it has four (one trapped).

Other readings of the idealized impact at the Table 1 data (tests/test_bounce_table1.py): no
restitution in 0 ... 1 gives a valid loop (``r <= 0.3``, the plastic ``r = 0`` included: no
root for flight times of 1e-4 ... 10 revolutions; ``r >= 0.4``: two roots, four from 0.9 to
the elastic 1, all with an outward departure); capping the friction impulse at what stops
the slip changes nothing, because the surface slip ``Omega R_r = 15 m/s`` dwarfs the Coulomb
change ``mu (1 + r) v_n- < 0.03 m/s`` (the law here is the sliding one and refuses sticking
impacts); loops of 2 and 3 impacts have no valid root either; and the impact map iterated
from random states always ends in free flight (orbit A) or chatters into continuous rub.
At ``r = 0.8`` orbits first appear between ``mu = 0.15`` and ``mu = 0.2``.
The compliant model agrees: the passive Fig. 9 FMUs started from 160 initial contacts
settle free or in a continuous rub, never bouncing (benchmarks/bench_bounce_survey.py).
Where orbits exist, :mod:`.bounce_verify` checks them by co-simulating the FMUs.

Example
-------
>>> from rotorcosim.optimization.problem import table1_problem
>>> res = find_bounce_orbits(table1_problem(speed=1200.0, restitution=0.5))
>>> [(o.name, round(o.loop_time / o.problem.period, 4), o.trapped) for o in res.orbits]
[('B1', 1.4675, False)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import casadi as ca
import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..models.component import ComponentError

from .problem import ContactProblem

__all__ = ["BounceSearch", "BounceOrbit", "BounceCandidate", "BounceModesResult",
           "flight", "flight_function", "impact_law", "first_impact", "impact_map",
           "poincare_jacobian", "find_bounce_orbits", "single_impact_orbits_exact",
           "simulate_impacts"]


# =============================================================================
# Closed-form flight
# =============================================================================
def _constants(p: ContactProblem):
    wd = p.omega_n * math.sqrt(1.0 - p.xi**2)
    sig = p.xi * p.omega_n
    zp = p.contact_free_orbit  # complex amplitude of the forced response
    return wd, sig, zp


def flight(problem: ContactProblem, z0: complex, v0: complex, t) -> tuple:
    """Closed-form free flight from ``z(0) = z0``, ``z'(0) = v0`` (unbalance on +x at t = 0).

    ``z(t) = Z_A e^{i Omega t} + A e^{l1 t} + B e^{l2 t}`` with ``Z_A`` orbit A
    (eq 50) and ``l1,2 = -xi omega_n ± i omega_d``. numpy, vectorized in ``t``.

    Returns
    -------
    (z, v):
        Complex position (m) and velocity (m/s) at ``t`` (s).

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> p = table1_problem()
    >>> z, v = flight(p, p.contact_free_orbit, 1j * p.speed * p.contact_free_orbit, 0.01)
    >>> bool(abs(z - p.contact_free_orbit * np.exp(10j)) < 1e-18)
    True
    """
    wd, sig, zp = _constants(problem)
    W = problem.speed
    l1, l2 = complex(-sig, wd), complex(-sig, -wd)
    a = z0 - zp
    b = v0 - 1j * W * zp
    B = (l1 * a - b) / (l1 - l2)
    A = a - B
    t = np.asarray(t, float)
    ew = np.exp(1j * W * t)
    e1, e2 = np.exp(l1 * t), np.exp(l2 * t)
    return zp * ew + A * e1 + B * e2, 1j * W * zp * ew + l1 * A * e1 + l2 * B * e2


def flight_function(problem: ContactProblem) -> ca.Function:
    """The same flight in real CasADi arithmetic: ``(z0[2], v0[2], t) -> (z[2], v[2])``.

    Each axis is ``x(t) = x_A(t) + e^{-xi omega_n t} (C1 cos omega_d t + C2 sin omega_d t)``
    with ``x_A + i y_A = Z_A e^{i Omega t}``.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> p = table1_problem()
    >>> f = flight_function(p)
    >>> z, v = f([5e-4, 0.0], [0.0, 0.1], 0.003)
    >>> zc, vc = flight(p, 5e-4, 0.1j, 0.003)
    >>> bool(abs(complex(*np.asarray(z).ravel()) - zc) < 1e-15)
    True
    """
    wd, sig, zp = _constants(problem)
    W = problem.speed
    z0 = ca.SX.sym("z0", 2)
    v0 = ca.SX.sym("v0", 2)
    t = ca.SX.sym("t")
    out_z, out_v = [], []
    for axis in range(2):
        # forced part: Re / Im of Z_A e^{i W t}
        c_re, c_im = (zp.real, zp.imag)
        if axis == 0:
            xa = c_re * ca.cos(W * t) - c_im * ca.sin(W * t)
            va = -W * (c_re * ca.sin(W * t) + c_im * ca.cos(W * t))
            xa0, va0 = c_re, -W * c_im
        else:
            xa = c_re * ca.sin(W * t) + c_im * ca.cos(W * t)
            va = W * (c_re * ca.cos(W * t) - c_im * ca.sin(W * t))
            xa0, va0 = c_im, W * c_re
        C1 = z0[axis] - xa0
        C2 = (v0[axis] - va0 + sig * C1) / wd
        dec = ca.exp(-sig * t)
        cs, sn = ca.cos(wd * t), ca.sin(wd * t)
        out_z.append(xa + dec * (C1 * cs + C2 * sn))
        out_v.append(va + dec * ((-sig * C1 + wd * C2) * cs + (-sig * C2 - wd * C1) * sn))
    return ca.Function("bounce_flight", [z0, v0, t], [ca.vertcat(*out_z), ca.vertcat(*out_v)],
                       ["z0", "v0", "t"], ["z", "v"])


# =============================================================================
# Impact law and the impact-to-impact map (numpy)
# =============================================================================
def impact_law(problem: ContactProblem, v_n: float, v_t: float) -> tuple[float, float]:
    """Post-impact ``(v_n+, v_t+)`` from the arrival normal/tangential velocity (m/s).

    Raises
    ------
    ComponentError
        If the rotor surface would stop sliding during the impact (the sliding
        impulse law does not apply).

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> [round(v, 6) for v in impact_law(table1_problem(), 0.2, 0.1)]
    [-0.16, 0.082]
    """
    p = problem
    slip = v_t + p.speed * p.R_r
    s = 1.0 if slip >= 0.0 else -1.0
    vt_new = v_t - p.mu * (1.0 + p.restitution) * v_n * s
    if (vt_new + p.speed * p.R_r) * s < 0.0:
        raise ComponentError(f"impact_law: the friction impulse would reverse the slip "
                             f"({slip:.4g} m/s before); sticking impacts are not modelled")
    return -p.restitution * v_n, vt_new


def first_impact(problem: ContactProblem, z0: complex, v0: complex, *,
                 t_max: float | None = None, samples_per_period: int = 400,
                 t_min: float = 0.0) -> float | None:
    """Time (s) of the first crossing of ``|z| = c_rb`` after ``t_min`` (None if none by ``t_max``).

    The flight is sampled densely; between samples where ``|z|^2 - c^2``
    stays negative its local maxima are refined (grazing), and the first sign
    change is located with Brent's method.
    """
    p = problem
    T = p.period
    t_max = 20.0 * T if t_max is None else t_max
    n = max(8, int(samples_per_period * t_max / T))
    ts = np.linspace(t_min, t_max, n + 1)
    z, _ = flight(p, z0, v0, ts)
    g = (np.abs(z) ** 2 - p.c_rb**2) / p.c_rb**2

    def gf(t):
        return (abs(flight(p, z0, v0, t)[0]) ** 2 - p.c_rb**2) / p.c_rb**2

    def crossing(a, b):
        # g(a) < 0 <= g(b) by the caller; g(b) == 0 is a touch at b itself
        gb = gf(b)
        return float(b) if gb == 0.0 else float(brentq(gf, a, b, xtol=1e-16, rtol=1e-15))

    # the departure point itself (t = t_min, on the circle) is skipped
    for i in range(1, n):
        if g[i] < 0.0 <= g[i + 1]:
            return crossing(ts[i], ts[i + 1])
        # a maximum between samples may touch the circle (grazing); the search starts
        # where the flight is inside (right after the departure it may round to g >= 0)
        if g[i] < 0.0 and g[i] >= g[i - 1] and g[i] >= g[i + 1]:
            lo = ts[i - 1] if g[i - 1] < 0.0 else ts[i]
            r = minimize_scalar(lambda t: -gf(t), bounds=(lo, ts[i + 1]),
                                method="bounded", options={"xatol": 1e-14})
            if -r.fun >= 0.0 and gf(lo) < 0.0:
                return crossing(lo, r.x)
    return None


def impact_map(problem: ContactProblem, state: Sequence[float], *,
               t_max: float | None = None) -> tuple[np.ndarray, float]:
    """One impact-to-impact step on the section ``(alpha, v_n+, v_t+)`` (rad, m/s, m/s).

    The flight starts at ``c_rb exp(i alpha)`` with the unbalance on +x; the
    next impact is the first crossing of the clearance circle. Returns the next
    section state and the flight time (s).

    Raises
    ------
    ComponentError
        If the rotor does not come back to the clearance circle within ``t_max``.
    """
    p = problem
    alpha, vn, vt = (float(v) for v in state)
    if not vn < 0.0:
        raise ComponentError(f"impact_map: state: expected an inward departure (v_n+ < 0 m/s), "
                             f"found v_n+ = {vn}")
    n0 = np.exp(1j * alpha)
    z0, v0 = p.c_rb * n0, (vn + 1j * vt) * n0
    # leave the circle first (an inward departure has g < 0 right after t = 0)
    tau = first_impact(p, z0, v0, t_max=t_max, t_min=0.0)
    if tau is None:
        raise ComponentError(f"impact_map: no impact within {t_max or 20 * p.period:.3g} s "
                             f"from state {tuple(state)}")
    z1, v1 = flight(p, z0, v0, tau)
    n1 = z1 / abs(z1)
    vn1 = float((v1 * np.conj(n1)).real)
    vt1 = float((v1 * np.conj(n1)).imag)
    vn_p, vt_p = impact_law(p, vn1, vt1)
    alpha1 = float(np.angle(z1 * np.exp(-1j * p.speed * tau)))
    return np.array([alpha1, vn_p, vt_p]), float(tau)


def simulate_impacts(problem: ContactProblem, state: Sequence[float], n_impacts: int):
    """Iterate :func:`impact_map`: section states (``n_impacts + 1`` rows) and flight times."""
    states = [np.asarray(state, float)]
    taus = []
    for _ in range(int(n_impacts)):
        s, tau = impact_map(problem, states[-1])
        states.append(s)
        taus.append(tau)
    return np.array(states), np.array(taus)


# =============================================================================
# CasADi shooting formulation
# =============================================================================
def _section_step(problem: ContactProblem):
    """CasADi ``(X[3], tau) -> (X_next[3], g)``: flight, arrival on the circle, impact law.

    ``X = (alpha, v_n/(c Omega), v_t/(c Omega))``; ``g = |z(tau)|^2 / c^2 - 1``;
    ``X_next`` uses the arrival point's rotating-frame angle (atan2) and assumes
    sliding in the positive sense (checked numerically afterwards).
    """
    p = problem
    c, W = p.c_rb, p.speed
    vs = c * W
    X = ca.SX.sym("X", 3)
    tau = ca.SX.sym("tau")
    ca_, sa = ca.cos(X[0]), ca.sin(X[0])
    z0 = c * ca.vertcat(ca_, sa)
    v0 = vs * (X[1] * ca.vertcat(ca_, sa) + X[2] * ca.vertcat(-sa, ca_))
    z, v = flight_function(p)(z0, v0, tau)
    r = ca.sqrt(ca.sumsqr(z))
    n = z / r
    t_ = ca.vertcat(-n[1], n[0])
    vn, vt = ca.dot(v, n), ca.dot(v, t_)
    vn_p = -p.restitution * vn
    vt_p = vt - p.mu * (1.0 + p.restitution) * vn
    # rotating-frame angle of the arrival point: arg(z) - W tau, kept continuous
    ang = ca.atan2(z[1] * ca.cos(W * tau) - z[0] * ca.sin(W * tau),
                   z[0] * ca.cos(W * tau) + z[1] * ca.sin(W * tau))
    Xn = ca.vertcat(ang, vn_p / vs, vt_p / vs)
    g = ca.sumsqr(z) / c**2 - 1.0
    arrival = ca.vertcat(vn / vs, vt / vs)
    return ca.Function("bounce_step", [X, tau], [Xn, g, arrival])


def _wrap(a):
    return ca.atan2(ca.sin(a), ca.cos(a))


def _shooting_function(problem: ContactProblem, k: int) -> ca.Function:
    """Residual of a ``k``-impact loop; unknowns ``(alpha_j, vn_j, vt_j, tau_j / T)`` stacked."""
    step = _section_step(problem)
    T = problem.period
    Z = ca.SX.sym("Z", 4 * k)
    res = []
    for j in range(k):
        Xj = Z[4 * j: 4 * j + 3]
        tau = Z[4 * j + 3] * T
        Xn, g, _ = step(Xj, tau)
        Xnext = Z[4 * ((j + 1) % k): 4 * ((j + 1) % k) + 3]
        res += [g, _wrap(Xn[0] - Xnext[0]), Xn[1] - Xnext[1], Xn[2] - Xnext[2]]
    return ca.Function("bounce_shooting", [Z], [ca.vertcat(*res)])


def poincare_jacobian(problem: ContactProblem, impacts: Sequence[Sequence[float]]) -> np.ndarray:
    """Jacobian of the loop's Poincare map at the impacts ``[(alpha, v_n+, v_t+, tau), ...]``.

    Section coordinates in SI (rad, m/s, m/s); the flight time of each flight
    follows the departure state implicitly (``d tau/dX = -g_X / g_tau``).
    """
    p = problem
    step = _section_step(p)
    vs = p.c_rb * p.speed
    X = ca.SX.sym("X", 3)
    tau = ca.SX.sym("tau")
    Xn, g, _ = step(X, tau)
    jac = ca.Function("j", [X, tau], [ca.jacobian(Xn, X), ca.jacobian(Xn, tau),
                                      ca.jacobian(g, X), ca.jacobian(g, tau)])
    S = np.diag([1.0, vs, vs])  # scaled -> SI
    M = np.eye(3)
    for a, vn, vt, t in impacts:
        Jx, Jt, gx, gt = (np.asarray(v) for v in jac([a, vn / vs, vt / vs], t))
        gt = float(np.asarray(gt).ravel()[0])
        if abs(gt) < 1e-300:
            raise ComponentError("poincare_jacobian: grazing arrival (d g / d tau = 0)")
        Js = Jx - Jt @ gx / gt
        M = (S @ Js @ np.linalg.inv(S)) @ M
    return M


# =============================================================================
# Results
# =============================================================================
@dataclass(frozen=True)
class BounceSearch:
    """Numerics of :func:`find_bounce_orbits` (multiple-start shooting).

    Attributes
    ----------
    impacts_per_loop:
        ``k``, the number of impacts before the orbit repeats in the (u, v) frame.
    phase_starts, flight_starts:
        Start grid: impact angles over a revolution and flight times from
        ``min_flight`` to ``max_flight`` revolutions; the departure velocity of
        each start is the one whose flight returns to the clearance circle
        (see ``_starts``).
    min_flight, max_flight:
        Bounds (in revolutions) of the flight times searched.
    tol:
        Newton tolerance (scaled residual).
    orbit_samples:
        Points per flight in the returned orbit samples.
    """

    impacts_per_loop: int = 1
    phase_starts: int = 72
    flight_starts: int = 200
    min_flight: float = 0.02
    max_flight: float = 4.0
    tol: float = 1e-13
    orbit_samples: int = 400

    def __post_init__(self):
        if int(self.impacts_per_loop) != self.impacts_per_loop or self.impacts_per_loop < 1:
            raise ComponentError(f"BounceSearch.impacts_per_loop: expected an integer >= 1, "
                                 f"found {self.impacts_per_loop}")
        if not 0.0 < self.min_flight < self.max_flight:
            raise ComponentError(f"BounceSearch: expected 0 < min_flight < max_flight "
                                 f"(revolutions), found {self.min_flight}, {self.max_flight}")


@dataclass(frozen=True)
class BounceCandidate:
    """A root of the shooting equations with the reason it is or is not a bounce orbit."""

    impacts: np.ndarray  # rows (alpha, v_n+, v_t+, tau), SI
    valid: bool
    reason: str
    arrival_normal_velocity: np.ndarray  # v_n- of each impact (m/s)
    max_radius_ratio: float  # max |z| / c_rb during the flights


@dataclass(frozen=True)
class BounceOrbit:
    """A periodic bounce orbit (B1, B2...) with its stability.

    Attributes
    ----------
    name:
        ``"B1"``... in order of increasing phase lag of the (first) impact point.
    impacts:
        Rows ``(alpha, v_n+, v_t+, tau)``: impact angle from the unbalance in
        the rotating frame (rad), departure normal/tangential velocity (m/s),
        flight time to the next impact (s).
    phase_lag_deg:
        Lag of the impact point behind the unbalance, ``-alpha`` in [0, 360).
    impact_speed:
        Arrival normal velocity ``v_n-`` of each impact (m/s).
    impulse_Ns:
        Normal impulse ``m (1 + r) v_n-`` of each impact (N s).
    mean_force_N:
        Normal impulse per loop divided by the loop time: the continuous-rub
        equivalent force.
    multipliers:
        Eigenvalues of the linearized Poincare map of one loop.
    trapped:
        All multipliers inside the unit circle.
    orbit_uv, orbit_xy:
        Rotor centre along one loop in the rotating and stationary frames, (n, 2), m.
    """

    name: str
    problem: ContactProblem
    impacts: np.ndarray
    phase_lag_deg: float
    impact_speed: np.ndarray
    impulse_Ns: np.ndarray
    mean_force_N: float
    multipliers: np.ndarray
    trapped: bool
    orbit_uv: np.ndarray
    orbit_xy: np.ndarray
    residual: float = 0.0

    @property
    def loop_time(self) -> float:
        """Duration of one loop, ``sum(tau)`` (s)."""
        return float(np.sum(self.impacts[:, 3]))

    @property
    def section_state(self) -> np.ndarray:
        """``(alpha, v_n+, v_t+)`` of the first impact, the start for :func:`simulate_impacts`."""
        return self.impacts[0, :3].copy()


@dataclass(frozen=True)
class BounceModesResult:
    """Bounce orbits of one problem, the rejected shooting roots, and orbit A."""

    problem: ContactProblem
    search: BounceSearch
    orbits: tuple[BounceOrbit, ...]
    rejected: tuple[BounceCandidate, ...] = field(default_factory=tuple)

    @property
    def contact_free_orbit(self) -> complex:
        """Orbit A (eq 50) in the rotating frame (m)."""
        return self.problem.contact_free_orbit

    @property
    def trapped(self) -> tuple[BounceOrbit, ...]:
        return tuple(o for o in self.orbits if o.trapped)

    @property
    def unstable(self) -> tuple[BounceOrbit, ...]:
        return tuple(o for o in self.orbits if not o.trapped)


# =============================================================================
# Search
# =============================================================================
def _return_velocity(p: ContactProblem, z0: complex, z1: complex, tau: float) -> complex:
    """Departure velocity whose flight from ``z0`` reaches ``z1`` at ``tau``.

    The arrival position is affine in the departure velocity: a 2x2 real solve.
    """
    za, _ = flight(p, z0, 0.0, tau)
    zb, _ = flight(p, z0, 1.0, tau)
    zc, _ = flight(p, z0, 1j, tau)
    # z(tau) = za + Re(v) (zb - za) + Im(v) (zc - za): solve the real 2x2 system
    A = np.array([[(zb - za).real, (zc - za).real], [(zb - za).imag, (zc - za).imag]])
    rhs = np.array([(z1 - za).real, (z1 - za).imag])
    try:
        x = np.linalg.solve(A, rhs)
    except np.linalg.LinAlgError:
        return complex("nan")
    return complex(x[0], x[1])


def _return_velocities(p: ContactProblem, z0: complex, z1, tau: np.ndarray) -> np.ndarray:
    """Vectorized :func:`_return_velocity` over flight times ``tau`` (targets ``z1`` per tau)."""
    za, _ = flight(p, z0, 0.0, tau)
    zb, _ = flight(p, z0, 1.0, tau)
    zc, _ = flight(p, z0, 1j, tau)
    a11, a12 = (zb - za).real, (zc - za).real
    a21, a22 = (zb - za).imag, (zc - za).imag
    r1, r2 = (z1 - za).real, (z1 - za).imag
    det = a11 * a22 - a12 * a21
    with np.errstate(divide="ignore", invalid="ignore"):
        return ((r1 * a22 - a12 * r2) + 1j * (a11 * r2 - a21 * r1)) / det


def _starts(p: ContactProblem, s: BounceSearch):
    """Shooting starts.

    ``k = 1``: on a grid of impact angles and flight times, the departure
    velocity that returns to the same point is solved for (the position is
    affine in it) and the remaining mismatch of the impact law evaluated; its
    local minima on the grid are the starts. ``k > 1``: the whole grid, with
    impacts spread evenly over a revolution.
    """
    T, c, W = p.period, p.c_rb, p.speed
    vs = c * W
    k = int(s.impacts_per_loop)
    alphas = np.linspace(0.0, 2 * np.pi, s.phase_starts, endpoint=False)
    taus = np.linspace(s.min_flight, s.max_flight, s.flight_starts) * T
    out = []
    if k == 1:
        R = np.full((len(alphas), len(taus)), np.inf)
        V = np.zeros_like(R, dtype=complex)
        for i, a in enumerate(alphas):
            z0 = c * np.exp(1j * a)
            v0 = _return_velocities(p, z0, c * np.exp(1j * (a + W * taus)), taus)
            with np.errstate(invalid="ignore", over="ignore"):
                z1, v1 = flight(p, z0, v0, taus)  # elementwise over the flight times
            n1 = z1 / np.abs(z1)
            vn1, vt1 = (v1 * np.conj(n1)).real, (v1 * np.conj(n1)).imag
            vl = v0 * np.exp(-1j * a)
            res = np.abs((vl.real + p.restitution * vn1)
                         + 1j * (vl.imag - vt1 + p.mu * (1 + p.restitution) * vn1)) / vs
            R[i] = np.where(np.isfinite(res), res, np.inf)
            V[i] = vl
        # local minima over the 8 neighbours (periodic in the angle, not in the flight time)
        Rp = np.pad(R, ((0, 0), (1, 1)), constant_values=np.inf)
        is_min = np.isfinite(R)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                if (di, dj) != (0, 0):
                    is_min &= R <= np.roll(Rp, -di, axis=0)[:, 1 + dj:1 + dj + len(taus)]
        for i, j in zip(*np.nonzero(is_min)):
            out.append(np.array([alphas[i], V[i, j].real / vs, V[i, j].imag / vs, taus[j] / T]))
        return out
    da = 2 * np.pi / k
    for a in alphas:
        for tau in taus:
            Z = []
            for j in range(k):
                aj = a + j * da
                z0 = c * np.exp(1j * aj)
                v0 = _return_velocity(p, z0, c * np.exp(1j * (aj + da + W * tau)), tau)
                if not np.isfinite(v0):
                    break
                vl = v0 * np.exp(-1j * aj)
                Z += [aj, vl.real / vs, vl.imag / vs, tau / T]
            if len(Z) == 4 * k:
                out.append(np.array(Z))
    return out


def _check(p: ContactProblem, impacts: np.ndarray):
    """Validity of a root: directions, no crossing during flights, sliding, returns reason."""
    arrivals, max_ratio = [], 0.0
    reason = ""
    k = len(impacts)
    for j, (a, vn, vt, tau) in enumerate(impacts):
        if tau <= 0.0:
            return False, "negative or zero flight time", np.array([]), float("nan")
        n0 = np.exp(1j * a)
        z0, v0 = p.c_rb * n0, (vn + 1j * vt) * n0
        ts = np.linspace(0.0, tau, 4001)
        z, _ = flight(p, z0, v0, ts)
        ratio = np.abs(z[1:-1]) / p.c_rb
        i = int(np.argmax(ratio))
        lo, hi = ts[max(i, 0)], ts[min(i + 2, len(ts) - 1)]
        r = minimize_scalar(lambda t: -abs(flight(p, z0, v0, t)[0]), bounds=(lo, hi),
                            method="bounded", options={"xatol": 1e-15})
        mr = max(float(ratio[i]), -float(r.fun) / p.c_rb)
        max_ratio = max(max_ratio, mr)
        z1, v1 = flight(p, z0, v0, tau)
        n1 = z1 / abs(z1)
        vn1 = float((v1 * np.conj(n1)).real)
        vt1 = float((v1 * np.conj(n1)).imag)
        arrivals.append(vn1)
        if not reason:
            if vn >= 0.0:
                reason = f"impact {j}: departs outwards (v_n+ = {vn:.4g} m/s)"
            elif vn1 <= 0.0:
                reason = f"impact {(j + 1) % k}: arrives moving inwards (v_n- = {vn1:.4g} m/s)"
            elif mr > 1.0 + 1e-9:
                reason = f"flight {j}: leaves the clearance circle (max |z|/c = {mr:.6f})"
            elif vt1 + p.speed * p.R_r <= 0.0 or \
                    vt1 - p.mu * (1 + p.restitution) * vn1 + p.speed * p.R_r <= 0.0:
                reason = f"impact {(j + 1) % k}: sticking, outside the sliding impulse law"
    return (not reason), (reason or "valid"), np.array(arrivals), max_ratio


def _canonical(impacts: np.ndarray) -> np.ndarray:
    """Rotate the loop to start at its smallest phase lag (for de-duplication)."""
    lags = np.mod(-impacts[:, 0], 2 * np.pi)
    j = int(np.argmin(lags))
    out = np.roll(impacts, -j, axis=0).copy()
    out[:, 0] = np.mod(out[:, 0] + np.pi, 2 * np.pi) - np.pi
    return out


def find_bounce_orbits(problem: ContactProblem,
                       search: BounceSearch = BounceSearch()) -> BounceModesResult:
    """Periodic bounce orbits with ``search.impacts_per_loop`` impacts per loop and their stability.

    CasADi Newton from every start of the grid; the roots are de-duplicated,
    checked (:class:`BounceCandidate` keeps the reason of each rejection) and the
    valid ones classified by the multipliers of the linearized Poincare map.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> res = find_bounce_orbits(table1_problem())   # Table 1, restitution 0.8
    >>> len(res.orbits), ["departs outwards" in c.reason for c in res.rejected]
    (0, [True, True])
    """
    p = problem
    if not p.restitution > 0.0:
        raise ComponentError("find_bounce_orbits: restitution = 0 (a plastic impact) leaves the "
                             "rotor on the clearance circle; expected a restitution > 0 "
                             "(continuous contact is the rub of rub_modes)")
    k = int(search.impacts_per_loop)
    fun = _shooting_function(p, k)
    rf = ca.rootfinder("bounce_newton", "newton", fun,
                       {"abstol": search.tol, "max_iter": 80, "error_on_fail": False,
                        "show_eval_warnings": False})
    T, vs = p.period, p.c_rb * p.speed
    roots = []
    for z0 in _starts(p, search):
        try:
            z = np.asarray(rf(z0)).reshape(-1)
        except RuntimeError:
            continue
        if not np.all(np.isfinite(z)):
            continue
        r = float(np.max(np.abs(np.asarray(fun(z)))))
        taus = z[3::4]
        if r > 1e3 * search.tol or np.any(taus < 0.5 * search.min_flight) or \
                np.any(taus > 2.0 * search.max_flight):
            continue
        imp = np.column_stack([z[0::4], z[1::4] * vs, z[2::4] * vs, taus * T])
        imp = _canonical(imp)
        if any(np.allclose(imp, o[0], rtol=1e-6, atol=1e-9 * vs) for o in roots):
            continue
        roots.append((imp, r))
    orbits, rejected = [], []
    for imp, r in roots:
        ok, reason, arrivals, mr = _check(p, imp)
        cand = BounceCandidate(imp, ok, reason, arrivals, mr)
        if not ok:
            rejected.append(cand)
            continue
        M = poincare_jacobian(p, imp)
        mult = np.linalg.eigvals(M)
        mult = mult[np.argsort(-np.abs(mult))]
        uv, xy = _orbit_samples(p, imp, search.orbit_samples)
        arrivals_cycle = np.roll(arrivals, 1)  # v_n- of impact j is the arrival of flight j-1
        impulse = p.m_r * (1.0 + p.restitution) * arrivals_cycle
        lag = math.degrees(float(np.mod(-imp[0, 0], 2 * np.pi)))
        mean_force = float(np.sum(impulse) / np.sum(imp[:, 3]))
        orbits.append(BounceOrbit("", p, imp, lag, arrivals_cycle, impulse, mean_force, mult,
                                  bool(np.all(np.abs(mult) < 1.0)), uv, xy, r))
    orbits.sort(key=lambda o: o.phase_lag_deg)
    from dataclasses import replace

    orbits = [replace(o, name=f"B{i + 1}") for i, o in enumerate(orbits)]
    return BounceModesResult(p, search, tuple(orbits), tuple(rejected))


def _orbit_samples(p: ContactProblem, impacts: np.ndarray, n: int):
    uv, xy = [], []
    t0 = 0.0
    for a, vn, vt, tau in impacts:
        n0 = np.exp(1j * a)
        ts = np.linspace(0.0, tau, n)
        z, _ = flight(p, p.c_rb * n0, (vn + 1j * vt) * n0, ts)
        w = z * np.exp(-1j * p.speed * ts)
        uv.append(w)
        xy.append(w * np.exp(1j * p.speed * (ts + t0)))
        t0 += tau
    uv, xy = np.concatenate(uv), np.concatenate(xy)
    return np.column_stack([uv.real, uv.imag]), np.column_stack([xy.real, xy.imag])


# =============================================================================
# Exact enumeration of single-impact orbits (independent of the shooting)
# =============================================================================
def single_impact_orbits_exact(problem: ContactProblem, *, tau_min: float = 0.02,
                               tau_max: float = 4.0, n_grid: int = 20000
                               ) -> list[tuple[float, float, float, float]]:
    """All single-impact loops ``(alpha, v_n+, v_t+, tau)`` by reduction to one equation in ``tau``.

    In the rotating frame the flight is linear: ``h = w - Z_A`` obeys a complex
    linear ODE with flow ``[h(tau), h'(tau)] = Phi(tau) [h(0), h'(0)]``. Seen
    from the impact normal, the loop conditions ``h(tau) = h(0)`` and the impact
    law (which leaves the rotating-frame rest velocity ``i Omega c_rb`` of the
    wall point unchanged) are *homogeneous linear* in ``h(0) = c_rb - q``,
    ``q = Z_A exp(-i alpha)``: a loop exists only where their 2x2 real
    determinant vanishes, ``det(tau) = 0``; then ``h(0)`` is a real multiple of
    the null vector and ``|q| = |Z_A|`` fixes the multiple (two intersections of
    a line and a circle). Roots of ``det`` are bracketed on a grid of ``tau``
    from ``tau_min`` to ``tau_max`` revolutions. Only the shooting conditions are
    solved here (no validity check); compare with :func:`find_bounce_orbits`
    (valid and rejected together).
    """
    p = problem
    W, c, T = p.speed, p.c_rb, p.period
    zA = p.contact_free_orbit
    s1, s2 = np.roots([1.0, p.c_amb / p.m_r + 2j * W,
                       p.omega_n**2 - W * W + 1j * (p.c_amb / p.m_r) * W])
    r, mu = p.restitution, p.mu

    def mats(tau):
        E1, E2 = np.exp(s1 * tau), np.exp(s2 * tau)
        d = s2 - s1
        P11 = (s2 * E1 - s1 * E2) / d
        P12 = (E2 - E1) / d
        P21 = s1 * s2 * (E1 - E2) / d
        P22 = (s2 * E2 - s1 * E1) / d
        P = (1.0 - P11) / P12  # h'(0) = P h(0) closes the loop
        Q = P21 + P22 * P      # h'(tau) = Q h(0)
        return P, Q

    def A(tau):
        P, Q = mats(tau)

        def R(h):
            v1 = Q * h
            return P * h - (-r * v1.real + 1j * (v1.imag - mu * (1 + r) * v1.real))
        a, b = R(1.0), R(1j)
        return np.array([[a.real, b.real], [a.imag, b.imag]]), P, Q

    def det(tau):
        M = A(tau)[0]
        return np.linalg.det(M) / np.sum(M * M)

    taus = np.linspace(tau_min * T, tau_max * T, n_grid)
    d = np.array([det(t) for t in taus])
    out = []
    for i in np.nonzero(np.sign(d[1:]) != np.sign(d[:-1]))[0]:
        if abs(d[i]) > 0.1 or abs(d[i + 1]) > 0.1:  # a pole of P, not a root
            continue
        tau = brentq(det, taus[i], taus[i + 1], xtol=1e-18, rtol=1e-15)
        M, P, Q = A(tau)
        nv = np.linalg.svd(M)[2][-1]
        nu = complex(nv[0], nv[1])
        qa, qb, qc = abs(nu) ** 2, -2.0 * c * nu.real, c * c - abs(zA) ** 2
        disc = qb * qb - 4 * qa * qc
        if disc < 0.0:
            continue
        for sg in (1.0, -1.0):
            s_ = (-qb + sg * math.sqrt(disc)) / (2 * qa)
            h0 = s_ * nu
            q = c - h0
            alpha = float(np.angle(zA) - np.angle(q))
            v0 = P * h0 + 1j * W * c  # stationary departure velocity, normal frame
            out.append((float(np.mod(alpha + np.pi, 2 * np.pi) - np.pi), float(v0.real),
                        float(v0.imag), float(tau)))
    return out
