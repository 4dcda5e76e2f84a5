"""Continuous synchronous rub modes C1, C2 (paper eq 52) and their stability.

A forward circular synchronous rub ``z = eps exp(i (Omega t - phi))`` of the
unbalanced rotor on the TDB (paper section 3.2, eq 51-52) is, in the frame
rotating with the unbalance, an equilibrium. This module finds every such
equilibrium and classifies it as trapped (a sustainable rub) or unstable by
the eigenvalues of the rotating-frame equations linearized about it.

Two formulations (``variant``):

``"paper-eq52"``
    Eq 52 exactly: linear isotropic AMB (``omega_n``, ``xi``), Coulomb friction
    ``mu f_c``, rigid fixed TDB (``eps = c_rb``). Unknowns ``f_c`` and ``phi``
    (CasADi Newton from a grid of starts); stability from the contact-constrained
    motion (one coordinate, ``phi``).
``"refined"``
    The TDB ring on its mount (``m_b``, ``c_b``, ``k_b``) and either the
    Hertzian contact of the TDB component (:class:`~.problem.TDBContact`,
    default) or a rigid contact (``contact="rigid"``); friction regularized as
    in the TDB component. With the linear isotropic AMB and no gravity the rub
    is still an equilibrium of the rotating-frame equations. With another AMB
    law (e.g. :func:`~.problem.magnetic_amb_law`, the 8-pole actuator) or with
    gravity the rub is a periodic orbit: it is found by harmonic balance in the
    stationary frame (:mod:`.harmonic_balance`) by continuation from the
    isotropic solution, and classified by its Floquet multipliers.

Gravity (``gravity=True``) is a constant load on rotor and ring. With
``amb_integral=True`` (the PID of section 3.7) the integrator is represented by
its steady state only: a constant AMB bias chosen so that the mean rotor
position is the bearing centre; its slow dynamics (the paper: "negligible
influence" at 300 rad/s) are frozen in the Floquet analysis. Without integral
action the rotor orbit is offset by the sag ``g / omega_n^2``.

The equations themselves (eq 52 residual, the constrained, compliant and
stationary models) are the functions :func:`eq52_residual`,
:func:`constrained_model`, :func:`compliant_model` and :func:`stationary_model`
of this module, reusable in optimization problems.

Conventions: complex positions ``z = x + i y``; the unbalance force is
``m_r e Omega^2 exp(i Omega t)``; the rotor spins counter-clockwise at Omega;
the rotating frame ``w = z exp(-i Omega t)`` has the unbalance on its +u axis,
so a rub sits at ``w = eps exp(-i phi)``: ``phi`` is the phase lag of the
rotor behind the unbalance.

Example
-------
>>> from rotorcosim.optimization.problem import table1_problem
>>> res = solve_rub_modes(table1_problem())
>>> [(m.name, round(m.contact_force_N, 1), round(m.phase_lag_deg, 2), m.trapped) for m in res.modes]
[('C1', 1871.7, 36.3, True), ('C2', 1059.0, 149.43, False)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import casadi as ca
import numpy as np

from ..models.component import ComponentError

from .problem import AMBLaw, ContactProblem, TDBContact

__all__ = ["eq52_residual", "RotatingModel", "constrained_model", "compliant_model",
           "stationary_model", "RubSolverOptions", "RubMode", "RubModesResult",
           "eq52_closed_form", "frictionless_closed_form", "refined_force_balance",
           "solve_rub_modes"]


def _cross(omega, p):
    """``Omega x p`` for a vector ``p`` in the plane: ``Omega (-p_y, p_x)``."""
    return omega * ca.vertcat(-p[1], p[0])


def eq52_residual(problem: ContactProblem, f_c, phi, *, radius=None):
    """Paper eq 52 divided by ``e Omega^2``: real and imaginary parts (dimensionless).

    ``(omega_n^2 - Omega^2 + 2 i xi omega_n Omega) eps e^{-i phi} - e Omega^2
    + (f_c / m)(1 + i mu) e^{-i phi} = 0`` with ``eps = c_rb`` unless ``radius``
    is given. ``f_c`` and ``phi`` may be CasADi expressions or floats.
    """
    p = problem
    eps = p.c_rb if radius is None else radius
    a = p.omega_n**2 - p.speed**2
    b = 2.0 * p.xi * p.omega_n * p.speed
    cph, sph = ca.cos(phi), -ca.sin(phi)  # e^{-i phi}
    g = f_c / p.m_r
    re = (a * eps + g) * cph - (b * eps + g * p.mu) * sph - p.e * p.speed**2
    im = (a * eps + g) * sph + (b * eps + g * p.mu) * cph
    return ca.vertcat(re, im) / (p.e * p.speed**2)


@dataclass(frozen=True)
class RotatingModel:
    """A rub model in the rotating frame: ``X' = ode(X)`` and its outputs.

    Attributes
    ----------
    ode:
        ``X -> X'`` (CasADi Function), ``X = (q, q')``.
    outputs:
        ``X -> [f_n, u_r, v_r, u_b, v_b, penetration]`` (N, m).
    n_q:
        Number of generalized coordinates (half the state size).
    names:
        Names of the coordinates ``q``.
    """

    ode: ca.Function
    outputs: ca.Function
    n_q: int
    names: tuple[str, ...]

    def equilibrium_residual(self) -> ca.Function:
        """``q -> q''(q, q' = 0)``: zero at a synchronous circular rub."""
        q = ca.SX.sym("q", self.n_q)
        xdot = self.ode(ca.vertcat(q, ca.SX.zeros(self.n_q)))
        return ca.Function("rub_equilibrium", [q], [xdot[self.n_q:]])

    def jacobian(self) -> ca.Function:
        """``X -> dX'/dX`` (exact)."""
        x = ca.SX.sym("X", 2 * self.n_q)
        return ca.Function("rub_jacobian", [x], [ca.jacobian(self.ode(x), x)])


def _contact_direction(problem, d, v_rel, *, friction: str, v_eps: float | None):
    """Unit normal ``n`` (ring to rotor) and the direction ``n + mu s t`` of the contact force."""
    r = ca.sqrt(ca.sumsqr(d))
    n = d / r
    t = ca.vertcat(-n[1], n[0])
    if friction == "paper":
        s = 1.0
    else:
        slip = ca.dot(t, v_rel) + problem.speed * problem.R_r
        s = ca.tanh(slip / v_eps)
    return n, n + problem.mu * s * t


def constrained_model(problem: ContactProblem, *, ring: bool,
                      friction_velocity_scale: float | None = None) -> RotatingModel:
    """Rotor on the clearance circle of the TDB, contact force as a Lagrange multiplier.

    Parameters
    ----------
    problem:
        The system data.
    ring:
        ``False``: rigid, fixed TDB (the paper's eq 52 setting); coordinate
        ``q = (phi,)`` with the rotor at ``w = c_rb exp(-i phi)``.
        ``True``: TDB ring on its mount (``m_b``, ``c_b``, ``k_b``);
        ``q = (u_b, v_b, phi)`` with the rotor at ``w_b + c_rb exp(-i phi)``.
    friction_velocity_scale:
        ``None`` uses the paper's friction ``mu f_c`` opposing the (positive)
        slip; a value ``v_eps`` (m/s) uses ``mu f_c tanh(slip / v_eps)`` as the
        TDB component does.

    Notes
    -----
    With ``a = J q'' + b(q, q')`` the stationary acceleration (rotating
    components, ``b`` holds the Coriolis and centripetal terms), the equations
    ``m_r a_r = F_r - lambda N`` and ``m_b a_b = F_b + lambda N`` (``N = n + mu s t``)
    are linear in ``(q'', lambda)`` and solved symbolically. ``lambda`` is the
    normal contact force; it must stay positive for the constraint to hold.
    """
    p = problem
    W = p.speed
    n_q = 3 if ring else 1
    q = ca.SX.sym("q", n_q)
    qd = ca.SX.sym("qd", n_q)
    phi = q[-1]
    rel = p.c_rb * ca.vertcat(ca.cos(phi), -ca.sin(phi))
    p_b = ca.vertcat(q[0], q[1]) if ring else ca.SX.zeros(2)
    p_r = p_b + rel
    bodies = [(p_r, p.m_r)] + ([(p_b, p.m_b)] if ring else [])
    rows_a, rows_b, vels = [], [], []
    for pos, _m in bodies:
        J = ca.jacobian(pos, q)
        vel_rot = ca.mtimes(J, qd)
        hdot = ca.mtimes(ca.jacobian(vel_rot, q), qd)
        b = hdot + 2.0 * _cross(W, vel_rot) - W * W * pos
        rows_a.append(J)
        rows_b.append(b)
        vels.append(vel_rot + _cross(W, pos))  # stationary velocity, rotating components
    v_rel = vels[0] - (vels[1] if ring else 0)
    fric = "paper" if friction_velocity_scale is None else "tanh"
    _n, N = _contact_direction(p, rel, v_rel, friction=fric, v_eps=friction_velocity_scale)
    F_r = ca.vertcat(p.m_r * p.e * W * W, 0.0) - p.k_amb * p_r - p.c_amb * vels[0]
    A = ca.SX.zeros(2 * len(bodies), n_q + 1)
    rhs = ca.SX.zeros(2 * len(bodies), 1)
    A[0:2, 0:n_q] = p.m_r * rows_a[0]
    A[0:2, n_q] = N
    rhs[0:2] = F_r - p.m_r * rows_b[0]
    if ring:
        F_b = -p.k_b * p_b - p.c_b * vels[1]
        A[2:4, 0:n_q] = p.m_b * rows_a[1]
        A[2:4, n_q] = -N
        rhs[2:4] = F_b - p.m_b * rows_b[1]
    sol = ca.solve(A, rhs)
    qdd, lam = sol[:n_q], sol[n_q]
    X = ca.vertcat(q, qd)
    ode = ca.Function("rub_constrained_ode", [X], [ca.vertcat(qd, qdd)])
    out = ca.Function("rub_constrained_out", [X],
                      [ca.vertcat(lam, p_r, p_b, 0.0)])
    names = ("u_b", "v_b", "phi") if ring else ("phi",)
    return RotatingModel(ode, out, n_q, names)


def compliant_model(problem: ContactProblem, contact: TDBContact) -> RotatingModel:
    """Rotor, TDB ring on its mount and the Hertzian contact, in the rotating frame.

    ``q = (u_r, v_r, u_b, v_b)``. The contact force is
    :func:`~rotorcosim.models.bearings.contact.rotor_tdb_contact` evaluated on
    rotating-frame components (it depends only on the relative position and the
    relative *stationary* velocity, so it is the same law in any frame).
    """
    p = problem
    W = p.speed
    q = ca.SX.sym("q", 4)
    qd = ca.SX.sym("qd", 4)
    p_r, p_b = q[0:2], q[2:4]
    v_r = qd[0:2] + _cross(W, p_r)
    v_b = qd[2:4] + _cross(W, p_b)
    d, dv = p_r - p_b, v_r - v_b
    cf = contact.force(p, d, dv)
    F_c = ca.vertcat(cf.fx, cf.fy)
    F_r = ca.vertcat(p.m_r * p.e * W * W, 0.0) - p.k_amb * p_r - p.c_amb * v_r + F_c
    F_b = -p.k_b * p_b - p.c_b * v_b - F_c
    acc = []
    for F, m, pos, vel in ((F_r, p.m_r, p_r, qd[0:2]), (F_b, p.m_b, p_b, qd[2:4])):
        acc.append(F / m - 2.0 * _cross(W, vel) + W * W * pos)
    X = ca.vertcat(q, qd)
    ode = ca.Function("rub_compliant_ode", [X], [ca.vertcat(qd, *acc)])
    out = ca.Function("rub_compliant_out", [X], [ca.vertcat(cf.f_normal, p_r, p_b,
                                                            cf.penetration)])
    return RotatingModel(ode, out, 4, ("u_r", "v_r", "u_b", "v_b"))


def stationary_model(problem: ContactProblem, contact: TDBContact, amb: AMBLaw, *,
                     gravity: float = 0.0, amb_blend: float = 1.0,
                     linear_bias_gain: float = 1.0):
    """Stationary-frame rotor/ring/contact equations ``X' = f(t, X, bias)``.

    ``X = (x_r, y_r, x_b, y_b, vx_r, vy_r, vx_b, vy_b)``. The AMB force is
    ``(1 - amb_blend) f_linear + amb_blend f_amb`` (a homotopy from the linear
    isotropic law; the linear part takes ``linear_bias_gain * bias``). Gravity
    ``gravity`` (m/s^2) acts along -y on rotor and ring.

    Returns
    -------
    (rhs, outputs):
        CasADi Functions ``(t, X, bias) -> X'`` and
        ``(t, X, bias) -> [f_n, penetration, fx_amb, fy_amb]``.
    """
    p = problem
    W = p.speed
    t = ca.SX.sym("t")
    X = ca.SX.sym("X", 8)
    bias = ca.SX.sym("bias", 2)
    p_r, p_b, v_r, v_b = X[0:2], X[2:4], X[4:6], X[6:8]
    d, dv = p_r - p_b, v_r - v_b
    cf = contact.force(p, d, dv)
    F_c = ca.vertcat(cf.fx, cf.fy)
    f_lin = -p.k_amb * p_r - p.c_amb * v_r + linear_bias_gain * bias
    f_amb = amb.function(p_r, v_r, bias)
    F_amb = (1.0 - amb_blend) * f_lin + amb_blend * f_amb
    unb = p.m_r * p.e * W * W * ca.vertcat(ca.cos(W * t), ca.sin(W * t))
    down = ca.vertcat(0.0, -gravity)
    a_r = (unb + F_amb + F_c) / p.m_r + down
    a_b = (-p.k_b * p_b - p.c_b * v_b - F_c) / p.m_b + down
    rhs = ca.Function("rub_stationary_rhs", [t, X, bias], [ca.vertcat(v_r, v_b, a_r, a_b)])
    out = ca.Function("rub_stationary_out", [t, X, bias],
                      [ca.vertcat(cf.f_normal, cf.penetration, F_amb)])
    return rhs, out


# =============================================================================
# Results and options
# =============================================================================
Variant = Literal["paper-eq52", "refined"]


@dataclass(frozen=True)
class RubSolverOptions:
    """Numerics of :func:`solve_rub_modes` (the formulation is the problem and the variant).

    Attributes
    ----------
    phase_starts, force_starts:
        Multiple starts: ``phase_starts`` phases evenly over a revolution times
        ``force_starts`` contact forces from 0.25 to 8 unbalance forces.
    tol:
        Newton tolerance on the scaled residual (accelerations divided by
        ``e Omega^2``, eq 52 divided by ``e Omega^2``).
    accept:
        Largest scaled residual of an accepted root. The stiff Hertzian contact
        makes the Newton matrix ill-conditioned (a floor near 1e-10 for
        ``K = 1e11``, 1e-8 for ``K = 1e12`` N/m^1.5); 1e-7 is a force imbalance
        of 1e-7 unbalance forces (5e-5 N for Table 1).
    max_iter:
        Newton iteration cap per start.
    harmonics:
        Harmonic-balance degree for the periodic (anisotropic AMB / gravity) case.
    continuation_steps:
        Initial number of homotopy steps from the linear isotropic AMB (and no
        gravity) to the given law; a failed step is halved (down to 1/256).
    orbit_samples:
        Points per revolution of the orbit samples returned for plotting.
    """

    phase_starts: int = 24
    force_starts: int = 4
    tol: float = 1e-12
    accept: float = 1e-7
    max_iter: int = 60
    harmonics: int = 12
    continuation_steps: int = 4
    orbit_samples: int = 181


@dataclass(frozen=True)
class RubMode:
    """One synchronous rub solution.

    Attributes
    ----------
    name:
        ``"C1"``, ``"C2"``... in order of increasing phase lag.
    variant:
        ``"paper-eq52"`` or ``"refined"``.
    contact_force_N:
        Normal contact force (its mean over a revolution for a periodic rub).
    phase_lag_deg:
        Lag ``phi`` of the rotor position behind the unbalance, degrees in [0, 360).
    whirl_radius_m:
        Rotor orbit radius ``eps_rb`` (m).
    trapped:
        Sustainable: linearly stable and in contact (positive force / penetration).
    eigenvalues:
        Rotating-frame eigenvalues (1/s); empty for the periodic (HB) case.
    multipliers:
        Floquet multipliers over one revolution (``exp(lambda T)`` for an equilibrium).
    orbit_uv:
        Rotor centre in the rotating frame, shape ``(n, 2)`` (m); one point for a circular rub.
    ring_uv:
        TDB ring centre in the rotating frame, shape ``(n, 2)`` (m), or ``None``.
    penetration_m:
        Mean contact penetration (m); 0 for a rigid contact.
    force_4x_amplitude_N:
        Amplitude of the 4 Omega harmonic of the contact force (periodic case), else 0.
    residual:
        Scaled residual of the solution.
    amb_bias:
        Steady AMB bias (integral action) of the periodic case, else zeros.
    """

    name: str
    variant: Variant
    contact_force_N: float
    phase_lag_deg: float
    whirl_radius_m: float
    trapped: bool
    eigenvalues: np.ndarray
    multipliers: np.ndarray
    orbit_uv: np.ndarray
    ring_uv: np.ndarray | None = None
    penetration_m: float = 0.0
    force_4x_amplitude_N: float = 0.0
    residual: float = 0.0
    amb_bias: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def phase_lag_rad(self) -> float:
        return math.radians(self.phase_lag_deg)

    @property
    def contact_point_uv(self) -> np.ndarray:
        """Mean rotor position in the rotating frame (m)."""
        return np.mean(self.orbit_uv, axis=0)


@dataclass(frozen=True)
class RubModesResult:
    """All synchronous rub solutions of one problem and formulation."""

    problem: ContactProblem
    variant: Variant
    modes: tuple[RubMode, ...]
    description: str = ""

    def mode(self, name: str) -> RubMode:
        """The mode called ``name`` (``"C1"``...), with a clear error if absent."""
        for m in self.modes:
            if m.name == name:
                return m
        raise ComponentError(f"rub modes ({self.variant}): no mode {name!r}; found "
                             f"{[m.name for m in self.modes]}")

    @property
    def trapped(self) -> tuple[RubMode, ...]:
        return tuple(m for m in self.modes if m.trapped)


# =============================================================================
# Closed form of eq 52 (independent of the CasADi solver)
# =============================================================================
def eq52_closed_form(problem: ContactProblem, *, radius: float | None = None
                     ) -> list[tuple[float, float]]:
    """All ``(f_c, phi)`` of eq 52 with ``f_c >= 0`` by eliminating the phase (numpy).

    Taking the modulus of eq 52, ``|D eps + (f_c / m)(1 + i mu)| = e Omega^2``
    with ``D = omega_n^2 - Omega^2 + 2 i xi omega_n Omega``, a quadratic in
    ``f_c``; then ``phi = arg(D eps + (f_c / m)(1 + i mu))``.

    Returns
    -------
    list of (f_c in N, phi in rad within [0, 2 pi)), in order of increasing phi.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> [(round(f, 1), round(math.degrees(ph), 2)) for f, ph in eq52_closed_form(table1_problem())]
    [(1871.7, 36.3), (1059.0, 149.43)]
    """
    p = problem
    eps = p.c_rb if radius is None else float(radius)
    De = p.dynamic_stiffness * eps
    u = p.e * p.speed**2
    # (1 + mu^2) g^2 + 2 g (Re De + mu Im De) + |De|^2 - u^2 = 0,  g = f_c / m
    roots = np.roots([1.0 + p.mu**2, 2.0 * (De.real + p.mu * De.imag), abs(De)**2 - u * u])
    out = []
    for g in roots:
        if abs(g.imag) > 1e-9 * max(1.0, abs(g.real)) or g.real < 0.0:
            continue
        g = float(g.real)
        phi = float(np.angle(De + g * (1.0 + 1j * p.mu))) % (2.0 * math.pi)
        out.append((g * p.m_r, phi))
    return sorted(out, key=lambda fp: fp[1])


def frictionless_closed_form(problem: ContactProblem) -> list[tuple[float, float]]:
    """Eq 52 with ``mu = 0``: ``f_c = m (-Re(D) c_rb ± sqrt((e Omega^2)^2 - (Im D c_rb)^2))``.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> [round(f, 2) for f, _ in frictionless_closed_form(table1_problem())]
    [1925.55, 1031.95]
    """
    p = problem
    De = p.dynamic_stiffness * p.c_rb
    u = p.e * p.speed**2
    disc = u * u - De.imag**2
    if disc < 0:
        return []
    out = []
    for sgn in (1.0, -1.0):
        g = -De.real + sgn * math.sqrt(disc)
        if g >= 0:
            out.append((g * p.m_r, float(np.angle(De + g)) % (2 * math.pi)))
    return sorted(out, key=lambda fp: fp[1])


def refined_force_balance(problem: ContactProblem, contact: TDBContact | Literal["rigid"], *,
                          n_grid: int = 4000) -> list[tuple[float, float]]:
    """Independent scalar solution of the refined circular rub (numpy/scipy).

    For a circular synchronous rub with contact normal ``n`` (rotating frame),
    the ring sits at ``w_b = H_b f (1 + i mu) n`` (``H_b`` the mount compliance
    at Omega), the rotor at ``w_r = n (c_rb + delta(f)) + w_b``, and the rotor
    balance ``n [Z_a (c_rb + delta + H_b f (1 + i mu)) + f (1 + i mu)] = m e Omega^2``
    (``Z_a = k - m Omega^2 + i c Omega``) gives one real equation in ``f`` (its
    modulus); ``phi = arg(...)``. ``delta(f) = (f / K)^(2/3)`` (0 for rigid);
    the friction is ``mu tanh(Omega (c_rb + delta + R_r) / v_eps)``, the slip of
    the TDB component. Roots are bracketed on a grid up to 20 unbalance forces.

    Returns
    -------
    list of (f in N, phi in rad), increasing phi.
    """
    from scipy.optimize import brentq

    p = problem
    Za = complex(p.k_amb - p.m_r * p.speed**2, p.c_amb * p.speed)
    Hb = p.ring_dynamic_compliance
    u = p.unbalance_force

    def parts(f):
        if contact == "rigid":
            delta, mu = 0.0, p.mu
        else:
            delta = contact.static_penetration(f)
            mu = p.mu * math.tanh(p.speed * (p.c_rb + delta + p.R_r)
                                  / contact.friction_velocity_scale)
        z = Za * (p.c_rb + delta + Hb * f * (1 + 1j * mu)) + f * (1 + 1j * mu)
        return z

    def g(f):
        return abs(parts(f)) - u

    fs = np.linspace(0.0, 20.0 * u, n_grid)
    vals = np.array([g(f) for f in fs])
    out = []
    for i in np.nonzero(np.sign(vals[1:]) != np.sign(vals[:-1]))[0]:
        f = brentq(g, fs[i], fs[i + 1], xtol=1e-13, rtol=1e-15)
        if f > 0.0:
            out.append((f, float(np.angle(parts(f))) % (2 * math.pi)))
    return sorted(out, key=lambda fp: fp[1])


# =============================================================================
# Solver
# =============================================================================
def _newton(fun: ca.Function, starts, *, tol: float, max_iter: int, accept: float):
    """Converged roots of ``fun`` from each start (CasADi Newton), residual max-norm."""
    rf = ca.rootfinder("rub_newton", "newton", fun,
                       {"abstol": tol, "max_iter": max_iter, "error_on_fail": False})
    out = []
    for z0 in starts:
        try:
            z = np.asarray(rf(ca.DM(z0))).reshape(-1)
        except RuntimeError:
            continue
        if not np.all(np.isfinite(z)):
            continue
        r = float(np.max(np.abs(np.asarray(fun(z)))))
        if r <= accept:
            out.append((z, r))
    return out


def _phase(phi: float) -> float:
    return float(phi) % (2.0 * math.pi)


def _unique(items, key, tol):
    out = []
    for it in items:
        k = key(it)
        if not any(np.max(np.abs(np.asarray(k) - np.asarray(key(o)))) < tol for o in out):
            out.append(it)
    return out


def _stability(model: RotatingModel, q: np.ndarray, period: float):
    X = np.concatenate([q, np.zeros(model.n_q)])
    lam = np.linalg.eigvals(np.asarray(model.jacobian()(X)))
    lam = lam[np.argsort(-lam.real)]
    return lam, np.exp(lam * period)


def _solve_paper(p: ContactProblem, opt: RubSolverOptions) -> list[RubMode]:
    z = ca.SX.sym("z", 2)  # (f_c / (m e Omega^2), phi)
    fun = ca.Function("eq52", [z], [eq52_residual(p, z[0] * p.unbalance_force, z[1])])
    starts = [(a, ph) for ph in np.linspace(0, 2 * np.pi, opt.phase_starts, endpoint=False)
              for a in np.geomspace(0.25, 8.0, opt.force_starts)]
    roots = [(np.array([z_[0], _phase(z_[1])]), r) for z_, r in
             _newton(fun, starts, tol=opt.tol, max_iter=opt.max_iter, accept=opt.accept)
             if z_[0] > 0.0]
    roots = _unique(roots, key=lambda it: (it[0][0], it[0][1]), tol=1e-7)
    model = constrained_model(p, ring=False)
    modes = []
    for z_, r in roots:
        f_c = float(z_[0] * p.unbalance_force)
        lam, mult = _stability(model, np.array([z_[1]]), p.period)
        lam_out = float(np.asarray(model.outputs(ca.DM([z_[1], 0.0])))[0, 0])
        trapped = bool(np.all(lam.real < 0.0) and f_c > 0.0 and lam_out > 0.0)
        w = p.c_rb * np.exp(-1j * z_[1])
        modes.append(RubMode("", "paper-eq52", f_c, math.degrees(z_[1]), p.c_rb, trapped, lam,
                             mult, np.array([[w.real, w.imag]]), None, 0.0, 0.0, r))
    return modes


def _refined_starts(p, contact, opt):
    """Initial ``q`` from circular-rub estimates over a grid of phases and forces."""
    Hb = p.ring_dynamic_compliance
    out = []
    for ph in np.linspace(0, 2 * np.pi, opt.phase_starts, endpoint=False):
        for a in np.geomspace(0.25, 8.0, opt.force_starts):
            f = a * p.unbalance_force
            n = np.exp(-1j * ph)
            wb = Hb * f * (1 + 1j * p.mu) * n
            if contact == "rigid":
                out.append(np.array([wb.real, wb.imag, ph]))
            else:
                wr = wb + n * (p.c_rb + contact.static_penetration(f))
                out.append(np.array([wr.real, wr.imag, wb.real, wb.imag]))
    return out


def _solve_refined_equilibria(p, contact, opt) -> list[RubMode]:
    if contact == "rigid":
        model = constrained_model(p, ring=True,
                                  friction_velocity_scale=_friction_scale_for_rigid(p))
    else:
        model = compliant_model(p, contact)
    res = model.equilibrium_residual()
    scale = p.unbalance_force / p.m_r  # m/s^2 of the rotor
    q = ca.SX.sym("q", model.n_q)
    if contact == "rigid":
        # q'' holds (u_b'', v_b'', phi''): scale the ring terms by c_rb
        fun = ca.Function("refined_eq", [q], [res(q) / ca.DM([scale, scale, scale / p.c_rb])])
    else:
        fun = ca.Function("refined_eq", [q], [res(q) / scale])
    starts = _refined_starts(p, contact, opt)
    if contact != "rigid":
        # the rigid-contact rubs, with the static penetration added, start the compliant search
        for m in _solve_refined_equilibria(p, "rigid", opt):
            n = np.exp(-1j * m.phase_lag_rad)
            wb = complex(*m.ring_uv[0])
            wr = wb + n * (p.c_rb + contact.static_penetration(m.contact_force_N))
            starts.insert(0, np.array([wr.real, wr.imag, wb.real, wb.imag]))
    roots = _newton(fun, starts, tol=opt.tol, max_iter=opt.max_iter, accept=opt.accept)
    modes = []
    for z_, r in roots:
        X = np.concatenate([z_, np.zeros(model.n_q)])
        o = np.asarray(model.outputs(X)).reshape(-1)
        f_n, wr, wb, pen = o[0], o[1] + 1j * o[2], o[3] + 1j * o[4], o[5]
        if f_n <= 0.0 or (contact != "rigid" and pen <= 0.0):
            continue
        lam, mult = _stability(model, z_, p.period)
        phi = _phase(-np.angle(wr))
        modes.append(RubMode("", "refined", float(f_n), math.degrees(phi), float(abs(wr)),
                             bool(np.all(lam.real < 0.0)), lam, mult,
                             np.array([[wr.real, wr.imag]]), np.array([[wb.real, wb.imag]]),
                             float(pen), 0.0, r))
    return _unique(modes, key=lambda m: (m.contact_force_N / p.unbalance_force,
                                         math.radians(m.phase_lag_deg)), tol=1e-7)


def _friction_scale_for_rigid(p: ContactProblem) -> float:
    """The TDB component's friction regularization speed (m/s)."""
    from .problem import _section

    return _section("tdb").value("friction_velocity_scale", unit="m/s")


def _periodic_rub(p, contact, amb: AMBLaw, mode0: RubMode, *, gravity: bool,
                  amb_integral: bool, opt: RubSolverOptions) -> RubMode:
    """Continue an isotropic circular rub to the periodic rub with ``amb`` / gravity."""
    from .harmonic_balance import HarmonicBalance, PeriodicSystem, floquet_multipliers, \
        solve_periodic

    hb = HarmonicBalance(harmonics=opt.harmonics, tol=opt.tol, max_iter=opt.max_iter)
    N = hb.nodes
    T = p.period
    times = np.arange(N) * T / N
    rot = np.exp(1j * p.speed * times)
    wr = complex(*mode0.orbit_uv[0])
    wb = complex(*mode0.ring_uv[0])
    zr, zb = wr * rot, wb * rot
    vr, vb = 1j * p.speed * zr, 1j * p.speed * zb
    X = np.vstack([zr.real, zr.imag, zb.real, zb.imag, vr.real, vr.imag, vb.real, vb.imag])
    scale = np.array([p.c_rb] * 4 + [p.c_rb * p.speed] * 4)
    # gain of the law's bias input at the centre (N per bias unit), for the linear blend
    b = ca.SX.sym("b", 2)
    gain = float(np.asarray(ca.Function("g", [b], [ca.jacobian(
        amb.function(ca.DM.zeros(2), ca.DM.zeros(2), b), b)])(ca.DM.zeros(2)))[0, 0])
    if amb_integral:
        Xs = ca.MX.sym("X", 8, N)
        th = ca.MX.sym("th", 2)
        cond = ca.Function("mean_position", [Xs, th],
                           [ca.vertcat(ca.sum2(Xs[0, :]), ca.sum2(Xs[1, :])) / (N * p.c_rb)])
    theta = np.zeros(2)

    def system_at(s):
        rhs, out = stationary_model(p, contact, amb, gravity=s * p.g if gravity else 0.0,
                                    amb_blend=s if not amb.isotropic_linear else 1.0,
                                    linear_bias_gain=gain)
        t_, x_ = ca.SX.sym("t"), ca.SX.sym("x", 8)
        if amb_integral:
            th_ = ca.SX.sym("th", 2)
            return PeriodicSystem(ca.Function("rhs", [t_, x_, th_], [rhs(t_, x_, th_)]), T,
                                  cond), out
        th_ = ca.SX.sym("th", 0)
        return PeriodicSystem(ca.Function("rhs", [t_, x_, th_], [rhs(t_, x_, ca.DM.zeros(2))]),
                              T), out

    # continuation in s (AMB law blend and gravity) with step halving on failure
    s_done, ds = 0.0, 1.0 / max(1, int(opt.continuation_steps))
    sol = None
    while s_done < 1.0:
        s_try = min(1.0, s_done + ds)
        system, out = system_at(s_try)
        try:
            sol = solve_periodic(system, X, hb, theta_guess=theta if amb_integral else None,
                                 state_scale=scale)
        except ComponentError:
            ds *= 0.5
            if ds < 1.0 / 256:
                raise
            continue
        X, theta = sol.x, (sol.theta if amb_integral else np.zeros(2))
        s_done = s_try
    assert sol is not None
    outs = np.asarray(out.map(N)(ca.DM(times).T, ca.DM(X), ca.repmat(ca.DM(theta), 1, N)))
    f_n, pen = outs[0], outs[1]
    z = X[0] + 1j * X[1]
    c1 = np.fft.fft(z)[1] / N  # rotor e^{+i Omega t} harmonic
    fl = floquet_multipliers(system, sol)
    t_dense = np.linspace(0.0, T, opt.orbit_samples)
    Xd = sol.at(t_dense)
    back = np.exp(-1j * p.speed * t_dense)
    w_r = (Xd[0] + 1j * Xd[1]) * back
    w_b = (Xd[2] + 1j * Xd[3]) * back
    fn_h = np.fft.fft(f_n) / N
    in_contact = bool(np.min(pen) > 0.0 and np.min(f_n) > 0.0)
    return RubMode("", "refined", float(np.mean(f_n)), math.degrees(_phase(-np.angle(c1))),
                   float(abs(c1)), bool(fl.stable and in_contact), np.array([]), fl.multipliers,
                   np.column_stack([w_r.real, w_r.imag]), np.column_stack([w_b.real, w_b.imag]),
                   float(np.mean(pen)), float(2.0 * abs(fn_h[4])) if N > 8 else 0.0,
                   max(sol.residual, fl.periodicity_error), np.asarray(theta, float))


def _named(modes: list[RubMode]) -> tuple[RubMode, ...]:
    modes = sorted(modes, key=lambda m: m.phase_lag_deg)
    from dataclasses import replace

    return tuple(replace(m, name=f"C{i + 1}") for i, m in enumerate(modes))


def solve_rub_modes(problem: ContactProblem, *, variant: Variant = "paper-eq52",
                    contact: TDBContact | Literal["rigid"] | None = None,
                    amb: AMBLaw | None = None, gravity: bool = False,
                    amb_integral: bool = True,
                    options: RubSolverOptions = RubSolverOptions()) -> RubModesResult:
    """Every synchronous circular rub of ``problem`` with its stability.

    Parameters
    ----------
    problem:
        System data (:func:`~.problem.table1_problem`).
    variant:
        ``"paper-eq52"`` (eq 52 as written) or ``"refined"`` (ring, contact
        compliance, optionally another AMB law and gravity).
    contact:
        Refined only: :class:`~.problem.TDBContact` (default: the TDB data of
        ``table1.toml``) or ``"rigid"``.
    amb:
        Refined only: AMB force law; ``None`` or a linear isotropic law keeps the
        rub circular. Any other law (e.g. :func:`~.problem.magnetic_amb_law`)
        is handled by harmonic balance, continued from the isotropic rubs.
    gravity:
        Refined only: include the weight of rotor and ring (harmonic balance).
    amb_integral:
        With harmonic balance: the AMB bias settles so that the mean rotor
        position is the centre (integral action), else the bias is zero.
    options:
        Numerics (:class:`RubSolverOptions`).

    Returns
    -------
    RubModesResult
        The modes named ``C1``, ``C2``... by increasing phase lag.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> res = solve_rub_modes(table1_problem(), variant="refined")
    >>> [m.name for m in res.modes], res.mode("C1").trapped
    (['C1', 'C2'], True)
    """
    p = problem
    if variant not in ("paper-eq52", "refined"):
        raise ComponentError(f"solve_rub_modes: variant: expected 'paper-eq52' or 'refined', "
                             f"found {variant!r}")
    if variant == "paper-eq52":
        if contact is not None or amb is not None or gravity:
            raise ComponentError("solve_rub_modes: variant 'paper-eq52' is eq 52 as written; "
                                 "contact, amb and gravity need variant='refined'")
        modes = _named(_solve_paper(p, options))
        return RubModesResult(p, variant, modes, "eq 52: linear isotropic AMB, rigid TDB")
    if contact is None:
        from .problem import table1_contact

        contact = table1_contact()
    if contact != "rigid" and not isinstance(contact, TDBContact):
        raise ComponentError(f"solve_rub_modes: contact: expected a TDBContact or 'rigid', "
                             f"found {contact!r}")
    if amb is not None and not isinstance(amb, AMBLaw):
        raise ComponentError(f"solve_rub_modes: amb: expected an AMBLaw, found {amb!r}")
    periodic = gravity or (amb is not None and not amb.isotropic_linear)
    base = _solve_refined_equilibria(p, contact, options)
    desc = "ring on mount, " + ("rigid contact" if contact == "rigid" else "Hertzian contact")
    if not periodic:
        return RubModesResult(p, variant, _named(base), desc + ", linear isotropic AMB")
    if contact == "rigid":
        raise ComponentError("solve_rub_modes: the periodic (harmonic balance) rub needs a "
                             "compliant contact; found contact='rigid'")
    from .problem import linear_amb_law

    law = amb if amb is not None else linear_amb_law(p)
    modes = []
    for m in base:
        try:
            modes.append(_periodic_rub(p, contact, law, m, gravity=gravity,
                                       amb_integral=amb_integral, opt=options))
        except ComponentError:
            continue  # the branch does not continue to the new law (reported by its absence)
    desc += f", {law.name} AMB" + (", gravity" if gravity else "") + \
        (", integral action" if amb_integral else "")
    return RubModesResult(p, variant, _named(modes), desc)
