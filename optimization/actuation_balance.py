"""Shifted rub balance and its assessment (eq 49-52 generalized to the moving TDB).

The rub balance at a contact angle (:func:`rub_balance_function`), the
tangential force deficit ``tau(theta)`` (:func:`tangential_deficit`), orbit A
(:func:`contact_free_orbit`), the effective unbalance (:func:`effective_unbalance`),
the bounce-orbit threshold (:func:`bounce_threshold`) and the classification of
a given actuation (:func:`assess_actuation`). The formulation is described in
:mod:`~rotorcosim.optimization.actuation`.

Example
-------
>>> from rotorcosim.optimization.actuation import actuation_problem
>>> assess_actuation(actuation_problem(variant="paper-eq52"), Actuation()).recovers
False
"""

from __future__ import annotations

import cmath
import functools
import math
from dataclasses import dataclass, field
from typing import Literal, Mapping

import casadi as ca
import numpy as np

from ..models.component import ComponentError

from .actuation_command import Actuation
from .actuation_plant import (ActuationLimits, AMBModel, PoleModel, SynchronousAMB, TDBDrive, _c,
                              _cmul, _cx, _wrap, synchronous_amb, tdb_drive)
from .problem import ContactProblem, TDBContact, table1_contact, table1_problem

__all__ = ["Variant", "ActuationProblem", "actuation_problem", "rub_balance_function", "effective_unbalance", "contact_free_orbit",
           "passive_rub_force", "tangential_deficit", "RubEquilibrium", "ActuationAssessment",
           "assess_actuation", "bounce_threshold"]


# =============================================================================
# the problem
# =============================================================================
Variant = Literal["paper-eq52", "refined"]


@dataclass(frozen=True)
class ActuationProblem:
    """Rotor/AMB/TDB data, models and limits of the actuation problem.

    Attributes
    ----------
    problem:
        System data (:class:`~.problem.ContactProblem`).
    variant:
        ``"paper-eq52"`` (prescribed rigid TDB, paper friction) or ``"refined"``
        (ring on its mount, drive dynamics, Hertzian contact).
    amb:
        :class:`SynchronousAMB`.
    drive:
        :class:`TDBDrive`.
    contact:
        Hertzian contact data (refined), or ``None`` for a rigid contact.
    limits:
        :class:`ActuationLimits`.
    unbalance_phase:
        ``beta`` of the rotor (rad): the unbalance is ``m e Omega^2 exp(i (Omega t + beta))``.
    """

    problem: ContactProblem
    variant: Variant
    amb: SynchronousAMB
    drive: TDBDrive
    contact: TDBContact | None
    limits: ActuationLimits = field(default_factory=ActuationLimits)
    unbalance_phase: float = 0.0

    def __post_init__(self):
        p = self.problem
        za = self.amb.dynamic_stiffness - p.m_r * p.speed**2
        if not za.real < 0.0:
            raise ComponentError(
                f"ActuationProblem: the formulation needs the rotor above the AMB critical speed "
                f"(Re Z_amb < m Omega^2: rotor pressed into the TDB at every contact angle); "
                f"found Re Z_amb = {self.amb.dynamic_stiffness.real:.4g} N/m >= m Omega^2 = "
                f"{p.m_r * p.speed**2:.4g} N/m")
        if self.variant == "paper-eq52" and (self.contact is not None or not self.drive.prescribed):
            raise ComponentError("ActuationProblem: variant 'paper-eq52' needs a rigid contact "
                                 "(contact=None) and a prescribed TDB (tdb_drive(prescribed=True))")

    @property
    def unbalance(self) -> complex:
        """``m e Omega^2 exp(i beta)`` (N, rotating frame)."""
        p = self.problem
        fx, fy = p.unbalance(self.unbalance_phase)  # the rotating-frame unbalance at t = 0
        return complex(float(fx), float(fy))

    @property
    def weight(self) -> float:
        return self.problem.m_r * self.limits.gravity

    @functools.cached_property
    def max_whirl_amplitude(self) -> float:
        """``min(stroke, c_ra - c_rb - margin, force-limited amplitude)`` (m)."""
        p, lim = self.problem, self.limits
        eps = min(lim.stroke, p.c_ra - p.c_rb - lim.amb_clearance_margin)
        if not self.drive.prescribed:
            f_rub = passive_rub_force(self)
            inertia = self.drive.base_mass * p.speed**2 * abs(self.drive.coupling_gain)
            if inertia > 0:
                eps = min(eps, (lim.actuator_force - f_rub) / inertia)
        if not eps > 0:
            raise ComponentError(f"ActuationProblem: no whirl amplitude is within the limits "
                                 f"(stroke {lim.stroke} m, c_ra - c_rb - margin = "
                                 f"{p.c_ra - p.c_rb - lim.amb_clearance_margin} m)")
        return eps

    @property
    def max_counter_force(self) -> float:
        """Rated AMB force less the weight (N); the feedback reserve is a constraint."""
        f = self.limits.amb_force - self.weight
        if not f > 0:
            raise ComponentError(f"ActuationProblem: the AMB rating {self.limits.amb_force} N does "
                                 f"not carry the weight {self.weight:.1f} N")
        return f


def actuation_problem(problem: ContactProblem | None = None, *, variant: Variant = "refined",
                      amb_model: AMBModel = "describing-function",
                      pole_model: PoleModel = "independent",
                      amb_parameters: Mapping[str, float] | None = None,
                      amb_values: Mapping[str, float] | None = None,
                      controller=None,
                      tdb_parameters: Mapping[str, float] | None = None,
                      contact: TDBContact | Literal["rigid"] | None = None,
                      limits: ActuationLimits | None = None,
                      unbalance_phase: float = 0.0) -> ActuationProblem:
    """Assemble an :class:`ActuationProblem` (defaults: Table 1, the Fig. 9 AMB).

    ``variant="paper-eq52"`` implies the ideal AMB, a prescribed TDB and a rigid contact.
    ``amb_values`` and ``controller``: see :func:`~.actuation_plant.synchronous_amb`.

    Example
    -------
    >>> ap = actuation_problem(variant="paper-eq52")
    >>> ap.amb.model, ap.drive.prescribed, ap.contact is None
    ('ideal', True, True)
    """
    p = problem if problem is not None else table1_problem()
    lim = limits if limits is not None else ActuationLimits()
    if variant == "paper-eq52":
        return ActuationProblem(p, variant, synchronous_amb(p, model="ideal"),
                                tdb_drive(p, prescribed=True), None, lim, unbalance_phase)
    if variant != "refined":
        raise ComponentError(f"actuation_problem: variant: expected 'paper-eq52' or 'refined', "
                             f"found {variant!r}")
    if contact is None:
        contact = table1_contact()
    elif contact != "rigid" and not isinstance(contact, TDBContact):
        raise ComponentError(f"actuation_problem: contact: expected a TDBContact, 'rigid' or "
                             f"None, found {contact!r}")
    amb = synchronous_amb(p, model=amb_model, pole_model=pole_model, parameters=amb_parameters,
                          values=amb_values, controller=controller)
    return ActuationProblem(p, variant, amb, tdb_drive(p, parameters=tdb_parameters),
                            None if contact == "rigid" else contact, lim, unbalance_phase)


# =============================================================================
# force balance
# =============================================================================
_FORCE_SCALE = "unbalance force"


def rub_balance_function(ap: ActuationProblem) -> ca.Function:
    """``(theta, s, act[4]) -> (N, tau, f_n, w_r[2], w_b[2])``: the rub balance at angle ``theta``.

    ``act = (x_c, y_c, F_x, F_y)`` (m, N; :meth:`Actuation.vector`). ``s`` is the
    penetration in units of ``c_rb`` (refined) or the normal force in units of
    the unbalance force (rigid contact); ``N`` and ``tau`` are the normal and
    tangential components of ``m a - sum F`` divided by the unbalance force.

    Example
    -------
    At ``theta = 0`` with ``f = 3 U`` and no actuation, eq 52 gives
    ``tau = (c_rb c Omega + 3 mu U) / U`` and ``N = (c_rb (k - m Omega^2) + 3 U - U) / U``:

    >>> from rotorcosim.optimization.actuation import actuation_problem
    >>> f = rub_balance_function(actuation_problem(variant="paper-eq52"))
    >>> [round(float(v), 4) for v in f(0.0, 3.0, [0, 0, 0, 0])[:2]]
    [-1.0333, 0.55]
    """
    p = ap.problem
    W = p.speed
    U = ap.unbalance
    u0 = p.unbalance_force
    th = ca.SX.sym("theta")
    s = ca.SX.sym("s")
    act = ca.SX.sym("act", 4)
    n = ca.vertcat(ca.cos(th), ca.sin(th))
    base = _cmul(ap.drive.ring_gain, act[0:2])
    if ap.contact is None:
        f = s * u0
        d = p.c_rb * n
        Fc = -f * (n + p.mu * ca.vertcat(-n[1], n[0]))
        if ap.variant == "refined":  # rigid contact with the TDB component's friction
            from .rub_modes import _friction_scale_for_rigid

            slip = W * p.c_rb + W * p.R_r
            Fc = -f * (n + p.mu * math.tanh(slip / _friction_scale_for_rigid(p))
                       * ca.vertcat(-n[1], n[0]))
        f_n = f
    else:
        c = ap.contact
        d = (p.c_rb + s * p.c_rb) * n
        dv = W * ca.vertcat(-d[1], d[0])  # stationary relative velocity i Omega d
        cf = c.force(p, d, dv)
        Fc = ca.vertcat(cf.fx, cf.fy)
        f_n = cf.f_normal
    w_b = base - _cmul(ap.drive.ring_compliance, Fc)
    w_r = w_b + d
    F_amb = ap.amb.force(w_r, act[2:4])
    R = -p.m_r * W * W * w_r - _c(U) - F_amb - Fc
    N = (n[0] * R[0] + n[1] * R[1]) / u0
    tau = (n[0] * R[1] - n[1] * R[0]) / u0
    return ca.Function("rub_balance", [th, s, act], [N, tau, f_n, w_r, w_b],
                       ["theta", "s", "act"], ["N", "tau", "f_n", "w_r", "w_b"])


def _orbit_function(ap: ActuationProblem) -> ca.Function:
    """``(w[2], act[4]) -> residual[2]`` of the contact-free orbit, / unbalance force."""
    p = ap.problem
    w = ca.SX.sym("w", 2)
    act = ca.SX.sym("act", 4)
    R = -p.m_r * p.speed**2 * w - _c(ap.unbalance) - ap.amb.force(w, act[2:4])
    return ca.Function("orbit_A", [w, act], [R / p.unbalance_force])


def effective_unbalance(ap: ActuationProblem, actuation: Actuation) -> complex:
    """``U_eff = U + g F - Z_a T H_c eps exp(i phi_w)`` with the AMB linearized (N).

    Exact for the ideal and linear AMB: the actuated problem is then the passive
    one with this unbalance, shifted by the ring offset.

    Example
    -------
    >>> from rotorcosim.optimization.actuation import actuation_problem
    >>> ap = actuation_problem(variant="paper-eq52")
    >>> round(abs(effective_unbalance(ap, Actuation())), 1)
    487.5
    """
    p = ap.problem
    za = ap.amb.dynamic_stiffness - p.m_r * p.speed**2
    return (ap.unbalance + ap.amb.counter_force_gain * actuation.counter
            - za * ap.drive.ring_gain * actuation.command)


def contact_free_orbit(ap: ActuationProblem, actuation: Actuation = Actuation()) -> complex:
    """Orbit A (eq 49-50) under ``actuation``, rotating frame (m).

    Example
    -------
    >>> from rotorcosim.optimization.actuation import actuation_problem
    >>> ap = actuation_problem(variant="paper-eq52")
    >>> w = contact_free_orbit(ap)
    >>> round(abs(w) * 1e6, 2), round(math.degrees(cmath.phase(w)), 2)
    (163.42, -172.49)
    """
    p = ap.problem
    za = ap.amb.dynamic_stiffness - p.m_r * p.speed**2
    w0 = (ap.unbalance + ap.amb.counter_force_gain * actuation.counter) / za
    if ap.amb.describing_function is None:
        return w0
    fun = _orbit_function(ap)
    w = ca.SX.sym("w", 2)
    scaled = ca.Function("orbit_scaled", [w], [fun(w * p.c_rb, ca.DM(actuation.vector()))])
    rf = ca.rootfinder("orbit_newton", "newton", scaled, {"abstol": 1e-13, "max_iter": 50,
                                                          "error_on_fail": False})
    sol = np.asarray(rf(ca.DM([w0.real, w0.imag]) / p.c_rb)).reshape(-1)
    if not np.max(np.abs(np.asarray(scaled(sol)))) < 1e-9:
        raise ComponentError(f"contact_free_orbit: no converged orbit A for {actuation}")
    return complex(sol[0], sol[1]) * p.c_rb


def passive_rub_force(ap: ActuationProblem) -> float:
    """Normal force of the passive trapped rub of ``ap`` (N), largest if several."""
    eqs = _rub_equilibria(ap, Actuation(), angles=180)[0]
    trapped = [e.contact_force_N for e in eqs if e.trapped]
    return max(trapped) if trapped else 0.0


# =============================================================================
# assessment of a given actuation
# =============================================================================
@dataclass(frozen=True)
class RubEquilibrium:
    """A synchronous rub of the actuated problem.

    Attributes
    ----------
    contact_angle_rad:
        ``theta`` of the contact normal (ring towards rotor) in the rotating frame.
    phase_lag_deg:
        Lag of the rotor centre behind the unbalance, degrees in [0, 360).
    contact_force_N:
        Normal contact force.
    rotor_uv, ring_uv:
        Rotor and ring centres in the rotating frame (m).
    stiffness:
        ``d tau / d theta`` along the rub family (scaled); > 0 is a trapped rub.
    trapped:
        Sustainable: the rotor displaced along the clearance circle is pushed back.
    """

    contact_angle_rad: float
    phase_lag_deg: float
    contact_force_N: float
    rotor_uv: complex
    ring_uv: complex
    stiffness: float
    trapped: bool


@dataclass(frozen=True)
class ActuationAssessment:
    """What the steady-state formulation predicts for one actuation.

    Attributes
    ----------
    actuation:
        The actuation assessed.
    equilibria:
        Every synchronous rub (:class:`RubEquilibrium`).
    min_tangential_deficit:
        ``min over theta of tau`` (fraction of the unbalance force): > 0 means
        no synchronous rub exists.
    min_contact_force_N:
        Least normal force over the contact angles (> 0: the rotor is pressed
        into the TDB at every angle, as the formulation assumes).
    orbit_A:
        Contact-free orbit under the actuation (m, rotating frame).
    orbit_A_gap_m:
        ``c_rb - |w_A - w_b|``: > 0 is contact-free.
    effective_unbalance_N:
        ``|U_eff|`` (linearized AMB).
    trapped_bounce:
        Names of trapped bounce orbits of the impulsive model at ``|U_eff|``
        (``None`` if not checked).
    within_limits:
        Stroke/AMB-gap, actuator force and AMB current budget respected.
    amb_current_budget_N:
        ``m g + k_i |i_fb(w_A)| + F`` (N), to compare with the AMB rating.
    """

    actuation: Actuation
    equilibria: tuple[RubEquilibrium, ...]
    min_tangential_deficit: float
    min_contact_force_N: float
    orbit_A: complex
    orbit_A_gap_m: float
    effective_unbalance_N: float
    trapped_bounce: tuple[str, ...] | None
    within_limits: bool
    amb_current_budget_N: float

    @property
    def trapped_rubs(self) -> tuple[RubEquilibrium, ...]:
        return tuple(e for e in self.equilibria if e.trapped)

    @property
    def recovers(self) -> bool:
        """No trapped rub, no trapped bounce orbit, orbit A contact-free."""
        return (not self.trapped_rubs and not (self.trapped_bounce or ())
                and self.orbit_A_gap_m > 0.0)


def _penetration_solver(ap: ActuationProblem):
    bal = rub_balance_function(ap)
    s, par = ca.SX.sym("s"), ca.SX.sym("par", 5)
    g = ca.Function("normal", [s, par], [bal(par[0], s, par[1:5])[0]])
    return bal, ca.rootfinder("penetration", "newton", g, {"abstol": 1e-12, "max_iter": 60,
                                                          "error_on_fail": False})


def _s_start(ap: ActuationProblem) -> float:
    p = ap.problem
    f0 = 3.0 * p.unbalance_force
    if ap.contact is None:
        return 3.0
    return ap.contact.static_penetration(f0) / p.c_rb


# the latest scan: (problem, (actuation, angles), result). The optimizer's last exchange
# check and the assessment of its optimum scan the same actuation one after the other.
_LAST_SCAN: list = []


def _scan(ap: ActuationProblem, act: np.ndarray, angles: int):
    """``bal, theta, s, tau, f_n`` on a grid of contact angles (continuation in theta)."""
    key = (tuple(float(a) for a in act), int(angles))
    if _LAST_SCAN and _LAST_SCAN[0][0] is ap and _LAST_SCAN[0][1] == key:
        bal, *arrays = _LAST_SCAN[0][2]
        return (bal, *(a.copy() for a in arrays))
    out = _scan_grid(ap, act, angles)
    _LAST_SCAN[:] = [(ap, key, out)]
    bal, *arrays = out
    return (bal, *(a.copy() for a in arrays))


def _scan_grid(ap: ActuationProblem, act: np.ndarray, angles: int):
    bal, solve = _penetration_solver(ap)
    th = np.linspace(0.0, 2.0 * math.pi, angles, endpoint=False)
    s_val = np.full(angles, np.nan)
    tau = np.full(angles, np.nan)
    fn = np.full(angles, np.nan)
    guess = _s_start(ap)
    for j, t in enumerate(th):
        par = ca.DM(np.concatenate([[t], act]))
        sj = float(solve(guess, par))
        r = bal(t, sj, act)
        if not (math.isfinite(sj) and abs(float(r[0])) < 1e-8):
            sj = float(solve(_s_start(ap), par))
            r = bal(t, sj, act)
            if not (math.isfinite(sj) and abs(float(r[0])) < 1e-8):
                continue
        s_val[j], tau[j], fn[j] = sj, float(r[1]), float(r[2])
        guess = sj
    return bal, th, s_val, tau, fn


def tangential_deficit(ap: ActuationProblem, actuation: Actuation = Actuation(), *,
                       angles: int = 360) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(theta, tau, f_n)`` on ``angles`` contact angles: the rub's tangential force deficit.

    ``tau`` in unbalance forces (NaN where the normal balance has no root), ``f_n``
    the normal force the normal balance needs at that angle (N). The rubs are the
    roots of ``tau``; ``tau > 0`` everywhere means no synchronous rub exists.

    Example
    -------
    >>> from rotorcosim.optimization.actuation import actuation_problem
    >>> ap = actuation_problem(variant="paper-eq52")
    >>> th, tau, fn = tangential_deficit(ap, angles=8)
    >>> bool(tau.min() < 0 < tau.max())
    True
    """
    if int(angles) != angles or angles < 3:
        raise ComponentError(f"tangential_deficit: angles: expected an integer >= 3, "
                             f"found {angles!r}")
    _b, th, _s, tau, fn = _scan(ap, actuation.vector(), int(angles))
    return th, tau, fn


def _rub_equilibria(ap: ActuationProblem, actuation: Actuation, *, angles: int):
    act = actuation.vector()
    bal, th, s_val, tau, fn = _scan(ap, act, angles)
    z = ca.SX.sym("z", 2)
    eq = ca.Function("rub_eq", [z], [ca.vertcat(*bal(z[0], z[1], act)[:2])])
    rf = ca.rootfinder("rub_root", "newton", eq, {"abstol": 1e-12, "max_iter": 60,
                                                  "error_on_fail": False})
    jac = ca.Function("rub_eq_jac", [z], [ca.jacobian(eq(z), z)])
    out = []
    ok = np.isfinite(tau)
    for j in range(angles):
        k = (j + 1) % angles
        if not (ok[j] and ok[k]) or np.sign(tau[j]) == np.sign(tau[k]):
            continue
        t0 = th[j] + (th[k] - th[j]) % (2 * math.pi) * tau[j] / (tau[j] - tau[k])
        zs = np.asarray(rf(ca.DM([t0, 0.5 * (s_val[j] + s_val[k])]))).reshape(-1)
        if not np.all(np.isfinite(zs)) or np.max(np.abs(np.asarray(eq(zs)))) > 1e-9:
            continue
        J = np.asarray(jac(zs))
        # d tau / d theta along N = 0: tau_theta - tau_s N_theta / N_s
        stiff = J[1, 0] - J[1, 1] * J[0, 0] / J[0, 1]
        r = bal(zs[0], zs[1], act)
        f_n = float(r[2])
        if f_n <= 0.0:
            continue
        w_r, w_b = _cx(r[3]), _cx(r[4])
        theta = _wrap(zs[0])
        if any(abs((theta - e.contact_angle_rad + math.pi) % (2 * math.pi) - math.pi) < 1e-7
               for e in out):
            continue
        lag = _wrap(ap.unbalance_phase - cmath.phase(w_r))
        out.append(RubEquilibrium(theta, math.degrees(lag), f_n, w_r, w_b, float(stiff),
                                  bool(stiff > 0.0)))
    out.sort(key=lambda e: e.phase_lag_deg)
    return tuple(out), th, tau, fn


def _budget(ap: ActuationProblem, actuation: Actuation, w_A: complex) -> float:
    return (ap.weight + ap.amb.current_gain * abs(ap.amb.feedback_current * w_A)
            + actuation.counter_force)


def assess_actuation(ap: ActuationProblem, actuation: Actuation, *, angles: int = 360,
                     bounce: bool = True) -> ActuationAssessment:
    """Classify ``actuation``: surviving rubs, orbit A, bounce orbits, limits.

    Parameters
    ----------
    ap:
        The problem.
    actuation:
        The actuation to assess.
    angles:
        Contact angles of the scan for rubs.
    bounce:
        Also look for trapped bounce orbits of the impulsive model (section 3.2)
        at the effective unbalance (:func:`~.bounce_modes.find_bounce_orbits`).

    Example
    -------
    >>> from rotorcosim.optimization.actuation import actuation_problem
    >>> ap = actuation_problem(variant="paper-eq52")
    >>> a = assess_actuation(ap, Actuation())
    >>> [(round(e.contact_force_N, 1), round(e.phase_lag_deg, 2), e.trapped) for e in a.equilibria]
    [(1871.7, 36.3, True), (1059.0, 149.43, False)]
    """
    if not isinstance(actuation, Actuation):
        raise ComponentError(f"assess_actuation: actuation: expected an Actuation, "
                             f"found {actuation!r}")
    p = ap.problem
    eqs, _th, tau, fn = _rub_equilibria(ap, actuation, angles=int(angles))
    w_A = contact_free_orbit(ap, actuation)
    w_bA = ap.drive.ring_gain * actuation.command
    u_eff = effective_unbalance(ap, actuation)
    trapped_b = None
    if bounce:
        trapped_b = _trapped_bounce(ap, abs(u_eff))
    budget = _budget(ap, actuation, w_A)
    within = (actuation.whirl_amplitude <= ap.max_whirl_amplitude * (1 + 1e-9)
              and budget <= ap.limits.amb_force * (1 + 1e-9))
    return ActuationAssessment(actuation, eqs, float(np.nanmin(tau)) if np.any(np.isfinite(tau))
                               else math.nan, float(np.nanmin(fn)) if np.any(np.isfinite(fn))
                               else math.nan, w_A, p.c_rb - abs(w_A - w_bA), abs(u_eff),
                               trapped_b, bool(within), budget)


@functools.lru_cache(maxsize=64)
def _bounce_names(problem: ContactProblem, e_eff: float) -> tuple[str, ...]:
    from .bounce_modes import find_bounce_orbits

    if e_eff <= 0:
        return ()
    res = find_bounce_orbits(problem.with_(e=e_eff))
    return tuple(o.name for o in res.trapped)


def _trapped_bounce(ap: ActuationProblem, u_eff: float) -> tuple[str, ...]:
    p = ap.problem
    e_eff = float(f"{u_eff / (p.m_r * p.speed**2):.12g}")
    return _bounce_names(p, e_eff)


def _has_trapped_bounce(args: tuple[ContactProblem, float]) -> bool:
    """Whether the impulsive model at effective eccentricity ``e`` traps a bounce orbit."""
    problem, e = args
    return bool(_bounce_names(problem, e))


def bounce_threshold(problem: ContactProblem, *, points: int = 8, bisections: int = 8,
                     grid_map=map) -> float:
    """Least effective unbalance (N) at which the impulsive model has a trapped bounce orbit.

    ``inf`` if none up to the problem's own unbalance force. The impulsive model
    (:mod:`.bounce_modes`) with a TDB moving on a synchronous circle is the
    fixed-TDB model with the effective unbalance, so this one number decides.
    The ``points`` of the first grid are independent: ``grid_map(fn, args)``
    (the builtin ``map`` by default, or a map over Dask workers) evaluates them
    and returns the answers in order; the bisection that follows runs here.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> bounce_threshold(table1_problem(), points=3)
    inf
    >>> 0 < bounce_threshold(table1_problem(mu=0.2), points=3, bisections=1) < 487.5
    True
    """
    u0 = problem.unbalance_force
    k = problem.m_r * problem.speed**2
    grid = np.linspace(u0 / points, u0, points)
    hit = [bool(h) for h in grid_map(_has_trapped_bounce,
                                     [(problem, float(f"{u / k:.12g}")) for u in grid])]
    if not any(hit):
        return math.inf
    j = hit.index(True)
    lo, hi = (grid[j - 1] if j > 0 else 0.0), grid[j]
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        if _bounce_names(problem, float(f"{mid / k:.12g}")):
            hi = mid
        else:
            lo = mid
    return float(hi)
