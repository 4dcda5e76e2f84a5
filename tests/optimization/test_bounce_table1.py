"""Bounce orbits of Table 1 (paper section 3.2, Fig. 7) under the readings of the idealized impact.

The paper reports four bounce orbits for Table 1 (B1, B2 trapped; B3, B4 unstable). The
impulsive model of :mod:`rotorcosim.optimization.bounce_modes` (closed-form flight on the
linear AMB, restitution ``r`` on the normal velocity, Coulomb friction impulse ``mu (1 + r)
m v_n-`` against the slip of the rotor surface) was examined at the Table 1 data
(``mu = 0.05``, ``omega_n = 300 rad/s``, ``xi = 0.2``, ``c_rb = 0.5 mm``, ``Omega = 1000
rad/s``; none of these changed) under every reading listed here. Measured finding: **no
reading gives a valid bounce orbit at Table 1**, so the Fig. 7 picture (trapped and unstable
B orbits) is not reproduced by this impulsive model, and no co-simulation check of a trapped
or unstable orbit can be made.

(a) Restitution 0 ... 1. For ``r <= 0.3`` (including the fully plastic ``r = 0``) the
    single-impact loop conditions have no root at all for flight times from 1e-4 to 10
    revolutions; for ``0.4 <= r <= 0.8`` there are exactly two roots and for ``r = 0.9`` up
    to the elastic ``r = 1`` four,
    and every one needs the rotor to leave the TDB moving outwards (``v_n+ = +0.095 ...
    +0.29 m/s``): they are unconstrained flights crossing the clearance circle, not bounces.
(b) Friction law. The rotor surface slides at ``Omega R_r = 15 m/s`` while the Coulomb
    impulse changes the tangential velocity by ``mu (1 + r) v_n- < 0.03 m/s`` at these roots,
    so a law that caps the tangential impulse at what stops the slip is never active: the
    sliding-Coulomb and capped laws are the same map here. Dropping friction (``mu = 0``, a
    race spun up to the rotor surface speed) changes nothing either. Orbits appear only with
    much more friction: at ``r = 0.8`` between ``mu = 0.15`` (none) and ``mu = 0.2`` (B1
    trapped, B2-B4 unstable, tests/optimization/test_bounce_modes.py); at ``r = 0.5`` none up to 0.2.
(c) Loops with 2 and 3 impacts (the ``impacts_per_loop`` search, which covers orbits that
    repeat in the rotating frame after several impacts and revolutions) at ``r`` = 0.05, 0.2,
    0.5, 0.8, 0.9: no valid loop; the roots found depart outwards or arrive moving inwards.
(d) Not the idealization: the passive Fig. 9 FMUs (8-pole AMB, TDB ring on its mount, Hertz
    contact) started from 160 initial contacts all end free (64) or in a continuous rub (96),
    none bouncing (benchmarks/bench_bounce_survey.py). The Fig. 7 family and its check by
    co-simulation are in tests/optimization/test_bounce_cosim.py (mu = 0.2, restitution 0.85).
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.optimization.bounce_modes import (BounceSearch, find_bounce_orbits, impact_law,
                                                  single_impact_orbits_exact)
from rotorcosim.optimization.problem import table1_problem

P = table1_problem()  # Table 1 data, mu = 0.05


@pytest.mark.slow
@pytest.mark.parametrize("restitution", [0.0, 0.1, 0.2, 0.3])
def test_low_restitution_has_no_loop_at_all(restitution):
    """(a) plastic and nearly plastic impacts: not even an unphysical root, 1e-4 ... 10 rev."""
    p = P.with_(restitution=restitution)
    assert single_impact_orbits_exact(p, tau_min=1e-4, tau_max=10.0, n_grid=60000) == []
    if restitution > 0.0:  # the shooting (plastic impacts are refused by it) agrees
        res = find_bounce_orbits(p)
        assert res.orbits == () and res.rejected == ()


@pytest.mark.parametrize("restitution,n_roots", [(0.4, 2), (0.5, 2), (0.6, 2), (0.7, 2),
                                                 (0.8, 2), (0.9, 4), (0.95, 4), (1.0, 4)])
@pytest.mark.slow
def test_higher_restitution_roots_all_depart_outwards(restitution, n_roots):
    """(a) the only roots of the loop conditions need an outward departure (v_n+ > 0)."""
    p = P.with_(restitution=restitution)
    res = find_bounce_orbits(p)
    assert res.orbits == ()
    assert len(res.rejected) == len(single_impact_orbits_exact(p)) == n_roots
    for c in res.rejected:
        assert "departs outwards" in c.reason
        assert c.impacts[0, 1] > 0.09  # m/s, outwards (measured 0.095 ... 0.29)


def test_friction_cap_is_never_active_at_table1():
    """(b) the Coulomb impulse is far below the one that stops the slip, for every root."""
    for r in (0.5, 0.8, 0.9):
        p = P.with_(restitution=r)
        for c in find_bounce_orbits(p).rejected:
            vn_arr = np.abs(c.arrival_normal_velocity)
            coulomb = p.mu * (1.0 + r) * vn_arr       # tangential velocity change (m/s)
            assert np.all(coulomb < 0.03)
            # slip-stopping change: the rotor surface speed plus the tangential velocity
            assert np.all(coulomb < 0.01 * (p.speed * p.R_r - 0.5))
    # for any arrival up to 2 m/s the sliding law keeps sliding: capped law == sliding law
    for vn in (0.1, 0.5, 2.0):
        for vt in (-0.5, 0.0, 0.5):
            vn_p, vt_p = impact_law(P, vn, vt)
            assert vt_p + P.speed * P.R_r > 14.0
            assert vt - vt_p == pytest.approx(P.mu * (1 + P.restitution) * vn, rel=1e-12)


@pytest.mark.parametrize("mu", [0.0, 0.15])
def test_friction_range_without_orbits(mu):
    """(b) no friction (race at the surface speed) and mu = 0.15 give no orbit at r = 0.8;
    orbits need mu >= ~0.2 (tests/optimization/test_bounce_modes.py), four times Table 1's."""
    res = find_bounce_orbits(P.with_(mu=mu))
    assert res.orbits == ()
    assert all("departs outwards" in c.reason for c in res.rejected)


@pytest.mark.slow
@pytest.mark.parametrize("k,restitution", [(2, 0.8), (2, 0.5), (3, 0.8)])
def test_multi_impact_loops_none_valid(k, restitution):
    """(c) a coarse multi-impact search (the full-grid measurement is in the module docstring)."""
    p = P.with_(restitution=restitution)
    res = find_bounce_orbits(p, BounceSearch(impacts_per_loop=k, phase_starts=12 if k == 3 else 24,
                                             flight_starts=20 if k == 3 else 40,
                                             min_flight=0.01, max_flight=2.0))
    assert res.orbits == ()
    for c in res.rejected:
        assert ("departs outwards" in c.reason or "arrives moving inwards" in c.reason
                or "leaves the clearance circle" in c.reason)


@pytest.mark.parametrize("restitution", [0.2, 0.5, 0.8, 0.9])
def test_impact_map_from_random_starts_never_settles_on_a_bounce(restitution):
    """Independent of any root finding: iterating the impact map from 30 random impact states,
    every run either leaves the TDB for good (no impact within 5 revolutions, decaying to
    orbit A) or chatters into continuous contact (``|v_n+|`` below 1 cm/s after at most ~50
    impacts: the accumulation of ever-smaller bounces that is the rub of rub_modes). None keeps
    bouncing, as a trapped B orbit would make some of them do."""
    from rotorcosim.models.component import ComponentError
    from rotorcosim.optimization.bounce_modes import impact_map

    p = P.with_(restitution=restitution)
    rng = np.random.default_rng(1)
    fates = {"free": 0, "rub": 0, "persists": 0}
    for _ in range(30):
        x = np.array([rng.uniform(-np.pi, np.pi), -rng.uniform(0.02, 0.6), rng.uniform(-0.5, 0.5)])
        fate = "persists"
        for _ in range(200):
            try:
                x, _ = impact_map(p, x, t_max=5 * p.period)
            except ComponentError:
                fate = "free"
                break
            if abs(x[1]) < 0.01:
                fate = "rub"
                break
        fates[fate] += 1
    assert fates["persists"] == 0
    assert fates["free"] > 0 and fates["rub"] > 0
