"""Numerical integration of a component in Python (no FMU involved).

Used as the accuracy reference for FMUs and co-simulation: CVODES (BDF, tight
tolerances) through CasADi by default, or fixed-step RK4 with the same
one-step map the FMU uses. Discrete states are updated at their clock ticks
``t_k = k * Ts`` exactly as the FMU wrapper does (update, then integrate the
continuous states with the held discrete values).

Example
-------
>>> import numpy as np
>>> from rotorcosim.models.jeffcott import jeffcott
>>> from rotorcosim.models.simulate import simulate
>>> res = simulate(jeffcott(), np.linspace(0.0, 0.01, 11))
>>> res.y.shape
(11, 4)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Literal, Mapping

import casadi as ca
import numpy as np

from .component import Component, ComponentError

__all__ = ["SimulationResult", "simulate", "rk4_step_function"]


@dataclass
class SimulationResult:
    """Trajectories on the requested time grid."""

    component: Component
    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    y: np.ndarray

    def output(self, name: str) -> np.ndarray:
        return self.y[:, self.component.index("outputs", name)]

    def state(self, name: str) -> np.ndarray:
        return self.x[:, self.component.index("states", name)]


def _rk4(f, t, x, xd, u, du, p, hs):
    """``(x1, stage arguments)`` of one classic RK4 substep of ``der(x) = f``."""
    stages = []

    def k(*args):
        stages.append(args)
        return f(*args)

    k1 = k(t, x, xd, u, p)
    k2 = k(t + hs / 2, x + hs / 2 * k1, xd, u + hs / 2 * du, p)
    k3 = k(t + hs / 2, x + hs / 2 * k2, xd, u + hs / 2 * du, p)
    k4 = k(t + hs, x + hs * k3, xd, u + hs * du, p)
    return x + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4), stages


def rk4_step_function(component: Component) -> ca.Function:
    """Classic RK4 substep ``x1 = step(t, x, xd, u0, du, p, h)`` with inputs ``u0 + du*(tau)``.

    ``du`` is the input slope (first-order input extrapolation, FMI
    ``fmi2SetRealInputDerivatives``); zero gives a zero-order hold.
    """
    t, x, xd, u, p = component.symbols()
    S = ca.SX if component.sym == "SX" else ca.MX
    du = S.sym("du", component.n_u)
    hs = S.sym("h")
    x1, _ = _rk4(component.f, t, x, xd, u, du, p, hs)
    return ca.Function(f"{component.name}_rk4", [t, x, xd, u, du, p, hs], [x1],
                       ["t", "x", "xd", "u", "du", "p", "h"], ["x_next"])


def rk4_quiet_step_function(component: Component) -> ca.Function:
    """The RK4 substep of ``f_quiet`` and ``engaged``: how many of its stages it does not cover.

    ``(x1, engaged) = step(t, x, xd, u0, du, p, h)`` with the stages of
    :func:`rk4_step_function`; ``engaged`` counts the guards (of
    :attr:`~.component.Component.guard`) that are not negative at the four
    stage arguments. Where it is zero, every stage evaluated a dormant law at
    a point where that law is exactly zero, so ``x1`` is the full substep's
    (up to the sign of a zero result). A NaN guard counts as engaged.
    """
    if component.f_quiet is None:
        raise ComponentError(f"{component.name}: no dormant law, no quiet step")
    t, x, xd, u, p = component.symbols()
    S = ca.SX if component.sym == "SX" else ca.MX
    du = S.sym("du", component.n_u)
    hs = S.sym("h")
    x1, stages = _rk4(component.f_quiet, t, x, xd, u, du, p, hs)
    engaged = 0
    for args in stages:
        g = component.guard(*args)
        engaged = engaged + ca.sum1(ca.if_else(g < 0, S.zeros(g.shape), S.ones(g.shape)))
    return ca.Function(f"{component.name}_rk4_quiet", [t, x, xd, u, du, p, hs],
                       [x1, engaged], ["t", "x", "xd", "u", "du", "p", "h"],
                       ["x_next", "engaged"])


def _ticks(component, p, t0, t1):
    """Clock tick times in [t0, t1) of a clocked component (update happens at a tick, before integrating on)."""
    if component.clock is None:
        return []
    Ts = float(p[component.index("parameters", component.clock.period_parameter)])
    if not Ts > 0:
        raise ComponentError(f"{component.name}: sample period must be > 0, found {Ts}")
    k0 = math.ceil(t0 / Ts - 1e-9)
    k1 = math.ceil(t1 / Ts - 1e-9)
    return [k * Ts for k in range(k0, k1)]


def simulate(
    component: Component,
    t_out: np.ndarray,
    *,
    x0: np.ndarray | Mapping[str, float] | None = None,
    xd0: np.ndarray | Mapping[str, float] | None = None,
    parameters: Mapping[str, float] | None = None,
    inputs: Mapping[str, float] | Callable[[float], np.ndarray] | None = None,
    method: Literal["cvodes", "rk4"] = "cvodes",
    rtol: float = 1e-10,
    atol: float = 1e-14,
    max_step: float | None = None,
) -> SimulationResult:
    """Integrate ``component`` and sample states and outputs at ``t_out``.

    Parameters
    ----------
    t_out:
        Increasing output times; the first is the initial time.
    inputs:
        Constant input values by name, or ``u(t) -> array`` held constant over
        each output interval (zero-order hold, like a co-simulation master).
    method:
        ``"cvodes"`` (variable-order BDF, ``rtol``/``atol``) or ``"rk4"``
        (fixed step no larger than ``max_step``).
    """
    t_out = np.asarray(t_out, float)
    if t_out.ndim != 1 or t_out.size < 1 or np.any(np.diff(t_out) <= 0):
        raise ComponentError("simulate: t_out must be a strictly increasing 1-D array")
    c = component
    p = c.parameter_vector(parameters)
    x = (c.start_vector(x0) if x0 is None or isinstance(x0, Mapping)
         else np.asarray(x0, float).copy())
    xd = (c.discrete_start_vector(xd0) if xd0 is None or isinstance(xd0, Mapping)
          else np.asarray(xd0, float).copy())
    if callable(inputs):
        u_of = inputs
    else:
        u_const = c.input_vector(inputs)
        u_of = lambda t: u_const  # noqa: E731

    if method == "cvodes":
        # one integrator on the unit interval: t = ta + tau * dt, dx/dtau = dt * f
        t, xs, xds, us, ps = c.symbols()
        S = ca.SX if c.sym == "SX" else ca.MX
        tau, ta_s, dt_s = S.sym("tau"), S.sym("ta"), S.sym("dt")
        dae = {"x": xs, "t": tau, "p": ca.vertcat(xds, us, ps, ta_s, dt_s),
               "ode": dt_s * c.f(ta_s + tau * dt_s, xs, xds, us, ps)}
        opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 10_000_000}
        integ = ca.integrator("F", "cvodes", dae, 0.0, [1.0], opts) if c.n_x else None

        def advance(x, xd, u, ta, tb):
            if integ is None:
                return x
            n = max(1, math.ceil((tb - ta) / max_step - 1e-9)) if max_step else 1
            for i in range(n):
                a, b_ = ta + (tb - ta) * i / n, ta + (tb - ta) * (i + 1) / n
                r = integ(x0=x, p=np.concatenate([xd, u, p, [a, b_ - a]]))
                x = np.asarray(r["xf"]).reshape(-1)
            return x
    elif method == "rk4":
        if not max_step:
            raise ComponentError("simulate: method 'rk4' needs max_step")
        step = rk4_step_function(c)
        du0 = np.zeros(c.n_u)

        def advance(x, xd, u, ta, tb):
            n = max(1, math.ceil((tb - ta) / max_step - 1e-9))
            h = (tb - ta) / n
            for i in range(n):
                x = np.asarray(step(ta + i * h, x, xd, u, du0, p, h)).reshape(-1)
            return x
    else:
        raise ComponentError(f"simulate: method must be 'cvodes' or 'rk4', found {method!r}")

    n = t_out.size
    X = np.empty((n, c.n_x))
    XD = np.empty((n, c.n_xd))
    Y = np.empty((n, c.n_y))
    X[0], XD[0] = x, xd
    Y[0] = c.evaluate_outputs(t_out[0], x, xd, u_of(t_out[0]), p)
    for k in range(1, n):
        ta, tb = t_out[k - 1], t_out[k]
        u = np.asarray(u_of(ta), float).reshape(-1)
        ticks = _ticks(c, p, ta, tb)
        # a tick that coincides with the interval start (to rounding) is the start
        ticks = [ta if abs(tt - ta) <= 1e-9 * (tb - ta) else tt for tt in ticks]
        bounds = sorted(set([ta, *ticks, tb]))
        for a, b_ in zip(bounds[:-1], bounds[1:]):
            if a in ticks:
                xd = c.discrete_update(a, x, xd, u, p)
            x = advance(x, xd, u, a, b_)
        X[k], XD[k] = x, xd
        Y[k] = c.evaluate_outputs(tb, x, xd, u_of(tb), p)
    return SimulationResult(c, t_out, X, XD, Y)


