"""Touchdown bearing component: ring on its mount, actuated base, rotor contact (Fig. 5, 8).

Per axis (x shown; y has the ring weight ``-m_b g`` in addition)::

    m_b x_b'' = -F_rotor,x - k_b (x_b - x_c) - c_b (x_b' - x_c')      ring (mass m_b)
    x_c''     = hydraulic coupling of the command (:mod:`.hydraulic`)  mount base

with the contact force ``F_rotor`` of :mod:`.contact` (Hertz + hysteresis
damping + regularized Coulomb friction, slip from rotor spin, whirl and race
spin) and the base command from the eq 48/53 whirl generator
(:mod:`.whirl`) plus the ``xc_cmd``/``yc_cmd`` inputs. A passive TDB is the
default: whirl amplitudes and commands zero keep the base at rest.

Options (structural, chosen when the component is built):

``race="fixed"`` (default)
    The TDB surface does not spin: the rotor slides with friction ``mu f_n``
    as in the paper's force balance of the rub (eq 52, friction ``mu f_c``).
    Table 1 names a ball-bearing TDB; its inner race spins up within tens of
    ms of a rub and then carries almost no friction, see ``"rotating"``.
``race="rotating"``
    Ball-bearing TDB: the inner race (inertia ``J``) is spun up by the
    friction torque ``R_b f_t`` against a drag ``T_c tanh(w/w_eps) + c_v w``.
``impact_velocity="latched"`` (default)
    The hysteresis damping uses the approach velocity of the current impact,
    held by a state that tracks the normal velocity out of contact (not below
    ``impact_velocity_floor``): the restitution is ``e`` for every impact.
``impact_velocity="reference"``
    Hunt–Crossley form with the fixed ``reference_impact_velocity``: the
    restitution is ``e`` at that velocity and higher for slower impacts.

The rotor to which ``x_r``... refer is the journal at the TDB station,
radius ``R_r = R_b - c_rb``. ``fx``, ``fy`` are the contact force ON the rotor.

Example
-------
>>> from rotorcosim.models.bearings.tdb import tdb
>>> c = tdb()
>>> [i.name for i in c.inputs]
['x_r', 'y_r', 'vx_r', 'vy_r', 'speed', 'angle', 'xc_cmd', 'yc_cmd']
>>> y = c.outputs_dict(c.evaluate_outputs(0.0, c.start_vector()))
>>> round(y["gap"], 6), y["f_normal"]
(0.0005, 0.0)
"""

from __future__ import annotations

from typing import Literal, Mapping

import casadi as ca

from ..component import Component, ComponentBuilder, ComponentError
from ..table1 import Table1Section
from .contact import (HYSTERESIS_MODELS, HysteresisModel, approach_velocity_rate,
                      hysteresis_factor, rotor_tdb_contact,
                      tdb_contact_stiffness)
from .hydraulic import coupling_axis
from .smooth import smooth_max
from .linear import spring_damper_force
from .whirl import whirl_command

__all__ = ["tdb", "RaceModel", "ImpactVelocityModel", "mount_force", "mount_frequency_response"]

RaceModel = Literal["fixed", "rotating"]
ImpactVelocityModel = Literal["latched", "reference"]

_POS = (0.0, 1e15)


def mount_force(k_b, c_b, displacement, velocity):
    """Force of the mount on the TDB ring, ``-k_b (x_b - x_c) - c_b (v_b - v_c)`` (N).

    ``displacement``, ``velocity``: the ring relative to its base (floats,
    complex phasors or CasADi expressions).

    Example
    -------
    >>> mount_force(1e7, 100.0, 1e-6, 0.0)
    -10.0
    """
    return spring_damper_force(k_b, c_b, displacement, velocity)


def mount_frequency_response(omega: float, *, k_b: float, c_b: float, m_b: float
                             ) -> tuple[complex, complex]:
    """``(H_b, T)`` of the ring on its mount at ``omega`` (rad/s), from :func:`mount_force`.

    ``H_b`` the ring displacement per force on the ring (m/N) with the base at
    rest, ``T`` the ring displacement per base displacement without contact:
    ``m_b (i omega)^2 x_b = F + mount_force(x_b - x_c, i omega (x_b - x_c))``.

    Example
    -------
    >>> H, T = mount_frequency_response(0.0, k_b=1e7, c_b=100.0, m_b=1.0)
    >>> round(H.real * 1e7, 12), round(T.real, 12), round(abs(T.imag), 12)
    (1.0, 1.0, 0.0)
    """
    s = 1j * omega
    z_mount = -mount_force(k_b, c_b, 1.0, s)  # mount dynamic stiffness k_b + i c_b omega
    z_ring = z_mount + m_b * s * s
    return 1.0 / z_ring, z_mount / z_ring


def contact_stiffness(parameters: Mapping[str, float]) -> float:
    """Hertz constant (N/m^1.5) of the TDB contact for a table of ``tdb`` parameter values.

    Example
    -------
    >>> from rotorcosim.models.table1 import table1_parameters
    >>> round(contact_stiffness(table1_parameters("tdb")) / 1e10, 3)
    1.265
    """
    p = parameters
    return float(tdb_contact_stiffness(
        p["contact_modulus"], rotor_radius=p["bore_radius"] - p["clearance"],
        bore_radius=p["bore_radius"], bearing_reference_load=p["bearing_reference_load"],
        bearing_reference_deflection=p["bearing_reference_deflection"]))


def tdb(name: str = "tdb", *, race: RaceModel = "fixed", hysteresis: HysteresisModel = "flores",
        impact_velocity: ImpactVelocityModel = "latched", energy: bool = False,
        parameters: Mapping[str, float] | None = None) -> Component:
    """Build the touchdown bearing component.

    Parameters
    ----------
    name:
        Component name.
    race:
        ``"fixed"`` (sliding contact, default) or ``"rotating"`` (ball-bearing inner race).
    hysteresis:
        Restitution-to-damping law of :func:`~.contact.hysteresis_factor`.
    impact_velocity:
        ``"latched"`` (approach velocity of each impact) or ``"reference"`` (fixed).
    energy:
        Add the energy bookkeeping (:func:`_energy_outputs`): dissipated energies
        and the work of the base integrated as states, and the stored energy.
    parameters:
        Overrides of the ``[tdb]`` defaults in ``table1.toml``.

    Notes
    -----
    Inputs: ``x_r``, ``y_r`` (m), ``vx_r``, ``vy_r`` (m/s) of the rotor at the TDB,
    ``speed`` (rad/s), ``angle`` (rad), ``xc_cmd``, ``yc_cmd`` (m, extra base command).
    Outputs: ``fx``, ``fy`` (N, on the rotor), ``f_normal`` (N), ``slip_velocity`` (m/s),
    ``heat_rate`` (W, friction power at the contact), ``contact`` (0/1), ``x_b``, ``y_b``
    (m, ring), ``xc``, ``yc`` (m, base), ``gap`` (m, negative = penetration),
    ``vx_b``, ``vy_b`` (m/s), ``fx_act``, ``fy_act`` (N, actuator forces), ``race_speed``
    (rad/s), ``impact_velocity`` (m/s, used by the damping), ``torque_rotor`` (N m,
    friction torque on the rotor about its axis, ``-R_r f_t``: connect it to a
    free-spin rotor's ``torque_<station>``) and ``torque_race`` (N m, on the inner
    race, ``R_b f_t``).

    With ``impact_velocity="latched"`` the state ``approach_velocity`` holds the
    approach velocity from 1 um before contact; a run that starts in contact
    should start it at the initial normal approach velocity (it starts at 0,
    i.e. at the floor).

    Example
    -------
    >>> c = tdb(race="rotating", parameters={"friction_coefficient": 0.3})
    >>> "race_spin" in [s.name for s in c.states]
    True
    """
    if race not in ("fixed", "rotating"):
        raise ComponentError(f"tdb race: expected 'fixed' or 'rotating', found {race!r}")
    if hysteresis not in HYSTERESIS_MODELS:
        raise ComponentError(f"tdb hysteresis: expected one of {HYSTERESIS_MODELS}, found {hysteresis!r}")
    if impact_velocity not in ("latched", "reference"):
        raise ComponentError(
            f"tdb impact_velocity: expected 'latched' or 'reference', found {impact_velocity!r}"
        )
    t1 = Table1Section("tdb")
    b = ComponentBuilder(name, description=f"touchdown bearing on an actuated mount "
                         f"({race} race, {hysteresis} hysteresis, {impact_velocity} impact velocity)")
    def p(n, unit, desc, bounds=_POS, tunable=False):
        return t1.parameter(b, n, unit=unit, description=desc, bounds=bounds, tunable=tunable)

    m_b = p("ring_mass", "kg", "TDB ring mass m_b", (1e-9, 1e6))
    k_b = p("mount_stiffness", "N/m", "mount stiffness k_b")
    c_b = p("mount_damping", "N.s/m", "mount damping c_b")
    c_rb = p("clearance", "m", "rotor/TDB radial clearance c_rb", (1e-9, 1.0))
    r_b = p("bore_radius", "m", "TDB bore radius R_b", (1e-6, 10.0))
    e_star = p("contact_modulus", "Pa", "contact modulus E* of rotor and race", (1.0, 1e15))
    f_bb = p("bearing_reference_load", "N", "radial load of the TDB ball set's reference point",
             (1e-9, 1e9))
    d_bb = p("bearing_reference_deflection", "m",
             "radial deflection of the TDB ball set at the reference load", (1e-12, 1.0))
    rest = p("restitution", "1", "coefficient of restitution e", (1e-3, 1.0))
    mu = p("friction_coefficient", "1", "Coulomb friction coefficient mu", (0.0, 10.0), True)
    v_eps = p("friction_velocity_scale", "m/s", "slip speed of the tanh friction regularization",
              (1e-9, 1e3))
    grav = p("gravity", "m/s2", "gravitational acceleration on the ring (along -y)", (0.0, 1e3))
    stroke = p("actuator_stroke", "m", "piezo stroke limit of the base motion", (1e-9, 1.0))
    f_lim = p("actuator_force_limit", "N", "piezo actuator force limit per axis", (1e-6, 1e9))
    w_h = p("coupling_corner_frequency", "rad/s", "corner of the hydraulic coupling", (1e-3, 1e9))
    z_h = p("coupling_damping", "1", "damping ratio of the hydraulic coupling", (1e-3, 100.0))
    m_h = p("base_mass", "kg", "moving mass of the actuated base", (1e-9, 1e6))
    w_fwd = p("whirl_amplitude", "m", "forward whirl amplitude eps_bF (eq 48)", (0.0, 1.0), True)
    w_bwd = p("whirl_backward_amplitude", "m", "backward whirl amplitude eps_bB (eq 48)",
              (0.0, 1.0), True)
    w_phi = p("whirl_phase", "rad", "whirl phase phi (eq 48)", (-1e6, 1e6), True)
    w_off = p("whirl_frequency_offset", "rad/s", "omega of eq 48 (0: synchronous, eq 53)",
              (-1e9, 1e9), True)
    w_t0 = p("whirl_start_time", "s", "whirl start time", (-1e9, 1e9), True)
    w_tr = p("whirl_ramp_time", "s", "whirl envelope rise time", (0.0, 1e9), True)
    if impact_velocity == "latched":
        v_floor = p("impact_velocity_floor", "m/s", "lowest approach velocity used by the damping",
                    (1e-9, 1e3))
        rate = p("approach_tracking_rate", "1/s", "rate of the approach-velocity tracker",
                 (1e-3, 1e9))
        latch = p("approach_latch_distance", "m", "gap below which the approach velocity is held",
                  (1e-12, 1.0))
    else:
        v_ref = p("reference_impact_velocity", "m/s", "impact velocity of the restitution e",
                  (1e-9, 1e3))
    if race == "rotating":
        j_r = p("race_inertia", "kg.m2", "inner race polar inertia (with the balls)", (1e-12, 1e3))
        t_c = p("race_drag_torque", "N.m", "Coulomb drag torque of the ball bearing", (0.0, 1e3))
        c_v = p("race_viscous_drag", "N.m.s/rad", "viscous drag of the ball bearing", (0.0, 1e3))
        w_eps = p("race_speed_scale", "rad/s", "speed of the tanh drag regularization", (1e-9, 1e3))

    x_r = b.input("x_r", unit="m", description="rotor displacement at the TDB, x")
    y_r = b.input("y_r", unit="m", description="rotor displacement at the TDB, y")
    vx_r = b.input("vx_r", unit="m/s", description="rotor velocity at the TDB, x")
    vy_r = b.input("vy_r", unit="m/s", description="rotor velocity at the TDB, y")
    speed = b.input("speed", unit="rad/s", description="rotor speed Omega")
    angle = b.input("angle", unit="rad", description="rotor angle (keyphasor)")
    xc_cmd = b.input("xc_cmd", unit="m", description="extra base displacement command, x")
    yc_cmd = b.input("yc_cmd", unit="m", description="extra base displacement command, y")

    x_b = b.state("ring_x", unit="m", description="ring displacement, x", nominal=1e-4)
    y_b = b.state("ring_y", unit="m", description="ring displacement, y", nominal=1e-4)
    vx_b = b.state("ring_vx", unit="m/s", description="ring velocity, x", nominal=1e-2)
    vy_b = b.state("ring_vy", unit="m/s", description="ring velocity, y", nominal=1e-2)
    xc = b.state("base_x", unit="m", description="base displacement, x", nominal=1e-4)
    yc = b.state("base_y", unit="m", description="base displacement, y", nominal=1e-4)
    vxc = b.state("base_vx", unit="m/s", description="base velocity, x", nominal=1e-2)
    vyc = b.state("base_vy", unit="m/s", description="base velocity, y", nominal=1e-2)
    if race == "rotating":
        w_race = b.state("race_spin", unit="rad/s", description="inner race speed", nominal=1e2)
        race_speed = w_race
    else:
        race_speed = 0.0
    if impact_velocity == "latched":
        v_imp_state = b.state("approach_velocity", unit="m/s",
                              description="normal approach velocity held during an impact",
                              nominal=0.1)
        v_imp = smooth_max(v_imp_state, v_floor, 0.1 * v_floor)
    else:
        v_imp = v_ref

    r_r = r_b - c_rb
    stiffness = tdb_contact_stiffness(e_star, rotor_radius=r_r, bore_radius=r_b,
                                      bearing_reference_load=f_bb,
                                      bearing_reference_deflection=d_bb)
    chi = hysteresis_factor(rest, model=hysteresis)
    con = rotor_tdb_contact(x_r - x_b, y_r - y_b, vx_r - vx_b, vy_r - vy_b, clearance=c_rb,
                            stiffness=stiffness, hysteresis=chi, impact_velocity=v_imp,
                            friction_coefficient=mu, friction_velocity_scale=v_eps,
                            rotor_surface_speed=speed * r_r, race_surface_speed=race_speed * r_b,
                            bore_radius=r_b)

    # out of contact (penetration < 0) the contact law is exactly zero: the FMU's
    # integrator then skips it (ComponentBuilder.dormant)
    fx_c, fy_c = b.dormant(con.fx, con.penetration), b.dormant(con.fy, con.penetration)
    mount_x = -mount_force(k_b, c_b, x_b - xc, vx_b - vxc)
    mount_y = -mount_force(k_b, c_b, y_b - yc, vy_b - vyc)
    b.der(x_b, vx_b)
    b.der(y_b, vy_b)
    b.der(vx_b, (-fx_c - mount_x) / m_b)
    b.der(vy_b, (-fy_c - mount_y) / m_b - grav)

    wx, wy = whirl_command(b.time, angle, forward_amplitude=w_fwd, backward_amplitude=w_bwd,
                           phase=w_phi, frequency_offset=w_off, start_time=w_t0, ramp_time=w_tr)
    ax = coupling_axis(wx + xc_cmd, xc, vxc, mount_x, stroke=stroke, force_limit=f_lim,
                       corner=w_h, damping=z_h, base_mass=m_h)
    ay = coupling_axis(wy + yc_cmd, yc, vyc, mount_y, stroke=stroke, force_limit=f_lim,
                       corner=w_h, damping=z_h, base_mass=m_h)
    b.der(xc, vxc)
    b.der(yc, vyc)
    b.der(vxc, ax.acceleration)
    b.der(vyc, ay.acceleration)
    drag = 0.0
    if race == "rotating":
        drag = t_c * ca.tanh(w_race / w_eps) + c_v * w_race
        b.der(w_race, (b.dormant(con.race_torque, con.penetration) - drag) / j_r)
    if impact_velocity == "latched":
        b.der(v_imp_state, approach_velocity_rate(v_imp_state, con.normal_velocity,
                                                  con.penetration, tracking_rate=rate,
                                                  latch_distance=latch))

    b.output("fx", con.fx, unit="N", description="contact force on the rotor, x")
    b.output("fy", con.fy, unit="N", description="contact force on the rotor, y")
    b.output("f_normal", con.f_normal, unit="N", description="normal contact force (>= 0)")
    b.output("slip_velocity", con.slip_velocity, unit="m/s",
             description="rotor surface speed relative to the TDB surface at the contact")
    b.output("heat_rate", con.heat_rate, unit="W", description="friction power at the contact")
    b.output("contact", con.contact, unit="1", description="1 in contact, else 0")
    b.output("x_b", x_b, unit="m", description="TDB ring displacement, x")
    b.output("y_b", y_b, unit="m", description="TDB ring displacement, y")
    b.output("xc", xc, unit="m", description="actual base displacement, x")
    b.output("yc", yc, unit="m", description="actual base displacement, y")
    b.output("gap", con.gap, unit="m",
             description="clearance minus relative radial displacement (negative: penetration)")
    b.output("vx_b", vx_b, unit="m/s", description="TDB ring velocity, x")
    b.output("vy_b", vy_b, unit="m/s", description="TDB ring velocity, y")
    b.output("fx_act", ax.actuator_force, unit="N", description="actuator force on the base, x")
    b.output("fy_act", ay.actuator_force, unit="N", description="actuator force on the base, y")
    b.output("race_speed", race_speed + 0.0 * x_b, unit="rad/s", description="inner race speed")
    b.output("impact_velocity", v_imp + 0.0 * x_b, unit="m/s",
             description="approach velocity used by the contact damping")
    b.output("torque_rotor", -r_r * con.friction_force, unit="N.m",
             description="friction torque on the rotor about its axis")
    b.output("torque_race", con.race_torque, unit="N.m",
             description="friction torque on the inner race")
    if energy:
        race_ke = 0.5 * j_r * w_race**2 if race == "rotating" else 0.0
        _energy_outputs(b, con, stiffness, (x_b - xc, y_b - yc), (vx_b, vy_b),
                        (vx_b - vxc, vy_b - vyc), (vxc, vyc), (mount_x, mount_y), m_b=m_b,
                        k_b=k_b, c_b=c_b, grav=grav, y_b=y_b, race_power=drag * race_speed,
                        race_kinetic=race_ke)
    comp = b.build()
    return comp.with_defaults(dict(parameters)) if parameters else comp


def _energy_outputs(b, con, stiffness, mount_dx, ring_v, mount_dv, base_v, mount_force, *,
                    m_b, k_b, c_b, grav, y_b, race_power, race_kinetic) -> None:
    """Energy bookkeeping of the TDB (``energy=True``).

    States (J): ``int_friction`` (``f_t v_slip``), ``int_contact`` (hysteresis:
    ``(f_n - K delta^1.5) delta'``, >= 0), ``int_mount_damping`` (``c_b |v_b - v_c|^2``),
    ``int_race_drag`` (``drag omega``) and ``int_base_work`` (work done on the ring
    and mount by the moving base, ``-F_mount . v_c``). Outputs ``energy_friction``,
    ``energy_contact``, ``energy_mount_damping``, ``energy_race_drag``,
    ``energy_dissipated`` (their sum), ``work_base`` and ``stored_energy`` (ring
    kinetic and gravity, mount and contact elastic, race kinetic). The power the
    rotor receives from the contact (its station force and torque work) plus
    ``stored_energy`` changes, dissipation and base work balance exactly.
    """
    spring = stiffness * ca.fmax(con.penetration, 0.0) ** 1.5
    rates = {
        # zero out of contact, like the contact law (ComponentBuilder.dormant)
        "friction": b.dormant(con.heat_rate, con.penetration),
        "contact": b.dormant((con.f_normal - spring) * con.normal_velocity, con.penetration),
        "mount_damping": c_b * (mount_dv[0] ** 2 + mount_dv[1] ** 2),
        "race_drag": race_power,
    }
    total = 0.0
    for key, rate in rates.items():
        st = b.state(f"int_{key}", unit="J", description=f"energy dissipated: {key}", nominal=1.0)
        b.der(st, rate + 0.0 * st)
        b.output(f"energy_{key}", st, unit="J", description=f"energy dissipated: {key}")
        total = total + st
    b.output("energy_dissipated", total, unit="J", description="energy dissipated in the TDB")
    wb = b.state("int_base_work", unit="J", description="work of the base on the mount", nominal=1.0)
    b.der(wb, -(mount_force[0] * base_v[0] + mount_force[1] * base_v[1]))
    b.output("work_base", wb, unit="J", description="work done on the mount by the moving base")
    stored = (0.5 * m_b * (ring_v[0] ** 2 + ring_v[1] ** 2) + m_b * grav * y_b
              + 0.5 * k_b * (mount_dx[0] ** 2 + mount_dx[1] ** 2)
              + stiffness * ca.fmax(con.penetration, 0.0) ** 2.5 / 2.5 + race_kinetic)
    b.output("stored_energy", stored, unit="J",
             description="ring kinetic and gravity, mount and contact elastic, race kinetic energy")
