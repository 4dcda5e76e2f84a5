"""Steady-state actuation formulation: analytic limits and cross-method agreement (no FMUs)."""

import cmath
import math

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.actuation import (Actuation, ActuationLimits, ActuationOptions,
                                               AngleSet, actuation_problem, assess_actuation,
                                               bounce_threshold, contact_free_orbit,
                                               effective_unbalance, optimize_actuation,
                                               rub_balance_function, synchronous_amb,
                                               tangential_deficit)
from rotorcosim.optimization.problem import table1_problem
from rotorcosim.optimization.rub_modes import eq52_closed_form, solve_rub_modes


@pytest.fixture(scope="module")
def paper():
    return actuation_problem(variant="paper-eq52")


@pytest.fixture(scope="module")
def refined_ideal():
    return actuation_problem(variant="refined", amb_model="ideal")


def _rho(ap):
    """Largest |U_eff| with min tau >= margin for eq 52:
    (c Im(Z_a (1 - i mu)) - margin U) / sqrt(1 + mu^2)."""
    p = ap.problem
    za = ap.amb.dynamic_stiffness - p.m_r * p.speed**2
    return (p.c_rb * (za.imag - p.mu * za.real) - ap.limits.existence_margin * p.unbalance_force) \
        / math.sqrt(1 + p.mu**2), za


def test_passive_eq52_equilibria_and_stability_match_rub_modes(paper):
    a = assess_actuation(paper, Actuation(), bounce=False)
    ref = solve_rub_modes(paper.problem, variant="paper-eq52-rigid")  # the TDB is prescribed
    assert [e.trapped for e in a.equilibria] == [m.trapped for m in ref.modes] == [True, False]
    for e, m in zip(a.equilibria, ref.modes):
        assert e.contact_force_N == pytest.approx(m.contact_force_N, rel=1e-9)
        assert e.phase_lag_deg == pytest.approx(m.phase_lag_deg, abs=1e-7)


@pytest.mark.parametrize("act", [Actuation(4e-5, 1.0), Actuation(7e-5, 3.5, 60.0, 2.0),
                                 Actuation(counter_force=150.0, counter_phase=2.5)])
def test_actuated_eq52_is_the_passive_problem_with_the_effective_unbalance(paper, act):
    """Shift z -> z - z_b(t): the rubs are eq 52's at e_eff = |U_eff| / (m Omega^2), rotated."""
    p = paper.problem
    ue = effective_unbalance(paper, act)
    ref = eq52_closed_form(p.with_(e=abs(ue) / (p.m_r * p.speed**2)), closure="rigid")
    got = assess_actuation(paper, act, bounce=False).equilibria
    assert len(got) == len(ref)
    assert len(ref) == (0 if act.whirl_amplitude == 7e-5 else 2)  # |U_eff| 259 N < 268.6 N
    for e, (f, phi) in zip(got, ref):
        assert e.contact_force_N == pytest.approx(f, rel=1e-9)
        # rotor relative to the TDB offset sits at c_rb e^{-i phi} rotated by arg(U_eff)
        rel = (e.rotor_uv - e.ring_uv) / cmath.exp(1j * cmath.phase(ue))
        assert rel == pytest.approx(p.c_rb * cmath.exp(-1j * phi), abs=1e-12)


@pytest.mark.parametrize("act", [Actuation(3e-5, 3.2), Actuation(6e-5, 0.8)])
def test_refined_rubs_and_their_stability_match_the_eigenvalue_analysis(refined_ideal, act):
    """Ring + Hertz: forces and trapped flags (d tau/d theta vs rotating-frame eigenvalues)."""
    p = refined_ideal.problem
    ue = effective_unbalance(refined_ideal, act)
    ref = solve_rub_modes(p.with_(e=abs(ue) / (p.m_r * p.speed**2)), variant="refined",
                          contact=refined_ideal.contact)
    got = assess_actuation(refined_ideal, act, bounce=False).equilibria
    assert len(got) == len(ref.modes) >= 2
    for e, m in zip(got, ref.modes):
        assert e.contact_force_N == pytest.approx(m.contact_force_N, rel=1e-7)
        assert e.trapped is m.trapped


def test_tangential_deficit_is_the_eq52_discriminant(paper):
    """min tau = (c Im(Z_a (1 - i mu)) - sqrt(1 + mu^2) |U_eff|) / U (closed form)."""
    p = paper.problem
    za = paper.amb.dynamic_stiffness - p.m_r * p.speed**2
    for act in (Actuation(), Actuation(8e-5, 3.3), Actuation(counter_force=300.0,
                                                                counter_phase=math.pi)):
        ue = abs(effective_unbalance(paper, act))
        expect = (p.c_rb * (za.imag - p.mu * za.real) - math.hypot(1, p.mu) * ue) \
            / p.unbalance_force
        a = assess_actuation(paper, act, angles=720, bounce=False)
        assert a.min_tangential_deficit == pytest.approx(expect, abs=2e-5)
        assert (a.min_tangential_deficit > 0) == (not a.equilibria)


@pytest.mark.parametrize("actuators", ["tdb", "amb"])
def test_eq52_optimum_is_the_closest_point_of_the_no_rub_disk(paper, actuators):
    """|U - Z_a w_c| <= rho: least whirl (U - rho)/|Z_a| at arg(U/Z_a); least force U - rho
    at pi."""
    rho, za = _rho(paper)
    U = paper.problem.unbalance_force
    r = optimize_actuation(paper, actuators=actuators)
    a = r.actuation
    if actuators == "tdb":
        assert a.counter_force == 0.0
        assert a.whirl_amplitude == pytest.approx((U - rho) / abs(za), rel=1e-5)
        assert math.degrees(a.whirl_phase) == pytest.approx(
            math.degrees(cmath.phase(U / za)) % 360, abs=0.2)
    else:
        assert a.whirl_amplitude == 0.0
        assert a.counter_force == pytest.approx(U - rho, rel=1e-5)
        assert math.degrees(a.counter_phase) == pytest.approx(180.0, abs=0.2)
    assert r.assessment.recovers and not r.assessment.equilibria
    assert r.assessment.min_tangential_deficit == pytest.approx(
        paper.limits.existence_margin, rel=1e-4)
    ok = [s for s in r.starts if s.success]
    assert len(ok) >= len(r.starts) - 1 and all(s.iterations > 0 and s.wall_time_s > 0
                                                for s in r.starts)
    assert all(s.return_status for s in r.starts)


@pytest.mark.parametrize("actuators", ["tdb", "amb"])
def test_exchange_tracks_the_minimum_of_tau_in_one_pass(paper, actuators):
    """The violating minimum found after the first pass becomes a variable of the NLP: one
    exchange solve puts the constraint on the minimum, which then meets the margin on a
    0.01 deg grid (fixed angles leave it between grid angles, a pass later still short)."""
    opt = ActuationOptions()
    r = optimize_actuation(paper, actuators=actuators, options=opt)
    assert len(r.starts) == opt.phase_starts + 1
    _th, tau, _fn = tangential_deficit(paper, r.actuation, angles=36000)
    assert np.nanmin(tau) >= paper.limits.existence_margin * (1 - opt.exchange_tol)
    assert len(r.angles_rad) == opt.angles + 1


def test_angle_set_windows_follow_their_minima():
    a = AngleSet.grid(4).with_minima([1.0], 0.1)
    assert a.fixed == AngleSet.grid(4).fixed and a.windows == ((0.9, 1.1),)
    assert a.with_minima([1.05], 0.1).fixed == tuple(sorted(a.fixed + (1.05,)))  # inside one
    assert a.followed([1.0]) is None                                # inside: stays
    moved = a.followed([1.1])                                       # on the edge: re-centred
    assert moved.windows == (pytest.approx((1.0, 1.2)),) and moved.fixed == a.fixed
    z = np.concatenate([np.zeros(4), [0.5, 0.5], [1.02], [0.3]])    # s_j, w_A, theta*, s*
    assert a.tracked(z).tolist() == [1.02]


def test_combined_optimum_splits_by_the_weights(paper):
    """Both actuators shorten U_eff along the same line; the weighted least-squares split of
    the reduction U - rho between them is the closed-form one."""
    rho, za = _rho(paper)
    U = paper.problem.unbalance_force
    w = (1.0, 200.0)
    r = optimize_actuation(paper, actuators="both",
                           options=ActuationOptions(weights=w, phase_starts=3))
    a = r.actuation
    e_max, f_max = paper.max_whirl_amplitude, paper.max_counter_force
    # reductions d_t = |Z_a| eps, d_a = F with d_t + d_a = U - rho, minimizing
    # w_t (d_t / (|Z_a| e_max))^2 + w_a (d_a / f_max)^2
    ct, cf = w[0] / (abs(za) * e_max) ** 2, w[1] / f_max**2
    d_t = (U - rho) * cf / (ct + cf)
    assert abs(za) * a.whirl_amplitude == pytest.approx(d_t, rel=1e-4)
    assert a.counter_force == pytest.approx(U - rho - d_t, rel=1e-4)


def test_describing_function_tends_to_the_linearized_amb():
    p = table1_problem()
    lin = synchronous_amb(p, model="linear")
    df = synchronous_amb(p, model="describing-function")
    for ang in (0.0, 0.7):
        w = 1e-6 * cmath.exp(1j * ang)
        F = complex(*np.asarray(df.describing_function([w.real, w.imag], [0.0, 0.0])).ravel())
        assert -F / w == pytest.approx(lin.dynamic_stiffness, rel=2e-5)
    # counter-force through the hold and amplifier: the linear gain
    i_ff = 1.0 / lin.current_gain
    F = complex(*np.asarray(df.describing_function([0.0, 0.0], [i_ff, 0.0])).ravel())
    assert F == pytest.approx(lin.counter_force_gain, rel=1e-4)


def test_describing_function_converges_spectrally_in_the_samples():
    """Harmonic-balance truncation: the error falls by orders of magnitude per doubling."""
    p = table1_problem()
    w = [5.5e-4 * math.cos(-0.9), 5.5e-4 * math.sin(-0.9)]
    vals = {n: complex(*np.asarray(synchronous_amb(p, samples=n).describing_function(
        w, [0.0, 0.0])).ravel()) for n in (8, 16, 32, 64)}
    err = [abs(vals[n] - vals[64]) for n in (8, 16, 32)]
    assert err[1] < 1e-2 * err[0] and err[2] < 1e-2 * max(err[1], 1e-14) + 1e-9
    assert err[1] / abs(vals[64]) < 1e-4


def test_contact_free_orbit_under_actuation(paper):
    """Orbit A: (Z - m Omega^2) w = U + F (eq 49-50 with the counter-force)."""
    p = paper.problem
    w0 = contact_free_orbit(paper)
    assert w0 == pytest.approx(p.contact_free_orbit, rel=1e-12)
    act = Actuation(counter_force=200.0, counter_phase=math.pi)
    za = paper.amb.dynamic_stiffness - p.m_r * p.speed**2
    assert contact_free_orbit(paper, act) == pytest.approx((p.unbalance_force - 200.0) / za,
                                                          rel=1e-12)


def test_orbit_gap_margin_becomes_the_active_constraint():
    """Gap margin 0.43 mm: orbit A must sit within 70 um of the TDB centre, so the whirl
    (along orbit A, eq 53 literal) grows from 89.7 um to |w_A| - 70 um."""
    ap = actuation_problem(variant="paper-eq52", limits=ActuationLimits(orbit_gap_margin=4.3e-4))
    r = optimize_actuation(ap, actuators="tdb")
    w_A = contact_free_orbit(ap)
    assert r.assessment.orbit_A_gap_m == pytest.approx(4.3e-4, rel=1e-6)
    assert r.actuation.whirl_amplitude == pytest.approx(abs(w_A) - 7e-5, rel=1e-5)
    assert r.assessment.amb_current_budget_N <= ap.limits.amb_force
    tight = actuation_problem(variant="paper-eq52",
                              limits=ActuationLimits(orbit_gap_margin=4.5e-4))
    with pytest.raises(ComponentError, match="no start converged"):
        optimize_actuation(tight, actuators="tdb")  # needs 113 um > the 0.1 mm stroke


def test_bounce_orbits_constrain_the_effective_unbalance():
    """mu = 0.2: trapped bounce B1 exists; the optimum keeps |U_eff| below its threshold."""
    ap = actuation_problem(table1_problem(mu=0.2), variant="paper-eq52")
    thr = bounce_threshold(ap.problem)
    assert 0.0 < thr < ap.problem.unbalance_force
    a0 = assess_actuation(ap, Actuation())
    assert a0.trapped_bounce and not a0.recovers
    r = optimize_actuation(ap, actuators="amb", options=ActuationOptions(phase_starts=3))
    ue = abs(effective_unbalance(ap, r.actuation))
    assert ue <= (1 - ap.limits.bounce_margin) * thr * (1 + 1e-6)
    assert r.assessment.trapped_bounce == () and r.assessment.recovers


def test_bounce_threshold_grid_runs_through_the_given_map():
    """The first grid's points go through ``grid_map`` (as on Dask workers); same threshold."""
    from rotorcosim.optimization.actuation_balance import _bounce_names

    problem = table1_problem(mu=0.2)
    calls = []

    def recording_map(fn, args):
        args = list(args)
        calls.append(len(args))
        return [fn(a) for a in args]

    plain = bounce_threshold(problem, points=3, bisections=2)
    _bounce_names.cache_clear()
    mapped = bounce_threshold(problem, points=3, bisections=2, grid_map=recording_map)
    assert calls == [3]
    assert mapped == plain and 0.0 < mapped < problem.unbalance_force


def test_balance_function_units(paper):
    f = rub_balance_function(paper)
    out = f(0.3, 2.0, [1e-5, 0.0, 0.0, 0.0])
    assert float(out[2]) == pytest.approx(2.0 * paper.problem.unbalance_force)


def test_limits_and_bad_input():
    ap = actuation_problem(variant="paper-eq52")
    assert ap.max_whirl_amplitude == pytest.approx(1e-4)  # min(0.1 mm stroke, 0.8-0.5-0.2 mm)
    assert ap.max_counter_force == pytest.approx(2500.0 - 3.25 * 9.81)
    with pytest.raises(ComponentError, match="whirl_amplitude"):
        Actuation(-1e-5, 0.0)
    with pytest.raises(ComponentError, match="counter_phase"):
        Actuation(counter_phase=math.nan)
    with pytest.raises(ComponentError, match="variant"):
        actuation_problem(variant="eq53")
    with pytest.raises(ComponentError, match="actuators"):
        optimize_actuation(ap, actuators="piezo")
    with pytest.raises(ComponentError, match="angles"):
        ActuationOptions(angles=0)
    with pytest.raises(ComponentError, match="stroke"):
        ActuationLimits(stroke=0.0)
    with pytest.raises(ComponentError, match="critical speed"):
        actuation_problem(table1_problem(speed=200.0), variant="paper-eq52")
