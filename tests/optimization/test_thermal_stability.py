"""Thermal-bend stability analyses: poles, Nyquist, thresholds and maps (eq 41–45)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.models.thermal.realization import ThermalRealization
from rotorcosim.models.thermal.section import ThermalSection
from rotorcosim.optimization.nyquist import nyquist
from rotorcosim.optimization.thermal_stability import (assess_stability, critical_parameter,
                                                       dominant_pole, example_loop,
                                                       parameter_map, speed_map,
                                                       threshold_speeds)


class LagLoop:
    """psi = K/(1 + s tau) psi: a one-mode 'thermal' loop with a constant gain."""

    def __init__(self, K, tau):
        self.K, self.tau = K, tau
        self.realization = ThermalRealization(np.array([-1 / tau]), np.array([1 / tau]),
                                              ThermalSection())

    def heat_gain(self, s, *, speed):
        return self.K * np.ones_like(np.asarray(s, complex))

    def characteristic(self, s, *, speed):
        return self.K / (1 + np.asarray(s, complex) * self.tau)


@pytest.mark.parametrize("K", [0.5 + 0.2j, 1.7 - 0.4j, 3.0 + 2.0j, -1.0])
def test_single_lag_pole_growth_and_spiral_rate(K):
    """s = (K - 1)/tau: growth rate (Re K - 1)/tau, spiral rate Im K / tau."""
    tau = 12.0
    p = dominant_pole(LagLoop(K, tau), 0.0)
    assert p.converged
    assert p.growth_rate == pytest.approx((K.real - 1) / tau, abs=1e-12)
    assert p.spiral_rate == pytest.approx(np.imag(K) / tau, abs=1e-12)
    nq = nyquist(lambda w: K / (1 + 1j * w * tau), features=[0.0], widths=[1 / tau])
    assert nq.stable == (p.growth_rate < 0)


@pytest.fixture(scope="module")
def loop():
    return example_loop()


def test_pole_solves_the_characteristic_equation_and_agrees_with_nyquist(loop):
    speeds = np.concatenate([np.linspace(100, 1000, 10), [620, 632, 636, 640, 642.5, 645]])
    m = speed_map(loop, speeds)
    for r in m.results:
        assert r.pole.converged
        assert abs(1 - loop.characteristic(np.array(r.dominant_pole),
                                           speed=r.speed_rad_s)) < 1e-8
        # realization estimate within 0.1 % of the root of the exact equation
        assert abs(r.pole.estimate - r.pole.s) < 1e-3 * abs(r.pole.s)
    # cross-method: the Nyquist verdict is the sign of the growth rate
    assert np.array_equal(m.stable, m.growth_rate < 0)
    assert set(m.unstable_speeds) == {632.0, 636.0, 640.0, 642.5}
    assert np.all(m.encirclements[~m.stable] >= 1)


def test_threshold_speeds_by_brentq_bracket_the_unstable_band(loop):
    """Newkirk: unstable just below the first critical speed (641 rad/s) only."""
    th = threshold_speeds(loop, (500.0, 800.0), n_scan=31)
    assert th.size == 2
    lo, hi = th
    assert 600 < lo < 641 < hi < 660
    for w, stable in [(lo - 0.3, True), (lo + 0.3, False), (hi - 0.3, False), (hi + 0.3, True)]:
        assert assess_stability(loop, w, with_pole=False).stable == stable
    # at a threshold the locus passes through +1 at omega = Im(pole)
    r = assess_stability(loop, lo)
    assert abs(r.dominant_pole.real) < 1e-5
    assert r.nyquist.min_distance < 1e-4
    assert r.nyquist.omega_closest == pytest.approx(r.dominant_pole.imag, abs=1e-3)


def test_sv_bound_is_conservative_and_sufficient(loop):
    for w in (150.0, 500.0, 636.0):
        r = assess_stability(loop, w)
        assert r.sv_bound_max >= np.abs(r.nyquist.L).max()
        if r.sv_bound_satisfied:
            assert r.stable
    soft = loop.replace(source=replace(loop.source, stiffness=1e3))
    r = assess_stability(soft, 150.0)
    assert r.sv_bound_satisfied and r.stable


def test_critical_seal_parameters_scale_with_mu_times_k(loop):
    """The loop is proportional to mu k: the critical products agree."""
    kc = critical_parameter(loop, "stiffness", (1e5, 1e8), speed=500.0)
    mc = critical_parameter(loop.replace(source=replace(loop.source, stiffness=2e5)),
                            "friction_coefficient", (0.01, 100.0), speed=500.0)
    assert mc * 2e5 == pytest.approx(0.2 * kc, rel=1e-7)
    at = loop.replace(source=replace(loop.source, stiffness=kc))
    r = assess_stability(at, 500.0)
    assert abs(r.dominant_pole.real) < 1e-8 and r.nyquist.min_distance < 1e-5
    for f, stable in [(0.97, True), (1.03, False)]:
        lp = loop.replace(source=replace(loop.source, stiffness=f * kc))
        assert assess_stability(lp, 500.0, with_pole=False).stable == stable


def test_parameter_maps(loop):
    m = parameter_map(loop, "half_arc", [0.05, 0.5, 1.5], [600.0])
    # a wider arc has a smaller first harmonic (sin t / t): less heat feedback
    assert m.growth_rate[0, 0] > m.growth_rate[1, 0] > m.growth_rate[2, 0]
    # axial position through a loop factory: the bend and the seal at node j
    from rotorcosim.models.thermal.loop import bend_vector_from_nodes
    z = np.linspace(0, 0.6, 7)

    def at_node(j):
        j = int(j)
        return loop.replace(rotor=loop.rotor.with_station(j, bend_vector_from_nodes(z, j)))

    pm = parameter_map(at_node, "station", [1, 3], [636.0])
    assert pm.stable[0, 0] and not pm.stable[1, 0]     # near a bearing: stable
    with pytest.raises(ComponentError, match="station"):
        parameter_map(loop, "station", [1], [600.0])
    with pytest.raises(ComponentError, match="parameter"):
        parameter_map(loop, "radius", [1], [600.0])
    with pytest.raises(ComponentError, match="same sign"):
        critical_parameter(loop, "stiffness", (1e3, 1e4), speed=300.0)
    with pytest.raises(ComponentError, match="speed_range"):
        threshold_speeds(loop, (800.0, 500.0))
