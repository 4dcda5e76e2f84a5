"""Periodic solutions of forced ODEs by harmonic balance, and their Floquet multipliers.

A ``T``-periodic solution of ``x' = f(t, x, theta)`` is sought as a
trigonometric polynomial of degree ``H``. Its values at the ``N = 2H + 1``
equispaced nodes ``t_j = j T / N`` are the unknowns; derivatives come from the
exact spectral differentiation matrix of that polynomial, so the collocation
equations ``D X - f(t_j, X_j) = 0`` are harmonic balance with the nonlinear
terms evaluated in the time domain (alternating frequency/time) and aliasing
above ``H``. Optional constant unknowns ``theta`` come with as many extra
conditions on the nodal values (e.g. "the mean rotor position is zero", the
steady state of an integrating controller).

Stability follows from Floquet theory: the monodromy matrix is the
sensitivity of the one-period flow map, computed by CVODES with exact
(algorithmic) derivatives, and the same integration measures how well the
truncated series is periodic.

Example
-------
>>> import casadi as ca, numpy as np
>>> t, x, th = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("th", 0)
>>> rhs = ca.Function("f", [t, x, th], [ca.vertcat(x[1], -x[0] - 0.2 * x[1] + ca.cos(2 * t))])
>>> sys = PeriodicSystem(rhs, period=np.pi)
>>> sol = solve_periodic(sys, np.zeros((2, 5)), HarmonicBalance(harmonics=2))
>>> round(float(abs(sol.harmonic(1)[0])), 6)   # |X| = 1/|1 - 4 + 0.4i|
0.330409
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..models.component import ComponentError

__all__ = ["PeriodicSystem", "HarmonicBalance", "PeriodicSolution", "differentiation_matrix",
           "solve_periodic", "floquet_multipliers", "FloquetResult", "resample"]


@dataclass(frozen=True)
class PeriodicSystem:
    """``x' = rhs(t, x, theta)`` with period ``period``; ``theta`` fixed by ``conditions``.

    Parameters
    ----------
    rhs:
        CasADi function ``(t, x[n], theta[k]) -> xdot[n]``.
    period:
        The forcing period ``T`` (s).
    conditions:
        CasADi function ``(X[n x N], theta[k]) -> r[k]`` of the nodal values, or
        ``None`` when ``theta`` is empty.
    """

    rhs: ca.Function
    period: float
    conditions: ca.Function | None = None

    def __post_init__(self):
        if not isinstance(self.rhs, ca.Function) or self.rhs.n_in() != 3:
            raise ComponentError("PeriodicSystem.rhs: expected a casadi.Function (t, x, theta)")
        if not (math.isfinite(self.period) and self.period > 0):
            raise ComponentError(f"PeriodicSystem.period: expected > 0 s, found {self.period}")
        if self.n_theta and self.conditions is None:
            raise ComponentError(f"PeriodicSystem: {self.n_theta} constant unknown(s) theta need "
                                 f"as many conditions; found conditions=None")

    @property
    def n_x(self) -> int:
        return int(self.rhs.size1_in(1))

    @property
    def n_theta(self) -> int:
        return int(self.rhs.size1_in(2))


@dataclass(frozen=True)
class HarmonicBalance:
    """Numerics of :func:`solve_periodic`: ``harmonics`` (H) and the Newton solver.

    Example
    -------
    >>> HarmonicBalance(harmonics=8).nodes
    17
    """

    harmonics: int = 12
    tol: float = 1e-11
    max_iter: int = 60

    def __post_init__(self):
        if int(self.harmonics) != self.harmonics or self.harmonics < 1:
            raise ComponentError(f"HarmonicBalance.harmonics: expected an integer >= 1, "
                                 f"found {self.harmonics}")

    @property
    def nodes(self) -> int:
        return 2 * int(self.harmonics) + 1


@dataclass(frozen=True)
class PeriodicSolution:
    """Nodal values of a periodic solution: ``x[:, j]`` at ``t[j]``; ``theta``; residual."""

    t: np.ndarray
    x: np.ndarray
    theta: np.ndarray
    period: float
    residual: float

    def harmonic(self, k: int) -> np.ndarray:
        """Complex amplitude of harmonic ``k`` of each state.

        ``x(t) = Re(sum_k A_k exp(i k 2 pi t / T))`` with ``A_0`` the mean and
        ``A_k`` (``k > 0``) the one-sided amplitude returned here.
        """
        n = self.x.shape[1]
        c = np.fft.fft(self.x, axis=1) / n
        return c[:, k] * (2.0 if k > 0 else 1.0)

    def at(self, t: np.ndarray) -> np.ndarray:
        """The trigonometric interpolant at times ``t`` (shape ``(n_x, len(t))``)."""
        return resample(self.x, self.period, np.asarray(t, float))


def differentiation_matrix(n: int, period: float) -> np.ndarray:
    """Derivative of the degree-``(n-1)/2`` trigonometric interpolant at its ``n`` nodes (odd ``n``).

    Example
    -------
    >>> t = np.arange(5) * 2 * np.pi / 5
    >>> np.allclose(differentiation_matrix(5, 2 * np.pi) @ np.sin(t), np.cos(t))
    True
    """
    if n % 2 != 1 or n < 3:
        raise ComponentError(f"differentiation_matrix: expected an odd node count >= 3, found {n}")
    h = 2.0 * np.pi / n
    d = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            if i != j:
                k = i - j
                d[i, j] = 0.5 * (-1.0) ** k / np.sin(0.5 * k * h)
    return d * (2.0 * np.pi / period)


def resample(x_nodes: np.ndarray, period: float, t: np.ndarray) -> np.ndarray:
    """Evaluate the trigonometric interpolant of equispaced nodal values at ``t``."""
    x_nodes = np.atleast_2d(x_nodes)
    n = x_nodes.shape[1]
    c = np.fft.fft(x_nodes, axis=1) / n
    k = np.fft.fftfreq(n, d=1.0 / n)
    phase = np.exp(2j * np.pi * np.outer(k, t) / period)
    return np.real(c @ phase)


def solve_periodic(system: PeriodicSystem, x_guess: np.ndarray,
                   strategy: HarmonicBalance = HarmonicBalance(), *,
                   theta_guess: np.ndarray | None = None,
                   state_scale: np.ndarray | None = None) -> PeriodicSolution:
    """Harmonic-balance (trigonometric collocation) solution of ``system``.

    Parameters
    ----------
    system:
        The periodic problem.
    x_guess:
        Initial nodal values, shape ``(n_x, N)``; any other node count is
        resampled to ``N = 2H + 1``.
    strategy:
        Harmonic count and Newton tolerances.
    theta_guess:
        Initial constant unknowns (zeros by default).
    state_scale:
        Typical magnitude of each state (residuals are divided by
        ``scale * 2 pi / T``); by default the largest value of each row of the guess.

    Raises
    ------
    ComponentError
        If Newton's method does not reach ``strategy.tol`` (max-norm of the
        residual scaled by the state magnitude).
    """
    n_x, n_th, N = system.n_x, system.n_theta, strategy.nodes
    T = system.period
    x_guess = np.asarray(x_guess, float)
    if x_guess.ndim != 2 or x_guess.shape[0] != n_x:
        raise ComponentError(f"solve_periodic: x_guess: expected shape ({n_x}, N), "
                             f"found {x_guess.shape}")
    if x_guess.shape[1] != N:
        x_guess = resample(x_guess, T, np.arange(N) * T / N)
    th0 = np.zeros(n_th) if theta_guess is None else np.asarray(theta_guess, float).reshape(-1)
    times = np.arange(N) * T / N
    D = ca.DM(differentiation_matrix(N, T))
    X = ca.MX.sym("X", n_x, N)
    th = ca.MX.sym("theta", n_th)
    F = system.rhs.map(N)(ca.DM(times).T, X, ca.repmat(th, 1, N))
    # scale each state row by its typical magnitude in the guess (and its rate)
    scale = np.max(np.abs(x_guess), axis=1)
    scale = np.where(scale > 0.0, scale, 1.0) if state_scale is None else \
        np.asarray(state_scale, float).reshape(-1)
    rate = scale * 2.0 * np.pi / T
    res = ca.vec(ca.mtimes(ca.diag(ca.DM(1.0 / rate)), ca.mtimes(X, D.T) - F))
    if n_th:
        res = ca.vertcat(res, system.conditions(X, th))
    z = ca.vertcat(ca.vec(X), th)
    zfun = ca.Function("hb_residual", [z], [res])
    z0 = np.concatenate([x_guess.reshape(-1, order="F"), th0])
    rf = ca.rootfinder("hb", "newton", zfun, {"abstol": strategy.tol, "max_iter": strategy.max_iter,
                                             "error_on_fail": False})
    z_sol = np.asarray(rf(z0)).reshape(-1)
    r = float(np.max(np.abs(np.asarray(zfun(z_sol)))))
    if not np.isfinite(r) or r > 1e3 * strategy.tol:
        raise ComponentError(f"solve_periodic: Newton did not converge (scaled residual {r:.3e}, "
                             f"expected <= {1e3 * strategy.tol:.1e}) with {strategy.harmonics} "
                             f"harmonics")
    x = z_sol[:n_x * N].reshape((n_x, N), order="F")
    return PeriodicSolution(times, x, z_sol[n_x * N:], T, r)


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers of a periodic solution and how periodic the flow found it."""

    multipliers: np.ndarray
    monodromy: np.ndarray
    periodicity_error: float = field(default=float("nan"))

    @property
    def stable(self) -> bool:
        return bool(np.all(np.abs(self.multipliers) < 1.0))


def floquet_multipliers(system: PeriodicSystem, solution: PeriodicSolution, *,
                        rtol: float = 1e-10, atol: float = 1e-14) -> FloquetResult:
    """Monodromy matrix of ``system`` along ``solution`` (CVODES with exact sensitivities).

    The flow is integrated from the solution's state at ``t = 0`` over one
    period; ``periodicity_error`` is ``|x(T) - x(0)|`` relative to ``|x(0)|``
    (max-norm over states scaled by their orbit amplitude).
    """
    n_x = system.n_x
    t = ca.MX.sym("t")
    x = ca.MX.sym("x", n_x)
    th = ca.DM(solution.theta)
    tau = ca.MX.sym("tau")  # normalized time in [0, 1]
    T = solution.period
    ode = {"x": x, "t": tau, "ode": T * system.rhs(tau * T, x, th)}
    del t
    integ = ca.integrator("floquet", "cvodes", ode, 0.0, 1.0,
                          {"abstol": atol, "reltol": rtol, "max_num_steps": 200000})
    x0 = ca.MX.sym("x0", n_x)
    xf = integ(x0=x0)["xf"]
    jac = ca.Function("monodromy", [x0], [xf, ca.jacobian(xf, x0)])
    start = solution.x[:, 0]
    end, mono = (np.asarray(v) for v in jac(start))
    scale = np.maximum(np.max(np.abs(solution.x), axis=1), 1e-300)
    err = float(np.max(np.abs(end.reshape(-1) - start) / scale))
    return FloquetResult(np.linalg.eigvals(mono), mono, err)
