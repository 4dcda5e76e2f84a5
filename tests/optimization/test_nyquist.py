"""Nyquist encirclement count on loops with known closed-loop poles."""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.nyquist import nyquist


@pytest.mark.parametrize("K", [0.5, 0.99 - 0.5j, 1.02, 1.5 + 4j, 3.0, -2.0 + 0.1j,
                               0.9 + 20j, 1.1 - 20j, 40.0 + 1j])
def test_single_lag_unstable_iff_re_K_above_one(K):
    """1 - K/(1 + s tau) = 0 at s = (K - 1)/tau: unstable iff Re K > 1."""
    tau = 7.0
    res = nyquist(lambda w: K / (1 + 1j * w * tau), features=[0.0], widths=[1 / tau])
    assert res.converged
    assert res.stable == (np.real(K) < 1)
    assert res.encirclements == (1 if np.real(K) > 1 else 0)
    assert abs(res.winding + res.encirclements) < 1e-6


def test_multiple_encirclements():
    """K/(1+s)^6 with K = 4^6: roots s = 4 e^{2 pi i k/6} - 1, three in the RHP."""
    res = nyquist(lambda w: 4.0**6 / (1 + 1j * w) ** 6, features=[0.0], widths=[1.0])
    assert res.encirclements == 3 and res.unstable_poles == 3
    # complex gain: rotate the roots; count from the closed form
    K = 3.0**5 * np.exp(0.4j)
    roots = K ** (1 / 5) * np.exp(2j * np.pi * np.arange(5) / 5) - 1
    res = nyquist(lambda w: K / (1 + 1j * w) ** 5, features=[0.0], widths=[1.0])
    assert res.encirclements == int(np.sum(roots.real > 0)) == 2


def _random_loop(rng, n):
    """Strictly proper complex rational loop with stable, non-conjugate poles."""
    poles = -rng.uniform(0.05, 3.0, n) + 1j * rng.uniform(-20, 20, n)
    num = (rng.normal(size=n) + 1j * rng.normal(size=n)) * rng.uniform(0.5, 30)
    num[0] = 0.0                                    # degree(num) < degree(den)
    den = np.poly(poles)

    def L(w):
        s = 1j * np.asarray(w)
        return np.polyval(num, s) / np.polyval(den, s)

    char = np.polysub(den, num)                      # 1 - N/D = 0  <=>  D - N = 0
    return L, poles, int(np.sum(np.roots(char).real > 0)), np.roots(char)


def test_random_rational_loops_match_polynomial_roots():
    rng = np.random.default_rng(7)
    counts = []
    for trial in range(40):
        L, poles, z, roots = _random_loop(rng, int(rng.integers(2, 6)))
        if np.min(np.abs(roots.real)) < 1e-3:
            continue                                  # marginal: skip
        res = nyquist(L, features=poles.imag, widths=-poles.real)
        assert res.converged, trial
        assert res.unstable_poles == z, (trial, res.winding, roots)
        counts.append(z)
    assert max(counts) >= 2 and min(counts) == 0      # the sample covers several counts


def test_classical_minus_one_convention():
    """1 + K/(1+s)^3 with K = 10: roots -1 + 10^{1/3} e^{+-i pi/3} are unstable."""
    res = nyquist(lambda w: 10.0 / (1 + 1j * w) ** 3, features=[0.0], widths=[1.0],
                  critical_point=-1.0)
    assert res.unstable_poles == 2
    assert nyquist(lambda w: 7.0 / (1 + 1j * w) ** 3, features=[0.0], widths=[1.0],
                   critical_point=-1.0).stable


@pytest.mark.parametrize("a, K, stable", [(0.5, -1.0, True), (0.5, -0.2, False),
                                          (2.0, -1.0 + 3j, False)])
def test_open_loop_unstable_pole(a, K, stable):
    """L = K/(s - a), a > 0: the closed-loop pole a + K; P = 1 must be given."""
    res = nyquist(lambda w: K / (1j * w - a), features=[0.0], widths=[a],
                  open_loop_rhp_poles=1)
    assert res.stable == stable
    assert res.unstable_poles == (0 if (a + K).real < 0 else 1)


def test_locus_near_the_critical_point_is_refined():
    """A locus passing 1e-4 from +1: the grid follows it, the count stays right."""
    tau, K = 1.0, 1.0 + 1e-4
    res = nyquist(lambda w: K / (1 + 1j * w * tau), features=[0.0], widths=[1.0])
    assert res.encirclements == 1
    assert res.min_distance == pytest.approx(1e-4, rel=1e-3)


def test_errors():
    with pytest.raises(ComponentError, match="strictly proper"):
        nyquist(lambda w: np.ones_like(w, dtype=complex), features=[0.0], widths=[1.0])
    with pytest.raises(ComponentError, match="shape"):
        nyquist(lambda w: np.ones(3, dtype=complex), features=[0.0], widths=[1.0])
    with pytest.raises(ComponentError, match="widths"):
        nyquist(lambda w: 1 / (1 + 1j * w), features=[0.0, 1.0], widths=[1.0])
    with pytest.raises(ComponentError, match="non-finite"), np.errstate(all="ignore"):
        nyquist(lambda w: 1 / (1j * w), features=[0.0], widths=[1.0])
