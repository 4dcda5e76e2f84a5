"""Continuous synchronous rub modes C1, C2 (paper eq 52) and their stability.

A forward circular synchronous rub ``z = eps exp(i (Omega t - phi))`` of the
unbalanced rotor on the TDB (paper section 3.2, eq 51-52) is, in the frame
rotating with the unbalance, an equilibrium. This module finds every such
equilibrium and classifies it as trapped (a sustainable rub) or unstable by
the eigenvalues of the rotating-frame equations linearized about it.

Three formulations (``variant``, :data:`VARIANTS`):

``"paper-eq52"``
    Eq 52 as the paper writes it: linear isotropic AMB (``omega_n``, ``xi``),
    Coulomb friction ``mu f_c``, and the rub radius closed by the passive TDB
    mount (eq 51 ``eps_rb > c_rb``, eq 53's TDB orbit ``eps_rb - c_rb``):
    ``eps_rb = c_rb + f_c / k_b``. Unknowns ``f_c`` and ``phi`` (CasADi Newton
    from a grid of starts); stability from the contact-constrained motion of the
    rotor on the TDB ring on its mount (coordinates ``u_b, v_b, phi``, paper
    friction) about its equilibrium nearest to the eq-52 root.
``"paper-eq52-rigid"``
    The same equation closed by a rigid, fixed TDB (``eps_rb = c_rb``; 4-6 %
    lower forces for Table 1); stability from the constrained motion of one
    coordinate, ``phi``.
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
[('C1', 1955.1, 38.8, True), ('C2', 1120.5, 148.0, False)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from ..models.bearings.tdb import mount_force
from ..models.component import ComponentError

from .problem import AMBLaw, ContactProblem, TDBContact
from .rub_periodic import periodic_rub, stationary_model
from .rub_results import RubMode, RubModesResult, RubSolverOptions, Variant, wrap_phase

__all__ = ["eq52_residual", "eq52_radius", "RotatingModel", "constrained_model",
           "compliant_model", "stationary_model", "RubSolverOptions", "RubMode",
           "RubModesResult", "VARIANTS", "eq52_closed_form", "frictionless_closed_form",
           "refined_force_balance", "solve_rub_modes"]


def _cross(omega, p):
    """``Omega x p`` for a vector ``p`` in the plane: ``Omega (-p_y, p_x)``."""
    return omega * ca.vertcat(-p[1], p[0])


#: rub-mode formulations of :func:`solve_rub_modes`
VARIANTS: tuple[str, ...] = ("paper-eq52", "paper-eq52-rigid", "refined")
#: closure of eq 52's rub radius per eq-52 variant
_CLOSURE = {"paper-eq52": "mount", "paper-eq52-rigid": "rigid"}


def eq52_radius(problem: ContactProblem, f_c, *, closure: Literal["mount", "rigid"] = "mount"):
    """Rub radius ``eps_rb`` closing eq 52 (m); ``f_c`` a float or CasADi expression.

    ``"mount"``: the passive TDB deflects on its mount, ``eps_rb = c_rb + f_c / k_b``
    (eq 51, the TDB orbit ``eps_rb - c_rb`` of eq 53); ``"rigid"``: ``eps_rb = c_rb``.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> p = table1_problem()
    >>> round(eq52_radius(p, 1000.0) - p.c_rb, 9) == round(1000.0 / p.k_b, 9)
    True
    """
    if closure == "mount":
        return problem.c_rb + f_c / problem.k_b
    if closure == "rigid":
        return problem.c_rb
    raise ComponentError(f"eq52_radius: closure: expected 'mount' or 'rigid', found {closure!r}")


def eq52_residual(problem: ContactProblem, f_c, phi, *, radius=None,
                  closure: Literal["mount", "rigid"] = "mount"):
    """Paper eq 52 divided by ``e Omega^2``: real and imaginary parts (dimensionless).

    ``(omega_n^2 - Omega^2 + 2 i xi omega_n Omega) eps e^{-i phi} - e Omega^2
    + (f_c / m)(1 + i mu) e^{-i phi} = 0`` with ``eps`` from :func:`eq52_radius`
    (``closure``) unless ``radius`` is given. ``f_c`` and ``phi`` may be CasADi
    expressions or floats.
    """
    p = problem
    eps = eq52_radius(p, f_c, closure=closure) if radius is None else radius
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
    F_r = ca.vertcat(*p.unbalance(0.0)) + p.amb_force(p_r, vels[0])
    A = ca.SX.zeros(2 * len(bodies), n_q + 1)
    rhs = ca.SX.zeros(2 * len(bodies), 1)
    A[0:2, 0:n_q] = p.m_r * rows_a[0]
    A[0:2, n_q] = N
    rhs[0:2] = F_r - p.m_r * rows_b[0]
    if ring:
        F_b = mount_force(p.k_b, p.c_b, p_b, vels[1])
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
    F_r = ca.vertcat(*p.unbalance(0.0)) + p.amb_force(p_r, v_r) + F_c
    F_b = mount_force(p.k_b, p.c_b, p_b, v_b) - F_c
    acc = []
    for F, m, pos, vel in ((F_r, p.m_r, p_r, qd[0:2]), (F_b, p.m_b, p_b, qd[2:4])):
        acc.append(F / m - 2.0 * _cross(W, vel) + W * W * pos)
    X = ca.vertcat(q, qd)
    ode = ca.Function("rub_compliant_ode", [X], [ca.vertcat(qd, *acc)])
    out = ca.Function("rub_compliant_out", [X], [ca.vertcat(cf.f_normal, p_r, p_b,
                                                            cf.penetration)])
    return RotatingModel(ode, out, 4, ("u_r", "v_r", "u_b", "v_b"))


# =============================================================================
# Closed form of eq 52 (independent of the CasADi solver)
# =============================================================================
def eq52_closed_form(problem: ContactProblem, *, radius: float | None = None,
                     closure: Literal["mount", "rigid"] = "mount"
                     ) -> list[tuple[float, float]]:
    """All ``(f_c, phi)`` of eq 52 with ``f_c >= 0`` by eliminating the phase (numpy).

    With ``eps = c_rb + s g m / k_b`` (``s = 1`` for the mount closure of
    :func:`eq52_radius`, 0 for a rigid TDB or a given ``radius``) and ``g = f_c / m``
    the modulus of eq 52 is ``|A + g B| = e Omega^2``, ``A = D eps_0``,
    ``B = s D m / k_b + 1 + i mu``, ``D = omega_n^2 - Omega^2 + 2 i xi omega_n Omega``:
    a quadratic in ``g``; then ``phi = arg(A + g B)``.

    Returns
    -------
    list of (f_c in N, phi in rad within [0, 2 pi)), in order of increasing phi.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> [(round(f, 1), round(math.degrees(ph), 2)) for f, ph in eq52_closed_form(table1_problem())]
    [(1955.1, 38.8), (1120.5, 148.0)]
    >>> [(round(f, 1), round(math.degrees(ph), 2))
    ...  for f, ph in eq52_closed_form(table1_problem(), closure="rigid")]
    [(1871.7, 36.3), (1059.0, 149.43)]
    """
    p = problem
    D = p.dynamic_stiffness
    mount = radius is None and closure == "mount"
    if radius is None and closure not in ("mount", "rigid"):
        eq52_radius(p, 0.0, closure=closure)  # raises the error
    A = D * (p.c_rb if radius is None else float(radius))
    B = (D * p.m_r / p.k_b if mount else 0.0) + (1.0 + 1j * p.mu)
    u = p.e * p.speed**2
    roots = np.roots([abs(B)**2, 2.0 * (A * B.conjugate()).real, abs(A)**2 - u * u])
    out = []
    for g in roots:
        if abs(g.imag) > 1e-9 * max(1.0, abs(g.real)) or g.real < 0.0:
            continue
        g = float(g.real)
        phi = float(np.angle(A + g * B)) % (2.0 * math.pi)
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
    Za = -p.amb_force(1.0, 1j * p.speed) - p.m_r * p.speed**2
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


def _solve_paper(p: ContactProblem, opt: RubSolverOptions, variant: str) -> list[RubMode]:
    closure = _CLOSURE[variant]
    z = ca.SX.sym("z", 2)  # (f_c / (m e Omega^2), phi)
    fun = ca.Function("eq52", [z], [eq52_residual(p, z[0] * p.unbalance_force, z[1],
                                                  closure=closure)])
    starts = [(a, ph) for ph in np.linspace(0, 2 * np.pi, opt.phase_starts, endpoint=False)
              for a in np.geomspace(0.25, 8.0, opt.force_starts)]
    roots = [(np.array([z_[0], wrap_phase(z_[1])]), r) for z_, r in
             _newton(fun, starts, tol=opt.tol, max_iter=opt.max_iter, accept=opt.accept)
             if z_[0] > 0.0]
    roots = _unique(roots, key=lambda it: (it[0][0], it[0][1]), tol=1e-7)
    model = constrained_model(p, ring=closure == "mount")
    modes = []
    for z_, r in roots:
        f_c = float(z_[0] * p.unbalance_force)
        q = np.array([z_[1]]) if closure == "rigid" else _mount_equilibrium(p, model, f_c, z_[1])
        lam, mult = _stability(model, q, p.period)
        lam_out = float(np.asarray(model.outputs(ca.DM(np.concatenate([q, 0 * q]))))[0, 0])
        trapped = bool(np.all(lam.real < 0.0) and f_c > 0.0 and lam_out > 0.0)
        eps = float(eq52_radius(p, f_c, closure=closure))
        w = eps * np.exp(-1j * z_[1])
        ring = None if closure == "rigid" else np.array([[q[0], q[1]]])
        modes.append(RubMode("", variant, f_c, math.degrees(z_[1]), eps, trapped, lam,
                             mult, np.array([[w.real, w.imag]]), ring, 0.0, 0.0, r))
    return modes


def _mount_equilibrium(p: ContactProblem, model: RotatingModel, f_c: float, phi: float):
    """Equilibrium ``(u_b, v_b, phi)`` of the constrained ring model nearest to an eq-52 root."""
    n = np.exp(-1j * phi)
    wb = f_c * (1.0 + 1j * p.mu) * n / p.k_b
    res = model.equilibrium_residual()
    q = ca.SX.sym("q", 3)
    scale = p.unbalance_force / p.m_r
    fun = ca.Function("eq52_ring", [q], [res(q) / ca.DM([scale, scale, scale / p.c_rb])])
    found = _newton(fun, [np.array([wb.real, wb.imag, phi])], tol=1e-12, max_iter=60,
                    accept=1e-7)
    if not found:
        raise ComponentError(f"solve_rub_modes (paper-eq52): the constrained ring model has no "
                             f"equilibrium near the eq-52 rub f_c = {f_c:.1f} N, "
                             f"phi = {math.degrees(phi):.2f} deg")
    return found[0][0]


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
        phi = wrap_phase(-np.angle(wr))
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
    if variant not in VARIANTS:
        raise ComponentError(f"solve_rub_modes: variant: expected one of {list(VARIANTS)}, "
                             f"found {variant!r}")
    if variant in _CLOSURE:
        if contact is not None or amb is not None or gravity:
            raise ComponentError(f"solve_rub_modes: variant {variant!r} is eq 52 as written; "
                                 f"contact, amb and gravity need variant='refined'")
        modes = _named(_solve_paper(p, options, variant))
        tdb = "TDB on its mount (eps_rb = c_rb + f_c/k_b)" if _CLOSURE[variant] == "mount" \
            else "rigid TDB (eps_rb = c_rb)"
        return RubModesResult(p, variant, modes, f"eq 52: linear isotropic AMB, {tdb}")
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
            modes.append(periodic_rub(p, contact, law, m, gravity=gravity,
                                       amb_integral=amb_integral, opt=options))
        except ComponentError:
            continue  # the branch does not continue to the new law (reported by its absence)
    desc += f", {law.name} AMB" + (", gravity" if gravity else "") + \
        (", integral action" if amb_integral else "")
    return RubModesResult(p, variant, _named(modes), desc)
