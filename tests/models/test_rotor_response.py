"""Receptance, unbalance response, bend input and static deflection: closed forms and
agreement with time simulation of the rotor component."""

import numpy as np
import pytest

from rotorcosim.models.rotor.bend import (bend_distance_vector, bend_force, bend_force_vector,
                                          bend_receptance, bend_restoring_force, bend_vector)
from rotorcosim.models.rotor.component import rotor_fe_component
from rotorcosim.models.rotor.elements import cowper_shear_coefficient
from rotorcosim.models.rotor.geometry import (RotorGeometry, ShaftSection, bearing_at, disk_at,
                                              support_at, unbalance_at)
from rotorcosim.models.rotor.materials import STEEL, Material
from rotorcosim.models.rotor.modal import campbell
from rotorcosim.models.rotor.reduction import modal_reduction
from rotorcosim.models.rotor.response import (receptance, static_deflection, station_receptance,
                                              unbalance_response)
from rotorcosim.models.rotor.table1 import table1_rotor
from rotorcosim.models.simulate import simulate

E = STEEL.youngs_modulus


def overhung_disk(c=2.0, me=1e-4):
    """Disk on a massless cantilever (see test_rotor_analytic), light damping at the disk."""
    massless = Material("massless steel", youngs_modulus=E, density=0.0, poisson_ratio=0.3)
    geo = RotorGeometry([ShaftSection(0.3, 0.01)], material=massless,
                        stations={"root": 0.0, "tip": 0.3},
                        attachments=[support_at("root", fix_rotation=True),
                                     disk_at("tip", mass=5.0, polar_inertia=0.04,
                                             diametral_inertia=0.02),
                                     bearing_at("tip", cxx=c, cyy=c),
                                     unbalance_at("tip", mass_eccentricity=me)])
    return geo.build(max_element_length=0.1, shear=False)


def test_unbalance_response_peaks_at_the_forward_critical_speed():
    r = overhung_disk()
    L, EI, m, Id, Ip = 0.3, E * np.pi * 0.01**4 / 4, 5.0, 0.02, 0.04
    k11, k12, k22 = 12 * EI / L**3, -6 * EI / L**2, 4 * EI / L
    # synchronous forward whirl w = Omega: (k11 - m W^2)(k22 + (Ip - Id) W^2) = k12^2
    p = np.poly1d([-m, 0.0, k11]) * np.poly1d([Ip - Id, 0.0, k22]) - k12**2
    crit = min(w.real for w in np.roots(p.coeffs) if abs(w.imag) < 1e-9 and w.real > 1.0)
    speeds = np.linspace(0.5 * crit, 1.5 * crit, 2001)
    resp = unbalance_response(r, speeds, stations=["tip"])
    peak = resp.peak_speed("tip")
    assert peak == pytest.approx(crit, rel=2e-3)
    # the same critical speed from the Campbell diagram (forward branch meets Omega)
    c = campbell(r, np.linspace(0.0, 2 * crit, 81), n_modes=2)
    fwd = [s for k, s in c.critical_speeds() if c.branch_whirl(k) == "forward"]
    assert fwd[0] == pytest.approx(crit, rel=1e-3)
    # isotropic rotor: the unbalance drives a purely forward orbit
    assert np.max(resp.backward_radius) < 1e-12 * np.max(resp.forward_radius)
    # the standstill natural frequency is not where the peak is (gyroscopic stiffening)
    p0 = np.poly1d([-m, 0.0, k11]) * np.poly1d([-Id, 0.0, k22]) - k12**2
    standstill = min(np.abs(np.roots(p0.coeffs)))
    assert abs(standstill - crit) / crit > 0.05


def test_receptance_reciprocity_with_reversed_speed():
    r = table1_rotor(amb="linear", max_element_length=0.05)
    s = 0.3 + 700j
    G1 = receptance(r, s, speed=800.0)
    G2 = receptance(r, s, speed=-800.0)
    np.testing.assert_allclose(G1.T, G2, rtol=1e-8, atol=1e-12 * np.abs(G1).max())
    H = station_receptance(r, s, ["amb", "seal"], speed=800.0)
    B = r.station_matrix(["amb", "seal"])
    # round-off of two different solves: ~1e-12 of the largest entry
    np.testing.assert_allclose(H, B @ G1, rtol=1e-8, atol=1e-10 * np.abs(G1).max())


def test_receptance_equals_steady_state_of_simulated_component():
    """G_R(i Omega) F_unbalance against the component integrated from rest (CVODES)."""
    r = table1_rotor(amb="linear")
    red = modal_reduction(r, cutoff=2e4)
    comp = rotor_fe_component(red, stations=["amb", "tdb", "seal"])
    W = 1000.0
    t = np.r_[0.0, 0.25 + np.linspace(0.0, 2 * np.pi / W, 9)]
    sim = simulate(comp, t, parameters={"gravity": 0.0, "speed": W}, rtol=1e-8, atol=1e-12)
    R = receptance(red, 1j * W, speed=W) @ r.unbalance_load(W)
    for st in ("amb", "tdb", "seal"):
        for axis in ("x", "y"):
            A = R[r.dof(st, axis)]
            want = np.real(A * np.exp(1j * W * t[1:]))
            got = sim.output(f"{axis}_{st}")[1:]
            # measured: <= 1.6e-6 of the amplitude (residual transient after 0.25 s)
            assert np.max(np.abs(got - want)) < 1e-5 * abs(A), (st, axis)


def test_bend_steady_state_of_simulated_component():
    """Constant bend psi0 (omega = 0) gives the synchronous orbit B_j G_R(i Omega) K_R e_j psi0."""
    r = table1_rotor(amb="linear")
    red = modal_reduction(r, cutoff=2e4, bend_station="seal")
    comp = rotor_fe_component(red, stations=["amb", "seal"], bend_station="seal")
    W, psi = 800.0, 1e-4 * (0.6 - 0.8j)
    F = bend_force_vector(r, "seal")
    Q = np.linalg.solve(red.dynamic_stiffness(1j * W, W), red.T.T @ F) * psi
    x0 = np.r_[Q.real, (1j * W * Q).real]  # steady state at t = 0
    t = np.linspace(0.0, 4 * np.pi / W, 17)
    sim = simulate(comp, t, x0=x0, parameters={"gravity": 0.0, "speed": W,
                                               "unbalance_eccentricity": 0.0},
                   inputs={"psi_u": psi.real, "psi_v": psi.imag}, rtol=1e-11, atol=1e-16)
    H = bend_receptance(red, 0.0, "seal", speed=W, at=["amb", "seal"]) * psi
    for k, st in enumerate(("amb", "seal")):
        for j, axis in enumerate(("x", "y")):
            A = H[2 * k + j]
            want = np.real(A * np.exp(1j * W * t))
            assert np.max(np.abs(sim.output(f"{axis}_{st}") - want)) < 1e-7 * abs(A), (st, axis)
    # the time-domain bend force is Re(K_R e_j psi e^{i angle})
    ang = 0.37
    np.testing.assert_allclose(bend_force(r, "seal", psi.real, psi.imag, ang),
                               np.real(F * psi * np.exp(1j * ang)), rtol=1e-12,
                               atol=1e-12 * np.abs(F).max() * abs(psi))


def test_bend_vectors_follow_eq_37_and_are_self_equilibrated():
    r = table1_rotor(shear=False)
    j = r.node("seal")
    d = bend_distance_vector(r, "seal")
    z = r.nodes
    assert np.all(d[:2 * j + 2] == 0.0)
    np.testing.assert_allclose(d[2 * j + 2::2], -(z[j + 1:] - z[j]))
    np.testing.assert_allclose(d[2 * j + 3::2], -1.0)
    e = bend_vector(r, "seal")
    np.testing.assert_allclose(e, np.r_[d, -1j * d])
    f = bend_force_vector(r, "seal", form="u")[: 2 * r.n_nodes].real
    nz = np.flatnonzero(np.abs(f) > 1e-9 * np.abs(f).max())
    assert set(nz) <= {2 * j, 2 * j + 1, 2 * j + 2, 2 * j + 3}
    # no net force or moment: orthogonal to rigid translation and rotation
    assert abs(f @ r.translation_vector) < 1e-9 * np.abs(f).max()
    rot = np.zeros(2 * r.n_nodes)
    rot[0::2], rot[1::2] = z, 1.0
    assert abs(f @ rot) < 1e-9 * np.abs(f).max()
    # F_Rj for an Euler-Bernoulli element: K_e [0, 0, -l, -1] = EI [6/l^2, 4/l, -6/l^2, 2/l]
    l = z[j + 1] - z[j]
    EI = E * np.pi * 0.015**4 / 4
    assert bend_restoring_force(r, "seal") == pytest.approx(
        EI * np.sqrt(2 * 36 / l**4 + 16 / l**2 + 4 / l**2), rel=1e-10)
    # the complex form loads both planes: |K_R e_j| = sqrt(2) F_Rj
    assert np.linalg.norm(bend_force_vector(r, "seal")) == pytest.approx(
        np.sqrt(2) * bend_restoring_force(r, "seal"), rel=1e-12)


@pytest.mark.parametrize("shear", [False, True])
def test_static_deflection_of_simply_supported_shaft(shear):
    L, R, g = 1.2, 0.02, 9.81
    geo = RotorGeometry([ShaftSection(L, R)], material=STEEL,
                        stations={"a": 0.0, "mid": L / 2, "b": L},
                        attachments=[support_at("a"), support_at("b")])
    r = geo.build(max_element_length=L / 8, shear=shear)
    res = static_deflection(r, gravity=g)
    A, I = np.pi * R**2, np.pi * R**4 / 4
    w = STEEL.density * A * g
    exact = -5 * w * L**4 / (384 * E * I)
    if shear:
        exact -= w * L**2 / (8 * cowper_shear_coefficient(0.3) * STEEL.shear_modulus * A)
    # consistent loads: nodally exact for a uniform load
    assert res.y("mid") == pytest.approx(exact, rel=1e-10)
    assert res.r[r.dof("mid", "x")] == 0.0


def test_static_deflection_reactions_carry_the_weight():
    r = table1_rotor(amb="linear")
    res = static_deflection(r, gravity=9.81)
    np.testing.assert_allclose(res.bearing_forces.sum(axis=0), [0.0, 3.25 * 9.81], rtol=1e-10,
                               atol=1e-9)
    # unsupported rotor: clear error
    with pytest.raises(Exception, match="not fully supported"):
        static_deflection(table1_rotor(), gravity=9.81)
