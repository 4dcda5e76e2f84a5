"""Digital PID position controller of the AMB, with gains placed from (omega_n, zeta).

Signal path per axis (x and y alike)::

    x_meas -> sensor (first-order lag, omega_s) -> sampler (period Ts)
           -> PID + synchronous counter-force feedforward -> radial current limit
           -> zero-order hold -> ix_ref            (to the actuator's amplifiers)

Discrete PID at the ticks ``t_k = k Ts`` (error ``e_k = -x_k``, reference at the centre)::

    u_k   = kp e_k + I_k + kd (e_k - e_{k-1}) / Ts + i_cf,k
    i_k   = clamp(|u_k|, i_c,max) u_k / |u_k|                 (both axes; smooth corner)
    I_k+1 = I_k + ki Ts e_k + (Ts / T_aw) (i_k - u_k)          (back-calculation anti-windup)

so ``C(z) = kp + ki Ts / (z - 1) + kd (1 - 1/z) / Ts``. The synchronous
counter-force (section 3.6, point 2.2) is a feedforward current
``(F_cf / k_i) [cos(angle + phi_cf), sin(angle + phi_cf)]``: with
``phi_cf = unbalance_phase + pi`` it opposes the unbalance force
``m e Omega^2 [cos(angle + unbalance_phase), ...]``. It is sampled like the
rest of the controller, so the applied force lags by the hold (``Omega Ts / 2``)
and the amplifier; an optimized phase absorbs both.

Gains (:func:`pid_gains`): the closed loop of a rigid rotor of mass ``m`` on the
linearized actuator ``f = k_i i + k_s x``, including the sensor and amplifier
lags and the sample-and-hold, has its dominant pole pair placed exactly at
``s0 = omega_n (-zeta ± i sqrt(1 - zeta^2))``::

    m s0^2 - k_s + k_i H(s0) C(exp(s0 Ts)) = 0,
    H(s) = omega_a/(s + omega_a) * omega_s/(s + omega_s) * (1 - exp(-s Ts)) / (s Ts)

(the sampled loop's aliasing terms are below 1e-3 of the baseband term for
Table 1; the exact sampled loop lands within 1e-5 of the target). The lags
matter: with ``k_s`` about 12 ``m omega_n^2`` the textbook gains
``kp = (m omega_n^2 + k_s)/k_i``, ``kd = 2 zeta omega_n m / k_i`` that ignore
them leave this loop unstable. The amplifier itself is in the actuator
component; ``plant_amplifier_bandwidth`` is the controller's design model of it.
The integral gain ``ki = omega_i m omega_n^2 / k_i`` gives a slow
real pole near ``-omega_i`` that removes the sag under the 32 N rotor weight;
``kp`` and ``kd`` are solved with ``ki`` included, so it does not move the
300 rad/s mode. The design runs inside the component on its tunable
parameters (``omega_n``, ``zeta``...), so changing them between steps changes
the gains; ``kp_override`` etc. (>= 0) replace a derived gain.

Example
-------
>>> from rotorcosim.models.bearings.amb_controller import pid_gains
>>> g = pid_gains(300.0, 0.2, 241.0, 3.5e6, 3.25)   # ideal continuous PD(I)
>>> round(g.kp * 241.0 - 3.5e6), round(g.kd * 241.0 / 3.25, 3)
(292500, 120.0)
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass
from typing import Mapping

import casadi as ca

from ..component import Component, ComponentBuilder, ComponentError
from ..table1 import Table1Section
from .linear import first_order_lag_rate, first_order_lag_response
from .smooth import smooth_vector_clamp

__all__ = ["PIDGains", "pid_gains", "pid_gain_expressions", "active_gain", "controller_gains",
           "sample_hold_response", "controller_frequency_response", "amb_controller"]


class _Cx:
    """Complex number with real and imaginary parts that may be CasADi expressions."""

    __slots__ = ("re", "im")

    def __init__(self, re, im=0.0):
        self.re, self.im = re, im

    @staticmethod
    def of(v):
        return v if isinstance(v, _Cx) else _Cx(v, 0.0)

    def __add__(self, o):
        o = _Cx.of(o)
        return _Cx(self.re + o.re, self.im + o.im)

    __radd__ = __add__

    def __sub__(self, o):
        o = _Cx.of(o)
        return _Cx(self.re - o.re, self.im - o.im)

    def __rsub__(self, o):
        return _Cx.of(o) - self

    def __mul__(self, o):
        o = _Cx.of(o)
        return _Cx(self.re * o.re - self.im * o.im, self.re * o.im + self.im * o.re)

    __rmul__ = __mul__

    def __truediv__(self, o):
        if not isinstance(o, _Cx):  # real divisor (also inf: a dropped lag)
            return _Cx(self.re / o, self.im / o)
        d = o.re * o.re + o.im * o.im
        return _Cx((self.re * o.re + self.im * o.im) / d, (self.im * o.re - self.re * o.im) / d)

    def __rtruediv__(self, o):
        return _Cx.of(o) / self

    def exp(self):
        m = ca.exp(self.re)
        return _Cx(m * ca.cos(self.im), m * ca.sin(self.im))


def _pid_terms(z, T):
    """Integral (per unit ``ki``) and derivative operators of the discrete PID at ``z``.

    The update of :func:`amb_controller` (``I_k+1 = I_k + ki T e_k``, derivative
    ``(e_k - e_k-1) / T``) in the z-domain: ``T / (z - 1)`` and ``(1 - 1/z) / T``.
    """
    return T / (z - 1.0), (1.0 - 1.0 / z) / T


def pid_gain_expressions(omega_n, zeta, current_gain, negative_stiffness, mass, *,
                         sample_period, sensor_bandwidth, amplifier_bandwidth,
                         integral_frequency):
    """``(kp, ki, kd)`` placing the dominant closed-loop pair at ``omega_n``, ``zeta``.

    Arguments may be floats or CasADi expressions (the component calls it on
    its parameter symbols). ``sample_period = 0`` (a float) gives the
    continuous-time PID ``kp + ki/s + kd s``; infinite bandwidths drop the lags.

    Example
    -------
    >>> kp, ki, kd = pid_gain_expressions(300.0, 0.2, 241.0, 0.0, 3.25, sample_period=0.0,
    ...     sensor_bandwidth=math.inf, amplifier_bandwidth=math.inf, integral_frequency=0.0)
    >>> round(kp * 241.0 / 3.25), round(kd * 241.0 / 3.25)
    (90000, 120)
    """
    s0 = _Cx(-zeta * omega_n, omega_n * ca.sqrt(1.0 - zeta * zeta))
    # inverse of the sensor and amplifier lags: (1 + s/omega_s)(1 + s/omega_a)
    inv_h = (1.0 + s0 / sensor_bandwidth) * (1.0 + s0 / amplifier_bandwidth)
    ki = integral_frequency * mass * omega_n * omega_n / current_gain
    continuous = isinstance(sample_period, (int, float)) and sample_period == 0
    if continuous:
        integral = ki / s0
        dterm = s0
    else:
        T = sample_period
        z0 = (s0 * T).exp()
        inv_h = inv_h * (s0 * T) / (1.0 - 1.0 / z0)  # 1 / ZOH(s0)
        i_per_ki, dterm = _pid_terms(z0, T)
        integral = ki * i_per_ki
    c_req = (negative_stiffness - mass * s0 * s0) * inv_h / current_gain
    rest = c_req - integral
    kd = rest.im / dterm.im
    kp = rest.re - kd * dterm.re
    return kp, ki, kd


@dataclass(frozen=True)
class PIDGains:
    """PID gains of one axis and what they mean for the levitated rigid rotor.

    Attributes
    ----------
    kp, ki, kd:
        Proportional (A/m), integral (A/(m.s)) and derivative (A.s/m) gains.
    omega_n, zeta:
        The dominant closed-loop pole pair they place.
    static_stiffness:
        ``kp k_i - k_s`` (N/m): stiffness against a static load before the
        integrator acts.
    gravity_sag:
        ``m g / static_stiffness`` (m) for ``g = 9.81 m/s^2``: the sag under the
        rotor weight that the integrator then removes.
    weight_current:
        ``m g / k_i`` (A): the integrator's steady y current holding the weight.
    """

    kp: float
    ki: float
    kd: float
    omega_n: float
    zeta: float
    static_stiffness: float
    gravity_sag: float
    weight_current: float


def pid_gains(omega_n: float, zeta: float, current_gain: float, negative_stiffness: float,
              mass: float, *, sample_period: float = 0.0, sensor_bandwidth: float = math.inf,
              amplifier_bandwidth: float = math.inf,
              integral_frequency: float = 0.0) -> PIDGains:
    """Design the PID gains for ``omega_n`` (rad/s) and ``zeta`` of a levitated rigid rotor.

    Parameters
    ----------
    omega_n, zeta:
        Wanted natural frequency (rad/s) and damping ratio (0 < zeta < 1).
    current_gain, negative_stiffness:
        Actuator linearization ``k_i`` (N/A) and ``k_s`` (N/m).
    mass:
        Rotor mass carried by the bearing, kg.
    sample_period:
        Controller sample period, s (0: continuous-time controller).
    sensor_bandwidth, amplifier_bandwidth:
        First-order lag corners, rad/s (``inf``: ideal).
    integral_frequency:
        ``omega_i`` in ``ki = omega_i m omega_n^2 / k_i``, rad/s (0: PD).

    Example
    -------
    >>> g = pid_gains(300.0, 0.2, 241.0, 3.5e6, 3.25, sample_period=1e-4,
    ...               sensor_bandwidth=3.1e4, amplifier_bandwidth=1.26e4, integral_frequency=30.0)
    >>> 1.0e4 < g.kp < 2.0e4 and g.ki > 0 and g.kd > 0
    True
    """
    checks = (("omega_n", omega_n, 0.0, math.inf), ("zeta", zeta, 0.0, 1.0),
              ("current_gain", current_gain, 0.0, math.inf), ("mass", mass, 0.0, math.inf))
    for name, v, lo, hi in checks:
        if not (isinstance(v, (int, float)) and lo < v < hi):
            raise ComponentError(f"pid_gains: {name}: expected a value in ({lo}, {hi}), found {v!r}")
    for name, v in (("sample_period", sample_period), ("integral_frequency", integral_frequency)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise ComponentError(f"pid_gains: {name}: expected a finite value >= 0, found {v!r}")
    for name, v in (("sensor_bandwidth", sensor_bandwidth),
                    ("amplifier_bandwidth", amplifier_bandwidth)):
        if not (isinstance(v, (int, float)) and v > 0):
            raise ComponentError(f"pid_gains: {name}: expected a value > 0 (or inf), found {v!r}")
    kp, ki, kd = (float(v) for v in pid_gain_expressions(
        float(omega_n), float(zeta), float(current_gain), float(negative_stiffness),
        float(mass), sample_period=float(sample_period),
        sensor_bandwidth=float(sensor_bandwidth), amplifier_bandwidth=float(amplifier_bandwidth),
        integral_frequency=float(integral_frequency)))
    k_static = kp * current_gain - negative_stiffness
    if not k_static > 0:
        raise ComponentError(
            f"pid_gains: omega_n={omega_n}, zeta={zeta} need kp = {kp:.4g} A/m, which leaves a "
            f"static stiffness kp*k_i - k_s = {k_static:.4g} N/m <= 0 (unstable); expected > 0"
        )
    return PIDGains(kp=kp, ki=ki, kd=kd, omega_n=float(omega_n), zeta=float(zeta),
                    static_stiffness=k_static, gravity_sag=mass * 9.81 / k_static,
                    weight_current=mass * 9.81 / current_gain)


def active_gain(override, derived):
    """The gain the controller runs with: ``override`` where it is >= 0, else ``derived``.

    Floats or CasADi expressions (the component calls it on its parameter symbols).

    Example
    -------
    >>> active_gain(-1.0, 5.0), active_gain(2.0, 5.0)
    (5.0, 2.0)
    """
    if isinstance(override, (int, float)) and isinstance(derived, (int, float)):
        return float(override) if override >= 0 else float(derived)
    return ca.if_else(override >= 0, override, derived)


def _derived_gains(v: Mapping[str, float]):
    return pid_gain_expressions(v["omega_n"], v["zeta"], v["plant_current_gain"],
                                v["plant_negative_stiffness"], v["plant_mass"],
                                sample_period=v["sample_period"],
                                sensor_bandwidth=v["sensor_bandwidth"],
                                amplifier_bandwidth=v["plant_amplifier_bandwidth"],
                                integral_frequency=v["integral_frequency"])


def controller_gains(values: Mapping[str, float]) -> tuple[float, float, float]:
    """Active ``(kp, ki, kd)`` of a controller with parameter ``values`` (component names).

    Example
    -------
    >>> c = amb_controller()
    >>> v = {q.name: q.value for q in c.parameters}
    >>> kp, ki, kd = controller_gains({**v, "kp_override": 1.0e4})
    >>> kp
    10000.0
    """
    derived = _derived_gains(values)
    return tuple(float(active_gain(float(values[f"{n}_override"]), float(d)))
                 for n, d in zip(("kp", "ki", "kd"), derived))


def sample_hold_response(sample_period: float, omega: float) -> complex:
    """First-harmonic gain of the zero-order hold, ``(1 - exp(-i omega Ts)) / (i omega Ts)``."""
    s = 1j * omega * sample_period
    return (1.0 - cmath.exp(-s)) / s if s != 0 else 1.0 + 0j


def controller_frequency_response(values: Mapping[str, float], omega: float) -> complex:
    """Current demand per metre of displacement, ``-i_ref / x``, at ``omega`` (A/m).

    The sensor lag and the sampled PID ``C(z) = kp + ki Ts / (z - 1) + kd (1 - 1/z) / Ts``
    at ``z = exp(i omega Ts)`` with the active gains (:func:`controller_gains`); the
    hold (:func:`sample_hold_response`) is not included. ``values``: the
    component's parameter values.

    Example
    -------
    >>> c = amb_controller()
    >>> G = controller_frequency_response({q.name: q.value for q in c.parameters}, 1000.0)
    >>> G.real > 0 and G.imag > 0
    True
    """
    Ts = values["sample_period"]
    kp, ki, kd = controller_gains(values)
    z = cmath.exp(1j * omega * Ts)
    integral, dterm = _pid_terms(z, Ts)
    C = kp + ki * integral + kd * dterm
    return C * first_order_lag_response(values["sensor_bandwidth"], omega)


def amb_controller(name: str = "amb_controller", *,
                   parameters: Mapping[str, float] | None = None) -> Component:
    """Build the digital PID AMB controller component (both axes).

    Parameters
    ----------
    name:
        Component name.
    parameters:
        Overrides of the defaults of ``[amb_controller]`` in ``table1.toml``.

    Notes
    -----
    Inputs ``x_meas``, ``y_meas`` (m, displacement at the sensor), ``angle``
    (rad, keyphasor for the counter-force); outputs ``ix_ref``, ``iy_ref`` (A)
    and the active gains ``kp``, ``ki``, ``kd``. Clocked by ``sample_period``.
    The integrator starts from ``integral_start_x``/``_y`` (A) at the first tick:
    ``m g / k_i`` in y starts a rotor already levitated against its weight.

    Example
    -------
    >>> c = amb_controller()
    >>> c.clock.period_parameter, [o.name for o in c.outputs][:2]
    ('sample_period', ['ix_ref', 'iy_ref'])
    """
    t1 = Table1Section("amb_controller")
    b = ComponentBuilder(name, description="digital PID AMB position controller with "
                         "synchronous counter-force feedforward")
    Ts = t1.parameter(b, "sample_period", unit="s", description="controller sample period",
                      bounds=(1e-7, 1.0))
    w_s = t1.parameter(b, "sensor_bandwidth", unit="rad/s",
                       description="displacement sensor bandwidth (first-order lag)",
                       bounds=(1e-3, 1e9))
    wn = t1.parameter(b, "omega_n", unit="rad/s", description="closed-loop natural frequency",
                      bounds=(1e-3, 1e6), tunable=True)
    zeta = t1.parameter(b, "zeta", unit="1", description="closed-loop damping ratio",
                        bounds=(1e-3, 0.99), tunable=True)
    w_i = t1.parameter(b, "integral_frequency", unit="rad/s",
                       description="integral gain as ki = omega_i m omega_n^2 / k_i",
                       bounds=(0.0, 1e4), tunable=True)
    m = t1.parameter(b, "plant_mass", unit="kg", description="design model: rotor mass at the AMB",
                     bounds=(1e-6, 1e6), tunable=True)
    k_i = t1.parameter(b, "plant_current_gain", unit="N/A",
                       description="design model: actuator current gain k_i", bounds=(1e-6, 1e9),
                       tunable=True)
    k_s = t1.parameter(b, "plant_negative_stiffness", unit="N/m",
                       description="design model: actuator negative stiffness k_s",
                       bounds=(0.0, 1e12), tunable=True)
    w_a = t1.parameter(b, "plant_amplifier_bandwidth", unit="rad/s",
                       description="design model: amplifier bandwidth", bounds=(1e-3, 1e9),
                       tunable=True)
    kp_o = t1.parameter(b, "kp_override", unit="A/m",
                        description="proportional gain if >= 0 (negative: derived)", tunable=True)
    ki_o = t1.parameter(b, "ki_override", unit="A/m.s",
                        description="integral gain if >= 0 (negative: derived)", tunable=True)
    kd_o = t1.parameter(b, "kd_override", unit="A.s/m",
                        description="derivative gain if >= 0 (negative: derived)", tunable=True)
    i_lim = t1.parameter(b, "max_control_current", unit="A",
                         description="limit of the control-current vector (radial force limit)",
                         bounds=(1e-6, 1e6), tunable=True)
    t_aw = t1.parameter(b, "anti_windup_time", unit="s",
                        description="back-calculation time constant of the anti-windup",
                        bounds=(1e-7, 1e3), tunable=True)
    f_cf = t1.parameter(b, "counter_force_amplitude", unit="N",
                        description="synchronous counter-force amplitude", bounds=(0.0, 1e6),
                        tunable=True)
    phi_cf = t1.parameter(b, "counter_force_phase", unit="rad",
                          description="counter-force phase relative to the rotor angle",
                          tunable=True)
    int_x0 = t1.parameter(b, "integral_start_x", unit="A",
                          description="integrator current at the first tick, x")
    int_y0 = t1.parameter(b, "integral_start_y", unit="A",
                          description="integrator current at the first tick, y")

    x_meas = b.input("x_meas", unit="m", description="measured rotor displacement, x")
    y_meas = b.input("y_meas", unit="m", description="measured rotor displacement, y")
    angle = b.input("angle", unit="rad", description="rotor angle (keyphasor)")

    xf = b.state("x_sensor", unit="m", description="sensor output, x", nominal=1e-4)
    yf = b.state("y_sensor", unit="m", description="sensor output, y", nominal=1e-4)
    b.der(xf, first_order_lag_rate(w_s, x_meas, xf))
    b.der(yf, first_order_lag_rate(w_s, y_meas, yf))

    ix_out = b.discrete_state("ix_hold", unit="A", description="held current demand, x")
    iy_out = b.discrete_state("iy_hold", unit="A", description="held current demand, y")
    ix_int = b.discrete_state("ix_integral", unit="A", description="integrator current, x")
    iy_int = b.discrete_state("iy_integral", unit="A", description="integrator current, y")
    ex_prev = b.discrete_state("ex_previous", unit="m", description="previous sampled error, x")
    ey_prev = b.discrete_state("ey_previous", unit="m", description="previous sampled error, y")
    started = b.discrete_state("started", unit="1", description="1 after the first tick")
    b.clock("sample_period")

    kp_d, ki_d, kd_d = pid_gain_expressions(wn, zeta, k_i, k_s, m, sample_period=Ts,
                                            sensor_bandwidth=w_s, amplifier_bandwidth=w_a,
                                            integral_frequency=w_i)
    kp = active_gain(kp_o, kp_d)
    ki = active_gain(ki_o, ki_d)
    kd = active_gain(kd_o, kd_d)

    ex, ey = -xf, -yf
    first = 1.0 - started
    i_x = started * ix_int + first * int_x0
    i_y = started * iy_int + first * int_y0
    ff = f_cf / k_i
    ux = kp * ex + i_x + started * kd * (ex - ex_prev) / Ts + ff * ca.cos(angle + phi_cf)
    uy = kp * ey + i_y + started * kd * (ey - ey_prev) / Ts + ff * ca.sin(angle + phi_cf)
    sx, sy = smooth_vector_clamp(ux, uy, i_lim, width=1e-3 * i_lim)
    b.update(ix_out, sx)
    b.update(iy_out, sy)
    b.update(ix_int, i_x + ki * Ts * ex + (Ts / t_aw) * (sx - ux))
    b.update(iy_int, i_y + ki * Ts * ey + (Ts / t_aw) * (sy - uy))
    b.update(ex_prev, ex)
    b.update(ey_prev, ey)
    b.update(started, 1.0 + 0.0 * started)

    b.output("ix_ref", ix_out, unit="A", description="control-current demand, x")
    b.output("iy_ref", iy_out, unit="A", description="control-current demand, y")
    b.output("kp", kp, unit="A/m", description="active proportional gain")
    b.output("ki", ki, unit="A/m.s", description="active integral gain")
    b.output("kd", kd, unit="A.s/m", description="active derivative gain")
    comp = b.build()
    return comp.with_defaults(dict(parameters)) if parameters else comp
