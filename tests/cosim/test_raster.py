"""The Pillow renderer: ticks as matplotlib chooses them, geometry of what is drawn, no matplotlib."""

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from rotorcosim.cosim import raster
from rotorcosim.cosim.charts import (Arrays, Chart, Line, Panel, VLine, contact_force_chart,
                                     orbit_chart)

WHITE = (255, 255, 255)


def _fixed(x, y):
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    return lambda lo, hi: (x[lo:hi], y[lo:hi])


def _chart(*panels, size=(6.0, 4.0), rows=1, cols=1):
    return Chart(size, rows, cols, list(panels))


def _color_pixels(img: Image.Image, rgb, tol=40) -> np.ndarray:
    """``(row, col)`` of the pixels within ``tol`` of colour ``rgb``."""
    a = np.asarray(img.convert("RGB")).astype(int)
    return np.argwhere(np.abs(a - np.array(rgb)).sum(axis=2) <= tol)


def _rgb(name):
    h = raster.COLORS[name].lstrip("#")
    return tuple(int(h[i:i + 2], 16) for i in (0, 2, 4))


# --- ticks -------------------------------------------------------------------------------

def test_ticks_are_those_of_matplotlibs_auto_locator():
    from matplotlib.ticker import MaxNLocator

    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(2000):
        centre = rng.normal() * 10.0 ** rng.integers(-6, 7)
        span = 10.0 ** rng.uniform(-7, 7)
        lo, hi = centre - span * rng.uniform(0, 1), centre + span * rng.uniform(0.01, 1)
        nbins = int(rng.integers(1, 10))
        ref = MaxNLocator(nbins=nbins, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
        tol = 1e-9 * (hi - lo)
        ref = ref[(ref >= lo - tol) & (ref <= hi + tol)]
        if abs(centre) > 1e4 * span:  # matplotlib subtracts an offset there; ticks then agree
            continue                    # only to its rounding
        ours = raster.nice_ticks(lo, hi, nbins)
        assert len(ours) == len(ref), (lo, hi, nbins, ours, ref)
        np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-9 * (hi - lo))
        checked += 1
    assert checked > 1500


@pytest.mark.parametrize("ticks, labels, exponent", [
    ([0.0, 0.5, 1.0], ["0.0", "0.5", "1.0"], None),
    ([-0.1, 0.0, 0.1], ["\u22120.1", "0.0", "0.1"], None),
    ([0, 1000, 2000, 3000], ["0", "1000", "2000", "3000"], None),
    ([0.0, 0.25, 0.5], ["0.00", "0.25", "0.50"], None),
    ([0.0, 2e-6, 4e-6], ["0", "2", "4"], -6),
    ([0.0, 2.5e6, 5e6], ["0.0", "2.5", "5.0"], 6),
    ([0.0, 2e-5, 4e-5], ["0", "2", "4"], -5),
    ([0.0, 1e-4, 2e-4], ["0.0000", "0.0001", "0.0002"], None),
])
def test_tick_labels(ticks, labels, exponent):
    assert raster.tick_labels(np.array(ticks)) == (labels, exponent)


def test_tick_labels_agree_with_matplotlibs_formatter_on_plain_ranges():
    from matplotlib.ticker import ScalarFormatter

    rng = np.random.default_rng(3)
    for _ in range(300):
        lo = rng.normal() * 10.0 ** rng.integers(-3, 4)
        span = 10.0 ** rng.uniform(-2, 4)
        ticks = raster.nice_ticks(lo, lo + span, int(rng.integers(2, 10)))
        if len(ticks) < 2 or raster.tick_labels(ticks)[1] is not None:
            continue
        f = ScalarFormatter(useOffset=False)
        f.create_dummy_axis()
        f.axis.set_view_interval(lo, lo + span)
        f.set_locs(ticks)
        assert raster.tick_labels(ticks)[0] == [f(v) for v in ticks], ticks


# --- geometry ----------------------------------------------------------------------------

def test_image_size_and_a_marker_where_the_layout_puts_it():
    chart = _chart(Panel(lines=[Line(_fixed([0, 1], [0, 2]), 2, "C0"),
                                Line(_fixed([0.3], [1.4]), 1, "C3", marker=6.0)]))
    img = raster.render(chart, dpi=100)
    assert img.size == (600, 400)
    (p,) = raster.layout(chart, dpi=100)
    # the view: the data limits widened by 5 % each side
    assert (p.x.lo, p.x.hi) == pytest.approx((-0.05, 1.05))
    assert (p.y.lo, p.y.hi) == pytest.approx((-0.1, 2.1))
    x0, y0, x1, y1 = p.box
    px = x0 + (0.3 - p.x.lo) / (p.x.hi - p.x.lo) * (x1 - x0)
    py = y0 + (p.y.hi - 1.4) / (p.y.hi - p.y.lo) * (y1 - y0)
    red = _color_pixels(img, _rgb("C3"), tol=60)
    assert len(red) > 20
    cy, cx = red.mean(axis=0)
    assert abs(cx + 0.5 - px) < 1.0 and abs(cy + 0.5 - py) < 1.0


def test_an_equal_aspect_panel_has_one_scale_and_a_circle_stays_round():
    t = np.linspace(0, 2 * np.pi, 721)
    r = 2e-4
    src = Arrays(len(t), {"x": 3e-4 * np.cos(t) + 1e-4, "y": 1e-4 * np.sin(t), "a": 0 * t})
    chart = orbit_chart(src, "x", "y", clearance=r)
    chart.panels[0].legend = False  # nothing else black inside the panel
    (p,) = raster.layout(chart)
    x0, y0, x1, y1 = p.box
    sx, sy = (x1 - x0) / (p.x.hi - p.x.lo), (y1 - y0) / (p.y.hi - p.y.lo)
    assert sx == pytest.approx(sy, rel=1e-12)
    img = raster.render(chart)
    black = _color_pixels(img, (0, 0, 0), tol=120)
    inside = black[(black[:, 1] > x0 + 3) & (black[:, 1] < x1 - 3)
                   & (black[:, 0] > y0 + 3) & (black[:, 0] < y1 - 3)]
    cx = x0 + (0.0 - p.x.lo) * sx       # the clearance circle: centre 0, radius r * 1e3 mm
    cy = y0 + (p.y.hi - 0.0) * sy
    radius = np.hypot(inside[:, 1] + 0.5 - cx, inside[:, 0] + 0.5 - cy)
    assert np.all(np.abs(radius - r * 1e3 * sx) < 1.5)
    # dashed: its pixels cover well under the whole circumference
    assert len(inside) < 0.9 * 2 * np.pi * r * 1e3 * sx * 1.5


def test_a_shared_x_axis_spans_both_panels_data():
    top = Panel(lines=[Line(_fixed([0, 1], [0, 1]), 2, "C0")])
    bottom = Panel(lines=[Line(_fixed([-1, 0.5], [0, 1]), 2, "C0")], sharex=0)
    a, b = raster.layout(_chart(top, bottom, rows=2))
    assert (a.x.lo, a.x.hi) == (b.x.lo, b.x.hi) == pytest.approx((-1.1, 1.1))
    assert a.box[0] == b.box[0] and a.box[2] == b.box[2]
    assert a.box[3] < b.box[1]


def test_a_gap_in_a_line_is_left_blank_and_a_vertical_line_crosses_the_panel():
    x = np.linspace(0.0, 1.0, 101)
    y = np.full_like(x, 0.5)
    y[40:60] = np.nan
    chart = _chart(Panel(lines=[Line(_fixed(x, y), len(x), "C0", width=1.5),
                                Line(_fixed([0, 1], [0, 1]), 2, "C7", width=0.0001)],
                         vlines=[VLine(0.8, "C3", width=1.5)], grid=None))
    (p,) = raster.layout(chart)
    img = np.asarray(raster.render(chart))
    x0, y0, x1, y1 = p.box
    row = int(y0 + (p.y.hi - 0.5) / (p.y.hi - p.y.lo) * (y1 - y0))

    def col(v):
        return int(x0 + (v - p.x.lo) / (p.x.hi - p.x.lo) * (x1 - x0))

    blue = np.array(_rgb("C0"))
    band = img[row - 2:row + 3].astype(int)
    near_blue = np.abs(band - blue).sum(axis=2).min(axis=0) < 60
    assert near_blue[col(0.2)] and near_blue[col(0.9)]
    assert not near_blue[col(0.45):col(0.55)].any()
    red = _color_pixels(Image.fromarray(img), _rgb("C3"), tol=60)
    assert red[:, 0].min() <= y0 + 1 and red[:, 0].max() >= y1 - 2   # the whole height
    assert np.all(np.abs(red[:, 1] - col(0.8)) <= 2)


def test_a_long_line_is_read_a_piece_at_a_time_and_peaks_survive():
    n = 300_001
    t = np.linspace(0.0, 1.0, n)
    f = np.where(np.arange(n) == 123_457, 50.0, np.sin(2e3 * t))
    asked = []

    class Logged(Arrays):
        def column(self, name, rows=slice(None)):
            asked.append(len(range(*rows.indices(n))))
            return super().column(name, rows)

    chart = contact_force_chart(Logged(n, {"time": t, "f": f}), "f")
    assert max(asked) < n                         # decimated block by block
    (p,) = raster.layout(chart)
    assert p.y.hi == pytest.approx(50.0 + 0.05 * 51.0)
    img = raster.render(chart)
    x0, y0, x1, y1 = p.box
    peak_row = y0 + (p.y.hi - 50.0) / (p.y.hi - p.y.lo) * (y1 - y0)
    blue = _color_pixels(img, _rgb("C0"), tol=150)
    blue = blue[(blue[:, 1] >= x0) & (blue[:, 1] < x1)]
    assert blue[:, 0].min() <= peak_row + 1.5
    peak_col = x0 + (t[123_457] - p.x.lo) / (p.x.hi - p.x.lo) * (x1 - x0)
    assert np.all(np.abs(blue[blue[:, 0] < peak_row + 3, 1] - peak_col) < 3)


def test_pieces_join_end_to_end():
    x = np.arange(10.0)
    line = Line(_fixed(x, x), 10, "C0", piece=4)
    got = [p[0].tolist() for p in line.pieces()]
    assert got == [[0, 1, 2, 3, 4], [4, 5, 6, 7, 8], [8, 9]]
    assert line.limits() == ((0.0, 9.0), (0.0, 9.0))


def test_labels_titles_and_legend_are_drawn_around_and_in_the_panel():
    chart = _chart(Panel(lines=[Line(_fixed([0, 1], [0, 1]), 2, "C0", label="rotor")],
                         title="title", xlabel="x (mm)", ylabel="y (mm)", legend=True))
    (p,) = raster.layout(chart)
    a = np.asarray(raster.render(chart)).astype(int).sum(axis=2)
    x0, y0, x1, y1 = p.box
    dark = a < 300
    assert dark[:y0 - 2].any()                       # the title above
    assert dark[y1 + 2:].any()                       # tick labels and the x label below
    assert dark[:, :x0 - 2].any()                    # tick labels and the y label left
    # the legend's frame (light grey) in the upper right corner of the panel
    grey = np.abs(np.asarray(raster.render(chart)).astype(int) - 204).sum(axis=2) < 30
    corner = grey[y0:y0 + (y1 - y0) // 3, x0 + (x1 - x0) * 2 // 3:x1]
    assert corner.sum() > 50


def test_an_empty_or_constant_panel_still_draws():
    chart = _chart(Panel(lines=[Line(_fixed([np.nan], [np.nan]), 1, "C0")]),
                   Panel(lines=[Line(_fixed([0, 1, 2], [3.0, 3.0, 3.0]), 3, "C0")]), rows=2)
    a, b = raster.layout(chart)
    assert (a.x.lo, a.x.hi) == (0.0, 1.0)
    assert b.y.lo < 3.0 < b.y.hi
    assert raster.render(chart).size == (720, 480)


def test_the_pillow_renderer_does_not_import_matplotlib(tmp_path):
    code = (
        "import sys, numpy as np\n"
        "from rotorcosim.cosim import figures\n"
        "from rotorcosim.cosim.scenario import PlotSpec\n"
        "t = np.linspace(0, 0.01, 1001)\n"
        "cols = {'x': np.cos(1e3 * t), 'y': np.sin(1e3 * t), 'a': 1e3 * t, 'f': t}\n"
        "spec = PlotSpec(orbit=('x', 'y'), angle='a', force='f', clearance=1.0)\n"
        f"files = figures.run_figures(t, cols, spec, {str(tmp_path)!r})\n"
        f"files.update(figures.spectrum_figures(t, cols, spec, {str(tmp_path)!r}))\n"
        "assert sorted(files) == ['contact_force', 'contact_spectrum', 'orbit'], files\n"
        "print('matplotlib' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"
    for name in ("orbit.png", "contact_force.png", "contact_spectrum.png"):
        assert Image.open(tmp_path / name).mode == "RGB"


def test_points_repeating_a_pixel_are_left_out_and_the_line_keeps_its_ends():
    rng = np.random.default_rng(1)
    px = np.concatenate([10.2 + 0.5 * rng.random(1000), np.linspace(11.0, 40.0, 30),
                         40.1 + 0.5 * rng.random(500)])
    py = np.concatenate([5.3 + 0.5 * rng.random(1000), np.linspace(6.0, 20.0, 30),
                         20.2 + 0.5 * rng.random(500)])
    kx, ky = raster._distinct(px, py)
    assert (kx[0], ky[0]) == (px[0], py[0]) and (kx[-1], ky[-1]) == (px[-1], py[-1])
    assert 30 <= len(kx) <= 34
    # every point left out lies in the pixel of the point kept before it
    kept = np.isin(px, kx)
    last = np.maximum.accumulate(np.where(kept, np.arange(len(px)), 0))
    assert np.all(np.floor(px[~kept]) == np.floor(px[last[~kept]]))
    assert np.all(np.floor(py[~kept]) == np.floor(py[last[~kept]]))


def test_view_limits_are_matplotlibs_for_the_same_chart():
    from rotorcosim.cosim.charts import spectrum_chart
    from rotorcosim.cosim.plots import figure_of

    t = np.linspace(0.0, 0.05, 5001)
    src = Arrays(len(t), {"time": t, "f": 200 * np.maximum(0, np.sin(4e3 * t)) + 3 * t,
                          "xb": 2e-5 * np.cos(1e3 * t), "yb": 3e-5 * np.sin(1e3 * t) - 1e-5})
    charts = [contact_force_chart(src, "f", x_b="xb", y_b="yb"),
              spectrum_chart(t, src.column("f"), speed=1e3, marks={4.0: 12.5})]
    for chart in charts:
        fig = figure_of(chart)
        fig.draw_without_rendering()
        for ax, p in zip(fig.axes, raster.layout(chart)):
            np.testing.assert_allclose((p.x.lo, p.x.hi), ax.get_xlim(), rtol=1e-12)
            np.testing.assert_allclose((p.y.lo, p.y.hi), ax.get_ylim(), rtol=1e-12)
