"""Bounce orbits (paper section 3.2, Fig. 7) against a co-simulation of the FMUs.

Table 1 (mu = 0.05) has no bounce orbit (tests/optimization/test_bounce_table1.py), so the check runs on
the ``[bounce_check]`` case of table1.toml: Table 1 with mu = 0.2 and restitution 0.85, the
``tdb`` FMU in its impulsive limit and the ``jeffcott`` FMU carrying the linear AMB. The
impact-map analysis predicts B1 trapped and B2-B4 unstable; the co-simulation started on
each orbit must do the same: stay on B1, leave the others.

Measured (step 1e-6 s, 0.15 s): B1 co-simulated impacts settle 1.6 deg and 3.5 % from the
predicted ones (the Flores contact restitutes slightly less than its parameter); B2, B3, B4
are left after 12, 7 and 7 ms, by 30-50 deg.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.bounce_modes import find_bounce_orbits, first_impact, impact_map
from rotorcosim.optimization.bounce_verify import (bounce_check_problem, bounce_scenario,
                                                   impact_sequence, verify_bounce_orbit)
from rotorcosim.optimization.problem import table1_problem

P = bounce_check_problem()


@pytest.fixture(scope="module")
def orbits():
    return {o.name: o for o in find_bounce_orbits(P).orbits}


def test_check_case_has_the_fig7_family(orbits):
    assert P.mu == 0.2 and P.restitution == 0.85 and P.speed == 1000.0 and P.c_rb == 5e-4
    assert sorted(orbits) == ["B1", "B2", "B3", "B4"]
    assert [orbits[n].trapped for n in sorted(orbits)] == [True, False, False, False]
    # B1, the trapped one, is the most in-phase bounce (the 'hard' TDB of section 3.2)
    assert orbits["B1"].phase_lag_deg < 40.0 < 140.0 < orbits["B4"].phase_lag_deg


@pytest.mark.slow
@pytest.mark.parametrize("perturbation", [0.0, 0.05])
def test_cosimulation_stays_on_the_trapped_orbit(orbits, perturbation):
    v = verify_bounce_orbit(orbits["B1"], perturbation=perturbation)
    assert v.stays and v.agrees and v.left_at_s is None
    n = v.impacts.time.size
    assert n >= 40  # one impact per loop (3.5 ms) over 0.15 s
    ang, spd = v.final_errors()
    assert ang < 3.0 and spd < 0.05
    # settled: the last impacts repeat (measured spread 0.14 deg over the last 5; an orbit
    # that is being left drifts by degrees per impact)
    assert np.ptp(np.degrees(v.impacts.angle[-5:])) < 0.3
    if perturbation:  # a 5 % kick decays: the first impacts are far from where they settle
        early = np.max(np.abs(v.angle_error_deg[:3] - v.angle_error_deg[-1]))
        assert early > 10.0 * np.ptp(np.degrees(v.impacts.angle[-5:]))  # measured 4.2 deg


@pytest.mark.slow
@pytest.mark.parametrize("name", ["B2", "B3", "B4"])
def test_cosimulation_leaves_an_unstable_orbit(orbits, name):
    v = verify_bounce_orbit(orbits[name], perturbation=0.01)
    assert not v.stays and v.agrees
    assert v.left_at_s is not None and v.left_at_s < 0.05
    # gone for good: by the end the rotor is free (orbit A) or in a continuous rub
    assert v.impacts.time[-1] < 0.1
    assert np.max(np.abs(v.angle_error_deg)) > 5.0 or v.impacts.in_contact_at_end


def test_impulsive_map_perturbations_grow_and_decay_at_the_multipliers(orbits):
    """A 1 % kick in the impulsive model itself: away from B2 at its multiplier 1.12 per
    impact (B2 left by > 20 deg within 40 impacts), back to B1 at its 0.73."""
    for name, grows in (("B2", True), ("B1", False)):
        o = orbits[name]
        lam = float(np.max(np.abs(o.multipliers)))
        s = o.section_state.copy()
        s[1] *= 1.01
        dev, ang = [], []
        for _ in range(40 if grows else 12):
            s, _tau = impact_map(P, s)
            dev.append(abs(s[1] / o.section_state[1] - 1.0))
            ang.append(abs(np.degrees(s[0] - o.section_state[0])))
        assert dev[10] / dev[5] == pytest.approx(lam**5, rel=0.1)
        if grows:
            assert lam > 1.0 and ang[-1] > 20.0
        else:
            assert lam < 1.0 and dev[-1] < 0.5 * dev[0]


def test_scenario_text_is_the_orbit_departure(orbits):
    o = orbits["B1"]
    text = bounce_scenario(o, perturbation=0.0)
    assert '"rotor.x_pos"' in text and "friction_coefficient = 0.2" in text
    assert "restitution = 0.85" in text and "ring_mass = 1000.0" in text
    with pytest.raises(ComponentError, match="bounce_scenario"):
        bounce_scenario(o, step=0.0)


def test_impact_sequence_of_synthetic_signals():
    t = np.arange(6) * 1e-3
    f = np.array([0.0, 5.0, 0.0, 0.0, 7.0, 7.0])
    x = np.full(6, 5e-4)
    y = np.zeros(6)
    imp = impact_sequence(t, x, y, np.full(6, 0.3), np.zeros(6), f, speed=0.0)
    assert imp.time.tolist() == [1e-3, 4e-3]
    assert np.allclose(imp.normal_speed, 0.3) and np.allclose(imp.angle, 0.0)
    assert imp.in_contact_at_end
    # interpolated to the clearance crossing: radius 0.49, 0.51 mm around the onset at 1 ms
    x = np.array([4.9e-4, 5.1e-4, 4.9e-4, 4.9e-4, 5.1e-4, 5.1e-4])
    imp = impact_sequence(t, x, y, np.full(6, 0.3), np.zeros(6), f, speed=0.0, clearance=5e-4)
    assert np.allclose(imp.time, [0.5e-3, 3.5e-3])


def test_first_impact_survives_slow_departures():
    """Departures with a tiny inward velocity used to hand brentq an interval without a sign
    change (the start rounds to the outside of the circle); each answer must be a crossing."""
    p = table1_problem()
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(200):
        a = rng.uniform(-np.pi, np.pi)
        vn, vt = -10 ** rng.uniform(-6, -0.5), rng.uniform(-0.6, 0.6)
        n0 = np.exp(1j * a)
        tau = first_impact(p, p.c_rb * n0, (vn + 1j * vt) * n0, t_max=3 * p.period)
        if tau is not None:
            from rotorcosim.optimization.bounce_modes import flight

            z, _v = flight(p, p.c_rb * n0, (vn + 1j * vt) * n0, tau)
            assert abs(abs(z) / p.c_rb - 1.0) < 1e-9
            found += 1
    assert found > 50


@pytest.fixture(scope="module")
def counter_force():
    """The least AMB counter-force that leaves no trapped rub and no trapped bounce (IPOPT)."""
    from rotorcosim.optimization.actuation import actuation_problem, optimize_actuation

    ap = actuation_problem(P, variant="paper-eq52")  # the linear AMB of the flight model
    return ap, optimize_actuation(ap, actuators="amb")


@pytest.mark.slow
def test_optimized_counter_force_frees_the_rotor_from_the_trapped_bounce(orbits, counter_force):
    from rotorcosim.optimization.actuation import assess_actuation, effective_unbalance

    ap, res = counter_force
    a = res.actuation
    pred = assess_actuation(ap, a)
    assert pred.recovers and pred.trapped_bounce == () and pred.equilibria == ()
    # the bounce constraint is the one that decides here: |U_eff| at (1 - margin) of the
    # least unbalance with a trapped bounce orbit
    u_eff = effective_unbalance(ap, a)
    assert abs(u_eff) == pytest.approx((1 - ap.limits.bounce_margin) * res.bounce_threshold_N,
                                       rel=1e-3)
    # applied to the rotor bouncing on B1 from 30 ms: it leaves B1 and ends contact-free
    v = verify_bounce_orbit(orbits["B1"], stop_time=0.2, effective_unbalance=u_eff,
                            actuation_time=0.03)
    assert not v.stays and v.left_at_s < 0.04
    assert v.free_after(0.1)  # measured: last contact at 53 ms


@pytest.mark.slow
def test_half_the_counter_force_leaves_the_rotor_on_a_trapped_bounce(orbits, counter_force):
    """Too little counter-force: the rotor moves to the trapped bounce orbit of the reduced
    effective unbalance, which the impulsive model predicts (measured 0.2 deg, 4 % off)."""
    from rotorcosim.optimization.actuation import Actuation, effective_unbalance

    ap, res = counter_force
    half = Actuation(counter_force=0.5 * res.actuation.counter_force,
                     counter_phase=res.actuation.counter_phase)
    u_eff = effective_unbalance(ap, half)
    moved = find_bounce_orbits(P.with_(e=abs(u_eff) / (P.m_r * P.speed**2)))
    b1 = moved.trapped[0]
    v = verify_bounce_orbit(orbits["B1"], stop_time=0.25, effective_unbalance=u_eff,
                            actuation_time=0.03)
    assert not v.free_after(0.2)
    last = v.impacts
    assert 0.25 - last.time[-1] < 2 * b1.loop_time  # still bouncing at the end
    angle = np.degrees(np.angle(np.exp(1j * (last.angle[-5:] - b1.impacts[0, 0]
                                             - np.angle(u_eff)))))
    assert np.max(np.abs(angle)) < 3.0
    assert np.max(np.abs(last.normal_speed[-5:] / b1.impact_speed[0] - 1.0)) < 0.06
