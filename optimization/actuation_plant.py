"""The actuators seen by synchronous circular orbits: AMB and TDB transfer functions, limits.

The AMB (:class:`SynchronousAMB`, :func:`synchronous_amb`) as the ideal PD, the
linearized builtin 8-pole AMB, or its describing function (harmonic balance of the
nonlinear magnetic circuit over one revolution); the actuated TDB mount and drive
(:class:`TDBDrive`, :func:`tdb_drive`); the hardware limits and design margins
(:class:`ActuationLimits`). The formulation they feed is described in
:mod:`~rotorcosim.optimization.actuation`.

Example
-------
>>> from rotorcosim.optimization.problem import table1_problem
>>> synchronous_amb(table1_problem(), model="ideal").model
'ideal'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Mapping

import casadi as ca
import numpy as np

from ..models.component import ComponentError

from .problem import ContactProblem

__all__ = ["AMBModel", "PoleModel", "SynchronousAMB", "synchronous_amb", "TDBDrive", "tdb_drive",
           "ActuationLimits"]

AMBModel = Literal["ideal", "linear", "describing-function"]
PoleModel = Literal["coupled", "independent", "horseshoe"]


# =============================================================================
# complex arithmetic on CasADi 2-vectors (re, im)
# =============================================================================
def _c(v: complex):
    return ca.DM([v.real, v.imag])


def _cmul(a: complex, v):
    """Complex constant ``a`` times the 2-vector ``v``."""
    return ca.vertcat(a.real * v[0] - a.imag * v[1], a.real * v[1] + a.imag * v[0])


def _rot(v, c, s):
    """``v`` times ``cos + i sin``."""
    return ca.vertcat(c * v[0] - s * v[1], s * v[0] + c * v[1])


def _cx(v) -> complex:
    a = np.asarray(v, dtype=float).reshape(-1)
    return complex(a[0], a[1])


def _wrap(phase: float) -> float:
    return float(phase) % (2.0 * math.pi)


# =============================================================================
# the AMB seen by synchronous circular orbits
# =============================================================================
@dataclass(frozen=True)
class SynchronousAMB:
    """AMB force for synchronous orbits, rotating frame (SI units).

    Attributes
    ----------
    model:
        ``"ideal"``, ``"linear"`` or ``"describing-function"`` (module docstring).
    speed:
        Omega (rad/s) the transfer functions are evaluated at.
    dynamic_stiffness:
        ``Z(Omega)`` with ``F = -Z w`` at small orbits (N/m).
    stiffness_slope:
        ``dZ/d omega`` at Omega (N s/m): the first-order correction for slowly
        varying rotating-frame motion, ``F = -Z w + i Z' w'``.
    counter_force_gain:
        Applied force per commanded counter-force ``F exp(i psi)`` (hold and
        amplifier lag; 1 for the ideal AMB).
    current_gain:
        ``k_i`` at the centre (N/A).
    feedback_current:
        Control-current demand per metre of rotor displacement (A/m, complex).
    max_control_current:
        Length limit of the control-current vector (A).
    describing_function:
        ``(w[2], i_ff[2]) -> F1[2]`` (m, A -> N) for the nonlinear model, else ``None``.
    identified:
        The identified controller (:class:`~.identify.IdentifiedController`) whose
        response it uses, else ``None`` (the controller's equations).
    """

    model: AMBModel
    speed: float
    dynamic_stiffness: complex
    stiffness_slope: complex
    counter_force_gain: complex
    current_gain: float
    feedback_current: complex
    max_control_current: float
    describing_function: ca.Function | None = None
    identified: object | None = None

    def force(self, w, counter):
        """First-harmonic AMB force (N, rotating frame) at ``w`` with counter-force ``counter``.

        ``w`` (m) and ``counter`` (N, the commanded ``F exp(i psi)``) are CasADi 2-vectors.
        """
        if self.describing_function is not None:
            return self.describing_function(w, counter / self.current_gain)
        return -_cmul(self.dynamic_stiffness, w) + _cmul(self.counter_force_gain, counter)


def _amb_parameters(pole_model: PoleModel, parameters: Mapping[str, float] | None):
    from ..models.bearings.amb import amb

    comp = amb(pole_model=pole_model, parameters=dict(parameters or {}))
    return {q.name: q.value for q in comp.parameters}


def _amb_transfers(P: Mapping[str, float], omega: float):
    """``(G, H)``: current demand per metre (the controller's response, sensor lag and PID)
    and delivered current per demand (zero-order hold and amplifier lag) at ``omega``."""
    from ..models.bearings.amb_controller import controller_frequency_response, \
        sample_hold_response
    from ..models.bearings.linear import first_order_lag_response

    ctrl = {k.split(".", 1)[1]: v for k, v in P.items() if k.startswith("controller.")}
    G = controller_frequency_response(ctrl, omega)
    hold = sample_hold_response(ctrl["sample_period"], omega) * \
        first_order_lag_response(P["actuator.amplifier_bandwidth"], omega)
    return G, hold


def _magnetics(P: Mapping[str, float]):
    from ..models.bearings.amb_magnetics import AMBMagnetics

    a = "actuator."
    return AMBMagnetics(gap=P[a + "gap"], pole_area=P[a + "pole_area"], turns=P[a + "turns"],
                        pole_half_angle=P[a + "pole_half_angle"],
                        saturation_flux_density=P[a + "saturation_flux_density"],
                        saturation_sharpness=P[a + "saturation_sharpness"],
                        minimum_gap=P[a + "minimum_gap"])


def _describing_function(P, pole_model: PoleModel, G: complex, H: complex,
                         samples: int) -> ca.Function:
    from ..models.bearings.amb_magnetics import amb_force, pair_currents
    from ..models.bearings.smooth import smooth_vector_clamp

    mag = _magnetics(P)
    i0 = P["actuator.bias_current"]
    i_lim = P["controller.max_control_current"]
    w = ca.SX.sym("w", 2)
    iff = ca.SX.sym("i_ff", 2)
    u = -_cmul(G, w) + iff
    if math.isfinite(i_lim):
        ux, uy = smooth_vector_clamp(u[0], u[1], i_lim, width=1e-3 * i_lim)
    else:  # an identified controller without a declared current limit
        ux, uy = u[0], u[1]
    cur = _cmul(H, ca.vertcat(ux, uy))
    acc = ca.SX.zeros(2)
    for k in range(samples):
        th = 2.0 * math.pi * k / samples
        c, s = math.cos(th), math.sin(th)
        p, i = _rot(w, c, s), _rot(cur, c, s)
        fx, fy = amb_force(p[0], p[1], pair_currents(i0, i[0], i[1]), mag, model=pole_model)
        acc += _rot(ca.vertcat(fx, fy), c, -s)
    return ca.Function("amb_describing_function", [w, iff], [acc / samples],
                       ["w", "i_ff"], ["force"])


def synchronous_amb(problem: ContactProblem, *, model: AMBModel = "describing-function",
                    pole_model: PoleModel = "independent",
                    parameters: Mapping[str, float] | None = None,
                    values: Mapping[str, float] | None = None,
                    controller=None,
                    samples: int = 16) -> SynchronousAMB:
    """The AMB for synchronous orbits at ``problem.speed``.

    Parameters
    ----------
    problem:
        System data; ``"ideal"`` uses its ``omega_n``, ``xi`` (``k = m omega_n^2``,
        ``c = 2 xi omega_n m``) and the paper's 241 N/A.
    model:
        ``"ideal"``, ``"linear"`` or ``"describing-function"``.
    pole_model, parameters:
        The builtin ``amb``'s magnetic circuit and parameter overrides
        (``"controller.zeta"``...), as in a scenario's ``build``/``parameters``.
    values:
        All parameter values (``controller.*``, ``actuator.*``) instead of the
        builtin ``amb`` with ``parameters``: a split AMB's components.
    controller:
        An object with ``at(omega) -> G`` (A/m; :class:`~.identify.IdentifiedController`),
        the current demand per metre of displacement
        *including* the controller's output hold, for a controller identified
        from its FMU (:mod:`.identify`); then the hold is not applied again, and
        ``values`` needs only ``actuator.*`` and ``controller.max_control_current``.
    samples:
        Points per revolution of the describing function's harmonic balance.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> a = synchronous_amb(table1_problem(), model="linear")
    >>> round(a.dynamic_stiffness.real / 1e5, 2), round(a.dynamic_stiffness.imag / 1e5, 2)
    (4.51, 4.38)
    """
    W = problem.speed
    if model not in ("ideal", "linear", "describing-function"):
        raise ComponentError(f"synchronous_amb: model: expected 'ideal', 'linear' or "
                             f"'describing-function', found {model!r}")
    if model == "ideal":
        from .problem import _section

        k_i = _section("amb_controller").value("plant_current_gain", unit="N/A")
        Z = complex(problem.k_amb, problem.c_amb * W)
        return SynchronousAMB("ideal", W, Z, complex(0.0, problem.c_amb), 1.0 + 0j, k_i,
                              Z / k_i, math.inf)
    if int(samples) != samples or samples < 8:
        raise ComponentError(f"synchronous_amb: samples: expected an integer >= 8, found {samples}")
    P = dict(values) if values is not None else _amb_parameters(pole_model, parameters)
    from ..models.bearings.amb_actuator import actuator_linearization, amb_actuator

    act = amb_actuator(pole_model=pole_model, parameters={k.split(".", 1)[1]: v for k, v in
                                                         P.items() if k.startswith("actuator.")})
    lin = actuator_linearization(act, pole_model=pole_model)

    def transfers(omega):
        if controller is None:
            return _amb_transfers(P, omega)
        from ..models.bearings.linear import first_order_lag_response

        return controller.at(omega), first_order_lag_response(P["actuator.amplifier_bandwidth"],
                                                           omega)

    def Z_of(omega):
        G, H = transfers(omega)
        return lin.current_gain * H * G - lin.negative_stiffness

    G, H = transfers(W)
    h = 1e-4 * W
    slope = (Z_of(W + h) - Z_of(W - h)) / (2.0 * h)
    df = _describing_function(P, pole_model, G, H, int(samples)) \
        if model == "describing-function" else None
    return SynchronousAMB(model, W, Z_of(W), slope, H, lin.current_gain, G,
                          P["controller.max_control_current"], df, controller)


# =============================================================================
# TDB drive and limits
# =============================================================================
@dataclass(frozen=True)
class TDBDrive:
    """The actuated TDB mount at Omega (synchronous transfer functions, SI units).

    Attributes
    ----------
    coupling_gain:
        Base displacement per commanded displacement, ``H_c(Omega)``.
    ring_transmissibility:
        Ring per base displacement without contact, ``T``.
    ring_compliance:
        Ring displacement per force on the ring, ``H_b`` (m/N).
    base_mass:
        Moving base mass ``m_h`` (kg).
    coupling_corner, coupling_damping:
        ``omega_h`` (rad/s) and ``zeta_h`` of the servo (``H_c`` at Omega is their response).
    prescribed:
        ``True``: the TDB follows the command exactly (eq 53 literal, ``paper-eq52``).
    """

    coupling_gain: complex
    ring_transmissibility: complex
    ring_compliance: complex
    base_mass: float
    coupling_corner: float = math.inf
    coupling_damping: float = 1.0
    prescribed: bool = False

    @property
    def ring_gain(self) -> complex:
        """Ring centre per commanded whirl, ``T H_c`` (1 when prescribed)."""
        return self.ring_transmissibility * self.coupling_gain


def tdb_drive(problem: ContactProblem, *, prescribed: bool = False,
              parameters: Mapping[str, float] | None = None) -> TDBDrive:
    """The TDB mount and piezo/hydraulic drive of the builtin ``tdb`` at ``problem.speed``.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> d = tdb_drive(table1_problem())
    >>> import cmath
    >>> round(abs(d.coupling_gain), 4), round(math.degrees(cmath.phase(d.coupling_gain)), 2)
    (0.9889, -12.11)
    """
    if prescribed:
        return TDBDrive(1.0 + 0j, 1.0 + 0j, 0j, 0.0, prescribed=True)
    from ..models.bearings.hydraulic import coupling_frequency_response
    from ..models.bearings.tdb import mount_frequency_response
    from ..models.table1 import table1_parameters

    t = {**table1_parameters("tdb"), **dict(parameters or {})}
    W = problem.speed
    Hc = coupling_frequency_response(W, corner=t["coupling_corner_frequency"],
                                     damping=t["coupling_damping"])
    Hb, T = mount_frequency_response(W, k_b=problem.k_b, c_b=problem.c_b, m_b=problem.m_b)
    return TDBDrive(Hc, T, Hb, t["base_mass"], t["coupling_corner_frequency"],
                    t["coupling_damping"])


@dataclass(frozen=True)
class ActuationLimits:
    """Hardware limits and design margins of the actuation (SI units).

    Attributes
    ----------
    stroke:
        Piezo stroke of the TDB base, ±0.1 mm (section 3.7; ``tdb.actuator_stroke``).
    amb_clearance_margin:
        Rotor/AMB gap kept while the TDB moves, ``c_ra - c_rb - eps >= margin``:
        0.2 mm (section 3.7).
    actuator_force:
        Piezo actuator force per axis, 10 kN (section 3.7).
    amb_force:
        Rated radial AMB force, 2500 N (section 3.7).
    gravity:
        Gravitational acceleration for the AMB's weight load (m/s^2).
    orbit_gap_margin:
        Least rotor/TDB gap on orbit A under the actuation: 50 um = 0.1 c_rb, four
        times the 12 um deviation of the co-simulated orbit A from a circle (4 Omega
        AMB forces, weight, integrator).
    existence_margin:
        Least tangential force deficit ``tau`` of the rub, as a fraction of the
        unbalance force (0.1: 49 N for Table 1, more than the 32 N rotor weight the
        isotropic steady-state model leaves out, and ten times the 4 N by which the
        describing function's damping force at the rub differs from the
        co-simulated one).
    bounce_margin:
        Relative margin on the bounce-orbit threshold ``|U_eff| <= (1 - m) U_bounce``.
    """

    stroke: float = 1e-4
    amb_clearance_margin: float = 2e-4
    actuator_force: float = 1e4
    amb_force: float = 2500.0
    gravity: float = 9.81
    orbit_gap_margin: float = 5e-5
    existence_margin: float = 0.1
    bounce_margin: float = 0.05

    def __post_init__(self):
        for f in ("stroke", "actuator_force", "amb_force"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ComponentError(f"ActuationLimits.{f}: expected a finite value > 0, "
                                     f"found {v!r}")
        for f in ("amb_clearance_margin", "gravity", "orbit_gap_margin", "existence_margin",
                  "bounce_margin"):
            v = getattr(self, f)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ComponentError(f"ActuationLimits.{f}: expected a finite value >= 0, "
                                     f"found {v!r}")
