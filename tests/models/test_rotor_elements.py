"""Shaft element matrices against the classical closed forms, and input checking."""

import math

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.models.rotor.elements import (Bearing, Disk, ShaftElement,
                                              cowper_shear_coefficient)
from rotorcosim.models.rotor.materials import STEEL, Material


def _el(l=0.1, ro=0.015, ri=0.0, **kw):
    return ShaftElement(l, ro, ri, STEEL, **kw)


def test_euler_bernoulli_matrices_are_the_classical_ones():
    l = 0.1
    e = _el(l, shear=False, rotary_inertia=False)
    EI = STEEL.youngs_modulus * e.second_moment
    K = EI / l**3 * np.array([[12, 6 * l, -12, 6 * l], [6 * l, 4 * l**2, -6 * l, 2 * l**2],
                              [-12, -6 * l, 12, -6 * l], [6 * l, 2 * l**2, -6 * l, 4 * l**2]])
    M = STEEL.density * e.area * l / 420 * np.array(
        [[156, 22 * l, 54, -13 * l], [22 * l, 4 * l**2, 13 * l, -3 * l**2],
         [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l**2, -22 * l, 4 * l**2]])
    np.testing.assert_allclose(e.stiffness(), K, rtol=1e-12, atol=1e-12 * np.abs(K).max())
    np.testing.assert_allclose(e.mass_matrix(), M, rtol=1e-12, atol=1e-12 * np.abs(M).max())
    # rotary inertia (Rayleigh) term: rho I / (30 l) [36, 3l, ...]
    er = _el(l, shear=False, rotary_inertia=True)
    Mr = STEEL.density * e.second_moment / (30 * l) * np.array(
        [[36, 3 * l, -36, 3 * l], [3 * l, 4 * l**2, -3 * l, -l**2],
         [-36, -3 * l, 36, -3 * l], [3 * l, -l**2, -3 * l, 4 * l**2]])
    np.testing.assert_allclose(er.mass_matrix() - e.mass_matrix(), Mr, rtol=1e-12,
                               atol=1e-12 * np.abs(Mr).max())
    # gyroscopic block uses the polar moment 2 I
    np.testing.assert_allclose(er.polar_inertia_matrix(), 2 * Mr, rtol=1e-12,
                               atol=1e-12 * np.abs(Mr).max())


@pytest.mark.parametrize("ri", [0.0, 0.01])
def test_timoshenko_stiffness_closed_form(ri):
    l = 0.03
    e = _el(l, 0.015, ri)
    ph = e.shear_parameter
    assert ph == pytest.approx(12 * STEEL.youngs_modulus * e.second_moment
                               / (e.shear_coefficient * STEEL.shear_modulus * e.area * l**2))
    EI = STEEL.youngs_modulus * e.second_moment
    K = EI / ((1 + ph) * l**3) * np.array(
        [[12, 6 * l, -12, 6 * l], [6 * l, (4 + ph) * l**2, -6 * l, (2 - ph) * l**2],
         [-12, -6 * l, 12, -6 * l], [6 * l, (2 - ph) * l**2, -6 * l, (4 + ph) * l**2]])
    np.testing.assert_allclose(e.stiffness(), K, rtol=1e-12, atol=1e-12 * np.abs(K).max())


def test_timoshenko_cantilever_tip_flexibility_is_exact():
    # tip deflection under a tip force P: P L^3 / (3 EI) + P L / (kappa G A)
    L, ro = 0.2, 0.03
    e = _el(L, ro)
    K = e.stiffness()[2:, 2:]  # node 1 clamped
    w = np.linalg.solve(K, [1.0, 0.0])[0]
    EI = STEEL.youngs_modulus * e.second_moment
    exact = L**3 / (3 * EI) + L / (e.shear_coefficient * STEEL.shear_modulus * e.area)
    assert w == pytest.approx(exact, rel=1e-12)


def test_rigid_body_motions():
    e = _el(0.05, 0.02, 0.005)
    for rigid in ([1, 0, 1, 0], [0, 1, e.length, 1]):
        np.testing.assert_allclose(e.stiffness() @ rigid, 0.0, atol=1e-6 * np.abs(e.stiffness()).max())
    t = np.array([1.0, 0.0, 1.0, 0.0])
    assert t @ e.mass_matrix() @ t == pytest.approx(e.mass, rel=1e-12)


def test_cowper_coefficients():
    assert cowper_shear_coefficient(0.3) == pytest.approx(6 * 1.3 / (7 + 1.8))
    # thin-walled tube limit m -> 1: 2 (1 + nu) / (4 + 3 nu)
    assert cowper_shear_coefficient(0.3, 0.999999) == pytest.approx(2 * 1.3 / (4 + 0.9), rel=1e-5)


def test_disk_from_geometry():
    d = Disk.from_geometry(3, outer_radius=0.2, width=0.08, density=7810.0, inner_radius=0.04)
    m = 7810.0 * math.pi * (0.2**2 - 0.04**2) * 0.08
    assert d.mass == pytest.approx(m)
    assert d.polar_inertia == pytest.approx(0.5 * m * (0.2**2 + 0.04**2))
    assert d.diametral_inertia == pytest.approx(0.25 * m * (0.2**2 + 0.04**2) + m * 0.08**2 / 12)


def test_bad_inputs_name_the_quantity():
    with pytest.raises(ComponentError, match="inner_radius"):
        _el(0.1, 0.01, 0.02)
    with pytest.raises(ComponentError, match="length"):
        _el(-0.1)
    with pytest.raises(ComponentError, match="poisson_ratio or shear_modulus"):
        Material("x", youngs_modulus=1e9, density=1.0)
    with pytest.raises(ComponentError, match="does not match"):
        Material("x", youngs_modulus=2e11, density=1.0, poisson_ratio=0.3, shear_modulus=1e9)
    with pytest.raises(ComponentError, match="kxx"):
        Bearing(0, kxx=-1.0)
    with pytest.raises(ComponentError, match="mass"):
        Disk(0, -1.0, 0.0, 0.0)
