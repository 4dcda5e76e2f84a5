"""Backward whirl estimates (eq 46-47): rolling kinematics and force formulas."""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.backward_whirl import backward_whirl_estimate, rolling_whirl_frequency
from rotorcosim.optimization.problem import table1_problem

P = table1_problem()


def test_rolling_contact_point_is_at_rest():
    """No slip: rotor centre velocity plus spin velocity at the contact point cancel."""
    w = backward_whirl_estimate(P)
    om = w.whirl_frequency_rad_s
    for theta in np.linspace(0.0, 2 * np.pi, 7):
        n = np.exp(1j * theta)                   # centre at c_rb n, contact at R_b n
        v_centre = 1j * om * P.c_rb * n
        v_surface = v_centre + 1j * P.speed * P.R_r * n
        assert abs(v_surface) < 1e-12 * P.speed * P.R_r


def test_table1_frequencies():
    w = backward_whirl_estimate(P)
    assert w.frequency_ratio == pytest.approx(-P.R_r / P.c_rb, rel=1e-14)   # -30
    assert w.paper_frequency_ratio == pytest.approx(P.R_b / P.c_rb, rel=1e-14)  # 31, eq 46
    assert w.paper_frequency_ratio > 30.0   # "a factor above 30"
    # with R_b = R_r + c_rb the paper's value is the whirl relative to the spinning rotor
    assert abs(w.relative_frequency_rad_s) == pytest.approx(w.paper_frequency_rad_s, rel=1e-12)


def test_contact_force_formulas():
    w = backward_whirl_estimate(P)
    assert w.paper_contact_force_N == pytest.approx(
        P.m_r * P.c_rb * (P.R_b / P.c_rb) ** 2 * P.speed**2, rel=1e-14)   # eq 47: 1.56 MN
    assert w.contact_force_N == pytest.approx(P.m_r * P.R_r**2 / P.c_rb * P.speed**2, rel=1e-14)
    assert w.amb_corrected_force_N == pytest.approx(w.contact_force_N - P.k_amb * P.c_rb)
    # the force dwarfs the unbalance force (section 3.2: "greatly exceed")
    assert w.force_to_unbalance_ratio > 1000.0
    # the AMB damping drag on the whirl is within what friction can transmit
    assert w.tangential_force_N == pytest.approx(P.c_amb * abs(w.whirl_frequency_rad_s) * P.c_rb)
    assert w.rolling_sustainable and w.tangential_force_N < w.friction_limit_N


def test_force_scales_with_speed_squared():
    f1 = backward_whirl_estimate(P.with_(speed=500.0)).contact_force_N
    f2 = backward_whirl_estimate(P.with_(speed=1000.0)).contact_force_N
    assert f2 / f1 == pytest.approx(4.0, rel=1e-12)


def test_rotating_race():
    # a race turning at Omega R_r / R_b removes the whirl; faster races reverse it
    still = rolling_whirl_frequency(P.speed, rotor_radius=P.R_r, clearance=P.c_rb,
                                    race_speed=P.speed * P.R_r / P.R_b, bore_radius=P.R_b)
    assert abs(still) < 1e-9
    w = backward_whirl_estimate(P, race_speed=0.5 * P.speed)
    assert w.whirl_frequency_rad_s == pytest.approx((0.5 * P.R_b - P.R_r) * P.speed / P.c_rb)


def test_bad_input():
    with pytest.raises(ComponentError, match="clearance"):
        rolling_whirl_frequency(1000.0, rotor_radius=0.015, clearance=0.0)
    with pytest.raises(ComponentError, match="race_speed"):
        backward_whirl_estimate(P, race_speed=float("nan"))
