"""The linear Table-1 rotor/AMB/TDB system used by the trapped-mode analyses.

One rigid rotor plane (mass ``m_r``, unbalance eccentricity ``e``, speed
``speed`` = Omega) on a linear isotropic AMB written as the closed-loop natural
frequency ``omega_n`` and damping ratio ``xi`` (paper section 3.6:
``k = m_r omega_n^2``, ``c = 2 xi omega_n m_r``), a touchdown bearing (TDB) at
radial clearance ``c_rb`` with Coulomb friction ``mu``, and the TDB ring
(mass ``m_b``) on its passive mount (``k_b``, ``c_b``). Paper section 3,
eq 46-53, Table 1.

All numbers come from ``models/data/table1.toml`` (:func:`table1_problem`).
The paper gives no restitution coefficient for the impulsive bounce model
(section 3.2); the TDB's restitution of the data file is used.

Example
-------
>>> from rotorcosim.optimization.problem import table1_problem
>>> p = table1_problem()
>>> round(p.k_amb), round(p.c_amb), round(p.unbalance_force)
(292500, 390, 488)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Literal

from ..models.bearings.linear import linear_amb_coefficients, linear_amb_force
from ..models.bearings.tdb import mount_frequency_response
from ..models.component import ComponentError
from ..models.rotor.elements import unbalance_force

__all__ = ["ContactProblem", "TDBContact", "AMBLaw", "table1_problem", "table1_contact",
           "linear_amb_law", "amb_law_from_position_function", "magnetic_amb_law"]

_UNITS = {"m_r": "kg", "e": "m", "R_r": "m", "c_ra": "m", "omega_n": "rad/s", "xi": "1",
          "m_b": "kg", "c_b": "N.s/m", "k_b": "N/m", "R_b": "m", "c_rb": "m", "mu": "1",
          "speed": "rad/s", "restitution": "1", "g": "m/s2"}

#: Where each field lives in models/data/table1.toml: (section, key); units are in _UNITS.
TABLE1_KEYS: dict[str, tuple[str, str]] = {
    "m_r": ("rotor", "mass"),
    "e": ("rotor", "unbalance_eccentricity"),
    "speed": ("rotor", "speed"),
    "g": ("rotor", "gravity"),
    "R_r": ("rotor.fe", "radius"),
    "c_ra": ("amb_actuator", "gap"),
    "omega_n": ("amb_controller", "omega_n"),
    "xi": ("amb_controller", "zeta"),
    "m_b": ("tdb", "ring_mass"),
    "k_b": ("tdb", "mount_stiffness"),
    "c_b": ("tdb", "mount_damping"),
    "c_rb": ("tdb", "clearance"),
    "R_b": ("tdb", "bore_radius"),
    "mu": ("tdb", "friction_coefficient"),
    "restitution": ("tdb", "restitution"),
}


@dataclass(frozen=True)
class ContactProblem:
    """Rigid rotor plane on a linear isotropic AMB with a touchdown bearing (SI units).

    Parameters
    ----------
    m_r, e, R_r:
        Rotor mass (kg), unbalance eccentricity (m), rotor radius at the TDB (m).
    c_ra, omega_n, xi:
        Rotor/AMB clearance (m); closed-loop AMB natural frequency (rad/s) and
        damping ratio of the linearized PD-controlled AMB (section 3.7).
    m_b, c_b, k_b, R_b, c_rb, mu:
        TDB ring mass (kg), mount damping (N s/m) and stiffness (N/m), bore
        radius (m), rotor/TDB radial clearance (m), friction coefficient.
    speed:
        Rotor speed Omega (rad/s), counter-clockwise; the unbalance rotates with it.
    restitution:
        Normal restitution coefficient of the impulsive bounce model (section 3.2).
    g:
        Gravitational acceleration (m/s^2), acting along -y; used only where a
        solver says so (refined rub modes).

    Example
    -------
    >>> p = table1_problem(speed=800.0)
    >>> round(p.period * 1e3, 4)
    7.854
    """

    m_r: float
    e: float
    R_r: float
    c_ra: float
    omega_n: float
    xi: float
    m_b: float
    c_b: float
    k_b: float
    R_b: float
    c_rb: float
    mu: float
    speed: float
    restitution: float
    g: float

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ComponentError(
                    f"ContactProblem.{f.name}: expected a finite real number "
                    f"[{_UNITS[f.name]}], found {v!r}")
            object.__setattr__(self, f.name, float(v))
        positive = ("m_r", "R_r", "c_ra", "omega_n", "m_b", "k_b", "R_b", "c_rb", "speed")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ComponentError(f"ContactProblem.{name}: expected a value > 0 "
                                     f"[{_UNITS[name]}], found {getattr(self, name)}")
        for name in ("e", "xi", "c_b", "mu", "g"):
            if getattr(self, name) < 0.0:
                raise ComponentError(f"ContactProblem.{name}: expected a value >= 0 "
                                     f"[{_UNITS[name]}], found {getattr(self, name)}")
        if not 0.0 <= self.restitution <= 1.0:
            raise ComponentError(f"ContactProblem.restitution: expected a value in [0, 1], "
                                 f"found {self.restitution}")
        if self.xi >= 1.0:
            raise ComponentError(f"ContactProblem.xi: expected an underdamped AMB (xi < 1), "
                                 f"found {self.xi}")
        if self.R_b <= self.R_r:
            raise ComponentError(f"ContactProblem.R_b: expected the TDB bore radius to exceed "
                                 f"the rotor radius R_r = {self.R_r} m, found {self.R_b} m")

    # -- derived quantities ---------------------------------------------------
    @property
    def k_amb(self) -> float:
        """Linear AMB stiffness ``m_r omega_n^2`` (N/m)."""
        return linear_amb_coefficients(self.m_r, self.omega_n, self.xi)[0]

    @property
    def c_amb(self) -> float:
        """Linear AMB damping ``2 xi omega_n m_r`` (N s/m)."""
        return linear_amb_coefficients(self.m_r, self.omega_n, self.xi)[1]

    def amb_force(self, position, velocity):
        """Linear AMB force on the rotor (:func:`~rotorcosim.models.bearings.linear.linear_amb_force`)."""
        return linear_amb_force(self.m_r, self.omega_n, self.xi, position, velocity)

    def unbalance(self, angle=0.0):
        """Unbalance force ``(fx, fy)`` at rotor angle ``angle`` (``Omega t + phase``), N."""
        return unbalance_force(self.m_r * self.e, self.speed, angle)

    @property
    def unbalance_force(self) -> float:
        """Unbalance force amplitude ``m_r e Omega^2`` (N); 487.5 N for Table 1."""
        return float(self.unbalance(0.0)[0])

    @property
    def period(self) -> float:
        """One revolution ``2 pi / Omega`` (s)."""
        return 2.0 * math.pi / self.speed

    @property
    def dynamic_stiffness(self) -> complex:
        """``omega_n^2 - Omega^2 + 2 i xi omega_n Omega`` (1/s^2), the bracket of eq 52."""
        return complex(self.omega_n**2 - self.speed**2, 2.0 * self.xi * self.omega_n * self.speed)

    @property
    def contact_free_orbit(self) -> complex:
        """Orbit A in the rotating frame (eq 50), m.

        ``e Omega^2 / (omega_n^2 - Omega^2 + 2 i xi omega_n Omega)``.
        """
        return self.e * self.speed**2 / self.dynamic_stiffness

    @property
    def ring_dynamic_compliance(self) -> complex:
        """Ring mount compliance at Omega, ``1 / (k_b - m_b Omega^2 + i c_b Omega)`` (m/N)."""
        return mount_frequency_response(self.speed, k_b=self.k_b, c_b=self.c_b, m_b=self.m_b)[0]

    def with_(self, **changes: float) -> "ContactProblem":
        """Copy with some values changed (checked).

        Example
        -------
        >>> table1_problem().with_(mu=0.0).mu
        0.0
        """
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ComponentError(f"ContactProblem: unknown field(s) {sorted(unknown)}; expected "
                                 f"one of {[f.name for f in fields(self)]}")
        return replace(self, **changes)


@dataclass(frozen=True)
class TDBContact:
    """Compliant rotor/TDB contact data for the refined rub model (SI units).

    The force law itself is :func:`rotorcosim.models.bearings.contact.rotor_tdb_contact`
    (Hertz ``K delta^1.5`` with hysteresis damping ``chi delta' / v_imp`` and
    tanh-regularized Coulomb friction); this object only carries its numbers.

    Parameters
    ----------
    stiffness:
        Hertz constant ``K`` (N/m^1.5).
    hysteresis:
        Damping factor ``chi`` of the hysteresis term (dimensionless).
    impact_velocity:
        Approach velocity ``v_imp`` (m/s) that scales the hysteresis damping. In
        a continuous rub the approach-velocity tracker of the TDB component is
        frozen; the value used here is the TDB's floor, the velocity a rub that
        grew out of grazing contact keeps.
    friction_velocity_scale:
        ``v_eps`` (m/s) of the tanh friction regularization.

    Example
    -------
    >>> c = table1_contact()
    >>> f"{c.stiffness:.3e}", round(c.hysteresis, 3)
    ('1.265e+10', 0.4)
    """

    stiffness: float
    hysteresis: float
    impact_velocity: float
    friction_velocity_scale: float

    def __post_init__(self):
        for name in ("stiffness", "impact_velocity", "friction_velocity_scale"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0.0):
                raise ComponentError(f"TDBContact.{name}: expected a finite value > 0, found {v!r}")
        if not (math.isfinite(self.hysteresis) and self.hysteresis >= 0.0):
            raise ComponentError(f"TDBContact.hysteresis: expected a value >= 0, "
                                 f"found {self.hysteresis!r}")

    def static_penetration(self, force: float) -> float:
        """Penetration (m) carrying a steady normal ``force`` (N): ``(f / K)^(2/3)``.

        Example
        -------
        >>> round(TDBContact(1e10, 0.0, 0.05, 0.05).static_penetration(1e3) * 1e6, 3)
        21.544
        """
        if not force >= 0.0:
            raise ComponentError(f"TDBContact.static_penetration: force must be >= 0 N, "
                                 f"found {force}")
        return (force / self.stiffness) ** (2.0 / 3.0)

    def force(self, problem: "ContactProblem", d, dv):
        """This contact law between ``problem``'s rotor and TDB (CasADi or numbers).

        ``d``, ``dv``: rotor-minus-ring position (m) and stationary-frame velocity (m/s),
        2-vectors. The clearance, friction coefficient, rotor surface speed and bore
        come from ``problem``. Returns the
        :func:`~rotorcosim.models.bearings.contact.rotor_tdb_contact` result.

        Example
        -------
        >>> p = table1_problem()   # 10 um into the TDB at rest: K delta^1.5
        >>> round(float(table1_contact().force(p, (5.1e-4, 0.0), (0.0, 0.0)).f_normal))
        400
        """
        from ..models.bearings.contact import rotor_tdb_contact

        p = problem
        return rotor_tdb_contact(d[0], d[1], dv[0], dv[1], clearance=p.c_rb,
                                 stiffness=self.stiffness, hysteresis=self.hysteresis,
                                 impact_velocity=self.impact_velocity, friction_coefficient=p.mu,
                                 friction_velocity_scale=self.friction_velocity_scale,
                                 rotor_surface_speed=p.speed * p.R_r, bore_radius=p.R_b)


# -- data file -----------------------------------------------------------------
def _section(name: str):
    from ..models.table1 import Table1Section

    return Table1Section(name)


def table1_problem(**overrides: float) -> ContactProblem:
    """The paper's Table 1 system, read from ``models/data/table1.toml``.

    The keys are listed in :data:`TABLE1_KEYS`; units are checked. The
    restitution coefficient of the impulsive bounce model is the TDB's
    ``restitution`` (0.8, a steel journal on a steel race; the paper gives none),
    so the impulsive and the compliant contact models lose the same energy.

    Example
    -------
    >>> p = table1_problem(speed=800.0)
    >>> p.speed, p.m_r, p.restitution
    (800.0, 3.25, 0.8)
    """
    sections: dict[str, object] = {}
    values: dict[str, float] = {}
    for name, (section, key) in TABLE1_KEYS.items():
        if name in overrides:
            continue
        if section not in sections:
            sections[section] = _section(section)
        values[name] = sections[section].value(key, unit=_UNITS[name])
    values.update(overrides)
    return ContactProblem(**values)


def table1_contact(**overrides: float) -> TDBContact:
    """The TDB contact data of ``models/data/table1.toml`` ([tdb] and [rotor.fe]).

    ``stiffness`` is the Hertz constant of the TDB contact (the journal in the
    bore in series with the TDB's ball set, as the ``tdb`` component uses it),
    ``hysteresis`` the Flores et al. factor of the TDB's restitution and
    ``impact_velocity`` the TDB's ``impact_velocity_floor``.

    Example
    -------
    >>> table1_contact(impact_velocity=0.3).impact_velocity
    0.3
    """
    from ..models.bearings.contact import hysteresis_factor
    from ..models.bearings.tdb import contact_stiffness
    from ..models.table1 import table1_parameters

    tdb = _section("tdb")
    values = {
        "stiffness": contact_stiffness(table1_parameters("tdb")),
        "hysteresis": float(hysteresis_factor(tdb.value("restitution", unit="1"))),
        "impact_velocity": tdb.value("impact_velocity_floor", unit="m/s"),
        "friction_velocity_scale": tdb.value("friction_velocity_scale", unit="m/s"),
    }
    values.update(overrides)
    return TDBContact(**values)


# -- AMB force laws -------------------------------------------------------------
@dataclass(frozen=True)
class AMBLaw:
    """AMB force ON the rotor as a CasADi function of the rotor state (stationary frame).

    ``function(pos[2], vel[2], bias[2]) -> force[2]`` (m, m/s, bias, N). ``bias``
    is the static control input an integrating controller settles to (a force
    in N for a linear law, a control current in A for the magnetic actuator);
    the refined rub solver finds it from the condition that the mean rotor
    position is the bearing centre.

    Example
    -------
    >>> law = linear_amb_law(table1_problem())
    >>> f = law.function([1e-4, 0.0], [0.0, 0.0], [0.0, 0.0]).full().ravel()
    >>> [round(float(v), 3) for v in f]
    [-29.25, 0.0]
    """

    function: object
    name: str
    bias_unit: Literal["N", "A"] = "N"
    isotropic_linear: bool = False

    def __post_init__(self):
        import casadi as ca

        f = self.function
        if not isinstance(f, ca.Function):
            raise ComponentError(f"AMBLaw {self.name}: function: expected a casadi.Function, "
                                 f"found {type(f).__name__}")
        shapes = [(f.size1_in(i), f.size2_in(i)) for i in range(f.n_in())]
        if f.n_in() != 3 or shapes != [(2, 1)] * 3 or f.n_out() != 1 or \
                (f.size1_out(0), f.size2_out(0)) != (2, 1):
            raise ComponentError(
                f"AMBLaw {self.name}: function: expected (pos[2], vel[2], bias[2]) -> force[2], "
                f"found inputs {shapes} and {f.n_out()} output(s)")


def linear_amb_law(problem: ContactProblem) -> AMBLaw:
    """The linear isotropic AMB of the paper: ``f = -k x - c v + bias``.

    Example
    -------
    >>> linear_amb_law(table1_problem()).isotropic_linear
    True
    """
    import casadi as ca

    pos, vel, bias = ca.SX.sym("pos", 2), ca.SX.sym("vel", 2), ca.SX.sym("bias", 2)
    f = ca.Function("amb_linear", [pos, vel, bias], [problem.amb_force(pos, vel) + bias])
    return AMBLaw(f, "linear isotropic", "N", True)


def amb_law_from_position_function(f_xy, problem: ContactProblem, *,
                                   name: str = "position law") -> AMBLaw:
    """Wrap a position-only law ``f_amb(x, y) -> (fx, fy)`` (N) as an :class:`AMBLaw`.

    A position law carries no damping; the linear AMB damping ``-c_amb v`` of the
    problem (``2 xi omega_n m_r``) is added, and the bias is a force (N).

    Example
    -------
    >>> import casadi as ca
    >>> x, y = ca.SX.sym("x"), ca.SX.sym("y")
    >>> p = table1_problem()
    >>> f = ca.Function("f", [x, y], [-p.k_amb * x, -p.k_amb * y])
    >>> law = amb_law_from_position_function(f, p)
    >>> round(float(law.function([0, 0], [0.01, 0], [0, 0])[0]), 3)
    -3.9
    """
    import casadi as ca

    if not isinstance(f_xy, ca.Function) or f_xy.n_in() != 2:
        raise ComponentError(f"amb_law_from_position_function: expected a casadi.Function "
                             f"f_amb(x, y), found {f_xy!r}")
    pos, vel, bias = ca.SX.sym("pos", 2), ca.SX.sym("vel", 2), ca.SX.sym("bias", 2)
    out = f_xy(pos[0], pos[1])
    force = ca.vertcat(*out) if isinstance(out, (list, tuple)) else out
    if force.numel() != 2:
        raise ComponentError(f"amb_law_from_position_function: f_amb must return 2 force "
                             f"components, found {force.numel()}")
    force = ca.reshape(force, 2, 1)
    f = ca.Function("amb_position_law", [pos, vel, bias],
                    [force - problem.c_amb * vel + bias])
    return AMBLaw(f, name, "N", False)


def magnetic_amb_law(problem: ContactProblem, *,
                     pole_model: Literal["coupled", "independent", "horseshoe"] = "coupled"
                     ) -> AMBLaw:
    """The 8-pole magnetic AMB of ``models/bearings`` under a continuous PD controller.

    Coil currents ``clamp(i0 +- (bias - kp x - kd v), 0, i_max)`` (per axis, the
    actuator's smooth clamp) drive :func:`~rotorcosim.models.bearings.amb_magnetics.amb_force`
    of the ``[amb_actuator]`` data; ``kp``, ``kd`` place the closed-loop pair of
    the linearized plant at ``omega_n``, ``xi``
    (:func:`~rotorcosim.models.bearings.amb_controller.pid_gains`, continuous time). Quasi-static: the sensor, amplifier and sampling lags of
    the digital controller are left out, so at the centre the law linearizes
    exactly to the paper's ``k = m omega_n^2``, ``c = 2 xi omega_n m``. The bias
    is the integrator's control current (A).

    Example
    -------
    >>> law = magnetic_amb_law(table1_problem())
    >>> law.bias_unit
    'A'
    """
    import casadi as ca

    from ..models.bearings.amb_controller import pid_gains
    from ..models.bearings.amb_magnetics import AMBMagnetics, amb_force, pair_currents
    from ..models.bearings.smooth import smooth_clamp

    act = _section("amb_actuator")
    ctl = _section("amb_controller")
    mag = AMBMagnetics(gap=act.value("gap", unit="m"), pole_area=act.value("pole_area", unit="m2"),
                       turns=act.value("turns", unit="1"),
                       pole_half_angle=act.value("pole_half_angle", unit="rad"),
                       saturation_flux_density=act.value("saturation_flux_density", unit="T"),
                       saturation_sharpness=act.value("saturation_sharpness", unit="1"),
                       minimum_gap=act.value("minimum_gap", unit="m"))
    i0 = act.value("bias_current", unit="A")
    i_max = act.value("max_coil_current", unit="A")
    k_i = ctl.value("plant_current_gain", unit="N/A")
    k_s = ctl.value("plant_negative_stiffness", unit="N/m")
    gains = pid_gains(problem.omega_n, problem.xi, k_i, k_s, problem.m_r)
    pos, vel, bias = ca.SX.sym("pos", 2), ca.SX.sym("vel", 2), ca.SX.sym("bias", 2)
    i_ctl = bias - gains.kp * pos - gains.kd * vel
    coil = [smooth_clamp(c, 0.0, i_max, width=1e-4 * i_max)
            for c in pair_currents(i0, i_ctl[0], i_ctl[1])]
    fx, fy = amb_force(pos[0], pos[1], coil, mag, model=pole_model)
    f = ca.Function(f"amb_magnetic_{pole_model}", [pos, vel, bias], [ca.vertcat(fx, fy)])
    return AMBLaw(f, f"8-pole magnetic ({pole_model})", "A", False)
