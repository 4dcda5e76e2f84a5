r"""Thermal-bend stability: Nyquist, the singular-value bound, dominant poles, maps.

The loop is :class:`~rotorcosim.models.thermal.loop.ThermalLoop` (paper eq 41–45).
At each rotor speed

* the Nyquist count of ``L(i omega)`` around ``+1`` over ``-inf < omega < inf``
  (:func:`~rotorcosim.optimization.nyquist.nyquist`, grid seeded at the thermal
  poles and at the rotor resonances ``Im(lambda_k) - Omega``) decides stability;
* the conservative bound of eq 44, ``sigma(B_T) sigma(B_j G_R) F_Rj < 1``, is
  evaluated on the same grid;
* the dominant closed-loop pole solves ``L(s) = 1``: a first estimate is the
  rightmost eigenvalue of the slow-time closed loop (modal thermal realization
  coupled with the rotor modes shifted by ``-i Omega``,
  :meth:`~rotorcosim.models.thermal.loop.ThermalLoop.closed_loop_matrix`;
  rotor modes the heat feedback leaves in place are skipped), refined by
  Newton's method on the exact (Bessel) characteristic equation. Its real part
  is the spiral growth rate (1/s), its imaginary part the rate (rad/s) at which
  the hot spot turns relative to the rotor; ``tests/test_thermal_spiral.py``
  compares both with a time-domain simulation of the composed components.

Threshold speeds (or seal parameters) are roots of the growth rate, a
continuous function, bracketed on a scan and found with ``scipy.optimize.brentq``.

Example
-------
>>> from rotorcosim.optimization.thermal_stability import example_loop, assess_stability
>>> loop = example_loop()
>>> res = assess_stability(loop, 300.0)
>>> res.stable, res.nyquist_encirclements
(True, 0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Literal, Sequence

import numpy as np
from scipy import optimize

from ..models.component import ComponentError
from ..models.thermal.heat_input import FrictionElement
from ..models.thermal.loop import (RotorMatrices, SVBound, ThermalLoop,
                                            bend_vector_from_nodes)
from ..models.thermal.section import ThermalSection

from .nyquist import NyquistResult, nyquist

__all__ = [
    "DominantPole",
    "StabilityResult",
    "SpeedMap",
    "ParameterMap",
    "assess_stability",
    "dominant_pole",
    "growth_rate",
    "speed_map",
    "threshold_speeds",
    "parameter_map",
    "critical_parameter",
    "NewkirkAngles",
    "newkirk_angles",
    "example_rotor",
    "example_loop",
]

SealParameter = Literal["friction_coefficient", "stiffness", "half_arc", "angle"]


@dataclass(frozen=True)
class DominantPole:
    """Dominant closed-loop pole of the thermal branch (rotor-frame ``s``, 1/s).

    ``estimate`` is the realization/frozen-gain value, ``s`` the Newton-refined
    root of ``L(s) = 1`` and ``residual = |1 - L(s)|``.
    """

    s: complex
    estimate: complex
    residual: float
    converged: bool

    @property
    def growth_rate(self) -> float:
        """``Re s`` (1/s): > 0 means a growing thermal spiral."""
        return float(self.s.real)

    @property
    def spiral_rate(self) -> float:
        """``Im s`` (rad/s): hot-spot drift relative to the rotor."""
        return float(self.s.imag)


@dataclass(frozen=True)
class StabilityResult:
    """Stability of the thermal loop at one speed."""

    speed_rad_s: float
    nyquist_encirclements: int
    stable: bool
    sv_bound_max: float
    sv_bound_satisfied: bool
    dominant_pole: complex | None = None
    pole: DominantPole | None = field(default=None, repr=False)
    nyquist: NyquistResult | None = field(default=None, repr=False)
    sv: SVBound | None = field(default=None, repr=False)


def _nyquist(loop: ThermalLoop, speed: float, **options) -> NyquistResult:
    centres, widths = loop.features(speed=speed)
    return nyquist(lambda w: loop.open_loop(w, speed=speed), features=centres, widths=widths,
                   critical_point=1.0, **options)


def dominant_pole(loop: ThermalLoop, speed: float, *, refine: bool = True,
                  max_iter: int = 30, tol: float = 1e-11) -> DominantPole:
    """Rightmost closed-loop pole at ``speed``.

    The estimate is the rightmost eigenvalue of
    :meth:`~rotorcosim.models.thermal.loop.ThermalLoop.closed_loop_matrix`
    (thermal realization coupled with the rotor modes; for rotors without modal
    data: the realization with the rotor/heat gain frozen at the pole,
    iterated). Newton's method on the exact ``L(s) = 1`` (Bessel conduction)
    then refines it.

    Parameters
    ----------
    loop:
        The thermal loop.
    speed:
        Rotor speed ``Omega`` (rad/s).
    refine:
        Newton-refine the estimate on the exact ``L(s) = 1``.
    max_iter, tol:
        Iteration cap and tolerance on ``|1 - L(s)|``.

    Example
    -------
    >>> loop = example_loop()
    >>> p = dominant_pole(loop, 300.0)
    >>> p.converged and p.growth_rate < 0
    True
    """
    real = loop.realization
    p, r = real.poles, real.residues
    scale = float(np.min(np.abs(p)))
    A = loop.closed_loop_matrix(speed=speed) if hasattr(loop, "closed_loop_matrix") else None
    if A is not None:
        ev = np.linalg.eigvals(A)
        # rotor modes the heat feedback does not reach (e.g. undamped shaft modes far
        # from the thermal band) stay at their open-loop place: not the thermal branch
        mu = np.diag(A)[p.size:]
        moved = np.min(np.abs(ev[:, None] - mu[None, :]), axis=1) > 1e-7 * (np.abs(ev) + scale)
        cand = ev[moved] if np.any(moved) else ev
        s = complex(cand[np.argmax(cand.real)])
    else:
        ones = np.ones(p.size)
        s = 0.0 + 0.0j
        for _ in range(50):
            g = complex(loop.heat_gain(np.array(s), speed=speed))
            ev = np.linalg.eigvals(np.diag(p).astype(complex) + g * np.outer(r, ones))
            s_new = complex(ev[np.argmax(ev.real)])
            done = abs(s_new - s) < 1e-12 * (abs(s_new) + scale)
            s = s_new
            if done:
                break
    estimate = s
    def f(z):
        return 1.0 - complex(loop.characteristic(np.array(z), speed=speed))

    res = abs(f(s))
    converged = res < tol
    if refine and not converged:
        z = s
        lim = 0.1 * (abs(estimate.real) + scale)
        for _ in range(max_iter):
            fz = f(z)
            h = 1e-7 * (abs(z) + scale)
            dfz = (f(z + h) - f(z - h)) / (2 * h)
            if dfz == 0:
                break
            step = fz / dfz
            if abs(step) > lim:          # stay on the branch of the estimate
                step *= lim / abs(step)
            z = z - step
            if abs(f(z)) < tol:
                break
        rz = abs(f(z))
        if rz < res:
            s, res = z, rz
        converged = res < max(tol, 1e-8)
    return DominantPole(s=complex(s), estimate=complex(estimate), residual=float(res),
                        converged=bool(converged))


def growth_rate(loop: ThermalLoop, speed: float) -> float:
    """``Re`` of the dominant pole (1/s); the continuous stability margin.

    Example
    -------
    >>> growth_rate(example_loop(), 300.0) < 0
    True
    """
    return dominant_pole(loop, speed).growth_rate


def assess_stability(loop: ThermalLoop, speed: float, *, with_pole: bool = True,
                     keep_curves: bool = True, **nyquist_options) -> StabilityResult:
    """Nyquist count, eq-44 bound and dominant pole at one speed.

    Parameters
    ----------
    loop:
        The thermal loop.
    speed:
        Rotor speed (rad/s).
    with_pole:
        Also compute the dominant pole.
    keep_curves:
        Keep the Nyquist locus and the bound curves in the result.
    **nyquist_options:
        Passed to :func:`~rotorcosim.optimization.nyquist.nyquist`.

    Example
    -------
    >>> res = assess_stability(example_loop(), 300.0)
    >>> res.sv_bound_max > 0
    True
    """
    speed = float(speed)
    if not math.isfinite(speed):
        raise ComponentError(f"thermal stability: speed: expected a finite value, found {speed}")
    nq = _nyquist(loop, speed, **nyquist_options)
    sv = loop.sv_bound(nq.omega, speed=speed)
    pole = dominant_pole(loop, speed) if with_pole else None
    return StabilityResult(
        speed_rad_s=speed,
        nyquist_encirclements=nq.encirclements,
        stable=nq.stable,
        sv_bound_max=sv.maximum,
        sv_bound_satisfied=sv.satisfied,
        dominant_pole=None if pole is None else pole.s,
        pole=pole,
        nyquist=nq if keep_curves else None,
        sv=sv if keep_curves else None,
    )


@dataclass(frozen=True)
class SpeedMap:
    """Stability over a set of speeds (arrays aligned with ``speeds``)."""

    speeds: np.ndarray
    encirclements: np.ndarray
    stable: np.ndarray
    sv_bound_max: np.ndarray
    growth_rate: np.ndarray
    spiral_rate: np.ndarray
    results: tuple[StabilityResult, ...] = field(repr=False)

    @property
    def unstable_speeds(self) -> np.ndarray:
        return self.speeds[~self.stable]


def speed_map(loop: ThermalLoop, speeds: Sequence[float], *, with_pole: bool = True,
              **nyquist_options) -> SpeedMap:
    """:func:`assess_stability` at each speed (curves not kept).

    Example
    -------
    >>> m = speed_map(example_loop(), [200.0, 400.0])
    >>> m.stable.tolist()
    [True, True]
    """
    speeds = np.asarray(speeds, float).reshape(-1)
    results = tuple(assess_stability(loop, w, with_pole=with_pole, keep_curves=False,
                                     **nyquist_options) for w in speeds)
    pole = [r.dominant_pole if r.dominant_pole is not None else complex("nan+nanj")
            for r in results]
    return SpeedMap(
        speeds=speeds,
        encirclements=np.array([r.nyquist_encirclements for r in results]),
        stable=np.array([r.stable for r in results]),
        sv_bound_max=np.array([r.sv_bound_max for r in results]),
        growth_rate=np.array([p.real for p in pole]),
        spiral_rate=np.array([p.imag for p in pole]),
        results=results,
    )


def _brackets(f, grid):
    vals = np.array([f(x) for x in grid])
    idx = np.where(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)[0]
    return vals, [(grid[i], grid[i + 1]) for i in idx]


def threshold_speeds(loop: ThermalLoop, speed_range: tuple[float, float], *,
                     n_scan: int = 41, xtol: float = 1e-6) -> np.ndarray:
    """Speeds where the dominant thermal pole crosses the imaginary axis.

    Scans the growth rate on ``n_scan`` speeds, brackets sign changes and
    refines each with ``brentq`` (``xtol`` relative to the speed).

    Example
    -------
    >>> loop = example_loop(stiffness=4e6)
    >>> th = threshold_speeds(loop, (100.0, 1000.0), n_scan=10)
    >>> th.size >= 1
    True
    """
    lo, hi = (float(v) for v in speed_range)
    if not (0 <= lo < hi and math.isfinite(hi)):
        raise ComponentError(f"thermal stability: speed_range: expected 0 <= lo < hi, "
                             f"found {speed_range!r}")
    grid = np.linspace(lo, hi, int(n_scan))
    f = lambda w: growth_rate(loop, w)  # noqa: E731
    _, br = _brackets(f, grid)
    return np.array([optimize.brentq(f, a, b, xtol=xtol * b, rtol=1e-12) for a, b in br])


def _with_parameter(loop: ThermalLoop, name: str, value: float) -> ThermalLoop:
    if name == "station":
        raise ComponentError("thermal stability: use parameter_map with a loop factory for the "
                             "axial position (it changes the rotor's bend vector and station)")
    src = loop.source
    if not isinstance(src, FrictionElement):
        raise ComponentError(f"thermal stability: {name}: the loop's source is not a "
                             f"FrictionElement; use parameter_map with a loop factory")
    allowed = ("friction_coefficient", "stiffness", "half_arc", "angle")
    if name not in allowed:
        raise ComponentError(f"thermal stability: parameter: expected one of {allowed}, "
                             f"found {name!r}")
    return loop.replace(source=replace(src, **{name: float(value)}))


@dataclass(frozen=True)
class ParameterMap:
    """Growth rate and stability over parameter values x speeds."""

    parameter: str
    values: np.ndarray
    speeds: np.ndarray
    growth_rate: np.ndarray      # (len(values), len(speeds))
    stable: np.ndarray           # Nyquist verdict, same shape
    encirclements: np.ndarray


def parameter_map(loop: ThermalLoop | Callable[[float], ThermalLoop],
                  parameter: SealParameter | str,
                  values: Sequence[float], speeds: Sequence[float]) -> ParameterMap:
    """Stability over a seal parameter (or any loop factory) and speed.

    ``loop`` is either a loop whose source is a
    :class:`~rotorcosim.models.thermal.heat_input.FrictionElement` (``parameter``
    one of ``friction_coefficient, stiffness, half_arc, angle``) or a callable
    ``value -> ThermalLoop`` (e.g. for the axial position of the seal, which
    changes the rotor's station and bend vector); ``parameter`` then only
    labels the result.

    Example
    -------
    >>> m = parameter_map(example_loop(), "friction_coefficient", [0.1, 0.2], [300.0])
    >>> m.growth_rate.shape
    (2, 1)
    """
    values = np.asarray(values, float).reshape(-1)
    speeds = np.asarray(speeds, float).reshape(-1)
    make = loop if callable(loop) and not isinstance(loop, ThermalLoop) else \
        (lambda v: _with_parameter(loop, parameter, v))
    gr = np.empty((values.size, speeds.size))
    st = np.empty(gr.shape, dtype=bool)
    enc = np.empty(gr.shape, dtype=int)
    for i, v in enumerate(values):
        lp = make(v)
        for j, w in enumerate(speeds):
            r = assess_stability(lp, w, keep_curves=False)
            gr[i, j] = r.dominant_pole.real
            st[i, j] = r.stable
            enc[i, j] = r.nyquist_encirclements
    return ParameterMap(parameter=parameter, values=values, speeds=speeds, growth_rate=gr,
                        stable=st, encirclements=enc)


def critical_parameter(loop: ThermalLoop | Callable[[float], ThermalLoop],
                       parameter: SealParameter | str,
                       bracket: tuple[float, float], *, speed: float,
                       xtol: float = 1e-8) -> float:
    """Parameter value at which the growth rate crosses zero (``brentq`` in ``bracket``).

    Example
    -------
    >>> k = critical_parameter(example_loop(), "stiffness", (1e5, 1e9), speed=450.0)
    >>> k > 1e5
    True
    """
    make = loop if callable(loop) and not isinstance(loop, ThermalLoop) else \
        (lambda v: _with_parameter(loop, parameter, v))
    f = lambda v: growth_rate(make(v), speed)  # noqa: E731
    a, b = (float(v) for v in bracket)
    fa, fb = f(a), f(b)
    if np.sign(fa) == np.sign(fb):
        raise ComponentError(f"thermal stability: bracket {bracket} of {parameter}: growth "
                             f"rate has the same sign at both ends ({fa:.3g}, {fb:.3g})")
    return float(optimize.brentq(f, a, b, xtol=xtol * max(abs(a), abs(b)), rtol=1e-12))


@dataclass(frozen=True)
class NewkirkAngles:
    """Rotor-frame angles (rad) relative to an imposed bend ``psi = 1`` (at angle 0).

    ``high_spot``: forward orbit at the seal, ``arg(eps_F)``; ``hot_spot``: the
    heat input, ``arg(W)``; ``new_bend``: the thermal bend it produces,
    ``arg(L)``; ``gain``: ``|L|``. At ``omega = 0`` (synchronous) below the first
    critical speed all three are near 0 — the new bend adds to the old one;
    above it they lag by about 180 deg and oppose it.
    """

    speeds: np.ndarray
    omega: float
    high_spot: np.ndarray
    hot_spot: np.ndarray
    new_bend: np.ndarray
    gain: np.ndarray


def newkirk_angles(loop: ThermalLoop, speeds: Sequence[float], *,
                   omega: float = 0.0) -> NewkirkAngles:
    """High spot, hot spot and new bend of the loop at perturbation ``omega``.

    Example
    -------
    >>> a = newkirk_angles(example_loop(), [300.0, 900.0])
    >>> np.degrees(a.high_spot).round(0).tolist()
    [-0.0, -179.0]
    """
    speeds = np.asarray(speeds, float).reshape(-1)
    hs, hot, nb, gain = [], [], [], []
    for w in speeds:
        Z = loop.bend_response(np.array([1j * (w + omega)]), w)[0]
        eps_F = 0.5 * (Z[0] + 1j * Z[1])
        W = complex(loop.heat_gain(np.array(1j * omega), speed=w))
        L = complex(loop.open_loop(np.array([omega]), speed=w)[0])
        hs.append(np.angle(eps_F))
        hot.append(np.angle(W))
        nb.append(np.angle(L))
        gain.append(abs(L))
    return NewkirkAngles(speeds=speeds, omega=float(omega), high_spot=np.array(hs),
                         hot_spot=np.array(hot), new_bend=np.array(nb), gain=np.array(gain))


# -- example system ---------------------------------------------------------------
def example_rotor(*, length: float = 0.6, radius: float = 0.015, disk_mass: float = 2.0,
                  bearing_stiffness: float = 5e6, damping_ratio_bearing: float = 0.02,
                  n_elements: int = 6, youngs_modulus: float = 2.1e11,
                  density: float = 7850.0) -> RotorMatrices:
    """A uniform steel shaft with a central disk on two isotropic bearings.

    Euler–Bernoulli elements (Hermite cubics, consistent mass) in eq-31 ordering,
    bearings at the end nodes (stiffness ``bearing_stiffness``, damping for
    ``damping_ratio_bearing`` of the rigid-support first mode), a disk of
    ``disk_mass`` (thin, polar inertia ``m R_d^2 / 2`` with ``R_d = 4 radius``)
    at mid-span, where the heat source and the bend sit. An explicit example
    for tests and notebooks; the package's rotor FE model is
    :mod:`rotorcosim.models.rotor`.

    Example
    -------
    >>> rot = example_rotor()
    >>> rot.n_nodes, rot.station
    (7, 3)
    """
    if n_elements % 2:
        raise ComponentError(f"example rotor: n_elements: expected an even number, "
                             f"found {n_elements}")
    E, rho = youngs_modulus, density
    A = math.pi * radius**2
    Iy = math.pi * radius**4 / 4
    le = length / n_elements
    N = n_elements + 1
    ke = E * Iy / le**3 * np.array([[12, 6 * le, -12, 6 * le],
                                    [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                                    [-12, -6 * le, 12, -6 * le],
                                    [6 * le, 2 * le**2, -6 * le, 4 * le**2]])
    me = rho * A * le / 420 * np.array([[156, 22 * le, 54, -13 * le],
                                        [22 * le, 4 * le**2, 13 * le, -3 * le**2],
                                        [54, 13 * le, 156, -22 * le],
                                        [-13 * le, -3 * le**2, -22 * le, 4 * le**2]])
    Kp = np.zeros((2 * N, 2 * N))
    Mp = np.zeros((2 * N, 2 * N))
    for e in range(n_elements):
        i = slice(2 * e, 2 * e + 4)
        Kp[i, i] += ke
        Mp[i, i] += me
    mid = n_elements // 2
    Rd = 4 * radius
    Ip = disk_mass * Rd**2 / 2
    Id = Ip / 2
    Mp[2 * mid, 2 * mid] += disk_mass
    Mp[2 * mid + 1, 2 * mid + 1] += Id
    Jp = np.zeros((2 * N, 2 * N))
    Jp[2 * mid + 1, 2 * mid + 1] = Ip
    KBp = np.zeros((2 * N, 2 * N))
    for node in (0, N - 1):
        KBp[2 * node, 2 * node] = bearing_stiffness
    m_tot = disk_mass + rho * A * length
    c_b = damping_ratio_bearing * 2 * math.sqrt(bearing_stiffness * m_tot / 2)
    CBp = KBp * (c_b / bearing_stiffness)
    I2 = np.eye(2)
    Z = np.zeros_like(Jp)
    G = np.block([[Z, Jp], [-Jp, Z]])
    node_z = np.linspace(0.0, length, N)
    return RotorMatrices(M=np.kron(I2, Mp), C=np.kron(I2, CBp), G=G, K_B=np.kron(I2, KBp),
                         K_R=np.kron(I2, Kp), d=bend_vector_from_nodes(node_z, mid),
                         station=mid)


def example_loop(*, friction_coefficient: float | None = None, stiffness: float | None = None,
                 section: ThermalSection | None = None, **rotor_options) -> ThermalLoop:
    """:func:`example_rotor` with the ``[seal]`` friction element and ``[thermal]`` section.

    ``friction_coefficient`` and ``stiffness`` override the table values;
    ``rotor_options`` go to :func:`example_rotor`.

    Example
    -------
    >>> example_loop().source.stiffness
    100000.0
    """
    sec = section if section is not None else ThermalSection.from_table1()
    over = {k: v for k, v in (("friction_coefficient", friction_coefficient),
                              ("stiffness", stiffness)) if v is not None}
    seal = FrictionElement.from_table1(strip_length=sec.strip_length,
                                       rotor_radius=sec.outer_radius, **over)
    return ThermalLoop(sec, seal, example_rotor(**rotor_options))
