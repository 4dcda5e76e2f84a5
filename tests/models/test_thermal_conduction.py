"""Conduction transfer functions and bend integrals (paper eq 4–13): analytic checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.models.thermal.bend import (bend_from_temperature, bend_integral,
                                            bend_per_heat, bend_per_heat_asymptote,
                                            bend_transfer, steady_bend_per_heat,
                                            steady_bend_transfer)
from rotorcosim.models.thermal.conduction import (axial_modes, h_n, radial_temperature,
                                                  temperature_grid, temperature_response)
from rotorcosim.models.thermal.section import ThermalSection

SOLID = ThermalSection()
HOLLOW = ThermalSection(inner_radius=0.006, h_inner=80.0)


def test_table1_defaults_are_the_section_defaults():
    assert ThermalSection.from_table1() == ThermalSection()


@pytest.mark.parametrize("h", [0.0, 150.0, 5000.0])
def test_steady_solid_bend_closed_form(h):
    """s -> 0: T = q r/(k + h R), psi/q = 2 alpha L/(k + h R) (derivation in bend.py)."""
    sec = SOLID.replace(h_outer=h)
    k, R, a, L = sec.conductivity, sec.outer_radius, sec.expansion, sec.strip_length
    closed = 2 * a * L / (k + h * R)
    assert steady_bend_transfer(sec) == pytest.approx(closed, rel=1e-14)
    # Bessel solution at s = 0 (static branch) and at a tiny s (Bessel branch)
    assert bend_transfer(sec, 0.0).real == pytest.approx(closed, rel=1e-12)
    w = 1e-3 / sec.time_scale
    assert abs(bend_transfer(sec, 1j * w).real / closed - 1) < 1e-6
    # the temperature field itself: linear in r
    r = np.linspace(0, R, 7)
    assert np.allclose(radial_temperature(sec, -1, r, 1j * 1e-9).real, r / (k + h * R),
                       rtol=1e-8, atol=0)
    # per watt: alpha / (pi R (k + h R))
    assert steady_bend_per_heat(sec) == pytest.approx(a / (math.pi * R * (k + h * R)), rel=1e-14)


def test_first_order_thermal_lag_of_an_insulated_solid_section():
    """h = 0: I_2(x)/(x I_1'(x)) = (1/4)(1 - 7 x^2/24 + ...), so H(s) = H(0)(1 - 7 s tau/24)."""
    sec = SOLID.replace(h_outer=0.0)
    tau = sec.time_scale
    x = np.array([1e-3, 3e-4, 1e-4])
    ratio = bend_transfer(sec, 1j * x / tau) / steady_bend_transfer(sec)
    lag = (1 - ratio) / (1j * x)
    assert np.allclose(lag, 7 / 24, rtol=1e-3)


def test_steady_bend_matches_beam_theory_of_a_linear_gradient():
    """eq 8 on a sampled field: a gradient G across the section bends it by alpha G L_S."""
    sec = SOLID
    r = np.linspace(0, sec.outer_radius, 401)
    beta = np.linspace(0, 2 * np.pi, 32, endpoint=False)
    z = np.linspace(-0.04, 0.04, 5)
    R, B, Z = np.meshgrid(r, beta, z, indexing="ij")
    G, hot = 250.0, 0.7
    T = G * R * np.cos(B - hot)        # hottest at beta = 0.7 rad
    psi = bend_from_temperature(sec, T, r, beta, z)
    expected = sec.expansion * G * 0.08 * np.exp(1j * hot)   # points to the hot side
    assert abs(psi / expected - 1) < 1e-4


def test_bend_points_to_the_heated_side():
    """Heat q cos(beta - beta_h): the n = -1 amplitude is (q/2) e^{i beta_h}; psi ~ e^{i beta_h}."""
    sec = SOLID.replace(strip_length=0.2, section_length=0.2)
    beta_h, q = 2.2, 1000.0
    r = np.linspace(0, sec.outer_radius, 301)
    beta = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    z = np.linspace(-0.1, 0.1, 3)
    # real temperature field of the real heat input (n = -1 and its conjugate n = +1)
    Tm1 = radial_temperature(sec, -1, r, 0.0).real
    T = (q / 2) * Tm1[:, None, None] * (np.exp(1j * beta_h) * np.exp(-1j * beta)[None, :, None]
                                        + np.exp(-1j * beta_h) * np.exp(1j * beta)[None, :, None])
    psi = bend_from_temperature(sec, T.real * np.ones((1, 1, z.size)), r, beta, z)
    predicted = bend_transfer(sec, 0.0) * (q / 2) * np.exp(1j * beta_h)
    assert abs(psi / predicted - 1) < 1e-4
    assert abs(np.angle(psi) - beta_h) < 1e-6


def test_hollow_steady_closed_form_and_solid_limit():
    sec = HOLLOW
    closed = steady_bend_transfer(sec)
    assert bend_transfer(sec, 0.0).real == pytest.approx(closed, rel=1e-12)
    assert abs(bend_transfer(sec, 1e-4j / sec.time_scale).real / closed - 1) < 1e-7
    # insulated bore, no convection: 2 alpha L (1 + 3 rho^2) / (k (1 - rho^4))
    ins = HOLLOW.replace(h_inner=0.0, h_outer=0.0)
    rho = ins.inner_radius / ins.outer_radius
    expect = 2 * ins.expansion * ins.strip_length * (1 + 3 * rho**2) / (
        ins.conductivity * (1 - rho**4))
    assert steady_bend_transfer(ins) == pytest.approx(expect, rel=1e-13)


@pytest.mark.parametrize("s, order", [(0.0, 2), (0.02j, 2), (1.0 + 0.5j, 2), (300j, 4)])
def test_hollow_tends_to_solid_as_bore_vanishes(s, order):
    """R_i -> 0: the hollow solution approaches the solid one like (R_i/R_o)^2.

    In the skin-depth regime (300 rad/s: depth 0.2 mm) the heat never reaches
    the bore, and only the second moment ``I ~ 1 - (R_i/R_o)^4`` changes.
    """
    ref = bend_transfer(SOLID, s)
    ratios = np.array([0.1, 0.03, 0.01, 0.003])
    err = np.array([abs(bend_transfer(SOLID.replace(inner_radius=q * SOLID.outer_radius), s)
                        / ref - 1) for q in ratios])
    slope = np.polyfit(np.log(ratios), np.log(err), 1)[0]
    assert order - 0.1 < slope < order + 0.1
    assert err[-1] < 1e-4


@pytest.mark.parametrize("sec", [SOLID, HOLLOW], ids=["solid", "hollow"])
def test_high_frequency_skin_depth_asymptote(sec):
    """|s| >> kappa/R^2: Hw -> alpha R/(I rho c s) (1 - (1 + Bi)/(gamma R)); fit the orders."""
    x = np.geomspace(30, 3000, 8)                 # |gamma R_o|
    s = 1j * x**2 * sec.diffusivity / sec.outer_radius**2
    exact = bend_per_heat(sec, s)
    e1 = np.abs(bend_per_heat_asymptote(sec, s, terms=1) / exact - 1)
    e2 = np.abs(bend_per_heat_asymptote(sec, s, terms=2) / exact - 1)
    p1 = np.polyfit(np.log(x), np.log(e1), 1)[0]
    p2 = np.polyfit(np.log(x), np.log(e2), 1)[0]
    assert -1.1 < p1 < -0.9
    assert -2.1 < p2 < -1.9
    assert e2[-1] < 1e-6
    # phase -> -90 deg: the bend lags the heat input by a quarter cycle
    assert abs(np.angle(exact[-1]) + np.pi / 2) < 1e-3


def test_axial_conduction_does_not_change_the_total_bend():
    """Quadrature of eq 12 over the axially resolved field equals the axial-mean closed form."""
    s = np.array([0.0, 0.01j, 0.2j, 3.0 + 2j, 50j])
    for sec in (SOLID, HOLLOW, SOLID.replace(strip_length=0.002, section_length=0.05)):
        H_quad = bend_integral(sec, s, n_axial=300, n_r=32, n_z=120)
        H_mean = bend_transfer(sec, s)
        assert np.max(np.abs(H_quad / H_mean - 1)) < 1e-5
    # ... although the local field is much cooler than without axial spreading
    spread = temperature_response(SOLID, -1, SOLID.outer_radius, 0.0, 0.05j)
    no_spread = radial_temperature(SOLID, -1, SOLID.outer_radius, 0.05j)
    assert abs(spread) < 0.6 * abs(no_spread)


@pytest.mark.slow
@pytest.mark.parametrize("sec", [SOLID, HOLLOW], ids=["solid", "hollow"])
@pytest.mark.parametrize("s", [0.0, 0.05j, 2.0 + 1j])
def test_temperature_response_solves_the_conduction_problem(sec, s):
    """Residuals of the PDE and of the surface conditions of conduction.py (finite differences)."""
    k, kap = sec.conductivity, sec.diffusivity
    n_ax = 300
    f = lambda r, z: temperature_response(sec, -1, r, z, s, n_axial=n_ax)  # noqa: E731
    r0, z0, h = 0.011, 0.003, 2e-5
    T = f(r0, z0)
    Trr = (f(r0 + h, z0) - 2 * T + f(r0 - h, z0)) / h**2
    Tr = (f(r0 + h, z0) - f(r0 - h, z0)) / (2 * h)
    Tzz = (f(r0, z0 + h) - 2 * T + f(r0, z0 - h)) / h**2
    residual = Trr + Tr / r0 - T / r0**2 + Tzz - s / kap * T
    terms = [Trr, Tr / r0, T / r0**2, Tzz, s / kap * T]
    assert abs(residual) < 1e-4 * max(abs(t) for t in terms)
    # outer surface: k T_r + h T = truncated flux series sum_k a_k cos(lambda_k z)
    lam, a = axial_modes(sec, n_ax)
    Ro, hh = sec.outer_radius, 1e-6
    for z in (0.0, 0.004, 0.03):
        g = lambda r: temperature_response(sec, -1, r, z, s, n_axial=n_ax)  # noqa: E731
        dT = (-g(Ro - 2 * hh) + 4 * g(Ro - hh) - 3 * g(Ro)) / (-2 * hh)
        flux = np.sum(a * np.cos(lam * z))
        assert abs(k * dT + sec.h_outer * g(Ro) - flux) < 2e-4
    if sec.is_hollow:
        Ri = sec.inner_radius
        g = lambda r: radial_temperature(sec, -1, r, s)  # noqa: E731
        dT = (-3 * g(Ri) + 4 * g(Ri + hh) - g(Ri + 2 * hh)) / (2 * hh)
        assert abs(k * dT - sec.h_inner * g(Ri)) < 1e-6 * k * abs(g(Ri)) / Ri


def test_h_n_is_the_reciprocal_and_temperature_grid_matches_pointwise():
    r = np.array([0.004, 0.015])
    z = np.array([0.0, 0.02])
    s = np.array([0.01j, 1j])
    grid = temperature_grid(SOLID, -1, r, z, s, n_axial=100)
    for i, j, k in np.ndindex(grid.shape):
        pt = temperature_response(SOLID, -1, r[i], z[j], s[k], n_axial=100)
        assert abs(grid[i, j, k] - pt) < 1e-12 * abs(pt)
        assert abs(h_n(SOLID, -1, r[i], z[j], s[k], n_axial=100) * pt - 1) < 1e-12


def test_higher_harmonics_are_consistent_with_their_static_limit():
    """n = 2: T = q R (r/R)^2 / (2 k + h R) at s -> 0."""
    sec = SOLID
    R, k, h = sec.outer_radius, sec.conductivity, sec.h_outer
    r = np.array([0.005, 0.01, 0.015])
    static = R * (r / R) ** 2 / (2 * k + h * R)
    assert np.allclose(radial_temperature(sec, 2, r, 1e-7j).real, static, rtol=1e-6)
    assert np.allclose(radial_temperature(sec, 2, r, 0.0).real, static, rtol=1e-12)


def test_errors_name_the_argument():
    with pytest.raises(ComponentError, match="inner_radius"):
        ThermalSection(inner_radius=0.02)
    with pytest.raises(ComponentError, match="strip_length"):
        ThermalSection(strip_length=0.5)
    with pytest.raises(ComponentError, match="conductivity"):
        ThermalSection(conductivity=-1.0)
    with pytest.raises(ComponentError, match=r"\br: expected radii"):
        radial_temperature(SOLID, -1, 0.02, 0.0)
    with pytest.raises(ComponentError, match="n: expected an integer"):
        radial_temperature(SOLID, 1.5, 0.01, 0.0)
    with pytest.raises(ComponentError, match="s: expected finite"):
        bend_transfer(SOLID, np.inf)
    with pytest.raises(ComponentError, match="no steady state"):
        radial_temperature(SOLID.replace(h_outer=0.0), 0, 0.01, 0.0)
    with pytest.raises(ComponentError, match="z: expected"):
        temperature_response(SOLID, -1, 0.01, 1.0, 0.0)
    with pytest.raises(ComponentError, match="terms"):
        bend_per_heat_asymptote(SOLID, 1j, terms=3)
