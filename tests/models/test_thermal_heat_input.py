"""Heat input of the friction element (eq 24–29) and the rub component.

The frequency-domain coefficients are checked against (a) a numerical double
Fourier transform of the heat flux field and (b) a time-domain simulation of
the rub and thermal-bend components driven by a prescribed orbit.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.models.thermal.bend import bend_per_heat
from rotorcosim.models.thermal.component import thermal_bend
from rotorcosim.models.thermal.heat_input import (FrictionElement, WhirlHeatSource,
                                                  bend_coefficients, thermal_transfer,
                                                  whirl_bend_coefficients)
from rotorcosim.models.thermal.rub import rub_heat
from rotorcosim.models.thermal.section import ThermalSection

SEC = ThermalSection()


def _seal(**kw):
    base = dict(friction_coefficient=0.2, stiffness=1e5, angle=0.3, half_arc=0.2618,
                strip_length=SEC.strip_length, rotor_radius=SEC.outer_radius)
    base.update(kw)
    return FrictionElement(**base)


def _numeric_q1m1(seal, Z_X, Z_Y, speed, varpi, contact, n_t=6000, n_th=400):
    """(1/2pi) int dtheta (varpi/2pi) int dt Q(theta, t) e^{i theta} e^{-i varpi t}."""
    t = (np.arange(n_t) + 0.5) / n_t * 2 * np.pi / varpi
    x = (Z_X * np.exp(1j * varpi * t)).real
    y = (Z_Y * np.exp(1j * varpi * t)).real
    delta = x * np.cos(seal.angle) + y * np.sin(seal.angle)
    fc = seal.stiffness * (np.maximum(delta, 0.0) if contact == "intermittent" else delta)
    area_density = seal.friction_coefficient * speed * fc / (2 * seal.half_arc
                                                             * seal.strip_length)
    th = seal.angle + seal.half_arc * (2 * (np.arange(n_th) + 0.5) / n_th - 1)
    arc = np.sum(np.exp(1j * th)) * (2 * seal.half_arc / n_th) / (2 * np.pi)
    return arc * np.mean(area_density * np.exp(-1j * varpi * t))


@pytest.mark.parametrize("contact", ["intermittent", "preloaded"])
def test_flux_coefficient_is_the_double_fourier_coefficient(contact):
    seal = _seal(contact=contact)
    speed, varpi = 800.0, 803.0
    Z_X, Z_Y = 2e-5 * np.exp(0.4j), 1e-5 * np.exp(-1.2j)
    num = _numeric_q1m1(seal, Z_X, Z_Y, speed, varpi, contact)
    ana = seal.flux_coefficient(Z_X, Z_Y, speed=speed)
    assert abs(ana / num - 1) < 1e-6


def test_paper_eq26_differs_by_minus_one_over_varpi():
    """Eq 26 as printed, -Q_X e^{i theta0} sin(theta1) Z_X / (4 pi varpi), is -1/varpi times
    the transform (W s/m^2 instead of W/m^2); this module uses the transform."""
    seal = _seal()
    speed, varpi, X = 800.0, 803.0, 1e-5
    Z_X = -1j * X                                   # x = X sin(varpi t), eq 24
    num = _numeric_q1m1(seal, Z_X, 0.0, speed, varpi, "intermittent")
    paper = (-seal.Q_X(speed) * np.exp(1j * seal.angle) * np.sin(seal.half_arc) * Z_X
             / (4 * np.pi * varpi))
    assert num / paper == pytest.approx(-varpi, rel=1e-6)
    assert seal.flux_coefficient(Z_X, 0.0, speed=speed) == pytest.approx(num, rel=1e-6)


def test_preload_doubles_the_bend_coefficients_and_the_forward_heat_ignores_the_angle():
    omega, speed = 0.05, 700.0
    B1 = np.array(bend_coefficients(SEC, _seal(), omega, speed=speed))
    B2 = np.array(bend_coefficients(SEC, _seal(contact="preloaded"), omega, speed=speed))
    assert np.allclose(B2, 2 * B1, rtol=1e-14)
    # eq 27-28: B_TX ~ Q_X e^{i theta0}, B_TY ~ Q_Y e^{i theta0}
    seal = _seal(angle=0.9)
    BTX, BTY = bend_coefficients(SEC, seal, omega, speed=speed)
    H = bend_per_heat(SEC, 1j * omega) * 2 * np.pi * SEC.outer_radius * SEC.strip_length
    common = np.exp(1j * seal.angle) * np.sin(seal.half_arc) / (4 * np.pi) * H
    assert BTX == pytest.approx(seal.Q_X(speed) * common, rel=1e-12)
    assert BTY == pytest.approx(seal.Q_Y(speed) * common, rel=1e-12)
    # forward whirl heats the same wherever the element is
    pF = [whirl_bend_coefficients(SEC, _seal(angle=a), omega, speed=speed)[1]
          for a in (0.0, 1.0, 2.5)]
    assert np.allclose(pF, pF[0], rtol=1e-14)


def test_thermal_transfer_is_the_continuation_of_the_bend_coefficients():
    seal = _seal(contact="preloaded", static_force=20.0)
    w = np.array([-0.3, 0.0, 0.02, 1.0])
    G = thermal_transfer(SEC, seal, 1j * w, speed=500.0)
    B = bend_coefficients(SEC, seal, w, speed=500.0)
    assert np.allclose(G, B, rtol=1e-14, atol=0)


def test_general_heat_source_interface():
    """A source given by (w_B, w_F) gives eq 21's B_TX, B_TY."""
    wB, wF = 3.0 - 1.0j, 0.5 + 2.0j
    src = WhirlHeatSource(w_backward=wB, w_forward=lambda s, speed: wF * np.ones_like(s))
    omega = np.array([0.0, 0.1])
    BTX, BTY = bend_coefficients(SEC, src, omega, speed=100.0)
    Hw = bend_per_heat(SEC, 1j * omega)
    assert np.allclose(BTX, 0.5 * Hw * (wB + wF))
    assert np.allclose(BTY, -0.5j * Hw * (wB - wF))
    with pytest.raises(ComponentError, match="heat_moment_coefficients"):
        bend_coefficients(SEC, object(), 0.0, speed=1.0)


def _simulate(seal, *, speed, omega, Z_X, Z_Y, dt=1e-3, t_end=61.0, n_modes=24):
    """RK4 of rub -> thermal_bend for the orbit Re(Z e^{i varpi t}); psi_0 by averaging."""
    th = thermal_bend(section=SEC, n_modes=n_modes)
    rub = rub_heat()
    pth = th.parameter_vector({"speed": speed, "heat_arc": seal.half_arc})
    prub = rub.parameter_vector({"speed": speed, "theta0": seal.angle,
                                 "mu": seal.friction_coefficient, "k_seal": seal.stiffness,
                                 "preload": seal.static_force})
    vp = speed + omega
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", th.n_x)

    def orbit(Z):
        return (Z.real * ca.cos(vp * t) - Z.imag * ca.sin(vp * t),
                vp * (-Z.real * ca.sin(vp * t) - Z.imag * ca.cos(vp * t)))

    (xx, vx), (yy, vy) = orbit(Z_X), orbit(Z_Y)
    yr = rub.g(t, ca.SX(0, 1), ca.SX(0, 1), ca.vertcat(xx, yy, vx, vy), prub)
    u = ca.vertcat(yr[rub.index("outputs", "Q_dot")], yr[rub.index("outputs", "theta_q")])
    f = ca.Function("f", [t, x], [th.f(t, x, ca.SX(0, 1), u, pth)])
    k1 = f(t, x)
    k2 = f(t + dt / 2, x + dt / 2 * k1)
    k3 = f(t + dt / 2, x + dt / 2 * k2)
    k4 = f(t + dt, x + dt * k3)
    z = ca.SX.sym("z", th.n_x + 1)
    step = ca.Function("step", [t, x], [t + dt, x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    nxt = step(z[0], z[1:])
    n = int(round(t_end / dt))
    traj = np.array(ca.Function("F", [z], [ca.vertcat(*nxt)]).mapaccum("acc", n)(
        np.zeros(th.n_x + 1)))
    ts, X = traj[0], traj[1:]
    psi_u = X[0::2].sum(axis=0)
    psi_v = X[1::2].sum(axis=0)
    psi = psi_u + 1j * psi_v
    window = ts > t_end - 2 * np.pi / omega
    return np.mean(psi[window] * np.exp(-1j * omega * ts[window]))


@pytest.mark.slow
@pytest.mark.parametrize("contact, f0", [("intermittent", 0.0), ("preloaded", 20.0)])
def test_time_domain_rub_and_conduction_reproduce_eq20(contact, f0):
    """Prescribed elliptic orbit at varpi = Omega + omega: the simulated slow bend
    psi_0 e^{i omega t} equals B_TX Z_X + B_TY Z_Y (eq 20) within 0.1 %."""
    seal = _seal(contact=contact, static_force=f0)
    speed, omega = 50.0, 0.3
    Z_X, Z_Y = -1j * 1e-5, 0.4e-5 * np.exp(0.7j)
    sim = _simulate(seal, speed=speed, omega=omega, Z_X=Z_X, Z_Y=Z_Y)
    BTX, BTY = bend_coefficients(SEC, seal, omega, speed=speed)
    pred = BTX * Z_X + BTY * Z_Y
    assert abs(sim / pred - 1) < 1e-3
    if f0:
        # the whirl-sliding heat term matters at this preload (1.3 % here)
        no_slide = np.array(bend_coefficients(SEC, _seal(contact=contact), omega, speed=speed))
        pred0 = no_slide[0] * Z_X + no_slide[1] * Z_Y
        assert abs(sim / pred0 - 1) > 5e-3


def test_rub_component_forces_and_heat():
    c = rub_heat()
    p = c.parameter_vector({"speed": 1000.0, "theta0": np.pi / 2, "mu": 0.3,
                            "k_seal": 2e5, "clearance": 1e-5})
    y = c.outputs_dict(c.evaluate_outputs(0.0, [], u=[0.0, 3e-5, 0.0, 0.0], p=p))
    fc = 2e5 * 2e-5
    assert y["f_c"] == pytest.approx(fc)
    assert y["Q_dot"] == pytest.approx(0.3 * fc * 1000.0 * 0.015)
    assert y["theta_q"] == pytest.approx(np.pi / 2)
    # element above the rotor (+y): the normal force pushes the rotor down; the surface
    # moves toward -x there (spin from x to y), so friction on the rotor acts along +x
    # and its torque opposes the spin
    assert y["fy"] == pytest.approx(-fc, abs=1e-12)
    assert y["fx"] == pytest.approx(0.3 * fc, rel=1e-12)
    # no contact inside the clearance
    y0 = c.outputs_dict(c.evaluate_outputs(0.0, [], u=[0.0, 0.5e-5, 0.0, 0.0], p=p))
    assert y0["f_c"] == 0.0 and y0["Q_dot"] == 0.0
    # whirl velocity adds to the sliding speed
    y1 = c.outputs_dict(c.evaluate_outputs(0.0, [], u=[0.0, 3e-5, -2.0, 0.0], p=p))
    assert y1["v_slip"] == pytest.approx(15.0 + 2.0)
    assert [o.name for o in c.outputs if o.direct_feedthrough] == [
        "f_c", "Q_dot", "fx", "fy", "v_slip"]


def test_friction_element_errors():
    with pytest.raises(ComponentError, match="half_arc"):
        _seal(half_arc=0.0)
    with pytest.raises(ComponentError, match="contact"):
        _seal(contact="sometimes")
    with pytest.raises(ComponentError, match="static_force"):
        _seal(static_force=3.0)
    with pytest.raises(ComponentError, match="stiffness"):
        _seal(stiffness=-1.0)
