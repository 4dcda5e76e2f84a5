"""Least-effort actuation that destabilizes the trapped rub (paper sections 3.6-3.8, eq 48-53).

Two actuators can act on a rotor trapped in a synchronous rub (section 3.2, C1 of
Fig. 7): the active TDB executing the open-loop forward synchronous whirl of
eq 53, ``x_c + i y_c = eps exp(i (Omega t + phi_w))`` (``tdb.whirl_amplitude``,
``tdb.whirl_phase``), and the AMB adding the synchronous counter-force of
section 3.6 point 2.2, ``F exp(i (Omega t + psi))``
(``amb.controller.counter_force_amplitude`` / ``_phase``).

Physics: in the frame rotating with the unbalance (``w = z exp(-i Omega t)``, the
unbalance ``m e Omega^2 exp(i beta)`` a constant vector) both actuations are
constant vectors, so a synchronous rub is still an *equilibrium*: the rotor rides
on the clearance circle centred at the TDB ring offset. With contact normal
``n = exp(i theta)`` (ring towards rotor) and penetration ``delta`` the balance is::

    R(theta, delta) = -m Omega^2 w_r - U - F_amb(w_r, F) - F_c = 0
    w_r = w_b + (c_rb + delta) n,   w_b = T H_c eps e^{i phi_w} - H_b F_c

``F_c`` the contact force on the rotor
(:func:`~rotorcosim.models.bearings.contact.rotor_tdb_contact`, Hertz + tanh
friction; its hysteresis term vanishes in a steady rub), ``H_c`` the hydraulic
coupling (:func:`~rotorcosim.models.bearings.hydraulic.coupling_frequency_response`),
``T = (k_b + i c_b Omega)/(k_b - m_b Omega^2 + i c_b Omega)`` the mount's
transmission of base motion to the ring and ``H_b`` the ring's compliance at
``Omega``. Variant ``"paper-eq52"`` is eq 52 with the TDB prescribed (``w_b`` the
command, rigid contact, ``F_c = -f (1 + i mu) n``), which makes eq 53 literal.

The AMB (:class:`SynchronousAMB`): ``"ideal"`` is the paper's PD,
``F = -(k + i c Omega) w``; ``"linear"`` is the builtin 8-pole AMB with its
sampled PID, sensor and amplifier lags, linearized at the centre; and
``"describing-function"`` keeps the 8-pole magnetic circuit of
:mod:`~rotorcosim.models.bearings.amb_magnetics` nonlinear: for a circular
orbit ``w`` the first harmonic of the force is computed by harmonic balance over
one revolution (``samples`` points; the 4 Omega and higher harmonics and the
sampling aliases are dropped) with the controller's current-vector limit. At
the rub radius (0.56 mm in a 0.8 mm gap) its damping part is 19 % above the
linearization (co-simulated Fig. 9 rub: 20 %), and its C1, 1854 N at 51.8 deg lag,
is the co-simulated rub's 1841 N mean at 52.9 deg to 0.7 %.

"Ceases to exist" as a smooth constraint. Project ``R`` on the normal and the
tangent: ``N(theta, delta) = Re(conj(n) R)`` fixes the penetration ``delta(theta)``
(the rotor is pressed into the TDB at every angle above the AMB critical speed,
``Re Z_amb < m Omega^2``, checked); ``tau(theta) = Im(conj(n) R(theta, delta(theta)))``
is the tangential force the rub lacks at that angle. Without unbalance
``tau = c_rb Im(Z_a (1 - i mu)) > 0`` (AMB damping plus friction); the passive
rubs C1, C2 are the two roots of ``tau`` (C1 where ``d tau / d theta > 0``: a
rotor displaced along the circle is pushed back). No synchronous rub exists iff
``tau(theta) > 0`` for every ``theta``, and for eq 52 this is exactly the
discriminant of the eq-52 quadratic generalized to the offset problem
being negative: with the effective unbalance ``U_eff = U + F - Z_a T H_c eps e^{i phi_w}``
(``Z_a = Z_amb - m Omega^2``), ``|U_eff|^2 (1 + mu^2) < c_rb^2 Im(Z_a (1 - i mu))^2``.
The NLP imposes ``tau(theta_j) >= margin`` (``margin`` a fraction of the
unbalance force) on ``n_angles`` contact angles with ``delta_j`` as variables
and ``N(theta_j, delta_j) = 0`` as equalities (semi-infinite constraint by
discretization), then checks ``tau`` on a fine grid (exchange method). Each
violating local minimum found there is tracked from the next pass on: its angle
``theta*`` becomes a variable, held at the minimum of ``tau`` along the normal
balance by a central difference, ``tau(theta* + h) = tau(theta* - h)`` with
``N = 0`` at both (their penetrations variables too), and ``tau(theta* - h) >=
margin`` (local reduction of the semi-infinite constraint, :class:`AngleSet`;
the difference, not the exact stationarity ``tau_theta N_delta - tau_delta
N_theta = 0``, keeps the NLP to the balance's second derivatives: its IPOPT
build 0.1 s instead of 0.6 s). The constraint then sits at the minimum wherever
the actuation moves it, instead of at a fixed angle that the next pass finds a
fraction of a degree off (fig9, TDB whirl: one exchange pass where fixed angles
took all four and still left the minimum 8e-6 of the margin short on a 0.01 deg
grid).

Further constraints: orbit A (eq 49-50) under the actuation stays contact-free,
``|w_A - T H_c eps e^{i phi_w}| <= c_rb - orbit_gap_margin`` (``w_A`` a variable
with its balance as an equality for the describing-function AMB); the stroke
and the rotor/AMB gap, ``eps <= min(stroke, c_ra - c_rb - amb_clearance_margin)``
(section 3.7: 0.1 mm and 0.2 mm); the actuator force, ``m_h Omega^2 |H_c| eps +
f_C1 <= 10 kN`` (base inertia plus the trapped-rub force transmitted through the
mount); the AMB current budget, ``m g + k_i |i_fb(w_A)| + F <= 2500 N`` (weight,
feedback current on orbit A, counter-force; a triangle bound on the rotating
current vector). Trapped bounce orbits (section 3.2) of the impulsive model
depend only on ``|U_eff|`` (the shift ``z -> z - z_b(t)`` maps the moving TDB to
a fixed one with unbalance ``U_eff``), so where they exist the NLP adds
``|U_eff| <= (1 - margin) U_bounce``, ``U_bounce`` the least ``|U_eff|`` with a
trapped bounce orbit. Objective: least normalized effort
``(eps/eps_max)^2 + (F/F_max)^2``. IPOPT (``casadi.nlpsol``) from several starts.

The same equations classify any given actuation (:func:`assess_actuation`,
:func:`predict_recovery`): every root of ``tau`` on a fine grid is refined by
Newton and is trapped if ``d tau / d theta > 0``; a prediction says "recovers"
when no trapped rub and no trapped bounce orbit survive and orbit A is
contact-free. Co-simulation decides (:mod:`.verify`). The non-synchronous whirl
of eq 48 is not an equilibrium in any rotating frame and is not optimized here;
a non-synchronous rub or backward whirl (eq 46-47) is not excluded by this
steady-state criterion either.

Example
-------
>>> from rotorcosim.optimization.actuation import Actuation, predict_recovery
>>> predict_recovery(1e-4, 3.6651914291880923), predict_recovery(1e-4, 0.5235987755982988)
(True, False)
"""

from __future__ import annotations

import math
import time
import uuid
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Iterable, Literal

import casadi as ca
import numpy as np

from ..models.component import ComponentError

# _c, _cmul, _cx, _s_start are also imported from here by .schedule
from .actuation_balance import (ActuationAssessment, ActuationProblem, RubEquilibrium, Variant,
                                _orbit_function, actuation_problem,
                                _penetration_solver, _s_start, _scan, assess_actuation,
                                bounce_threshold, contact_free_orbit, effective_unbalance,
                                passive_rub_force, rub_balance_function, tangential_deficit)
from .actuation_command import Actuation
# _cx is imported from here by .schedule
from .actuation_plant import (ActuationLimits, AMBModel, SynchronousAMB, TDBDrive, _c,  # noqa: F401
                              _cmul, _cx, _wrap, synchronous_amb, tdb_drive)

Actuators = Literal["tdb", "amb", "both"]
__all__ = ["Variant", "AMBModel", "Actuators", "SynchronousAMB", "TDBDrive", "ActuationLimits",
           "ActuationProblem", "Actuation", "synchronous_amb", "tdb_drive",
           "actuation_problem", "rub_balance_function",
           "effective_unbalance", "contact_free_orbit", "passive_rub_force",
           "tangential_deficit", "RubEquilibrium",
           "ActuationAssessment",
           "assess_actuation", "predict_recovery", "bounce_threshold", "ActuationOptions",
           "StartStatistics", "ActuationResult", "optimize_actuation", "StartTask",
           "solve_start", "StartsMap", "AngleSet"]

# =============================================================================
# prediction for a given actuation
# =============================================================================
def predict_recovery(amplitude: float, phase: float, *, counter_force: float = 0.0,
                     counter_phase: float = 0.0, problem: ActuationProblem | None = None,
                     angles: int = 180) -> bool:
    """Does the trapped mode cease under this actuation? (steady-state prediction)

    Parameters
    ----------
    amplitude, phase:
        ``tdb.whirl_amplitude`` (m) and ``tdb.whirl_phase`` (rad).
    counter_force, counter_phase:
        ``amb.controller.counter_force_amplitude`` (N) and ``_phase`` (rad).
    problem:
        Default: :func:`fig9_actuation_problem` (refined, describing-function AMB).
    angles:
        Contact angles of the rub scan.

    Example
    -------
    >>> predict_recovery(0.0, 0.0)
    False
    """
    if problem is None:
        from .roles import fig9_actuation_problem

        problem = fig9_actuation_problem()
    ap = problem
    return assess_actuation(ap, Actuation(amplitude, phase, counter_force, counter_phase),
                            angles=angles).recovers


# =============================================================================
# the NLP
# =============================================================================
@dataclass(frozen=True)
class ActuationOptions:
    """Numerics of :func:`optimize_actuation` (the formulation is the problem).

    Attributes
    ----------
    angles:
        Contact angles ``theta_j`` of the discretized ``tau >= margin`` constraint.
    check_angles:
        Fine grid on which the solution is checked (exchange method).
    refinements:
        Most exchange passes (the violating local minima of ``tau``, refined in
        ``theta``, are tracked from the next pass on: :class:`AngleSet`).
    exchange_tol:
        Relative shortfall of ``min tau`` below the margin that triggers a pass.
    phase_starts:
        Starts per actuator at phases evenly over a revolution (``"both"``: all
        pairs with the TDB phases).
    start_fraction:
        Start amplitude as a fraction of the largest admissible one.
    max_iter, tol:
        IPOPT iteration cap and tolerance.
    weights:
        Weights of the TDB and AMB terms of the effort (``"both"``): with equal
        weights each actuator's effort is its amplitude relative to its limit.
    """

    angles: int = 36
    check_angles: int = 360
    refinements: int = 4
    exchange_tol: float = 1e-6
    phase_starts: int = 6
    start_fraction: float = 0.6
    max_iter: int = 300
    tol: float = 1e-8
    weights: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self):
        if len(self.weights) != 2 or not all(math.isfinite(w) and w > 0 for w in self.weights):
            raise ComponentError(f"ActuationOptions.weights: expected two finite values > 0, "
                                 f"found {self.weights!r}")
        for f in ("angles", "check_angles", "phase_starts", "max_iter"):
            v = getattr(self, f)
            if int(v) != v or v < 1:
                raise ComponentError(f"ActuationOptions.{f}: expected an integer >= 1, found {v!r}")
        if not 0 < self.start_fraction <= 1:
            raise ComponentError(f"ActuationOptions.start_fraction: expected a value in (0, 1], "
                                 f"found {self.start_fraction}")


@dataclass(frozen=True)
class StartStatistics:
    """One IPOPT run of the multi-start."""

    start: Actuation
    return_status: str
    success: bool
    iterations: int
    wall_time_s: float
    effort: float
    actuation: Actuation | None


@dataclass(frozen=True)
class ActuationResult:
    """Least-effort actuation and how it was found.

    Attributes
    ----------
    problem, actuators:
        What was optimized.
    actuation:
        The optimum (feasible start of least effort).
    effort:
        ``w_t (eps/eps_max)^2 + w_a (F/F_max)^2`` (:attr:`ActuationOptions.weights`).
    assessment:
        :func:`assess_actuation` of the optimum.
    starts:
        Statistics of every start of every exchange pass.
    angles_rad:
        The contact angles of the final pass: its fixed angles and the angles of
        the minima it tracked (:class:`AngleSet`), at the optimum.
    wall_time_s:
        Total.
    """

    problem: ActuationProblem
    actuators: Actuators
    actuation: Actuation
    effort: float
    assessment: ActuationAssessment
    starts: tuple[StartStatistics, ...]
    angles_rad: tuple[float, ...]
    wall_time_s: float
    bounce_threshold_N: float

    @property
    def predicted_recovery(self) -> bool:
        return self.assessment.recovers


@dataclass(frozen=True)
class AngleSet:
    """Where a :func:`recovery_block` imposes ``tau >= margin``: fixed angles and tracked minima.

    ``fixed``: contact angles (rad), each with its own penetration variable.
    ``windows``: ``(lo, hi)`` intervals (rad), each holding one local minimum
    of ``tau`` found by the exchange check. A window's angle ``theta*`` is a
    variable of the NLP, held at the minimum by ``d tau / d theta = 0`` along
    the normal balance (a central difference over ``theta* -+ STEP``, each
    side with its own penetration variable), so the constraint follows the
    minimum as the actuation moves instead of being chased by further passes of
    fixed angles. ``tau`` at ``theta* - STEP`` exceeds the minimum by
    ``tau'' STEP^2 / 2``, below 1e-10 of the unbalance force on fig9.
    """

    #: half the central difference (rad)
    STEP: ClassVar[float] = 1e-5

    fixed: tuple[float, ...]
    windows: tuple[tuple[float, float], ...] = ()

    @classmethod
    def grid(cls, n: int) -> "AngleSet":
        """``n`` fixed angles evenly over a revolution."""
        return cls(tuple(float(a) for a in np.linspace(0.0, 2 * math.pi, int(n),
                                                       endpoint=False)))

    def with_minima(self, minima, half_width: float) -> "AngleSet":
        """This set with a window of ``+-half_width`` around each of ``minima`` (rad).

        A minimum inside a window already tracked gets a fixed angle instead (the
        window's minimum left it, or it holds two).
        """
        fixed, windows = list(self.fixed), list(self.windows)
        for t in minima:
            if any(_in_window(t, w) for w in windows):
                fixed.append(float(t))
            else:
                windows.append((float(t) - half_width, float(t) + half_width))
        return AngleSet(tuple(sorted(fixed)), tuple(windows))

    def followed(self, thetas) -> "AngleSet | None":
        """The windows re-centred on ``thetas`` (the tracked minima at a solution), if any
        of them reached its window's edge; ``None`` if every minimum stayed inside.

        A minimum on the edge means the window, not the physics, held it: the
        constraint would otherwise tie the actuation to where the minimum may lie.
        """
        edge = [min(t - w[0], w[1] - t) < 1e-9 * (w[1] - w[0]) for t, w in zip(thetas,
                                                                                self.windows)]
        if not any(edge):
            return None
        return AngleSet(self.fixed, tuple(
            (float(t) - 0.5 * (w[1] - w[0]), float(t) + 0.5 * (w[1] - w[0])) if e else w
            for t, w, e in zip(thetas, self.windows, edge)))

    def tracked(self, z_block: np.ndarray) -> np.ndarray:
        """The tracked minima's angles in a :func:`recovery_block`'s variables ``z_block``."""
        M, W = len(self.fixed), len(self.windows)
        return np.asarray(z_block[M + 2:M + 2 + W], dtype=float)

    def variables(self) -> int:
        """How many variables a :func:`recovery_block` on this set has."""
        return len(self.fixed) + 2 + 3 * len(self.windows)

    def constraints(self) -> int:
        """How many of its constraints are on ``tau``: two per fixed angle, four per window."""
        return 2 * len(self.fixed) + 4 * len(self.windows)


def _in_window(t: float, w: tuple[float, float]) -> bool:
    c, h = 0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0])
    return abs((t - c + math.pi) % (2 * math.pi) - math.pi) <= h


def recovery_block(ap: ActuationProblem, act, angles: AngleSet, u_bounce: float,
                   *, tag: str = "", counter: bool = True) -> dict[str, Any]:
    """The constraints "no trapped mode of ``ap`` exists under ``act``" of the NLP.

    ``act``: the physical actuation ``(x_c, y_c, F_x, F_y)`` (m, N) as a CasADi
    expression of the decision variables; ``counter``: whether the counter-force
    is used. Returns ``{"z", "lbz", "ubz", "cons"}``: the block's own variables
    (penetrations ``s_j`` at the fixed angles, orbit A in ``c_rb``, the angle of
    each tracked minimum, then the penetrations either side of each) with their
    bounds, and its constraints as ``(expression, lower, upper)``: normal
    balance, tangential deficit ``>= existence_margin``, orbit A and its gap,
    the AMB current budget, where trapped bounce orbits exist (``u_bounce``
    finite) the effective-unbalance bound and, for each window of ``angles``,
    the normal balance either side of its angle, ``d tau / d theta = 0`` there
    and ``tau >= existence_margin``. The single-model NLP has one block;
    :mod:`.robust` has one per model and probe, all sharing ``act``.
    """
    p, lim = ap.problem, ap.limits
    f_max = ap.max_counter_force
    u0 = p.unbalance_force
    M = len(angles.fixed)
    s = ca.MX.sym(f"s{tag}", M)
    wA = ca.MX.sym(f"wA{tag}", 2)  # orbit A / c_rb
    out = rub_balance_function(ap).map(M)(ca.DM(angles.fixed).T, s.T, ca.repmat(act, 1, M))
    cons = []

    def add(expr, lo, hi):
        cons.append((expr, lo, hi))

    add(out[0].T, 0.0, 0.0)                           # normal balance at each angle
    add(out[1].T, lim.existence_margin, math.inf)     # no rub: tangential deficit
    add(_orbit_function(ap)(wA * p.c_rb, act), 0.0, 0.0)   # orbit A under the actuation
    rel = wA - _cmul(ap.drive.ring_gain, act[0:2]) / p.c_rb
    add(ca.sumsqr(rel), -math.inf, (1.0 - lim.orbit_gap_margin / p.c_rb)**2)
    fb = _cmul(ap.amb.feedback_current, wA * p.c_rb)
    budget = (ap.weight + ap.amb.current_gain * ca.sqrt(ca.sumsqr(fb) + 1e-12)
              + (ca.sqrt(ca.sumsqr(act[2:4]) + (1e-6 * f_max)**2) if counter else 0.0)
              ) / lim.amb_force
    add(budget, -math.inf, 1.0)                       # AMB current budget
    if math.isfinite(u_bounce):
        za = ap.amb.dynamic_stiffness - p.m_r * p.speed**2
        ue = (_c(ap.unbalance) + _cmul(ap.amb.counter_force_gain, act[2:4])
              - _cmul(za * ap.drive.ring_gain, act[0:2])) / u0
        add(ca.sumsqr(ue), -math.inf, ((1.0 - lim.bounce_margin) * u_bounce / u0)**2)
    W = len(angles.windows)
    tw = ca.MX.sym(f"tw{tag}", W)                     # the tracked minima's angles
    s_pm = ca.MX.sym(f"spm{tag}", 2 * W)              # penetrations at tw - h, tw + h
    if W:
        h = AngleSet.STEP
        pm = rub_balance_function(ap).map(2 * W)(ca.horzcat((tw - h).T, (tw + h).T), s_pm.T,
                                                 ca.repmat(act, 1, 2 * W))
        tau_m, tau_p = pm[1][:W], pm[1][W:]
        add(pm[0].T, 0.0, 0.0)                        # normal balance either side
        add(((tau_p - tau_m) / (2 * h)).T, 0.0, 0.0)  # d tau / d theta = 0 at tw
        add(tau_m.T, lim.existence_margin, math.inf)  # the margin at the minimum
    # s >= 0: penetration (Hertz) or normal force (rigid); orbit A within 10 c_rb
    return {"z": ca.vertcat(s, wA, tw, s_pm),
            "lbz": [0.0] * M + [-10.0] * 2 + [w[0] for w in angles.windows] + [0.0] * 2 * W,
            "ubz": [math.inf] * M + [10.0] * 2 + [w[1] for w in angles.windows]
            + [math.inf] * 2 * W, "cons": cons}


def stack_constraints(cons) -> tuple[Any, np.ndarray, np.ndarray]:
    """``(g, lbg, ubg)`` of a list of ``(expression, lower, upper)``."""
    lbg, ubg = [], []
    for expr, lo, hi in cons:
        n = int(expr.numel())
        lbg.extend([lo] * n)
        ubg.extend([hi] * n)
    return ca.vertcat(*[c[0] for c in cons]), np.array(lbg), np.array(ubg)


def block_start(ap: ActuationProblem, act0: Actuation, angles: AngleSet) -> np.ndarray:
    """Start values of a :func:`recovery_block`'s variables for the actuation ``act0``."""
    wA0 = contact_free_orbit(ap, act0) / ap.problem.c_rb
    return np.concatenate([np.full(len(angles.fixed), _s_start(ap)), [wA0.real, wA0.imag],
                           [0.5 * (w[0] + w[1]) for w in angles.windows],
                           np.full(2 * len(angles.windows), _s_start(ap))])


def _nlp(ap: ActuationProblem, actuators: Actuators, angles: AngleSet, u_bounce: float,
         weights: tuple[float, float]):
    eps_max, f_max = ap.max_whirl_amplitude, ap.max_counter_force
    x = ca.MX.sym("x", 4)  # scaled (x_c, y_c) / eps_max, (F_x, F_y) / F_max
    use_t = actuators in ("tdb", "both")
    use_f = actuators in ("amb", "both")
    act = ca.vertcat(x[0] * eps_max * use_t, x[1] * eps_max * use_t,
                     x[2] * f_max * use_f, x[3] * f_max * use_f)
    b = recovery_block(ap, act, angles, u_bounce, counter=use_f)
    cons = list(b["cons"])
    if use_t:                                         # stroke and rotor/AMB gap
        cons.insert(4, (x[0]**2 + x[1]**2, -math.inf, 1.0))
    g, lbg, ubg = stack_constraints(cons)
    effort = use_t * weights[0] * (x[0]**2 + x[1]**2) + use_f * weights[1] * (x[2]**2 + x[3]**2)
    nlp = {"x": ca.vertcat(x, b["z"]), "f": effort, "g": g}
    lbx = [-1.0 if use_t else 0.0] * 2 + [-1.0 if use_f else 0.0] * 2 + b["lbz"]
    ubx = [1.0 if use_t else 0.0] * 2 + [1.0 if use_f else 0.0] * 2 + b["ubz"]
    return nlp, np.array(lbx), np.array(ubx), lbg, ubg


def _violating_minima(ap: ActuationProblem, act: Actuation, n: int, rel_tol: float):
    """Angles of the local minima of ``tau`` (refined by Brent's method) below the margin."""
    from scipy.optimize import minimize_scalar

    bal, th, s_val, tau, _fn = _scan(ap, act.vector(), n)
    _b, solve = _penetration_solver(ap)
    v = act.vector()
    margin = ap.limits.existence_margin
    out = []
    for j in range(n):
        if not (np.isfinite(tau[j]) and tau[j] <= tau[j - 1] and tau[j] <= tau[(j + 1) % n]):
            continue
        guess = s_val[j]

        def tau_at(t, guess=guess):
            sj = float(solve(guess, ca.DM(np.concatenate([[t], v]))))
            return float(bal(t, sj, v)[1])

        h = 2 * math.pi / n
        r = minimize_scalar(tau_at, bounds=(th[j] - h, th[j] + h), method="bounded",
                            options={"xatol": 1e-10})
        t_min, tau_min = (r.x, r.fun) if r.fun < tau[j] else (th[j], tau[j])
        if tau_min < margin * (1.0 - rel_tol):
            out.append(_wrap(t_min))
    return out


def _start_points(ap: ActuationProblem, actuators: Actuators, opt: ActuationOptions):
    k = int(opt.phase_starts)
    phases = [2 * math.pi * (j + 0.5) / k for j in range(k)]
    a = opt.start_fraction
    if actuators == "tdb":
        return [np.array([a * math.cos(q), a * math.sin(q), 0.0, 0.0]) for q in phases]
    if actuators == "amb":
        return [np.array([0.0, 0.0, a * math.cos(q), a * math.sin(q)]) for q in phases]
    return [np.array([a * math.cos(q), a * math.sin(q), a * math.cos(r), a * math.sin(r)])
            for q in phases for r in phases[::2]]


#: ``starts_map(solve_start, tasks)`` -> the results in the order of ``tasks``
StartsMap = Callable[[Callable[["StartTask"], tuple], Iterable["StartTask"]], Iterable[tuple]]


@dataclass(frozen=True)
class StartTask:
    """One IPOPT solve of :func:`optimize_actuation`: values only (picklable, no paths).

    ``token`` names the problem for the solver cache of the process that
    solves it (the NLP of one pass is built once per process, not per start).
    """

    token: str
    problem: ActuationProblem
    actuators: str
    angles: AngleSet
    u_bounce: float
    weights: tuple[float, float]
    ipopt: tuple[tuple[str, Any], ...]
    x0: np.ndarray  # the start's scaled actuation; the rest of the point is made where it is solved


# key -> (solver, bounds) of the latest passes solved in this process
_SOLVERS: OrderedDict = OrderedDict()


def solve_cached(key, build, z0: np.ndarray) -> tuple[np.ndarray, float, str, bool, int, float]:
    """Solve the NLP ``build()`` makes (``(solver, lbx, ubx, lbg, ubg)``) from ``z0``.

    The solver is built once per ``key`` in each process and kept for the two
    latest keys (the passes of one multi-start). Returns ``(z, effort,
    return_status, success, iterations, wall_time_s)``.
    """
    hit = _SOLVERS.get(key)
    if hit is None:
        hit = _SOLVERS[key] = build()
        while len(_SOLVERS) > 2:
            _SOLVERS.popitem(last=False)
    solver, lbx, ubx, lbg, ubg = hit
    t0 = time.perf_counter()
    sol = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    st = solver.stats()
    return (np.asarray(sol["x"]).reshape(-1), float(sol["f"]), str(st["return_status"]),
            bool(st["success"]), int(st["iter_count"]), time.perf_counter() - t0)


def ipopt_options(options: ActuationOptions) -> dict[str, Any]:
    """IPOPT settings of the actuation multi-starts: silent, ``options``' limits."""
    return {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.max_iter": int(options.max_iter), "ipopt.tol": options.tol,
            "ipopt.constr_viol_tol": 1e-9}


def _build_solver(task: StartTask):
    nlp, lbx, ubx, lbg, ubg = _nlp(task.problem, task.actuators, task.angles, task.u_bounce,
                                   task.weights)
    return ca.nlpsol("actuation", "ipopt", nlp, dict(task.ipopt)), lbx, ubx, lbg, ubg


def _scaled_actuation(ap: ActuationProblem, x: np.ndarray) -> Actuation:
    return Actuation.from_vector(np.concatenate([x[:2] * ap.max_whirl_amplitude,
                                                 x[2:4] * ap.max_counter_force]))


def _initial_point(task: StartTask) -> np.ndarray:
    """The NLP start of ``task``: its actuation, then :func:`block_start` there."""
    ap = task.problem
    return np.concatenate([task.x0, block_start(ap, _scaled_actuation(ap, task.x0),
                                                task.angles)])


def solve_start(task: StartTask) -> tuple[np.ndarray, float, str, bool, int, float]:
    """Solve one start: ``(z, effort, return_status, success, iterations, wall_time_s)``."""
    key = (task.token, task.actuators, task.angles, task.u_bounce, task.weights, task.ipopt)
    return solve_cached(key, lambda: _build_solver(task), _initial_point(task))


def optimize_actuation(ap: ActuationProblem, *, actuators: Actuators = "tdb",
                       options: ActuationOptions = ActuationOptions(),
                       starts_map: StartsMap | None = None) -> ActuationResult:
    """Least-effort synchronous actuation that leaves no trapped mode (IPOPT, multi-start).

    Parameters
    ----------
    ap:
        The problem (:func:`actuation_problem`, :func:`fig9_actuation_problem`).
    actuators:
        ``"tdb"`` (eq 53 whirl), ``"amb"`` (counter-force) or ``"both"``.
    options:
        :class:`ActuationOptions`.
    starts_map:
        How the independent starts of the first pass are solved:
        ``starts_map(solve_start, tasks)`` returns the results of
        :func:`solve_start` in the order of ``tasks`` (default: the builtin
        ``map``, one after another here;
        :class:`~rotorcosim.optimization.distributed.ClusterMap` spreads them
        over Dask workers); the same map evaluates the independent grid points
        of :func:`~.actuation_balance.bounce_threshold`. The exchange passes are
        warm-started from the best point of the previous one and stay here. The
        same tasks give the same results wherever they are solved.

    Returns
    -------
    ActuationResult

    Raises
    ------
    ComponentError
        If no start reaches a feasible point.

    Example
    -------
    >>> r = optimize_actuation(actuation_problem(variant="paper-eq52"),
    ...                        options=ActuationOptions(phase_starts=2))
    >>> r.predicted_recovery, r.actuation.whirl_amplitude < 1e-4
    (True, True)
    """
    if actuators not in ("tdb", "amb", "both"):
        raise ComponentError(f"optimize_actuation: actuators: expected 'tdb', 'amb' or 'both', "
                             f"found {actuators!r}")
    t_all = time.perf_counter()
    p = ap.problem
    eps_max, f_max = ap.max_whirl_amplitude, ap.max_counter_force
    u_bounce = (bounce_threshold(p, grid_map=starts_map or map) if ap.problem.mu > 0
                else math.inf)
    angles = AngleSet.grid(options.angles)
    starts = _start_points(ap, actuators, options)
    stats: list[StartStatistics] = []
    best = None
    ipopt = ipopt_options(options)
    token = uuid.uuid4().hex   # names this problem in the solver cache of each process
    for _pass in range(int(options.refinements) + 1):
        seeds = starts if best is None else [best[0][:4]]  # exchange passes: warm start
        tasks = [StartTask(token, ap, actuators, angles, u_bounce, tuple(options.weights),
                           tuple(ipopt.items()), x0) for x0 in seeds]
        # the first pass's starts are independent: the one place a map can spread them
        mapper = starts_map if (starts_map is not None and len(tasks) > 1) else map
        results = []
        for task, out in zip(tasks, mapper(solve_start, tasks)):
            z, f, status, ok, iters, wall = out
            act0 = _scaled_actuation(ap, task.x0)
            act = _scaled_actuation(ap, z).clipped(eps_max, f_max) if ok else None
            stats.append(StartStatistics(act0, status, ok, iters, wall, f, act))
            if ok:
                results.append((z, f))
        if not results:
            status = [s.return_status for s in stats[-len(seeds):]]
            if all(st == "Infeasible_Problem_Detected" for st in status):
                raise ComponentError(
                    f"optimize_actuation ({actuators}): infeasible: no actuation within the "
                    f"bounds (whirl amplitude <= {eps_max:.4g} m, counter-force <= "
                    f"{f_max:.4g} N) leaves no trapped rub ({len(status)} starts)")
            raise ComponentError(f"optimize_actuation ({actuators}): no start converged; "
                                 f"statuses {status}")
        z_best, f_best = min(results, key=lambda r: r[1])
        best = (z_best, f_best)
        act = _scaled_actuation(ap, z_best).clipped(eps_max, f_max)  # IPOPT's bound relaxation
        nxt = next_angles(ap, act, angles, best[0][4:], options)
        if nxt is None:
            break
        angles = nxt
    assessment = assess_actuation(ap, act, angles=int(options.check_angles))
    return ActuationResult(ap, actuators, act, best[1], assessment, tuple(stats),
                           tuple(sorted(angles.fixed + tuple(angles.tracked(best[0][4:])))),
                           time.perf_counter() - t_all, u_bounce)


def next_angles(ap: ActuationProblem, act: Actuation, angles: AngleSet, z_block: np.ndarray,
                options: ActuationOptions) -> AngleSet | None:
    """The exchange step: the angle set of the next pass, or ``None`` when ``act`` is done.

    A tracked minimum that reached its window's edge gets its window re-centred
    (:meth:`AngleSet.followed`); else the local minima of ``tau`` on the fine
    grid, refined in ``theta``, that violate the margin are tracked from the
    next pass on (:meth:`AngleSet.with_minima`, windows of half the spacing of
    the fixed angles either side).
    """
    moved = angles.followed(angles.tracked(z_block))
    if moved is not None:
        return moved
    bad = _violating_minima(ap, act, int(options.check_angles), options.exchange_tol)
    return angles.with_minima(bad, math.pi / int(options.angles)) if bad else None
