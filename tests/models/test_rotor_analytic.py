"""FE rotor frequencies against closed-form beam and rotor solutions."""

import numpy as np
import pytest

from rotorcosim.models.rotor.elements import cowper_shear_coefficient
from rotorcosim.models.rotor.geometry import (RotorGeometry, ShaftSection, bearing_at, disk_at,
                                              support_at)
from rotorcosim.models.rotor.materials import STEEL, Material
from rotorcosim.models.rotor.modal import campbell, modal_analysis

E, G, RHO = STEEL.youngs_modulus, STEEL.shear_modulus, STEEL.density


def uniform_beam(L, R, n, *, bc, shear=False, rotary_inertia=False, material=STEEL):
    att = [support_at("a"), support_at("b")] if bc == "pinned" else []
    geo = RotorGeometry([ShaftSection(L, R)], material=material, stations={"a": 0.0, "b": L},
                        attachments=att)
    return geo.build(max_element_length=L / n, shear=shear, rotary_inertia=rotary_inertia)


def plane_frequencies(rotor, k=3):
    """Lowest k frequencies of one plane (modes come in x/y pairs at zero speed)."""
    f = modal_analysis(rotor, 0.0).frequencies
    np.testing.assert_allclose(f[0::2], f[1::2], rtol=1e-9)
    return f[0::2][:k]


def eb_factor(L, R):
    return np.sqrt(E * (np.pi * R**4 / 4) / (RHO * np.pi * R**2 * L**4))


@pytest.mark.parametrize("bc, beta_l", [
    ("pinned", np.pi * np.array([1.0, 2.0, 3.0])),
    # free-free roots of cos(bL) cosh(bL) = 1
    ("free", np.array([4.730040744862704, 7.853204624095838, 10.995607838001671])),
])
def test_euler_bernoulli_beam_first_three_frequencies(bc, beta_l):
    L, R = 1.0, 0.02
    exact = beta_l**2 * eb_factor(L, R)
    f = plane_frequencies(uniform_beam(L, R, 16, bc=bc))
    err = np.abs(f - exact) / exact
    # measured: pinned 1.0e-6, 1.6e-5, 8.3e-5; free 5.2e-6, 3.9e-5, 1.5e-4
    assert np.all(err < 1e-3), err


def test_free_free_beam_has_four_rigid_modes_left_out():
    r = uniform_beam(1.0, 0.02, 8, bc="free")
    res = modal_analysis(r, 0.0)
    assert res.frequencies[0] > 100.0  # no spurious near-zero "oscillatory" rigid modes
    assert len(res) == r.n_dof - 4  # one mode per DOF, two rigid modes per plane


def test_mesh_convergence_order_of_first_frequency_is_four():
    L, R = 1.0, 0.02
    exact = np.pi**2 * eb_factor(L, R)
    ns = np.array([2, 4, 8, 16])
    errs = np.array([plane_frequencies(uniform_beam(L, R, n, bc="pinned"), 1)[0] - exact
                     for n in ns]) / exact
    assert np.all(errs > 0)  # consistent mass: Rayleigh-Ritz upper bound
    slope = np.polyfit(np.log(L / ns), np.log(errs), 1)[0]
    assert 3.8 < slope < 4.2, slope


def timoshenko_pinned(L, R, n_mode, *, shear, rotary_inertia, nu=0.3):
    """Closed-form pinned-pinned Timoshenko frequency (lower root), k = n pi / L.

    rho A w'' = kGA (w'' - psi'),  rho I psi'' = EI psi'' + kGA (w' - psi)  give
    (rho^2 I / kG) w^4 - (rho A + rho I k^2 (1 + E / kG)) w^2 + EI k^4 = 0.
    """
    A, I = np.pi * R**2, np.pi * R**4 / 4
    kap = cowper_shear_coefficient(nu)
    k = n_mode * np.pi / L
    a = RHO * I * RHO / (kap * G) if (shear and rotary_inertia) else 0.0
    b = RHO * A + (RHO * I * k**2 if rotary_inertia else 0.0) \
        + (RHO * I * E / (kap * G) * k**2 if shear else 0.0)
    c = E * I * k**4
    if a == 0.0:
        return np.sqrt(c / b)
    return np.sqrt((b - np.sqrt(b * b - 4 * a * c)) / (2 * a))


@pytest.mark.parametrize("shear, rotary_inertia", [(False, True), (True, False), (True, True)])
def test_timoshenko_short_thick_beam(shear, rotary_inertia):
    L, R = 0.2, 0.05  # L / D = 2
    exact = np.array([timoshenko_pinned(L, R, n, shear=shear, rotary_inertia=rotary_inertia)
                      for n in (1, 2)])
    eb = np.array([timoshenko_pinned(L, R, n, shear=False, rotary_inertia=False) for n in (1, 2)])
    f = plane_frequencies(uniform_beam(L, R, 40, bc="pinned", shear=shear,
                                       rotary_inertia=rotary_inertia), 2)
    # measured at 40 elements: <= 8e-5 (mode 1), <= 6.6e-4 (mode 2)
    np.testing.assert_allclose(f, exact, rtol=1e-3)
    # direction and size of the effect: lower than Euler-Bernoulli by the closed-form ratio
    assert np.all(f < eb)
    np.testing.assert_allclose(f / eb, exact / eb, rtol=1e-3)
    if shear and rotary_inertia:
        assert exact[0] / eb[0] == pytest.approx(0.8002, abs=1e-4)


def test_timoshenko_convergence_is_second_order_when_shear_dominates_the_element():
    # With Phi = 12 EI / (kappa G A l^2) >> 1 the interdependent-interpolation
    # element converges as h^2 (measured, documented in the report).
    L, R = 0.2, 0.05
    exact = timoshenko_pinned(L, R, 1, shear=True, rotary_inertia=True)
    ns = np.array([10, 20, 40])
    errs = np.array([plane_frequencies(uniform_beam(L, R, n, bc="pinned", shear=True,
                                                    rotary_inertia=True), 1)[0]
                     for n in ns]) / exact - 1
    slope = np.polyfit(np.log(1.0 / ns), np.log(errs), 1)[0]
    assert 1.9 < slope < 2.1, slope


RIGID = Material("stiff steel", youngs_modulus=2.1e15, density=RHO, poisson_ratio=0.3)


def rigid_rotor_on_bearings(k, L=0.5, R=0.05):
    geo = RotorGeometry([ShaftSection(L, R)], material=RIGID, stations={"a": 0.0, "b": L},
                        attachments=[bearing_at("a", kxx=k, kyy=k), bearing_at("b", kxx=k, kyy=k)])
    return geo.build(max_element_length=L / 8)


@pytest.mark.parametrize("speed", [0.0, 300.0, 3000.0])
def test_rigid_rotor_bounce_and_conical_modes(speed):
    L, R, k = 0.5, 0.05, 1e5
    r = rigid_rotor_on_bearings(k, L, R)
    m = RHO * np.pi * R**2 * L
    assert r.total_mass == pytest.approx(m, rel=1e-12)
    Id, Ip = m * (3 * R**2 + L**2) / 12, m * R**2 / 2
    kc = 2 * k * (L / 2) ** 2
    bounce = np.sqrt(2 * k / m)
    # Id w^2 -/+ Ip Omega w - kc = 0: backward (-) and forward (+) conical
    back = (-Ip * speed + np.sqrt((Ip * speed) ** 2 + 4 * Id * kc)) / (2 * Id)
    fwd = (Ip * speed + np.sqrt((Ip * speed) ** 2 + 4 * Id * kc)) / (2 * Id)
    res = modal_analysis(r, speed, n_modes=4)
    np.testing.assert_allclose(res.frequencies, np.sort([bounce, bounce, back, fwd]), rtol=1e-5)
    if speed > 0:
        i_f = int(np.argmin(np.abs(res.frequencies - fwd)))
        i_b = int(np.argmin(np.abs(res.frequencies - back)))
        assert res.whirl[i_f] == "forward" and res.whirl[i_b] == "backward"


def stodola_green_roots(speed, *, L, EI, m, Id, Ip):
    """Whirl frequencies of a disk on a massless cantilever (e^{i w t}, w > 0 forward).

    Tip stiffness in (deflection, slope): EI/L^3 [[12, -6L], [-6L, 4L^2]];
    (k11 - m w^2)(k22 - Id w^2 + Ip Omega w) - k12^2 = 0.
    """
    k11, k12, k22 = 12 * EI / L**3, -6 * EI / L**2, 4 * EI / L
    p = np.poly1d([-m, 0.0, k11]) * np.poly1d([-Id, Ip * speed, k22]) - k12**2
    return np.sort(np.roots(p.coeffs).real)


def test_gyroscopic_splitting_overhung_disk_closed_form():
    """Classic overhung disk on a massless cantilever shaft (the Stodola-Green rotor).

    Closed form from the cantilever flexibility; the FE model (one massless
    Euler-Bernoulli element, exact for statics, and three elements with the
    massless DOFs condensed) must give the same four whirl frequencies, and the
    forward branches must rise with speed while the backward ones fall.
    """
    L, R = 0.3, 0.01
    m, Id, Ip = 5.0, 0.02, 0.04
    EI = E * np.pi * R**4 / 4
    massless = Material("massless steel", youngs_modulus=E, density=0.0, poisson_ratio=0.3)
    speeds = np.array([0.0, 1000.0, 5000.0])
    for n in (1, 3):
        geo = RotorGeometry([ShaftSection(L, R)], material=massless,
                            stations={"root": 0.0, "tip": L},
                            attachments=[support_at("root", fix_rotation=True),
                                         disk_at("tip", mass=m, polar_inertia=Ip,
                                                 diametral_inertia=Id)])
        r = geo.build(max_element_length=L / n, shear=False)
        for s in speeds:
            roots = stodola_green_roots(s, L=L, EI=EI, m=m, Id=Id, Ip=Ip)
            res = modal_analysis(r, s)
            want = np.sort(np.abs(roots))
            np.testing.assert_allclose(res.frequencies, want, rtol=1e-9)
            if s > 0:
                for w in roots:
                    i = int(np.argmin(np.abs(res.frequencies - abs(w))))
                    assert res.whirl[i] == ("forward" if w > 0 else "backward")
    c = campbell(r, np.linspace(0.0, 5000.0, 21), n_modes=4)
    f0, f1 = c.frequencies[0], c.frequencies[-1]
    for k in range(4):
        if c.branch_whirl(k) == "forward":
            assert f1[k] > f0[k]
        else:
            assert c.branch_whirl(k) == "backward" and f1[k] < f0[k]
    assert sorted(c.branch_whirl(k) for k in range(4)) == ["backward"] * 2 + ["forward"] * 2


def test_jeffcott_midspan_disk_critical_speed():
    """Jeffcott rotor: disk at mid-span of a massless pinned shaft, w = sqrt(48 EI / (m L^3))."""
    L, R, m = 0.8, 0.01, 10.0
    massless = Material("massless steel", youngs_modulus=E, density=0.0, poisson_ratio=0.3)
    geo = RotorGeometry([ShaftSection(L, R)], material=massless,
                        stations={"a": 0.0, "mid": L / 2, "b": L},
                        attachments=[support_at("a"), support_at("b"),
                                     disk_at("mid", mass=m, polar_inertia=0.0,
                                             diametral_inertia=0.0)])
    r = geo.build(max_element_length=L / 4, shear=False)
    EI = E * np.pi * R**4 / 4
    res = modal_analysis(r, 500.0)
    np.testing.assert_allclose(res.frequencies, [np.sqrt(48 * EI / (m * L**3))] * 2, rtol=1e-10)
