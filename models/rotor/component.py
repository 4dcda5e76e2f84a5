"""Rotor components for co-simulation: single-plane rigid rotor and FE rotor.

Port conventions (shared with the AMB and TDB components): inputs
``fx_<station>``, ``fy_<station>`` (N, force ON the rotor), outputs
``x_<station>``, ``y_<station>`` (m), ``vx_<station>``, ``vy_<station>`` (m/s),
``angle`` (rad) and the rotor speed (rad/s). FMI forbids a parameter and an
output of the same name, so the speed *parameter* is ``speed`` and the speed
*output* is ``speed_out`` (:data:`SPEED_OUTPUT`).

Rotor angle and speed: ``angle = speed * time``; the unbalance force is
``m e speed^2 [cos, sin](angle + unbalance_phase)``. ``speed`` is a tunable
parameter, so a slowly varying speed is imposed by changing it between
communication steps; note that the angle is recomputed as ``speed * time``,
so a change ``d speed`` at time ``t`` shifts the angle (and the unbalance
phase) by ``d speed * t`` — keep such changes small per step, or restart the
time origin, when phase continuity matters.

No output depends directly on an input (no direct feedthrough).

Example
-------
>>> from rotorcosim.models.rotor.component import rigid_rotor_component
>>> c = rigid_rotor_component()
>>> [s.name for s in c.states], c.n_u
(['x', 'y', 'vx', 'vy'], 4)
"""

from __future__ import annotations

from typing import Sequence

import casadi as ca
import numpy as np

from ..component import Component, ComponentBuilder, ComponentError
from .bend import bend_distance_vector
from .elements import unbalance_force
from .model import LinearRotorSystem, RotorModel, as_system
from .spin import SpinModel, check_spin, fe_spin_terms, rigid_spin_terms, spin_polar_inertia

__all__ = ["SPEED_OUTPUT", "rigid_rotor_component", "rotor_fe_component"]

#: Name of the rotor speed output (the parameter is ``speed``).
SPEED_OUTPUT = "speed_out"


def _station_outputs(b, stations, x, y, vx, vy) -> None:
    """Displacement and velocity outputs of a rigid plane, the same at every station."""
    for s in stations:
        b.output(f"x_{s}", x, unit="m", description=f"rotor displacement at {s}, x")
        b.output(f"y_{s}", y, unit="m", description=f"rotor displacement at {s}, y")
        b.output(f"vx_{s}", vx, unit="m/s", description=f"rotor velocity at {s}, x")
        b.output(f"vy_{s}", vy, unit="m/s", description=f"rotor velocity at {s}, y")


def _speed_params(b: ComponentBuilder, speed: float, gravity: float):
    sp = b.parameter("speed", speed, unit="rad/s", tunable=True,
                     description="rotor speed Omega (change between steps for slow speed changes)")
    g = b.parameter("gravity", gravity, unit="m/s2", tunable=True, bounds=(-1e3, 1e3),
                    description="gravitational acceleration, acting along -y")
    return sp, g


def rigid_rotor_component(*, name: str = "rotor", mass: float = 3.25,
                          unbalance_eccentricity: float = 1.5e-4, unbalance_phase: float = 0.0,
                          speed: float = 1000.0, gravity: float = 9.81,
                          stations: Sequence[str] = ("amb", "tdb"), spin: SpinModel = "constant",
                          polar_inertia: float = 3.65625e-4) -> Component:
    """Single-plane rigid rotor (paper Fig. 5): mass ``m`` with every station at one plane.

    ``m x'' = sum fx + m e Omega^2 cos(Omega t + beta)``,
    ``m y'' = sum fy + m e Omega^2 sin(Omega t + beta) - m g``.

    Parameters
    ----------
    mass, unbalance_eccentricity, unbalance_phase, speed, gravity:
        Default parameter values (kg, m, rad, rad/s, m/s^2).
    stations:
        Station names; each gets force inputs and motion outputs (all equal).
    spin:
        ``"constant"`` (default): the speed is the parameter ``speed``;
        ``"free"``: speed and angle are states driven by torques (see
        :func:`_free_spin_ports` and :mod:`.spin`); ``speed`` is then the start
        value of the state ``spin_speed``.
    polar_inertia:
        Polar inertia about the journal axis (kg m^2), ``spin="free"`` only.

    Example
    -------
    >>> c = rigid_rotor_component()
    >>> [o.name for o in c.outputs][-2:]
    ['angle', 'speed_out']
    """
    stations = list(stations)
    if not stations or len(set(stations)) != len(stations):
        raise ComponentError(f"{name}: stations: expected distinct names, found {stations}")
    check_spin(name, spin)
    if spin == "free":
        return _rigid_free(name, mass, unbalance_eccentricity, unbalance_phase, speed, gravity,
                           stations, polar_inertia)
    b = ComponentBuilder(name, description="single-plane rigid rotor (Keogh Fig. 5)")
    m = b.parameter("mass", mass, unit="kg", bounds=(1e-9, 1e9), description="rotor mass m_r")
    e = b.parameter("unbalance_eccentricity", unbalance_eccentricity, unit="m", tunable=True,
                    bounds=(0.0, 1.0), description="mass-centre eccentricity e")
    beta = b.parameter("unbalance_phase", unbalance_phase, unit="rad", tunable=True,
                       description="unbalance phase at t = 0")
    sp, g = _speed_params(b, speed, gravity)
    fx, fy = [], []
    for s in stations:
        fx.append(b.input(f"fx_{s}", unit="N", description=f"force on the rotor at {s}, x"))
        fy.append(b.input(f"fy_{s}", unit="N", description=f"force on the rotor at {s}, y"))
    x = b.state("x", unit="m", description="displacement, x", nominal=1e-4)
    y = b.state("y", unit="m", description="displacement, y", nominal=1e-4)
    vx = b.state("vx", unit="m/s", description="velocity, x", nominal=1e-2)
    vy = b.state("vy", unit="m/s", description="velocity, y", nominal=1e-2)
    ang = sp * b.time
    fux, fuy = unbalance_force(m * e, sp, ang + beta)
    b.der(x, vx)
    b.der(y, vy)
    b.der(vx, (sum(fx) + fux) / m)
    b.der(vy, (sum(fy) + fuy) / m - g)
    _station_outputs(b, stations, x, y, vx, vy)
    b.output("angle", ang, unit="rad", description="rotor angle speed * time")
    b.output(SPEED_OUTPUT, sp, unit="rad/s", description="rotor speed")
    return b.build()


def rotor_fe_component(model: RotorModel | LinearRotorSystem, *, name: str = "rotor_fe",
                       stations: Sequence[str] | None = None, bend_station: str | None = None,
                       speed: float = 1000.0, gravity: float = 9.81,
                       description: str | None = None, spin: SpinModel = "constant",
                       polar_inertia: float | None = None) -> Component:
    """Component of a (reduced) FE rotor: ``M q'' + (C + Omega G) q' + K q = T^T f``.

    Parameters
    ----------
    model:
        A :class:`RotorModel` (full model on its free DOFs) or a reduced
        :class:`LinearRotorSystem` from
        :func:`~rotorcosim.models.rotor.reduction.modal_reduction`.
    stations:
        Stations with force inputs and motion outputs (default: all).
    bend_station:
        Station of the thermal bend; adds inputs ``psi_u``, ``psi_v`` (rad,
        rotor frame) entering as ``K_R Re(e_j psi e^{i Omega t})`` (eq 38).
    speed, gravity:
        Default parameter values.
    spin:
        ``"constant"`` (default, speed parameter ``speed``) or ``"free"``: speed
        and angle are states driven by torques, ``speed`` their start value, with
        the ports and energy outputs of :func:`_free_spin_ports` (the bend load,
        if any, is not in the energy balance).
    polar_inertia:
        Polar inertia (kg m^2) for ``spin="free"``; default: shaft and disks of
        the rotor (:func:`~.spin.spin_polar_inertia`).

    Loads: station forces, gravity ``-g M_R [0; 1]``, the distributed unbalance
    ``e Omega^2 M_R [cos; sin]`` (parameters ``unbalance_eccentricity``,
    ``unbalance_phase``) and each point unbalance ``k`` of the rotor
    (parameters ``unbalance_me_k`` in kg m and ``unbalance_phase_k``).
    States ``q<i>``, ``dq<i>``: generalized coordinates and their rates
    (modal coordinates in sqrt(kg) m for a reduced model, physical free DOFs
    for the full model).

    Example
    -------
    >>> from rotorcosim.models.rotor.table1 import table1_rotor
    >>> from rotorcosim.models.rotor.reduction import modal_reduction
    >>> red = modal_reduction(table1_rotor(), cutoff=2e4, bend_station="seal")
    >>> c = rotor_fe_component(red, stations=["amb", "tdb", "seal"], bend_station="seal")
    >>> [i.name for i in c.inputs]
    ['fx_amb', 'fy_amb', 'fx_tdb', 'fy_tdb', 'fx_seal', 'fy_seal', 'psi_u', 'psi_v']
    """
    sys_ = as_system(model)
    rotor = sys_.rotor
    check_spin(name, spin)
    free = spin == "free"
    stations = list(rotor.stations) if stations is None else list(stations)
    if not stations:
        raise ComponentError(f"{name}: expected at least one station; the rotor has "
                             f"{sorted(rotor.stations)}")
    for s in stations:
        rotor.node(s)
    if len(set(stations)) != len(stations):
        raise ComponentError(f"{name}: stations: expected distinct names, found {stations}")
    if bend_station is not None:
        bend_distance_vector(rotor, bend_station)  # checks the station

    n = sys_.n
    T = sys_.T
    M = sys_.M
    if np.allclose(M, np.eye(n), rtol=0.0, atol=1e-10):
        Minv = np.eye(n)
    else:
        try:
            Minv = np.linalg.inv(M)
        except np.linalg.LinAlgError:
            raise ComponentError(f"{name}: mass matrix is singular") from None
    n2 = 2 * rotor.n_nodes
    body = rotor.plane_mass @ rotor.translation_vector
    zero = np.zeros(n2)
    Bst = rotor.station_matrix(stations)
    BT = Bst @ T
    # accelerations per unit load, all premultiplied by M^-1
    A_K = -Minv @ sys_.K
    A_C = -Minv @ sys_.C
    A_G = -Minv @ sys_.G
    B_F = Minv @ BT.T
    b_bx = Minv @ (T.T @ np.r_[body, zero])
    b_by = Minv @ (T.T @ np.r_[zero, body])

    b = ComponentBuilder(name, sym="MX", description=description or (
        f"FE rotor {rotor.name} ({sys_.kind}, {n} coordinates)"))
    e = b.parameter("unbalance_eccentricity", rotor.distributed_eccentricity, unit="m",
                    tunable=True, bounds=(0.0, 1.0),
                    description="uniform mass-centre eccentricity of the rotor masses")
    beta = b.parameter("unbalance_phase", rotor.distributed_phase, unit="rad", tunable=True,
                       description="phase of the distributed unbalance at t = 0")
    point, raw_points = [], []
    for k, u in enumerate(rotor.unbalances):
        me = b.parameter(f"unbalance_me_{k}", u.mass_eccentricity, unit="kg.m", tunable=True,
                         bounds=(0.0, 1e6), description=f"point unbalance {k} at node {u.node}")
        ph = b.parameter(f"unbalance_phase_{k}", u.phase, unit="rad", tunable=True,
                         description=f"phase of point unbalance {k}")
        ex = np.zeros(rotor.n_dof)
        ey = np.zeros(rotor.n_dof)
        ex[rotor.dof(u.node, "x")] = 1.0
        ey[rotor.dof(u.node, "y")] = 1.0
        point.append((me, ph, Minv @ (T.T @ ex), Minv @ (T.T @ ey)))
        raw_points.append((T.T @ ex, T.T @ ey))
    if free:
        g = b.parameter("gravity", gravity, unit="m/s2", tunable=True, bounds=(-1e3, 1e3),
                        description="gravitational acceleration, acting along -y")
    else:
        sp, g = _speed_params(b, speed, gravity)
    F = []
    for s in stations:
        F.append(b.input(f"fx_{s}", unit="N", description=f"force on the rotor at {s}, x"))
        F.append(b.input(f"fy_{s}", unit="N", description=f"force on the rotor at {s}, y"))
    if free:
        J, torques, drive = _free_spin_ports(
            b, stations, spin_polar_inertia(rotor) if polar_inertia is None else polar_inertia)
    if bend_station is not None:
        psi_u = b.input("psi_u", unit="rad", description=f"thermal bend angle at {bend_station}, u")
        psi_v = b.input("psi_v", unit="rad", description=f"thermal bend angle at {bend_station}, v")
        Kd = rotor.plane_stiffness @ bend_distance_vector(rotor, bend_station)
        b_px = Minv @ (T.T @ np.r_[Kd, zero])
        b_py = Minv @ (T.T @ np.r_[zero, Kd])

    what = "modal coordinate" if sys_.kind == "reduced" else "free DOF"
    qs = [b.state(f"q{i}", description=f"{what} {i}", nominal=1e-4) for i in range(n)]
    dqs = [b.state(f"dq{i}", description=f"rate of {what} {i}", nominal=1e-2) for i in range(n)]
    q = ca.vertcat(*qs)
    dq = ca.vertcat(*dqs)
    DM = ca.DM
    if free:
        ang, sp = _spin_states(b, speed)
    else:
        ang = sp * b.time
    acc = DM(A_K) @ q + DM(A_C) @ dq + sp * (DM(A_G) @ dq) + DM(B_F) @ ca.vertcat(*F)
    fux, fuy = unbalance_force(e, sp, ang + beta)
    acc = acc + fux * DM(b_bx) + (fuy - g) * DM(b_by)
    for me, ph, bx, by in point:
        fkx, fky = unbalance_force(me, sp, ang + ph)
        acc = acc + fkx * DM(bx) + fky * DM(by)
    if bend_station is not None:
        ca_, sa_ = ca.cos(ang), ca.sin(ang)
        acc = acc + (psi_u * ca_ - psi_v * sa_) * DM(b_px) + (psi_u * sa_ + psi_v * ca_) * DM(b_py)
    if free:
        terms = fe_spin_terms(
            acc0=acc, dq=dq, angle=ang, speed=sp, torque=sum(torques) + drive, gravity=g,
            polar_inertia=J, total_mass=rotor.total_mass, eccentricity=e, phase=beta,
            body_x=T.T @ np.r_[body, zero], body_y=T.T @ np.r_[zero, body],
            minv_body_x=b_bx, minv_body_y=b_by, mass_matrix=M,
            points=[(me, ph, rx, ry, bx, by)
                    for (me, ph, bx, by), (rx, ry) in zip(point, raw_points)])
        acc = terms.acc
        b.der(ang, sp)
        b.der(sp, terms.alpha)
    for i in range(n):
        b.der(qs[i], dqs[i])
        b.der(dqs[i], acc[i])
    pos = DM(BT) @ q
    vel = DM(BT) @ dq
    for k, s in enumerate(stations):
        b.output(f"x_{s}", pos[2 * k], unit="m", description=f"rotor displacement at {s}, x")
        b.output(f"y_{s}", pos[2 * k + 1], unit="m", description=f"rotor displacement at {s}, y")
        b.output(f"vx_{s}", vel[2 * k], unit="m/s", description=f"rotor velocity at {s}, x")
        b.output(f"vy_{s}", vel[2 * k + 1], unit="m/s", description=f"rotor velocity at {s}, y")
    b.output("angle", ang, unit="rad",
             description="rotor angle (state)" if free else "rotor angle speed * time")
    b.output(SPEED_OUTPUT, sp, unit="rad/s", description="rotor speed")
    if free:
        forces = [(F[2 * k], F[2 * k + 1]) for k in range(len(stations))]
        vels = [(vel[2 * k], vel[2 * k + 1]) for k in range(len(stations))]
        potential = (0.5 * ca.dot(q, DM(sys_.K) @ q) + g * ca.dot(DM(T.T @ np.r_[zero, body]), q)
                     + terms.unbalance_potential)
        _energy_outputs(b, stations, forces, vels, torques, drive, sp, kinetic=terms.kinetic,
                        potential=potential, damping_rate=ca.dot(dq, DM(sys_.C) @ dq))
    return b.build()


def _free_spin_ports(b: ComponentBuilder, stations: Sequence[str], polar_inertia: float):
    """Polar inertia parameter, torque inputs ``torque_<station>`` and ``drive_torque``.

    Free-spin rotors (``spin="free"``) have, besides the constant-speed ports:
    parameter ``polar_inertia`` (kg m^2); inputs ``torque_<station>`` (N m,
    torque on the rotor about its axis at each station, e.g. a TDB's
    ``torque_rotor``) and ``drive_torque`` (N m, motor); states ``spin_angle``,
    ``spin_speed``; outputs ``kinetic_energy``, ``potential_energy`` (J) and
    the work done on the rotor ``work_<station>`` (station forces),
    ``work_contact_torque`` (station torques), ``work_drive`` (J).
    """
    J = b.parameter("polar_inertia", polar_inertia, unit="kg.m2", bounds=(1e-12, 1e6),
                    description="polar inertia about the journal axis")
    torques = [b.input(f"torque_{s}", unit="N.m",
                       description=f"torque on the rotor at {s} about its axis (e.g. contact friction)")
               for s in stations]
    drive = b.input("drive_torque", unit="N.m", description="drive (motor) torque on the rotor")
    return J, torques, drive


def _spin_states(b: ComponentBuilder, speed: float):
    theta = b.state("spin_angle", unit="rad", description="rotor angle theta", nominal=1e3)
    omega = b.state("spin_speed", start=speed, unit="rad/s", description="rotor speed Omega",
                    nominal=1e3)
    return theta, omega


def _energy_outputs(b: ComponentBuilder, stations, forces, velocities, torques, drive, omega, *,
                    kinetic, potential, damping_rate=None) -> None:
    """Work integrals (states ``int_*``) and energy outputs of a free-spin rotor."""
    for s, (fx, fy), (vx, vy) in zip(stations, forces, velocities):
        w = b.state(f"int_work_{s}", unit="J", description=f"work of the forces at {s}")
        b.der(w, fx * vx + fy * vy)
        b.output(f"work_{s}", w, unit="J", description=f"work done on the rotor by the forces at {s}")
    wt = b.state("int_work_contact_torque", unit="J", description="work of the station torques")
    b.der(wt, sum(torques) * omega)
    b.output("work_contact_torque", wt, unit="J",
             description="work done on the rotor spin by the station torques")
    wd = b.state("int_work_drive", unit="J", description="work of the drive torque")
    b.der(wd, drive * omega)
    b.output("work_drive", wd, unit="J", description="work done on the rotor by the drive torque")
    if damping_rate is not None:
        d = b.state("int_damping", unit="J", description="energy dissipated by the rotor damping")
        b.der(d, damping_rate)
        b.output("energy_damping", d, unit="J", description="energy dissipated by the rotor damping")
    b.output("kinetic_energy", kinetic, unit="J",
             description="kinetic energy: lateral motion, spin and their unbalance coupling")
    b.output("potential_energy", potential, unit="J",
             description="potential energy: elastic and gravity (eccentric masses included)")


def _rigid_free(name, mass, ecc, phase, speed, gravity, stations, polar_inertia) -> Component:
    """The rigid rotor with ``spin="free"`` (see :func:`rigid_rotor_component`)."""
    b = ComponentBuilder(name, description="single-plane rigid rotor, free spin (Keogh Fig. 5)")
    m = b.parameter("mass", mass, unit="kg", bounds=(1e-9, 1e9), description="rotor mass m_r")
    e = b.parameter("unbalance_eccentricity", ecc, unit="m", tunable=True,
                    bounds=(0.0, 1.0), description="mass-centre eccentricity e")
    beta = b.parameter("unbalance_phase", phase, unit="rad", tunable=True,
                       description="unbalance phase at angle 0")
    g = b.parameter("gravity", gravity, unit="m/s2", tunable=True, bounds=(-1e3, 1e3),
                    description="gravitational acceleration, acting along -y")
    fx, fy = [], []
    for s in stations:
        fx.append(b.input(f"fx_{s}", unit="N", description=f"force on the rotor at {s}, x"))
        fy.append(b.input(f"fy_{s}", unit="N", description=f"force on the rotor at {s}, y"))
    J, torques, drive = _free_spin_ports(b, stations, polar_inertia)
    x = b.state("x", unit="m", description="displacement, x", nominal=1e-4)
    y = b.state("y", unit="m", description="displacement, y", nominal=1e-4)
    vx = b.state("vx", unit="m/s", description="velocity, x", nominal=1e-2)
    vy = b.state("vy", unit="m/s", description="velocity, y", nominal=1e-2)
    theta, omega = _spin_states(b, speed)
    terms = rigid_spin_terms(mass=m, eccentricity=e, phase=beta, gravity=g, polar_inertia=J,
                             fx=sum(fx), fy=sum(fy), torque=sum(torques) + drive, vx=vx, vy=vy,
                             angle=theta, speed=omega)
    b.der(x, vx)
    b.der(y, vy)
    b.der(vx, terms.acc[0])
    b.der(vy, terms.acc[1])
    b.der(theta, omega)
    b.der(omega, terms.alpha)
    _station_outputs(b, stations, x, y, vx, vy)
    b.output("angle", theta, unit="rad", description="rotor angle (state)")
    b.output(SPEED_OUTPUT, omega, unit="rad/s", description="rotor speed (state)")
    _energy_outputs(b, stations, list(zip(fx, fy)), [(vx, vy)] * len(stations), torques, drive,
                    omega, kinetic=terms.kinetic,
                    potential=m * g * y + terms.unbalance_potential)
    return b.build()
