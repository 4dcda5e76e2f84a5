"""Synchronous rub modes C1, C2 (paper eq 52): two solution methods, stability, limits."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.problem import (amb_law_from_position_function, magnetic_amb_law,
                                             table1_contact, table1_problem)
from rotorcosim.optimization.rub_modes import (RubSolverOptions, constrained_model,
                                               eq52_closed_form, eq52_residual,
                                               frictionless_closed_form, refined_force_balance,
                                               solve_rub_modes)

P = table1_problem()
PAPER_MEAN_FORCE = 1650.0  # N, section 3.8 / Fig. 9


@pytest.fixture(scope="module")
def paper():
    """Eq 52 closed by a rigid TDB (eps_rb = c_rb): the hand linearizations below are its."""
    return solve_rub_modes(P, variant="paper-eq52-rigid")


@pytest.fixture(scope="module")
def mount():
    """Eq 52 as the paper writes it: closed by the passive mount, eps_rb = c_rb + f_c / k_b."""
    return solve_rub_modes(P)


@pytest.fixture(scope="module")
def refined():
    return solve_rub_modes(P, variant="refined")


def test_eq52_casadi_equals_closed_form_and_two_solutions(paper):
    closed = eq52_closed_form(P, closure="rigid")
    assert len(paper.modes) == 2 and len(closed) == 2
    for m, (f, phi) in zip(paper.modes, closed):
        assert abs(m.contact_force_N - f) <= 1e-9 * f
        assert abs(m.phase_lag_rad - phi) <= 1e-9
        # and the root satisfies eq 52 as written
        r = np.asarray(eq52_residual(P, m.contact_force_N, m.phase_lag_rad, closure="rigid"))
        assert np.max(np.abs(r)) < 1e-12


def test_eq52_mount_closure_table1(mount, paper):
    """Table 1, 1000 rad/s: C1 1955 N at 38.8 deg (trapped), C2 1121 N at 148.0 deg (unstable)."""
    assert mount.variant == "paper-eq52" and len(mount.modes) == 2
    c1, c2 = mount.mode("C1"), mount.mode("C2")
    assert c1.contact_force_N == pytest.approx(1955.0, rel=0.01)
    assert abs(c1.phase_lag_deg - 38.8) <= 0.5 and c1.trapped
    assert c2.contact_force_N == pytest.approx(1121.0, rel=0.01)
    assert abs(c2.phase_lag_deg - 148.0) <= 0.5 and not c2.trapped
    for m, (f, phi) in zip(mount.modes, eq52_closed_form(P)):
        assert abs(m.contact_force_N - f) <= 1e-9 * f and abs(m.phase_lag_rad - phi) <= 1e-9
        assert m.whirl_radius_m == pytest.approx(P.c_rb + f / P.k_b, rel=1e-12)
        r = np.asarray(eq52_residual(P, m.contact_force_N, m.phase_lag_rad))
        assert np.max(np.abs(r)) < 1e-12
    # the rigid closure is 4-6 % lower
    for mm, mr in zip(mount.modes, paper.modes):
        assert 0.04 <= 1.0 - mr.contact_force_N / mm.contact_force_N <= 0.06


def test_c1_trapped_c2_unstable(paper):
    c1, c2 = paper.mode("C1"), paper.mode("C2")
    assert c1.trapped and not c2.trapped
    assert np.all(c1.eigenvalues.real < 0) and np.any(c2.eigenvalues.real > 0)
    assert np.all(np.abs(c1.multipliers) < 1) and np.any(np.abs(c2.multipliers) > 1)
    # the trapped rub is the more in-phase one (paper section 3.2)
    assert c1.phase_lag_deg < 90.0 < c2.phase_lag_deg
    assert c1.contact_force_N > c2.contact_force_N > 0


def test_constrained_eigenvalues_match_hand_linearization(paper):
    """phi'' + (2 xi wn + 2 mu W) phi' + (e W^2 / c)(cos phi0 + mu sin phi0) phi = 0."""
    for m in paper.modes:
        phi0 = m.phase_lag_rad
        a1 = 2 * P.xi * P.omega_n + 2 * P.mu * P.speed
        a0 = P.e * P.speed**2 / P.c_rb * (math.cos(phi0) + P.mu * math.sin(phi0))
        expect = np.sort_complex(np.roots([1.0, a1, a0]))
        got = np.sort_complex(m.eigenvalues)
        assert np.allclose(got, expect, rtol=1e-9, atol=1e-9)


def test_lagrange_multiplier_is_eq52_contact_force(paper):
    model = constrained_model(P, ring=False)
    for m in paper.modes:
        lam = float(np.asarray(model.outputs(ca.DM([m.phase_lag_rad, 0.0])))[0, 0])
        assert abs(lam - m.contact_force_N) <= 1e-9 * m.contact_force_N


def test_frictionless_limit():
    p0 = P.with_(mu=0.0)
    res = solve_rub_modes(p0, variant="paper-eq52-rigid")
    exact = frictionless_closed_form(p0)
    assert len(res.modes) == len(exact) == 2
    for m, (f, phi) in zip(res.modes, exact):
        assert abs(m.contact_force_N - f) <= 1e-9 * f
        assert abs(m.phase_lag_rad - phi) <= 1e-9
    # mu = 0: f_c = m(-Re(D) c +- sqrt(u^2 - (Im D c)^2)); Table 1: 1925.55 N and 1031.95 N
    assert [round(m.contact_force_N, 2) for m in res.modes] == [1925.55, 1031.95]


def test_no_rub_when_unbalance_too_small():
    """|D| c_rb > e Omega^2 (+ friction) rules out a rub: eq 52 has no root with f_c > 0."""
    small = P.with_(e=1e-6)
    assert eq52_closed_form(small) == []
    assert solve_rub_modes(small).modes == ()


@pytest.mark.parametrize("contact", ["rigid", "hertz"])
def test_refined_equilibria_match_scalar_force_balance(contact):
    c = "rigid" if contact == "rigid" else table1_contact()
    res = solve_rub_modes(P, variant="refined", contact=c)
    scalar = refined_force_balance(P, c)
    assert len(res.modes) == len(scalar) == 2
    for m, (f, phi) in zip(res.modes, scalar):
        assert abs(m.contact_force_N - f) <= 1e-9 * f
        d = complex(*m.orbit_uv[0]) - complex(*m.ring_uv[0])  # contact normal, ring to rotor
        assert abs(((-np.angle(d)) % (2 * np.pi)) - phi) <= 1e-8
        assert abs(abs(d) - P.c_rb - m.penetration_m) <= 1e-12
    assert res.mode("C1").trapped and not res.mode("C2").trapped


def test_compliant_rub_tends_to_rigid_contact_as_k_to_infinity():
    """f(K) - f_rigid is proportional to the penetration (f/K)^(2/3): fitted slope -2/3."""
    rigid = solve_rub_modes(P, variant="refined", contact="rigid").mode("C1").contact_force_N
    ks = np.array([1e10, 1e11, 1e12])
    diff = [solve_rub_modes(P, variant="refined", contact=table1_contact(stiffness=k))
            .mode("C1").contact_force_N - rigid for k in ks]
    slope = np.polyfit(np.log(ks), np.log(diff), 1)[0]
    assert abs(slope + 2.0 / 3.0) < 0.03, slope


def test_refined_c1_force_against_paper_figure(refined, paper):
    """Reported figure: C1 mean force over the paper's 1650 N (DESIGN.md: 15-25 % above)."""
    c1 = refined.mode("C1")
    ratio = c1.contact_force_N / PAPER_MEAN_FORCE
    assert 1.15 < ratio < 1.25, ratio
    # the refined rub sits on the eq-52 C1 branch: same phase quadrant, larger radius
    assert abs(c1.phase_lag_deg - paper.mode("C1").phase_lag_deg) < 5.0
    assert c1.whirl_radius_m > P.c_rb and c1.penetration_m > 0


def test_harmonic_balance_and_floquet_reproduce_rotating_equilibrium(refined):
    """The linear law run through the periodic (HB + Floquet) path: same force, exp(lambda T)."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [-P.k_amb * x, -P.k_amb * y])
    law = amb_law_from_position_function(f, P)
    res = solve_rub_modes(P, variant="refined", amb=law, options=RubSolverOptions(harmonics=4))
    for m_hb, m_eq in zip(res.modes, refined.modes):
        assert abs(m_hb.contact_force_N - m_eq.contact_force_N) <= 1e-8 * m_eq.contact_force_N
        assert m_hb.trapped == m_eq.trapped
        dominant_hb = np.sort(np.abs(m_hb.multipliers))[::-1][:4]
        dominant_eq = np.sort(np.abs(m_eq.multipliers))[::-1][:4]
        assert np.allclose(dominant_hb, dominant_eq, rtol=1e-6)
        assert m_hb.force_4x_amplitude_N < 1e-6


def test_magnetic_amb_linearizes_to_paper_law():
    law = magnetic_amb_law(P)
    pos, vel, b = ca.SX.sym("p", 2), ca.SX.sym("v", 2), ca.SX.sym("b", 2)
    J = ca.Function("J", [pos, vel, b], [ca.jacobian(law.function(pos, vel, b),
                                                     ca.vertcat(pos, vel))])
    j = np.asarray(J([0, 0], [0, 0], [0, 0]))
    assert abs(-j[0, 0] - P.k_amb) < 1e-4 * P.k_amb and abs(-j[1, 1] - P.k_amb) < 1e-4 * P.k_amb
    assert abs(-j[0, 2] - P.c_amb) < 1e-4 * P.c_amb and abs(j[0, 1]) < 1e-6 * P.k_amb


@pytest.mark.slow
def test_magnetic_amb_rub_by_harmonic_balance():
    res = solve_rub_modes(P, variant="refined", amb=magnetic_amb_law(P),
                          options=RubSolverOptions(harmonics=10))
    c1, c2 = res.mode("C1"), res.mode("C2")
    assert c1.trapped and not c2.trapped
    # the 8-pole AMB makes the rub non-circular: a 4 Omega component of the contact force
    assert 100.0 < c1.force_4x_amplitude_N < 1000.0
    assert 1.0 < c1.contact_force_N / PAPER_MEAN_FORCE < 1.3
    # harmonic-balance accuracy: the one-period flow from the HB state closes on itself
    assert c1.residual < 1e-3


def test_gravity_with_integral_action():
    res = solve_rub_modes(P, variant="refined", gravity=True, options=RubSolverOptions(harmonics=6))
    ref = solve_rub_modes(P, variant="refined")
    c1 = res.mode("C1")
    # the integrator carries the rotor weight; the mean rub force changes only at second order
    assert abs(c1.amb_bias[1] - P.m_r * P.g) < 0.02 * P.m_r * P.g
    assert abs(c1.contact_force_N - ref.mode("C1").contact_force_N) < 1e-4 * c1.contact_force_N
    assert c1.trapped


def test_bad_input_errors():
    with pytest.raises(ComponentError, match="variant"):
        solve_rub_modes(P, variant="paper")
    with pytest.raises(ComponentError, match="paper-eq52"):
        solve_rub_modes(P, contact="rigid")
    with pytest.raises(ComponentError, match="compliant contact"):
        solve_rub_modes(P, variant="refined", contact="rigid", gravity=True)
    with pytest.raises(ComponentError, match="m_r"):
        P.with_(m_r=-1.0)
    with pytest.raises(ComponentError, match="restitution"):
        P.with_(restitution=1.5)
