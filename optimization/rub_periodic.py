"""Periodic synchronous rubs: the stationary-frame model and its harmonic balance.

With an AMB law other than the linear isotropic one (the 8-pole actuator) or with
gravity a synchronous rub is no longer an equilibrium of the rotating frame but a
periodic orbit. :func:`stationary_model` writes the rotor/ring/contact equations
in the stationary frame; :func:`periodic_rub` continues an isotropic circular rub
(:func:`~.rub_modes.solve_rub_modes`) to that orbit by harmonic balance
(:mod:`.harmonic_balance`) and classifies it by its Floquet multipliers.

Example
-------
>>> from rotorcosim.optimization.problem import table1_contact, table1_problem, linear_amb_law
>>> p = table1_problem()
>>> rhs, out = stationary_model(p, table1_contact(), linear_amb_law(p))
>>> rhs.n_in(), out.n_out()
(3, 1)
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ..models.bearings.tdb import mount_force
from ..models.component import ComponentError

from .problem import AMBLaw, ContactProblem, TDBContact
from .rub_results import RubMode, RubSolverOptions, wrap_phase

__all__ = ["stationary_model", "periodic_rub"]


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
    f_lin = p.amb_force(p_r, v_r) + linear_bias_gain * bias
    f_amb = amb.function(p_r, v_r, bias)
    F_amb = (1.0 - amb_blend) * f_lin + amb_blend * f_amb
    unb = ca.vertcat(*p.unbalance(W * t))
    down = ca.vertcat(0.0, -gravity)
    a_r = (unb + F_amb + F_c) / p.m_r + down
    a_b = (mount_force(p.k_b, p.c_b, p_b, v_b) - F_c) / p.m_b + down
    rhs = ca.Function("rub_stationary_rhs", [t, X, bias], [ca.vertcat(v_r, v_b, a_r, a_b)])
    out = ca.Function("rub_stationary_out", [t, X, bias],
                      [ca.vertcat(cf.f_normal, cf.penetration, F_amb)])
    return rhs, out


def periodic_rub(p, contact, amb: AMBLaw, mode0: RubMode, *, gravity: bool,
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
    return RubMode("", "refined", float(np.mean(f_n)), math.degrees(wrap_phase(-np.angle(c1))),
                   float(abs(c1)), bool(fl.stable and in_contact), np.array([]), fl.multipliers,
                   np.column_stack([w_r.real, w_r.imag]), np.column_stack([w_b.real, w_b.imag]),
                   float(np.mean(pen)), float(2.0 * abs(fn_h[4])) if N > 8 else 0.0,
                   max(sol.residual, fl.periodicity_error), np.asarray(theta, float))
