"""Dormant laws: ``f`` as if written inline, ``f_quiet`` equal to it wherever the guard is negative."""

import numpy as np
import pytest

from rotorcosim.models.bearings.tdb import tdb
from rotorcosim.models.component import ComponentError
from rotorcosim.models.simulate import rk4_quiet_step_function, rk4_step_function
from rotorcosim.models.table1 import table1_parameters

from dormant_support import bouncer


def test_f_is_the_inline_law_bit_for_bit_and_only_dormant_components_get_f_quiet():
    rng = np.random.default_rng(3)
    inline, dormant = bouncer(False), bouncer(True)
    assert inline.f_quiet is None and inline.guard is None
    assert dormant.f_quiet is not None
    p = inline.parameter_vector()
    for _ in range(500):
        x = rng.normal(1e-3, 5e-4, 2)
        u = rng.normal(0.0, 10.0, 1)
        a = inline.f(0.0, x, [], u, p).full()
        assert np.array_equal(a, dormant.f(0.0, x, [], u, p).full())
        assert np.array_equal(inline.g(0.0, x, [], u, p).full(), dormant.g(0.0, x, [], u, p).full())
        quiet = dormant.f_quiet(0.0, x, [], u, p).full()
        if x[0] < 1e-3:   # out of contact: the same numbers without the law
            assert np.array_equal(a, quiet)
        elif x[0] > 1e-3:
            assert not np.array_equal(a, quiet)
        assert float(dormant.guard(0.0, x, [], u, p)) == x[0] - 1e-3


def test_the_quiet_rk4_substep_is_the_full_one_where_no_stage_touches_the_law():
    c = bouncer(True)
    full, quiet = rk4_step_function(c), rk4_quiet_step_function(c)
    p = c.parameter_vector()
    h = 1e-5
    for x0, v0, engaged in [(0.5e-3, 0.0, 0), (0.999e-3, 0.01, 0),   # nowhere near the wall
                            (0.99999e-3, 2.0, 3),    # reaches the wall by the second stage
                            (1.001e-3, -0.01, 4)]:   # in contact at every stage
        x = np.array([x0, v0])
        x_full = full(0.0, x, [], [0.0], [0.0], p, h).full()
        x_quiet, n = quiet(0.0, x, [], [0.0], [0.0], p, h)
        assert float(n) == engaged, (x0, v0)
        if engaged == 0:
            assert np.array_equal(x_full, x_quiet.full())
        else:
            assert not np.array_equal(x_full, x_quiet.full())


def test_a_nan_guard_counts_as_engaged():
    c = bouncer(True)
    _, n = rk4_quiet_step_function(c)(0.0, [np.nan, 0.0], [], [0.0], [0.0],
                                       c.parameter_vector(), 1e-5)
    assert float(n) == 4


def test_no_quiet_step_without_a_dormant_law():
    with pytest.raises(ComponentError, match="no dormant law"):
        rk4_quiet_step_function(bouncer(False))


@pytest.mark.parametrize("race", ["fixed", "rotating"])
def test_tdb_out_of_contact_the_quiet_substep_equals_the_full_one(race):
    c = tdb(race=race)
    clearance = table1_parameters("tdb")["clearance"]
    full, quiet = rk4_step_function(c), rk4_quiet_step_function(c)
    p = c.parameter_vector({"whirl_amplitude": 2e-5, "whirl_ramp_time": 0.0})
    rng = np.random.default_rng(11)
    x = c.start_vector()
    seen = {0: 0, "engaged": 0}
    for _ in range(300):
        r = clearance * rng.uniform(0.2, 1.05)
        th = rng.uniform(0, 2 * np.pi)
        u = c.input_vector({"x_r": r * np.cos(th), "y_r": r * np.sin(th),
                            "vx_r": rng.normal(0, 0.2), "vy_r": rng.normal(0, 0.2),
                            "speed": 1000.0, "angle": rng.uniform(0, 100)})
        du = rng.normal(0.0, 10.0, c.n_u)
        xs = x + rng.normal(0, 1e-6, c.n_x)
        x_full = full(0.01, xs, [], u, du, p, 1e-6).full()
        x_quiet, n = quiet(0.01, xs, [], u, du, p, 1e-6)
        if float(n) == 0:
            seen[0] += 1
            assert np.array_equal(x_full, x_quiet.full())
        else:
            seen["engaged"] += 1
    assert seen[0] > 100 and seen["engaged"] > 10
