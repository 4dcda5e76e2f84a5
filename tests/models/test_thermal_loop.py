"""Rotor/thermal-bend loop (eq 36–45) with an explicit beam rotor and the package FE rotor."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.models.thermal.fe_rotor import FERotorBend
from rotorcosim.models.thermal.heat_input import bend_coefficients
from rotorcosim.models.thermal.loop import RotorMatrices, ThermalLoop, bend_vector_from_nodes
from rotorcosim.optimization.thermal_stability import example_loop, example_rotor


@pytest.fixture(scope="module")
def loop():
    return example_loop()


def test_pinned_shaft_with_a_mid_span_kink_bows_by_L_over_4():
    """Rigid bearings, static: a kink psi at mid-span lifts the mid-span by L psi / 4
    toward the bend direction; the complex input gives the forward circle (1, -i)."""
    rot = example_rotor(bearing_stiffness=1e13)
    Z = rot.at_speed(0.0).bend_response(np.array([0.0]), "complex")[0]
    assert Z[0] == pytest.approx(0.6 / 4, rel=1e-6)
    assert Z[1] == pytest.approx(-1j * 0.6 / 4, rel=1e-6)
    Zp = rot.at_speed(0.0).bend_response(np.array([0.0]), "paper")[0]
    assert Zp[0] == pytest.approx(0.6 / 4, rel=1e-6) and abs(Zp[1]) < 1e-9


def test_modal_expansion_equals_direct_solves(loop):
    at = loop.rotor.at_speed(640.0)
    assert at.use_modal
    s = 1j * np.array([0.0, 300.0, 640.5, 2500.0]) + 0.3
    Zd = np.linalg.solve(loop.rotor.dynamic_stiffness(s, 640.0),
                         (loop.rotor.K_R @ loop.rotor.bend_vector("complex"))[None, :, None])
    Zd = (loop.rotor.selector() @ Zd)[..., 0]
    assert np.allclose(at.bend_response(s), Zd, rtol=1e-9, atol=0)
    rows = np.linalg.solve(np.swapaxes(loop.rotor.dynamic_stiffness(s, 640.0), -1, -2),
                           np.broadcast_to(loop.rotor.selector().T, (4,) + (28, 2)))
    assert np.allclose(at.receptance_rows(s), np.swapaxes(rows, -1, -2), rtol=1e-9)


def test_newkirk_high_spot_in_phase_below_critical_lagging_above(loop):
    """Synchronous response to a bend: forward whirl in phase below the first critical
    (about 641 rad/s), 180 deg behind above it; the backward part vanishes (isotropic)."""
    crit = np.min(np.abs(loop.rotor.at_speed(0.0).poles.imag))
    assert 600 < crit < 700
    for speed, phase in [(200.0, 0.0), (500.0, 0.0), (900.0, -np.pi)]:
        Z = loop.bend_response(np.array([1j * speed]), speed)[0]
        eF, eB = 0.5 * (Z[0] + 1j * Z[1]), 0.5 * (Z[0] - 1j * Z[1])
        assert abs(eB) < 1e-9 * abs(eF)
        assert abs(np.angle(eF * np.exp(-1j * phase))) < np.radians(2)


def test_isotropic_loop_does_not_depend_on_the_element_angle(loop):
    w = np.array([-0.2, 0.0, 0.05])
    L0 = loop.open_loop(w, speed=600.0)
    L1 = loop.replace(source=replace(loop.source, angle=2.0)).open_loop(w, speed=600.0)
    assert np.allclose(L0, L1, rtol=1e-12)
    # eq 43 as printed ([d_j; 0]) sees only x: it scales with e^{i theta0} cos(theta0)
    lp = loop.replace(bend_input="paper")
    Lp0 = lp.open_loop(w, speed=600.0)
    Lp1 = lp.replace(source=replace(loop.source, angle=1.0)).open_loop(w, speed=600.0)
    assert np.allclose(Lp1, Lp0 * np.exp(1j) * np.cos(1.0), rtol=1e-10)
    assert np.allclose(Lp0, L0, rtol=1e-12)     # element on x: both inputs agree


def test_eq43_is_BT_times_orbit_per_bend(loop):
    w = np.array([0.0, 0.3])
    BTX, BTY = bend_coefficients(loop.section, loop.source, w, speed=500.0)
    Z = loop.bend_response(1j * (500.0 + w), 500.0)
    assert np.allclose(loop.open_loop(w, speed=500.0), BTX * Z[:, 0] + BTY * Z[:, 1])
    # the analytic continuation agrees on the axis
    assert np.allclose(loop.characteristic(1j * w, speed=500.0),
                       loop.open_loop(w, speed=500.0), rtol=1e-13)


@pytest.mark.parametrize("bend_input", ["complex", "paper"])
@pytest.mark.parametrize("speed", [150.0, 600.0, 641.0, 900.0])
def test_singular_value_bound_is_an_upper_bound(loop, bend_input, speed):
    lp = loop.replace(bend_input=bend_input)
    w = np.concatenate([-np.geomspace(1e-4, 3e3, 300)[::-1], [0.0], np.geomspace(1e-4, 3e3, 300),
                        np.linspace(-speed - 50, -speed + 50, 101)])
    L = np.abs(lp.open_loop(w, speed=speed))
    sv = lp.sv_bound(w, speed=speed)
    assert np.all(L <= sv.two_factor * (1 + 1e-12))
    assert np.all(sv.two_factor <= sv.bound * (1 + 1e-12))
    assert sv.maximum >= L.max()
    # eq 45: sigma([B_TX, B_TY]) and F_R
    BTX, BTY = bend_coefficients(lp.section, lp.source, w, speed=speed)
    assert np.allclose(sv.thermal, np.hypot(np.abs(BTX), np.abs(BTY)))
    assert sv.F_R == pytest.approx(np.linalg.norm(lp.rotor.K_R @ lp.rotor.bend_vector(bend_input)))


def test_complex_restoring_force_is_sqrt2_paper_value(loop):
    assert loop.rotor.restoring_force_norm("complex") == pytest.approx(
        np.sqrt(2) * loop.rotor.restoring_force_norm("paper"), rel=1e-14)


def test_eq44_bound_grows_with_mesh_refinement_while_the_loop_converges():
    """K_R e_j is a moment pair on the element after the bend: F_Rj ~ EI / l^2."""
    F, Lmax, bound = [], [], []
    w = np.linspace(-0.5, 0.5, 201)
    for ne in (2, 4, 8):
        lp = example_loop(n_elements=ne)
        F.append(lp.rotor.restoring_force_norm("paper"))
        Lmax.append(np.abs(lp.open_loop(w, speed=600.0)).max())
        bound.append(lp.sv_bound(w, speed=600.0).maximum)
    assert F[1] / F[0] == pytest.approx(4.0, rel=0.02)
    assert F[2] / F[1] == pytest.approx(4.0, rel=0.01)
    assert abs(Lmax[2] / Lmax[1] - 1) < abs(Lmax[1] / Lmax[0] - 1) < 0.05
    assert bound[2] / bound[1] > 4.0


def test_bend_vector_from_nodes_and_errors():
    d = bend_vector_from_nodes([0.0, 0.1, 0.25, 0.4], 1)
    assert np.allclose(d, [0, 0, 0, 0, -0.15, -1, -0.3, -1])
    with pytest.raises(ComponentError, match="bend_node"):
        bend_vector_from_nodes([0.0, 0.1], 2)
    I2, Z4 = np.eye(2), np.zeros((4, 4))
    good = dict(M=np.kron(I2, np.diag([1.0, 0.01])), C=Z4, G=Z4, K_B=np.eye(4), K_R=np.eye(4),
                d=np.array([0.0, -1.0]), station=0)
    RotorMatrices(**good)
    with pytest.raises(ComponentError, match="K_R: expected shape"):
        RotorMatrices(**{**good, "K_R": np.eye(3)})
    with pytest.raises(ComponentError, match="station"):
        RotorMatrices(**{**good, "station": 1})
    with pytest.raises(ComponentError, match=r"\bd: expected length"):
        RotorMatrices(**{**good, "d": np.zeros(3)})
    with pytest.raises(ComponentError, match="bend_input"):
        ThermalLoop(example_loop().section, example_loop().source, RotorMatrices(**good),
                    bend_input="x")


# -- the package's rotor FE model (models/rotor) -----------------------------------------
@pytest.fixture(scope="module")
def table1_fe():
    from rotorcosim.models.rotor.reduction import modal_reduction
    from rotorcosim.models.rotor.table1 import table1_rotor

    rot = table1_rotor(amb="linear")
    red = modal_reduction(rot, cutoff=2e4, bend_station="seal", correction_stations=("seal",))
    return rot, red


def test_fe_adapter_matches_the_rotor_package_bend_receptance(table1_fe):
    from rotorcosim.models.rotor.bend import bend_receptance

    rot, red = table1_fe
    full, reduced = FERotorBend(rot, "seal"), FERotorBend(red, "seal")
    for speed, w in [(300.0, 0.0), (800.0, 0.2), (1000.0, -3.0)]:
        ref = bend_receptance(rot, 1j * w, "seal", speed=speed)
        assert np.allclose(full.at_speed(speed).bend_response(1j * (speed + w)), ref,
                           rtol=1e-7)
        assert np.allclose(reduced.at_speed(speed).bend_response(1j * (speed + w)), ref,
                           rtol=1e-4)
        refp = bend_receptance(rot, 1j * w, "seal", speed=speed, form="u")
        assert np.allclose(full.at_speed(speed).bend_response(1j * (speed + w), "paper"), refp,
                           rtol=1e-7)
    from rotorcosim.models.rotor.bend import bend_restoring_force
    assert full.restoring_force_norm("paper") == pytest.approx(bend_restoring_force(rot, "seal"))
    with pytest.raises(ComponentError, match="station"):
        FERotorBend(rot, "nowhere")


def test_table1_fe_loop_bound_holds(table1_fe):
    _, red = table1_fe
    base = example_loop()
    lp = ThermalLoop(base.section, base.source, FERotorBend(red, "seal"))
    w = np.concatenate([-np.geomspace(1e-3, 2e4, 200)[::-1], [0.0], np.geomspace(1e-3, 2e4, 200)])
    for speed in (300.0, 1000.0):
        L = np.abs(lp.open_loop(w, speed=speed))
        assert np.all(L <= lp.sv_bound(w, speed=speed).bound)
