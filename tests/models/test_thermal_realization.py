"""Modal realization of the bend response and the time-domain thermal component."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import optimize, special

from rotorcosim.models.component import ComponentError
from rotorcosim.models.thermal.bend import bend_per_heat, steady_bend_per_heat
from rotorcosim.models.thermal.component import thermal_bend
from rotorcosim.models.thermal.realization import build_realization, radial_fe_matrices
from rotorcosim.models.thermal.section import ThermalSection

SOLID = ThermalSection()
HOLLOW = ThermalSection(inner_radius=0.006, h_inner=80.0)


def _band(sec, factor):
    """|omega| <= factor / tau, both signs, log-spaced plus 0."""
    w = np.geomspace(1e-4, factor, 120) / sec.time_scale
    return np.concatenate([-w[::-1], [0.0], w])


@pytest.mark.parametrize("sec", [SOLID, HOLLOW], ids=["solid", "hollow"])
def test_realization_matches_the_analytic_h_minus_1_within_1_percent(sec):
    """24 modes vs the Bessel-function Hw over |omega| <= 1000 kappa/R^2 (55 rad/s here).

    The loop's thermal band is |omega| of a few times the first pole (0.2 rad/s);
    the realization is checked 250x beyond it.
    """
    real = build_realization(sec, n_modes=24)
    w = _band(sec, 1000.0)
    exact = bend_per_heat(sec, 1j * w)
    err = np.abs(real.frequency_response(1j * w) / exact - 1)
    assert err.max() < 1e-2
    assert err[np.abs(w) * sec.time_scale <= 100].max() < 1e-3
    assert abs(real.dc_gain() / steady_bend_per_heat(sec) - 1) < 1e-5


def test_realization_error_falls_with_more_modes():
    w = _band(SOLID, 2000.0)
    exact = bend_per_heat(SOLID, 1j * w)
    errs = [np.max(np.abs(build_realization(SOLID, n_modes=m).frequency_response(1j * w)
                          / exact - 1)) for m in (4, 8, 16, 32)]
    assert all(b < a for a, b in zip(errs, errs[1:]))
    assert errs[-1] < 1e-3


def test_first_pole_is_the_bessel_root():
    """Slowest mode: J_1(b) profile with b J_1'(b) + Bi J_1(b) = 0, p = -kappa b^2 / R^2."""
    sec = SOLID
    Bi = sec.biot_outer
    f = lambda b: b * special.jvp(1, b) + Bi * special.jv(1, b)  # noqa: E731
    b1 = optimize.brentq(f, 1.0, 3.0)
    p1 = -sec.diffusivity * b1**2 / sec.outer_radius**2
    errs = []
    for ne in (4, 8, 16):
        real = build_realization(sec, n_modes=2, n_elements=ne)
        errs.append(abs(real.poles[0] / p1 - 1))
    # quadratic elements: eigenvalue error ~ h^4
    order = np.polyfit(np.log([4, 8, 16]), np.log(errs), 1)[0]
    assert order < -3.5
    assert errs[-1] < 1e-7


def test_fe_matrices_are_symmetric_positive():
    M, K, b, c, r = radial_fe_matrices(HOLLOW, n_elements=20, grading=3.0)
    assert np.allclose(M, M.T) and np.allclose(K, K.T)
    assert np.all(np.linalg.eigvalsh(M) > 0) and np.all(np.linalg.eigvalsh(K) > 0)
    assert r[0] == pytest.approx(HOLLOW.inner_radius) and r[-1] == pytest.approx(0.015)
    assert np.all(np.diff(np.diff(r[::2])) < 0)     # graded toward the surface
    # c integrates r^2 exactly: sum c_i * (T_i = 1) = (R_o^3 - R_i^3) / 3
    assert c.sum() == pytest.approx((0.015**3 - 0.006**3) / 3, rel=1e-12)


def test_errors():
    with pytest.raises(ComponentError, match="n_modes"):
        build_realization(SOLID, n_modes=0)
    with pytest.raises(ComponentError, match="n_elements"):
        radial_fe_matrices(SOLID, n_elements=1)
    with pytest.raises(ComponentError, match="rotor_angle"):
        thermal_bend(rotor_angle="clock")


def _linear_parts(c, u, p):
    """A, B (d x / d u), C of the (linear-in-state) component at given inputs."""
    import casadi as ca
    t, x, xd, uu, pp = c.symbols()
    f = c.f(t, x, xd, uu, pp)
    y = c.g(t, x, xd, uu, pp)
    J = ca.Function("J", [t, x, uu, pp], [ca.jacobian(f, x), ca.jacobian(y, x), f])
    A, C, f0 = J(0.0, np.zeros(c.n_x), u, p)
    return np.array(A), np.array(C), np.array(f0).ravel()


def test_component_steady_bend_equals_hw0_times_heat():
    """Constant heat at a fixed rotor-frame angle: steady psi = Hw(0) * sinc * P * e^{i beta}."""
    c = thermal_bend(section=SOLID, n_modes=16, rotor_angle="input")
    P, theta_q, phi, arc = 40.0, 1.1, 0.3, 0.2
    u = c.input_vector({"Q_dot": P, "theta_q": theta_q, "phi_r": phi})
    p = c.parameter_vector({"heat_arc": arc})
    A, C, f0 = _linear_parts(c, u, p)
    x_ss = np.linalg.solve(A, -f0)
    y = c.outputs_dict(c.evaluate_outputs(0.0, x_ss, u=u, p=p))
    real = build_realization(SOLID, n_modes=16, n_elements=60)
    expect = real.dc_gain() * np.sin(arc) / arc * P * np.exp(1j * (theta_q - phi))
    assert y["psi_u"] + 1j * y["psi_v"] == pytest.approx(expect, rel=1e-12)
    # stationary frame: the bend points at theta_q
    assert np.angle(y["psi_x"] + 1j * y["psi_y"]) == pytest.approx(theta_q, abs=1e-12)
    # the state matrix is the realization's
    assert np.allclose(np.sort(np.linalg.eigvals(A).real), np.sort(np.repeat(real.poles, 2)))
    assert not any(o.direct_feedthrough for o in c.outputs if o.name in ("psi_u", "psi_v"))


def test_component_with_speed_parameter_rotates_the_input():
    """rotor_angle='parameter': phi = speed t + phi0, the heat turns backward in the rotor."""
    c = thermal_bend(section=SOLID, n_modes=4)
    p = c.parameter_vector({"speed": 100.0, "phi0": 0.2})
    u = c.input_vector({"Q_dot": 1.0, "theta_q": 0.0})
    t = 0.01
    x = np.zeros(c.n_x)
    dx = c.derivatives(t, x, u=u, p=p)
    real = build_realization(SOLID, n_modes=4, n_elements=60)
    phi = 100.0 * t + 0.2
    assert dx[0] == pytest.approx(real.residues[0] * np.cos(-phi), rel=1e-12)
    assert dx[1] == pytest.approx(real.residues[0] * np.sin(-phi), rel=1e-12)
    assert c.index("states", "bend_v[3]") == 7
