"""Min/max decimation of long plot lines: per column, the extremes (and so the peaks) stay."""

import numpy as np
import pytest

from rotorcosim.cosim.plots import contact_force_figure, min_max_decimate


def _columns(t, t0, t1, columns):
    """Column of each time, as the decimation cuts the axis."""
    edges = np.linspace(t0, t1, columns + 1)[1:-1]
    return np.searchsorted(edges, t, side="right")


def test_every_column_keeps_its_minimum_maximum_first_and_last():
    rng = np.random.default_rng(7)
    t = np.sort(rng.uniform(0.0, 2.0, 60_001))
    y = np.cumsum(rng.normal(size=t.size))
    z = rng.normal(size=t.size) ** 3
    columns = 700
    td, yd, zd = min_max_decimate(t, y, z, columns=columns)
    assert len(td) <= 6 * columns + 2
    assert np.all(np.diff(td) > 0)                      # time order, no duplicates
    full, dec = _columns(t, t[0], t[-1], columns), _columns(td, t[0], t[-1], columns)
    for c in range(columns):
        m, d = full == c, dec == c
        assert yd[d].max() == y[m].max() and yd[d].min() == y[m].min()
        assert zd[d].max() == z[m].max() and zd[d].min() == z[m].min()
        assert td[d][0] == t[m][0] and td[d][-1] == t[m][-1]
    # the kept points are samples of the signal, not new values
    idx = np.searchsorted(t, td)
    assert np.array_equal(t[idx], td) and np.array_equal(y[idx], yd)


def test_an_isolated_peak_survives():
    t = np.linspace(0.0, 0.3, 30_001)
    f = np.where(np.sin(2000 * t) > 0, 1800.0, 0.0)
    f[12_345] = 4940.6
    td, fd = min_max_decimate(t, f)
    assert len(td) < len(t) / 3
    assert fd.max() == 4940.6 and td[fd.argmax()] == t[12_345]


def test_gaps_stay_gaps_and_do_not_hide_extremes():
    t = np.linspace(0.0, 1.0, 50_000)
    y = np.sin(50 * t)
    y[1000] = np.nan
    y[1001] = -3.0
    td, yd = min_max_decimate(t, y, columns=100)
    assert np.isnan(yd).sum() == 1 and td[np.isnan(yd)][0] == t[1000]
    assert np.nanmin(yd) == -3.0


@pytest.mark.parametrize("n", [0, 1, 2, 100])
def test_short_lines_are_returned_unchanged(n):
    t = np.linspace(0.0, 1.0, n)
    td, yd = min_max_decimate(t, t ** 2, columns=50)
    assert np.array_equal(td, t) and np.array_equal(yd, t ** 2)


def test_contact_force_figure_draws_decimated_lines_with_the_peak():
    t = np.linspace(0.0, 0.3, 30_001)
    f = 1800.0 + 100.0 * np.sin(4000 * t)
    f[20_000] = 4940.6
    fig = contact_force_figure(t, f, x_b=1e-4 * np.cos(1000 * t), y_b=1e-4 * np.sin(1000 * t))
    line = fig.axes[0].get_lines()[0]
    assert len(line.get_xdata()) < len(t) / 3
    assert max(line.get_ydata()) == 4940.6
    assert max(fig.axes[1].get_lines()[0].get_ydata()) == pytest.approx(0.1, rel=1e-6)
