"""Actuation time schedule by multiple shooting on a reduced rotating-frame model.

The steady-state formulation (:mod:`.actuation`) says which constant synchronous
actuation leaves no trapped rub; this module optimizes *how* to get there from
the trapped rub: when the TDB whirl starts (``tdb.whirl_start_time``), how fast
it ramps (``tdb.whirl_ramp_time``, the C1 envelope of
:func:`~rotorcosim.models.bearings.whirl.whirl_envelope`) and the amplitude and
phase of ``segments`` piecewise-constant segments (and optionally of the AMB
counter-force), over a short horizon after the decision time, minimizing the
contact impulse plus the actuation effort.

Model (reduced, rotating frame ``w = z exp(-i Omega t)``, 13 states): rotor
``w_r``, TDB ring ``w_b`` on its mount (``k_b``, ``c_b``) and the actuated base
``w_c`` with the piezo/hydraulic servo of :mod:`~rotorcosim.models.bearings.hydraulic`
(second order, ``omega_h``, ``zeta_h``; stroke and force limits not active),
their velocities and the running contact impulse::

    m (w_r'' + 2 i Omega w_r' - Omega^2 w_r) = U + F_amb + F_c
    m_b (w_b'' + 2 i Omega w_b' - Omega^2 w_b) = -k_b (w_b - w_c) - c_b (v_b - v_c) - F_c
    w_c'' + 2 i Omega w_c' - Omega^2 w_c = omega_h^2 (env(t) a_k - w_c) - 2 zeta_h omega_h v_c

(``v = w' + i Omega w`` the stationary velocities in rotating components). ``F_c``
is the TDB's contact law (:func:`~rotorcosim.models.bearings.contact.rotor_tdb_contact`:
Hertz, hysteresis damping at the TDB's approach-velocity floor, tanh friction).
``F_amb = -Z(|w_r|) w_r + i Z'(Omega) w_r' + g F``: the amplitude-dependent
synchronous stiffness ``Z(r)`` of the 8-pole AMB's describing function
(:class:`~.actuation.SynchronousAMB`, fitted by a polynomial in ``|w_r|^2`` to
0.65 mm, error < 0.4 %), its first-order change with the rotating-frame rate, and
the counter-force through the hold and amplifier. Dropped: the 4 Omega AMB
harmonics (the model is isotropic), gravity and the slow integrator, the
sampling of the controller. In this frame the rub is slow, so the horizon needs
no resolution of the rotation; RK4 with ``substeps`` per shooting interval
(2e-5 s: the hysteresis damping of the contact on the 0.18 kg ring is the
stiffest term).

Multiple shooting: ``intervals`` intervals over ``horizon``, states at their
ends as NLP variables with continuity equalities; the controls (start delay,
ramp, segment commands) are shared. The last segment must satisfy the
steady-state no-rub constraint of :mod:`.actuation` (``tau >= margin``), so
the schedule ends in an actuation that leaves no rub to return to. Objective:
``int f_n dt / (U T) + w_e int env^2 |a|^2 dt / (eps_max^2 T)``. IPOPT, a few
starts (the steady optimum, the paper's Fig. 9 actuation).

Example
-------
>>> from rotorcosim.optimization.schedule import Schedule
>>> s = Schedule(0.15, 0.0, 1e-3, 5e-3, (1e-4,), (3.67,))
>>> [round(e["time"], 3) for e in s.events()]
[0.15]
"""

from __future__ import annotations

import cmath
import math
import time
from dataclasses import dataclass, field
from typing import Any, Literal

import casadi as ca
import numpy as np

from ..models.bearings.hydraulic import servo_acceleration
from ..models.bearings.tdb import mount_force
from ..models.component import ComponentError

from .actuation import (Actuation, ActuationProblem, _c, _cmul, _cx, _s_start, assess_actuation,
                        optimize_actuation, rub_balance_function)

__all__ = ["ReducedModel", "reduced_model", "trapped_state", "Schedule", "simulate_schedule",
           "ScheduleOptions", "ScheduleStart", "ScheduleResult", "optimize_schedule"]

_NX = 13


@dataclass(frozen=True)
class ReducedModel:
    """The rotating-frame rub model: ``X' = ode(t, X, u)``.

    Attributes
    ----------
    ode:
        ``(X[13], u[4]) -> X'`` with ``X = (w_r, w_b, w_c, w_r', w_b', w_c', J)``
        (2 components each, m and m/s; ``J = int f_n dt`` in N s) and
        ``u = (a_x, a_y, F_x, F_y)``: the enveloped whirl command (m) and the
        counter-force (N), rotating frame.
    outputs:
        ``X -> (f_n, gap)`` (N, m).
    amb_fit:
        Coefficients of ``Z(rho) = sum z_j rho^j``, ``rho = (|w| / c_rb)^2`` (N/m).
    amb_fit_error:
        Largest relative error of the fit against the describing function.
    problem:
        The :class:`~.actuation.ActuationProblem` it was built from.
    """

    ode: ca.Function
    outputs: ca.Function
    amb_fit: tuple[complex, ...]
    amb_fit_error: float
    problem: ActuationProblem = field(repr=False)

    @property
    def scale(self) -> np.ndarray:
        """State scales (positions c_rb, velocities c_rb Omega, impulse U / Omega)."""
        p = self.problem.problem
        c, v = p.c_rb, p.c_rb * p.speed
        return np.array([c] * 6 + [v] * 6 + [p.unbalance_force / p.speed])


def _amb_fit(ap: ActuationProblem, r_max: float, degree: int):
    amb = ap.amb
    c = ap.problem.c_rb
    rs = np.linspace(1e-3 * r_max, r_max, 12 * degree)
    if amb.describing_function is None:
        return (amb.dynamic_stiffness,), 0.0
    Z = np.array([-_cx(amb.describing_function([r, 0.0], [0.0, 0.0])) / r for r in rs])
    A = np.vander((rs / c) ** 2, degree + 1, increasing=True)
    coef, *_ = np.linalg.lstsq(A, Z, rcond=None)
    err = float(np.max(np.abs(A @ coef - Z) / np.abs(Z)))
    return tuple(complex(z) for z in coef), err


def reduced_model(ap: ActuationProblem, *, fit_radius: float = 6.5e-4,
                  fit_degree: int = 8) -> ReducedModel:
    """Build the reduced rotating-frame model of ``ap`` (refined variant, Hertzian contact).

    Example
    -------
    >>> from rotorcosim.optimization.verify import fig9_actuation_problem
    >>> m = reduced_model(fig9_actuation_problem())
    >>> m.ode.size1_in(0), m.amb_fit_error < 5e-3
    (13, True)
    """
    if ap.variant != "refined" or ap.contact is None:
        raise ComponentError("reduced_model: expected a refined ActuationProblem with a "
                             "Hertzian contact (the schedule model integrates the contact)")
    p, con = ap.problem, ap.contact
    W = p.speed
    coef, err = _amb_fit(ap, fit_radius, int(fit_degree))
    wh, zh = ap.drive.coupling_corner, ap.drive.coupling_damping
    X = ca.SX.sym("X", _NX)
    u = ca.SX.sym("u", 4)
    wr, wb, wc = X[0:2], X[2:4], X[4:6]
    dr, db, dc = X[6:8], X[8:10], X[10:12]

    def jw(v):  # i Omega v
        return W * ca.vertcat(-v[1], v[0])

    vr, vb, vc = dr + jw(wr), db + jw(wb), dc + jw(wc)
    d, dv = wr - wb, vr - vb
    cf = con.force(p, d, dv)
    Fc = ca.vertcat(cf.fx, cf.fy)
    rho = (wr[0] ** 2 + wr[1] ** 2) / p.c_rb**2
    Zre, Zim = 0.0, 0.0
    for j, z in enumerate(coef):
        Zre = Zre + z.real * rho**j
        Zim = Zim + z.imag * rho**j
    F_amb = -ca.vertcat(Zre * wr[0] - Zim * wr[1], Zre * wr[1] + Zim * wr[0]) \
        + _cmul(1j * ap.amb.stiffness_slope, dr) + _cmul(ap.amb.counter_force_gain, u[2:4])
    F_mount = mount_force(p.k_b, p.c_b, wb - wc, vb - vc)
    U = _c(ap.unbalance)

    def acc(F, m, w, dw):  # w'' from m (w'' + 2 i Omega w' - Omega^2 w) = F
        return F / m - 2.0 * jw(dw) + W * W * w

    a_r = acc(U + F_amb + Fc, p.m_r, wr, dr)
    a_b = acc(F_mount - Fc, p.m_b, wb, db)
    a_c = -2.0 * jw(dc) + W * W * wc + servo_acceleration(u[0:2], wc, vc, corner=wh, damping=zh)
    ode = ca.Function("rub_reduced_ode", [X, u],
                      [ca.vertcat(dr, db, dc, a_r, a_b, a_c, cf.f_normal)], ["X", "u"], ["Xdot"])
    out = ca.Function("rub_reduced_out", [X], [ca.vertcat(cf.f_normal, cf.gap)], ["X"], ["y"])
    return ReducedModel(ode, out, coef, err, ap)


def trapped_state(model: ReducedModel) -> np.ndarray:
    """The passive trapped rub (C1) as a state of the reduced model (zero velocities).

    Newton on the model's equilibrium from the steady-state C1 of
    :func:`~.actuation.assess_actuation`.

    Example
    -------
    >>> from rotorcosim.optimization.verify import fig9_actuation_problem
    >>> m = reduced_model(fig9_actuation_problem())
    >>> x = trapped_state(m)
    >>> 1700 < float(m.outputs(x)[0]) < 2000
    True
    """
    ap = model.problem
    a = assess_actuation(ap, Actuation(), angles=180, bounce=False)
    c1 = [e for e in a.trapped_rubs]
    if not c1:
        raise ComponentError("trapped_state: the passive problem has no trapped rub")
    e = max(c1, key=lambda e: e.contact_force_N)
    sc = model.scale
    q = ca.SX.sym("q", 4)
    Xq = ca.vertcat(q * ap.problem.c_rb, ca.DM.zeros(_NX - 4))
    res = model.ode(Xq, ca.DM.zeros(4))[6:10] / (ap.problem.unbalance_force / ap.problem.m_r)
    rf = ca.rootfinder("trapped_state", "newton", ca.Function("eq", [q], [res]),
                       {"abstol": 1e-12, "max_iter": 80, "error_on_fail": False})
    q0 = np.array([e.rotor_uv.real, e.rotor_uv.imag, e.ring_uv.real, e.ring_uv.imag]) \
        / ap.problem.c_rb
    qs = np.asarray(rf(q0)).reshape(-1)
    x = np.concatenate([qs * ap.problem.c_rb, np.zeros(_NX - 4)])
    r = np.asarray(model.ode(x, np.zeros(4))).reshape(-1) / sc
    if not np.all(np.isfinite(qs)) or np.max(np.abs(r[:12])) > 1e-6 * ap.problem.speed:
        raise ComponentError("trapped_state: no converged rub equilibrium of the reduced model")
    return x


# =============================================================================
# schedules
# =============================================================================
@dataclass(frozen=True)
class Schedule:
    """Piecewise-constant synchronous actuation after a decision time.

    Attributes
    ----------
    decision_time:
        Absolute time the schedule starts (s), e.g. 0.15 in Fig. 9.
    start_delay, ramp_time:
        The whirl envelope starts at ``decision_time + start_delay`` and rises over
        ``ramp_time`` (``tdb.whirl_start_time``, ``tdb.whirl_ramp_time``).
    segment_duration:
        Length of each segment (s); the last one holds after the horizon.
    whirl_amplitudes, whirl_phases:
        Per segment (m, rad).
    counter_forces, counter_phases:
        Per segment (N, rad); empty: no counter-force.
    """

    decision_time: float
    start_delay: float
    ramp_time: float
    segment_duration: float
    whirl_amplitudes: tuple[float, ...]
    whirl_phases: tuple[float, ...]
    counter_forces: tuple[float, ...] = ()
    counter_phases: tuple[float, ...] = ()

    def __post_init__(self):
        n = len(self.whirl_amplitudes)
        if n < 1 or len(self.whirl_phases) != n:
            raise ComponentError(f"Schedule: expected as many whirl phases as amplitudes (>= 1), "
                                 f"found {len(self.whirl_phases)} and {n}")
        if len(self.counter_forces) not in (0, n) or \
                len(self.counter_phases) != len(self.counter_forces):
            raise ComponentError(f"Schedule: counter-force segments must match the {n} whirl "
                                 f"segments, found {len(self.counter_forces)} forces and "
                                 f"{len(self.counter_phases)} phases")
        if not (self.segment_duration > 0 and self.start_delay >= 0 and self.ramp_time >= 0):
            raise ComponentError(f"Schedule: expected segment_duration > 0, start_delay >= 0, "
                                 f"ramp_time >= 0; found {self.segment_duration}, "
                                 f"{self.start_delay}, {self.ramp_time}")

    @property
    def segments(self) -> int:
        return len(self.whirl_amplitudes)

    def actuation(self, k: int) -> Actuation:
        """Segment ``k`` as an :class:`~.actuation.Actuation`."""
        cf = (self.counter_forces[k], self.counter_phases[k]) if self.counter_forces else (0, 0)
        return Actuation(self.whirl_amplitudes[k], self.whirl_phases[k], *cf)

    @property
    def final(self) -> Actuation:
        """The actuation held after the schedule."""
        return self.actuation(self.segments - 1)

    def events(self, *, tdb: str = "tdb", amb: str = "amb", counter: str | None = None,
               step: float = 1e-5) -> list[dict[str, Any]]:
        """``[[events]]``: envelope and first segment at the decision time, then one per segment.

        Segment times are rounded to the communication ``step``.
        """
        out = []
        for k in range(self.segments):
            t = self.decision_time + k * self.segment_duration
            t = round(t / step) * step
            vals = self.actuation(k).parameters(tdb=tdb, amb=amb, counter=counter)
            if k == 0:
                vals[f"{tdb}.whirl_start_time"] = self.decision_time + self.start_delay
                vals[f"{tdb}.whirl_ramp_time"] = self.ramp_time
            elif self.actuation(k) == self.actuation(k - 1):
                continue
            out.append({"time": float(f"{t:.12g}"), "set": vals})
        return out

    def as_dict(self) -> dict[str, Any]:
        return {"decision_time_s": self.decision_time, "start_delay_s": self.start_delay,
                "ramp_time_s": self.ramp_time, "segment_duration_s": self.segment_duration,
                "whirl_amplitudes_m": list(self.whirl_amplitudes),
                "whirl_phases_rad": list(self.whirl_phases),
                "counter_forces_N": list(self.counter_forces),
                "counter_phases_rad": list(self.counter_phases)}


def _envelope(t, start, ramp):
    from ..models.bearings.whirl import whirl_envelope

    return whirl_envelope(t, start, ramp)


def _rk4(model: ReducedModel, substeps: int, h: float) -> ca.Function:
    """One shooting interval: ``(t0, X0, a[2], F[2], start, ramp) -> (X1, effort)``."""
    t0 = ca.SX.sym("t0")
    X = ca.SX.sym("X", _NX)
    a, F = ca.SX.sym("a", 2), ca.SX.sym("F", 2)
    start, ramp = ca.SX.sym("start"), ca.SX.sym("ramp")
    x = X
    eff = 0.0

    def f(t, x):
        env = _envelope(t, start, ramp)
        return model.ode(x, ca.vertcat(env * a, F)), env

    for j in range(substeps):
        t = t0 + j * h
        k1, e1 = f(t, x)
        k2, e2 = f(t + h / 2, x + h / 2 * k1)
        k3, _ = f(t + h / 2, x + h / 2 * k2)
        k4, e4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        eff = eff + h / 6 * (e1**2 + 4 * e2**2 + e4**2)
    eff = eff * ca.sumsqr(a)
    return ca.Function("shoot", [t0, X, a, F, start, ramp], [x, eff])


def simulate_schedule(model: ReducedModel, schedule: Schedule | Actuation, *, horizon: float,
                      x0: np.ndarray | None = None, step: float = 2e-5,
                      samples: int = 400) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RK4 run of the reduced model from ``x0`` (default: the trapped rub).

    ``schedule`` times are relative to its decision time; an :class:`Actuation`
    is applied as a step at time 0. Returns ``(t, f_n, gap)`` at ``samples``
    points (s from the decision time, N, m).

    Example
    -------
    >>> from rotorcosim.optimization.verify import fig9_actuation_problem
    >>> m = reduced_model(fig9_actuation_problem())
    >>> t, f, gap = simulate_schedule(m, Actuation(1e-4, 3.67), horizon=0.03)
    >>> bool(f[0] > 1000 and f[-1] == 0.0)
    True
    """
    if isinstance(schedule, Actuation):
        schedule = Schedule(0.0, 0.0, 0.0, horizon, (schedule.whirl_amplitude,),
                            (schedule.whirl_phase,), (schedule.counter_force,),
                            (schedule.counter_phase,))
    x = trapped_state(model) if x0 is None else np.asarray(x0, float)
    n_per = max(1, int(round(horizon / samples / step)))
    h = horizon / (samples * n_per)
    shoot = _rk4(model, n_per, h)
    ts, fs, gs = [0.0], [], []
    y = np.asarray(model.outputs(x)).reshape(-1)
    fs.append(y[0]), gs.append(y[1])
    for i in range(samples):
        t0 = i * n_per * h
        k = min(int(t0 / schedule.segment_duration + 1e-9), schedule.segments - 1)
        act = schedule.actuation(k)
        x = np.asarray(shoot(t0, x, [act.command.real, act.command.imag],
                             [act.counter.real, act.counter.imag], schedule.start_delay,
                             schedule.ramp_time)[0]).reshape(-1)
        y = np.asarray(model.outputs(x)).reshape(-1)
        ts.append(t0 + n_per * h), fs.append(y[0]), gs.append(y[1])
    return np.array(ts), np.array(fs), np.array(gs)


# =============================================================================
# the optimal control problem
# =============================================================================
@dataclass(frozen=True)
class ScheduleOptions:
    """Formulation sizes and numerics of :func:`optimize_schedule`.

    Attributes
    ----------
    horizon:
        Length of the optimized window after the decision time (s).
    intervals, substeps:
        Shooting intervals over the horizon; RK4 steps per interval.
    segments:
        Piecewise-constant actuation segments (``intervals`` must be a multiple).
    actuators:
        ``"tdb"``, ``"amb"`` or ``"both"``.
    effort_weight:
        ``w_e`` of the objective.
    min_ramp:
        Least ramp time (s): the envelope must be slower than the servo (0.2 ms).
    max_delay:
        Largest start delay (s).
    angles:
        Contact angles of the final segment's no-rub constraint.
    max_iter, tol:
        IPOPT.
    hessian:
        ``"limited-memory"`` (L-BFGS) or ``"exact"``.
    """

    horizon: float = 0.02
    intervals: int = 40
    substeps: int = 25
    segments: int = 4
    actuators: Literal["tdb", "amb", "both"] = "tdb"
    effort_weight: float = 0.5
    min_ramp: float = 5e-4
    max_delay: float = 5e-3
    angles: int = 24
    max_iter: int = 300
    tol: float = 1e-6
    hessian: Literal["limited-memory", "exact"] = "limited-memory"

    def __post_init__(self):
        if not (self.horizon > 0 and self.min_ramp > 0 and self.max_delay >= 0):
            raise ComponentError(f"ScheduleOptions: expected horizon > 0, min_ramp > 0, "
                                 f"max_delay >= 0; found {self.horizon}, {self.min_ramp}, "
                                 f"{self.max_delay}")
        for f in ("intervals", "substeps", "segments", "angles", "max_iter"):
            v = getattr(self, f)
            if int(v) != v or v < 1:
                raise ComponentError(f"ScheduleOptions.{f}: expected an integer >= 1, found {v!r}")
        h = self.horizon / (self.intervals * self.substeps)
        if h > 3e-5:
            raise ComponentError(
                f"ScheduleOptions: RK4 step horizon / (intervals * substeps) = {h:.3g} s; expected "
                f"<= 3e-5 s (the contact's hysteresis damping on the ring, ~9e4 1/s, makes larger "
                f"steps unstable); raise substeps or intervals")
        if self.intervals % self.segments:
            raise ComponentError(f"ScheduleOptions: intervals ({self.intervals}) must be a "
                                 f"multiple of segments ({self.segments})")
        if self.actuators not in ("tdb", "amb", "both"):
            raise ComponentError(f"ScheduleOptions.actuators: expected 'tdb', 'amb' or 'both', "
                                 f"found {self.actuators!r}")
        if self.hessian not in ("limited-memory", "exact"):
            raise ComponentError(f"ScheduleOptions.hessian: expected 'limited-memory' or "
                                 f"'exact', found {self.hessian!r}")


@dataclass(frozen=True)
class ScheduleStart:
    """One IPOPT run."""

    name: str
    return_status: str
    success: bool
    iterations: int
    wall_time_s: float
    objective: float


@dataclass(frozen=True)
class ScheduleResult:
    """Optimized schedule and what the reduced model predicts for it.

    Attributes
    ----------
    schedule:
        The optimum (decision time as given).
    objective:
        Scaled objective value.
    contact_impulse_Ns:
        ``int f_n dt`` over the horizon, reduced model.
    effort:
        ``int env^2 |a|^2 dt / (eps_max^2 T)`` (+ counter-force term).
    passive_impulse_Ns:
        The same horizon without actuation (the trapped rub's ``f_C1 T``).
    final_assessment:
        Steady-state assessment of the final segment.
    starts:
        IPOPT statistics per start.
    trajectory:
        ``(t, f_n)`` at the shooting nodes (s from the decision time, N).
    wall_time_s:
        Total (model build, starts).
    """

    schedule: Schedule
    objective: float
    contact_impulse_Ns: float
    effort: float
    passive_impulse_Ns: float
    final_assessment: Any
    starts: tuple[ScheduleStart, ...]
    trajectory: tuple[np.ndarray, np.ndarray]
    wall_time_s: float
    options: ScheduleOptions
    model_fit_error: float


def optimize_schedule(ap: ActuationProblem, *, decision_time: float = 0.15,
                      options: ScheduleOptions = ScheduleOptions(),
                      initial: Actuation | None = None, progress=None) -> ScheduleResult:
    """Optimal start, ramp and segment actuation from the trapped rub (multiple shooting).

    Parameters
    ----------
    ap:
        A refined problem (:func:`~.actuation.fig9_actuation_problem`).
    decision_time:
        Absolute time the schedule starts (the scenario's actuation time).
    options:
        :class:`ScheduleOptions`.
    progress:
        Optional callable taking one line per stage.
    initial:
        Start guess for every segment; default: the least-effort steady
        actuation of :func:`~.actuation.optimize_actuation` (a second start is
        the Fig. 9 actuation, 0.1 mm at 7 pi / 6).

    Example
    -------
    >>> from rotorcosim.optimization.verify import fig9_actuation_problem
    >>> opt = ScheduleOptions(horizon=0.01, intervals=10, segments=2, substeps=50)
    >>> r = optimize_schedule(fig9_actuation_problem(), options=opt)  # doctest: +SKIP
    >>> r.contact_impulse_Ns < r.passive_impulse_Ns                     # doctest: +SKIP
    True
    """
    t_all = time.perf_counter()
    opt = options
    say = progress or (lambda _line: None)
    p, lim = ap.problem, ap.limits
    say("schedule: reduced rotating-frame model and its trapped rub")
    model = reduced_model(ap)
    x0 = trapped_state(model)
    sc = model.scale
    eps_max, f_max = ap.max_whirl_amplitude, ap.max_counter_force
    use_t = opt.actuators in ("tdb", "both")
    use_f = opt.actuators in ("amb", "both")
    N, K, T = int(opt.intervals), int(opt.segments), float(opt.horizon)
    dt = T / N
    per = N // K
    shoot = _rk4(model, int(opt.substeps), dt / opt.substeps)
    # variables: segment commands (scaled), start delay / ramp (scaled by T), states (scaled)
    A = ca.MX.sym("A", 4, K)
    tsr = ca.MX.sym("tsr", 2)
    Xs = ca.MX.sym("Xs", _NX, N)
    start, ramp = tsr[0] * T, tsr[1] * T
    g, lbg, ubg = [], [], []
    smap = shoot.map(N)
    t0s = ca.DM(np.arange(N) * dt).T
    a_cols = ca.horzcat(*[A[0:2, i // per] * eps_max * use_t for i in range(N)])
    f_cols = ca.horzcat(*[A[2:4, i // per] * f_max * use_f for i in range(N)])
    X_start = ca.horzcat(ca.DM(x0), Xs[:, :-1] * ca.repmat(ca.DM(sc), 1, N - 1))
    X_end, eff = smap(t0s, X_start, a_cols, f_cols, ca.repmat(start, 1, N), ca.repmat(ramp, 1, N))
    g.append(ca.vec((X_end - Xs * ca.repmat(ca.DM(sc), 1, N)) / ca.repmat(ca.DM(sc), 1, N)))
    lbg += [0.0] * (N * _NX)
    ubg += [0.0] * (N * _NX)
    effort = ca.sum2(eff) / (eps_max**2 * T)
    if use_f:
        effort = effort + ca.sumsqr(A[2:4, :]) / K
    impulse = Xs[_NX - 1, N - 1] * sc[_NX - 1]
    J = impulse / (p.unbalance_force * T) + opt.effort_weight * effort
    # final segment: no synchronous rub in steady state
    bal = rub_balance_function(ap)
    M = int(opt.angles)
    angles = np.linspace(0.0, 2 * math.pi, M, endpoint=False)
    s_fin = ca.MX.sym("s_fin", M)
    act_fin = ca.vertcat(A[0:2, K - 1] * eps_max * use_t, A[2:4, K - 1] * f_max * use_f)
    out = bal.map(M)(ca.DM(angles).T, s_fin.T, ca.repmat(act_fin, 1, M))
    g += [out[0].T, out[1].T]
    lbg += [0.0] * M + [lim.existence_margin] * M
    ubg += [0.0] * M + [math.inf] * M
    for k in range(K):  # stroke / AMB rating of every segment
        for on, rows in ((use_t, slice(0, 2)), (use_f, slice(2, 4))):
            if on:
                g.append(ca.sumsqr(A[rows, k]))
                lbg.append(-math.inf)
                ubg.append(1.0)
    z = ca.vertcat(ca.vec(A), tsr, ca.vec(Xs), s_fin)
    nA = 4 * K
    lbx = np.concatenate([np.tile([-1.0 * use_t] * 2 + [-1.0 * use_f] * 2, K),
                          [0.0, opt.min_ramp / T], np.full(N * _NX, -np.inf), np.zeros(M)])
    ubx = np.concatenate([np.tile([1.0 * use_t] * 2 + [1.0 * use_f] * 2, K),
                          [opt.max_delay / T, 0.5], np.full(N * _NX, np.inf), np.full(M, np.inf)])
    ipopt = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
             "ipopt.max_iter": int(opt.max_iter), "ipopt.tol": opt.tol,
             "ipopt.hessian_approximation": opt.hessian}
    solver = ca.nlpsol("schedule", "ipopt", {"x": z, "f": J, "g": ca.vertcat(*g)}, ipopt)
    # starts: steady optimum, Fig. 9 actuation
    if initial is None:
        say("schedule: steady least-effort actuation (first start)")
        steady = optimize_actuation(ap, actuators=opt.actuators).actuation
    else:
        steady = initial
    seeds = [("steady optimum", steady)]
    if use_t:
        seeds.append(("fig9 whirl", Actuation(min(1e-4, eps_max), 7 * math.pi / 6)))
    starts, best = [], None
    s_guess = np.full(M, _s_start(ap))
    for name, act in seeds:
        a0 = np.array([act.command.real / eps_max, act.command.imag / eps_max,
                       act.counter.real / f_max, act.counter.imag / f_max])
        sched0 = Schedule(0.0, 0.0, 2 * opt.min_ramp, T / K, (act.whirl_amplitude,) * K,
                          (act.whirl_phase,) * K, (act.counter_force,) * K,
                          (act.counter_phase,) * K)
        xs0 = _initial_states(shoot, model, x0, sched0, N, dt)
        z0 = np.concatenate([np.tile(a0, K), [0.0, 2 * opt.min_ramp / T],
                             (xs0 / sc[:, None]).T.reshape(-1), s_guess])
        say(f"schedule: IPOPT from the {name}")
        t0 = time.perf_counter()
        sol = solver(x0=z0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        st = solver.stats()
        say(f"schedule: {st['return_status']} after {st['iter_count']} iterations")
        starts.append(ScheduleStart(name, str(st["return_status"]), bool(st["success"]),
                                    int(st["iter_count"]), time.perf_counter() - t0,
                                    float(sol["f"])))
        if st["success"] and (best is None or float(sol["f"]) < best[1]):
            best = (np.asarray(sol["x"]).reshape(-1), float(sol["f"]))
    if best is None:
        raise ComponentError(f"optimize_schedule: no start converged; statuses "
                             f"{[s.return_status for s in starts]}")
    zb, fb = best
    Av = zb[:nA].reshape(K, 4).T
    ts_ = min(max(zb[nA] * T, 0.0), opt.max_delay)  # IPOPT relaxes bounds by ~1e-8
    tr_ = max(zb[nA + 1] * T, opt.min_ramp)
    Xv = zb[nA + 2:nA + 2 + N * _NX].reshape(N, _NX).T * sc[:, None]
    cmds = [complex(Av[0, k], Av[1, k]) * eps_max * use_t for k in range(K)]
    cfs = [complex(Av[2, k], Av[3, k]) * f_max * use_f for k in range(K)]
    sched = Schedule(float(decision_time), float(ts_), float(tr_), T / K,
                     tuple(min(abs(c), eps_max) for c in cmds),
                     tuple(cmath.phase(c) % (2 * math.pi)
                                                       for c in cmds),
                     tuple(min(abs(c), f_max) for c in cfs) if use_f else (),
                     tuple(cmath.phase(c) % (2 * math.pi) for c in cfs) if use_f else ())
    fn = np.array([float(model.outputs(x0)[0])] +
                  [float(model.outputs(Xv[:, i])[0]) for i in range(N)])
    tn = np.arange(N + 1) * dt
    f_eff = ca.Function("eff", [z], [effort])
    passive = float(model.outputs(x0)[0]) * T
    return ScheduleResult(sched, fb, float(Xv[_NX - 1, -1]), float(f_eff(zb)), passive,
                          assess_actuation(ap, sched.final, angles=180), tuple(starts),
                          (tn, fn), time.perf_counter() - t_all, opt, model.amb_fit_error)


def _initial_states(shoot, model, x0, sched: Schedule, N: int, dt: float) -> np.ndarray:
    out = np.zeros((_NX, N))
    x = np.asarray(x0, float)
    for i in range(N):
        k = min(int(i * dt / sched.segment_duration + 1e-9), sched.segments - 1)
        act = sched.actuation(k)
        x = np.asarray(shoot(i * dt, x, [act.command.real, act.command.imag],
                             [act.counter.real, act.counter.imag], sched.start_delay,
                             sched.ramp_time)[0]).reshape(-1)
        out[:, i] = x
    return out
