"""Bounce orbits (paper section 3.2, Fig. 7): shooting vs exact enumeration, re-simulation,
Poincare multipliers vs finite differences, the real Table 1 finding."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.bounce_modes import (BounceSearch, find_bounce_orbits, flight,
                                                  flight_function, impact_law, impact_map,
                                                  poincare_jacobian, simulate_impacts,
                                                  single_impact_orbits_exact)
from rotorcosim.optimization.problem import table1_problem

P = table1_problem()                 # Table 1, restitution 0.8 from the TDB data
P_DRY = table1_problem(mu=0.2)       # the same with dry steel-on-steel friction


@pytest.fixture(scope="module")
def dry():
    return find_bounce_orbits(P_DRY)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_flight_closed_form_against_numerical_integration():
    z0, v0 = 4e-4 * np.exp(0.7j), 0.2 - 0.35j
    p = P

    def rhs(t, s):
        f = p.e * p.speed**2 * np.exp(1j * p.speed * t)
        z, v = s[0] + 1j * s[1], s[2] + 1j * s[3]
        a = f - 2 * p.xi * p.omega_n * v - p.omega_n**2 * z
        return [s[2], s[3], a.real, a.imag]

    ts = np.linspace(0.0, 3 * p.period, 7)
    sol = solve_ivp(rhs, (0, ts[-1]), [z0.real, z0.imag, v0.real, v0.imag], t_eval=ts,
                    method="DOP853", rtol=1e-13, atol=1e-17)
    z, v = flight(p, z0, v0, ts)
    assert np.max(np.abs(z - (sol.y[0] + 1j * sol.y[1]))) < 1e-9 * p.c_rb
    assert np.max(np.abs(v - (sol.y[2] + 1j * sol.y[3]))) < 1e-9 * p.c_rb * p.speed
    # the real-arithmetic CasADi flight is the same closed form
    f = flight_function(p)
    for t in ts:
        zc, vc = (np.asarray(a).ravel() for a in f([z0.real, z0.imag], [v0.real, v0.imag], t))
        zn, vn = flight(p, z0, v0, t)
        assert abs(complex(*zc) - zn) < 1e-15 and abs(complex(*vc) - vn) < 1e-12


def test_impact_law():
    vn, vt = impact_law(P, 0.3, 0.1)
    assert vn == pytest.approx(-P.restitution * 0.3, rel=1e-15)
    # friction impulse = mu * normal impulse, against the (positive) slip
    assert (0.1 - vt) == pytest.approx(P.mu * (0.3 - vn), rel=1e-12)
    with pytest.raises(ComponentError, match="sticking"):
        impact_law(P.with_(mu=10.0, speed=1.0), 1.0, 0.0)
    with pytest.raises(ComponentError, match="inward departure"):
        impact_map(P, [0.0, 0.1, 0.0])
    with pytest.raises(ComponentError, match="restitution"):
        find_bounce_orbits(P.with_(restitution=0.0))


@pytest.mark.parametrize("restitution", [0.8, 0.5])
def test_table1_has_no_bounce_orbit(restitution):
    """Real finding: for Table 1 no single-impact loop is a valid bounce orbit.

    The shooting conditions have exactly two roots (the exact enumeration finds the
    same two), and both need the rotor to leave the TDB moving outwards (they are
    orbits of the unconstrained flight crossing the clearance circle), so the
    idealized impulsive model of Table 1 has no B-type orbit; section 3.2's B1..B4
    are not reproduced at mu = 0.05 (see test_dry_friction_*).
    """
    p = P.with_(restitution=restitution)
    res = find_bounce_orbits(p)
    assert res.orbits == ()
    exact = single_impact_orbits_exact(p)
    assert len(res.rejected) == len(exact) == 2
    for c in res.rejected:
        assert "departs outwards" in c.reason
        assert c.impacts[0, 1] > 0.0


@pytest.mark.parametrize("p", [P_DRY, table1_problem(speed=2000.0, restitution=0.5),
                               table1_problem(speed=1200.0, restitution=0.5)],
                         ids=["dry", "2000", "1200"])
def test_shooting_roots_equal_exact_enumeration(p):
    res = find_bounce_orbits(p)
    found = [o.impacts[0] for o in res.orbits] + [c.impacts[0] for c in res.rejected]
    exact = single_impact_orbits_exact(p)
    assert len(found) == len(exact)
    for a, vn, vt, tau in exact:
        match = [f for f in found
                 if abs(_wrap(f[0] - a)) < 1e-9 and abs(f[3] - tau) < 1e-9 * p.period]
        assert len(match) == 1
        assert abs(match[0][1] - vn) < 1e-9 and abs(match[0][2] - vt) < 1e-9


def test_dry_friction_gives_four_orbits_one_trapped(dry):
    """Table 1 with mu = 0.2: B1 (trapped, in phase) ... B4 (unstable), as in Fig. 7."""
    assert [o.name for o in dry.orbits] == ["B1", "B2", "B3", "B4"]
    assert len(dry.trapped) >= 1 and len(dry.unstable) >= 1
    b1 = dry.orbits[0]
    assert b1.trapped and b1.phase_lag_deg < 90.0
    assert not dry.orbits[-1].trapped and dry.orbits[-1].phase_lag_deg > 90.0
    for o in dry.orbits:
        assert np.all(o.impact_speed > 0) and np.all(o.impacts[:, 1] < 0)
        assert np.max(np.hypot(*o.orbit_uv.T)) <= P_DRY.c_rb * (1 + 1e-9)


def test_orbits_repeat_when_resimulated(dry):
    """Re-simulated from its impact state with the closed-form flight and the impact law."""
    for o in dry.orbits:
        states, taus = simulate_impacts(P_DRY, o.section_state, 5)
        start = o.section_state
        for s in states[1:]:
            assert abs(_wrap(s[0] - start[0])) < 1e-9
            assert np.max(np.abs(s[1:] - start[1:])) < 1e-9 * P_DRY.c_rb * P_DRY.speed
        assert np.allclose(taus, o.loop_time, rtol=1e-9)


def test_multipliers_match_finite_difference_jacobian(dry):
    vs = P_DRY.c_rb * P_DRY.speed
    for o in dry.orbits:
        x0 = o.section_state
        steps = np.array([1e-6, 1e-6 * vs, 1e-6 * vs])
        J = np.zeros((3, 3))
        for j in range(3):
            d = np.zeros(3)
            d[j] = steps[j]
            xp, _ = impact_map(P_DRY, x0 + d)
            xm, _ = impact_map(P_DRY, x0 - d)
            diff = xp - xm
            diff[0] = _wrap(diff[0])
            J[:, j] = diff / (2 * steps[j])
        Ja = poincare_jacobian(P_DRY, o.impacts)
        S = np.diag([1.0, 1 / vs, 1 / vs])  # compare in scaled coordinates
        Si = np.linalg.inv(S)
        assert np.max(np.abs(S @ (J - Ja) @ Si)) < 1e-5 * np.max(np.abs(S @ Ja @ Si))
        mf = np.sort_complex(np.linalg.eigvals(J))
        ma = np.sort_complex(o.multipliers)
        assert np.max(np.abs(mf - ma)) < 1e-5 * np.max(np.abs(ma))


def test_trapped_orbit_attracts_and_unstable_repels(dry):
    """Nonlinear check of the classification with the impact map itself."""
    vs = P_DRY.c_rb * P_DRY.speed
    for o in (dry.trapped[0], dry.unstable[-1]):
        x0 = o.section_state
        x = x0 + np.array([1e-6, 1e-6 * vs, -1e-6 * vs])
        d0 = None
        for _ in range(12):
            x, _ = impact_map(P_DRY, x)
        d = np.hypot(_wrap(x[0] - x0[0]), np.linalg.norm((x[1:] - x0[1:]) / vs))
        d0 = np.sqrt(3) * 1e-6
        if o.trapped:
            assert d < 0.2 * d0
        else:
            assert d > 5.0 * d0


def test_grazing_check_rejects_crossing_flights():
    p = table1_problem(speed=1200.0, restitution=0.5)
    res = find_bounce_orbits(p)
    crossing = [c for c in res.rejected if "leaves the clearance circle" in c.reason]
    assert len(res.orbits) == 1 and len(crossing) == 1
    c = crossing[0]
    assert c.max_radius_ratio > 1.0
    # the real flight from that state hits the TDB before the loop closes
    _, tau = impact_map(p, c.impacts[0, :3])
    assert tau < c.impacts[0, 3] * (1 - 1e-6)


def test_two_impact_loop_formulation(dry):
    """A period-1 orbit traversed twice solves the 2-impact shooting equations; its loop
    multipliers are the squares of the single loop's."""
    from rotorcosim.optimization.bounce_modes import _shooting_function

    vs = P_DRY.c_rb * P_DRY.speed
    b1 = dry.orbits[0]
    twice = np.vstack([b1.impacts, b1.impacts])
    z = np.column_stack([twice[:, 0], twice[:, 1] / vs, twice[:, 2] / vs,
                         twice[:, 3] / P_DRY.period]).ravel()
    assert np.max(np.abs(np.asarray(_shooting_function(P_DRY, 2)(z)))) < 1e-12
    m2 = np.sort_complex(np.linalg.eigvals(poincare_jacobian(P_DRY, twice)))
    assert np.allclose(m2, np.sort_complex(b1.multipliers**2), rtol=1e-9, atol=1e-12)
    # a small 2-impact search finds no other valid loop for this problem (reported figure)
    res = find_bounce_orbits(P_DRY, BounceSearch(impacts_per_loop=2, phase_starts=8,
                                                 flight_starts=10, max_flight=1.5))
    assert res.orbits == () and len(res.rejected) >= 1


def test_modes_figure_draws_every_mode(dry):
    from rotorcosim.studies.plots_modes import bounce_xy_figure, modes_uv_figure
    from rotorcosim.optimization.rub_modes import solve_rub_modes

    # mu = 0.2: eq 52 closed by the mount has no rub (the two merge and vanish); the rigid
    # closure still has C1 and C2
    fig = modes_uv_figure(P_DRY, rub=[solve_rub_modes(P_DRY, variant="paper-eq52-rigid")],
                          bounce=dry)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    for name in ("A", "B1", "B2", "B3", "B4", "C1", "C2"):
        assert any(lbl.startswith(name) for lbl in labels), name
    assert len(bounce_xy_figure(dry.orbits[0], loops=3).axes) == 2
