"""What the figures of a run show, described as data, independent of what draws them.

A :class:`Chart` is a figure described as data: its size, a grid of
:class:`Panel` objects, and in each the :class:`Line` and :class:`VLine`
items in drawing order, with colours, widths, labels, titles and the axes'
options (equal aspect, grid, legend, shared x axis). A line holds no points:
``read(lo, hi)`` gives its points ``lo:hi`` when it is drawn, so results kept
on disk are read a block at a time and a figure's memory does not grow with
the run. Two renderers draw a chart (:func:`rotorcosim.cosim.figures.save_chart`):

* ``"pillow"`` -- :func:`rotorcosim.cosim.raster.save_png`, rasterized with
  Pillow in the style of matplotlib's defaults; the default for the PNGs a
  run writes (:mod:`~rotorcosim.cosim.figures`).
* ``"matplotlib"`` -- :func:`rotorcosim.cosim.plots.figure_of`, a
  :class:`matplotlib.figure.Figure` (what :mod:`~rotorcosim.cosim.plots`
  returns, to adjust and save in any format).

This module imports neither. The charts of a run:

* :func:`orbit_chart` -- the rotor orbit in the stationary frame (x, y) and
  in the synchronously rotating frame (u, v), ``u + i v = (x + i y)
  exp(-i angle)``, with the clearance circle (paper Fig. 6); optionally the
  TDB ring motion.
* :func:`contact_force_chart` -- contact force against time over the TDB ring
  displacements (paper Fig. 9); long lines are reduced by
  :func:`min_max_decimate` to what the panel's pixel columns can show
  (minimum and maximum per column, so peaks stay).
* :func:`spectrum_chart` -- amplitude spectrum of the contact force, with the
  frequency axis in multiples of the rotor speed when it is given.

Lengths are plotted in mm, forces in N.

Example
-------
>>> import numpy as np
>>> t = np.linspace(0, 0.01, 200); w = 1000.0
>>> src = Arrays(200, {"x": 3e-4 * np.cos(w * t), "y": 3e-4 * np.sin(w * t), "a": w * t})
>>> chart = orbit_chart(src, "x", "y", angle="a", clearance=5e-4)
>>> [p.title for p in chart.panels], [line.label for line in chart.panels[0].lines]
(['stationary frame (x, y)', 'rotating frame (u, v)'], ['rotor', 'clearance'])
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from .results import ROW_BLOCK, Results, amplitude_spectrum

__all__ = ["Chart", "Panel", "Line", "VLine", "Arrays", "orbit_chart", "contact_force_chart",
           "spectrum_chart", "rotating_frame", "min_max_decimate", "decimate_rows"]

_MM = 1e3

#: points of an orbit line drawn at a time: a longer line is drawn in pieces of this many
#: points, each read when it is drawn, so that a figure's memory does not grow with the run
LINE_CHUNK = ROW_BLOCK
#: points of a decimated time trace of a run longer than LINE_CHUNK rows drawn at a time:
#: the antialiasing rasterizer's memory grows with the length of the strokes it fills at
#: once, and the min/max strokes of a decimated trace get longer as each pixel column
#: covers more of a longer run
TRACE_PIECE = 1024
#: points per panel width a time-series line is reduced to (2 per pixel column
#: of an 8-inch panel at 120 dpi, twice over)
TRACE_COLUMNS = 2000

Reader = Callable[[int, int], "tuple[np.ndarray, np.ndarray]"]


@dataclass
class Line:
    """``n`` points ``read(lo, hi) -> (x, y)`` joined by a line (or marked, with ``marker``).

    ``color`` is a matplotlib colour name (``"C0"``..``"C9"``, ``"k"``);
    ``width`` and ``marker`` (the diameter of round markers drawn instead of a
    line) are in points. A line of more than ``piece`` points is read and
    drawn ``piece`` points at a time.
    """

    read: Reader
    n: int
    color: str
    width: float = 0.6
    dashed: bool = False
    label: str | None = None
    marker: float | None = None
    piece: int = LINE_CHUNK

    def limits(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """``((xmin, xmax), (ymin, ymax))`` of the finite points; ``None`` if there are none."""
        low, high = np.full(2, np.inf), np.full(2, -np.inf)
        for lo in range(0, self.n, self.piece):
            for k, c in enumerate(self.read(lo, min(lo + self.piece, self.n))):
                c = np.asarray(c, dtype=float)
                c = c[np.isfinite(c)]
                if c.size:
                    low[k], high[k] = min(low[k], c.min()), max(high[k], c.max())
        if not np.all(np.isfinite(low)):
            return None
        return (float(low[0]), float(high[0])), (float(low[1]), float(high[1]))

    def pieces(self):
        """The points ``(x, y)`` a piece at a time, each piece starting at the last one's end."""
        for lo in range(0, max(self.n - 1, 1), self.piece):
            yield self.read(lo, min(lo + self.piece + 1, self.n))


@dataclass
class VLine:
    """A vertical line across the panel at ``x``."""

    x: float
    color: str
    width: float = 0.8
    dashed: bool = False
    label: str | None = None


@dataclass
class Panel:
    """One axes: its items in drawing order, titles and options.

    ``grid``: width (points) of the grid lines, ``None`` for none; ``equal``:
    equal scales on both axes, the data limits widened to fill the panel;
    ``legend``: a legend of the labelled items in the upper right corner;
    ``sharex``: index (in the chart) of an earlier panel whose x axis this
    one shares.
    """

    lines: list[Line] = field(default_factory=list)
    vlines: list[VLine] = field(default_factory=list)
    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    grid: float | None = 0.3
    equal: bool = False
    legend: bool = False
    sharex: int | None = None


@dataclass
class Chart:
    """A figure: ``size`` (inches), panels on a ``rows`` x ``cols`` grid, row by row."""

    size: tuple[float, float]
    rows: int
    cols: int
    panels: list[Panel]
    title: str = ""


def rotating_frame(x: np.ndarray, y: np.ndarray, angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u, v)`` with ``u + i v = (x + i y) exp(-i angle)``.

    Example
    -------
    >>> u, v = rotating_frame(np.array([0.0]), np.array([1.0]), np.array([np.pi / 2]))
    >>> round(float(u[0]), 12), round(float(v[0]), 12)
    (1.0, 0.0)
    """
    z = (np.asarray(x) + 1j * np.asarray(y)) * np.exp(-1j * np.asarray(angle))
    return z.real, z.imag


def min_max_decimate(t, *ys, columns: int = TRACE_COLUMNS):
    """``t, *ys`` reduced to the first, minimum, maximum and last point per column.

    The time axis is cut into ``columns`` equal columns (pixel columns of the
    panel, or finer); in each, every signal keeps the samples where any of the
    signals reaches its minimum or maximum, plus the column's first and last
    sample, in time order. A line through them covers exactly the pixels the
    full line covers: peaks and the envelope are kept, only points hidden
    inside a column's vertical span are left out. Short inputs (no more than
    four points per column) are returned as they are.

    Example
    -------
    >>> t = np.linspace(0.0, 1.0, 100_001); y = np.sin(200 * t); y[31_234] = 5.0
    >>> td, yd = min_max_decimate(t, y, columns=500)
    >>> len(td) <= 4 * 500, float(yd.max()), float(td[yd.argmax()]) == float(t[31_234])
    (True, 5.0, True)
    """
    t = np.asarray(t, dtype=float)
    ys = [np.asarray(y, dtype=float) for y in ys]
    n = len(t)
    if n <= 4 * columns or n < 2 or not (t[-1] > t[0]):
        return (t, *ys)
    edges = np.searchsorted(t, np.linspace(t[0], t[-1], columns + 1)[1:-1])
    idx = _kept(ys, np.unique(np.concatenate(([0], edges))), n)
    return (t[idx], *(y[idx] for y in ys))


def _kept(ys, starts: np.ndarray, n: int) -> np.ndarray:
    """Rows :func:`min_max_decimate` keeps of columns starting at rows ``starts`` (sorted)."""
    ends = np.append(starts[1:], n) - 1
    keep = [starts, ends]
    widths = np.diff(np.append(starts, n))
    for y in ys:
        good = np.isfinite(y)
        for red, fill in ((np.minimum, np.inf), (np.maximum, -np.inf)):
            v = np.where(good, y, fill)
            ext = red.reduceat(v, starts)
            # the first index in each column where the signal equals the extremum
            hit = np.flatnonzero(v == np.repeat(ext, widths))
            col = np.searchsorted(starts, hit, side="right") - 1
            first = np.unique(col, return_index=True)[1]
            keep.append(hit[first])
        keep.append(np.flatnonzero(~good))  # gaps stay gaps
    return np.unique(np.concatenate(keep))


def decimate_rows(read_t, read_y, n: int, *, columns: int = TRACE_COLUMNS):
    """:func:`min_max_decimate` of a trace of ``n`` rows read a block at a time.

    ``read_t(lo, hi)`` and ``read_y(lo, hi)`` give rows ``lo:hi`` of the time
    and of the signal (e.g. :meth:`~rotorcosim.cosim.results.Results.column`
    of results kept on disk). The result equals ``min_max_decimate(t, y)`` of
    the whole arrays, element for element; only a block of columns' rows is in
    memory at a time.

    Example
    -------
    >>> t = np.linspace(0.0, 1.0, 100_001); y = np.cos(300 * t)
    >>> a = decimate_rows(lambda lo, hi: t[lo:hi], lambda lo, hi: y[lo:hi], len(t))
    >>> b = min_max_decimate(t, y)
    >>> all(np.array_equal(p, q) for p, q in zip(a, b))
    True
    """
    if n <= max(4 * columns, ROW_BLOCK):
        return min_max_decimate(read_t(0, n), read_y(0, n), columns=columns)
    t0, t1 = float(read_t(0, 1)[0]), float(read_t(n - 1, n)[0])
    if not (t1 > t0):
        return min_max_decimate(read_t(0, n), read_y(0, n), columns=columns)
    bounds = np.linspace(t0, t1, columns + 1)[1:-1]
    edges = np.zeros(len(bounds), dtype=np.intp)
    for lo in range(0, n, ROW_BLOCK):  # searchsorted over the whole (sorted) time, blockwise
        edges += np.searchsorted(read_t(lo, lo + ROW_BLOCK), bounds)
    starts = np.unique(np.concatenate(([0], edges)))
    parts_t, parts_y = [], []
    i = 0
    while i < len(starts):  # a block of whole columns at a time
        j = max(i + 1, int(np.searchsorted(starts, starts[i] + ROW_BLOCK, side="right")))
        lo, hi = int(starts[i]), int(starts[j]) if j < len(starts) else n
        t, y = read_t(lo, hi), read_y(lo, hi)
        idx = _kept([y], starts[i:j] - lo, hi - lo)
        parts_t.append(t[idx])
        parts_y.append(y[idx])
        i = j
    return np.concatenate(parts_t), np.concatenate(parts_y)


class Arrays:
    """Named arrays with the ``column``, ``len``, ``in`` and ``rows`` of :class:`Results`."""

    def __init__(self, n: int, arrays: Mapping[str, Any]):
        self._n = n
        self._a = {k: np.asarray(v) for k, v in arrays.items() if v is not None}

    def __len__(self) -> int:
        return self._n

    def __contains__(self, name: str) -> bool:
        return name in self._a

    def column(self, name: str, rows: slice = slice(None)) -> np.ndarray:
        return self._a[name][rows]

    rows = Results.rows


def _fixed(x, y) -> Reader:
    return lambda lo, hi: (x[lo:hi], y[lo:hi])


def _circle(r: float, label: str = "clearance") -> Line:
    th = np.linspace(0, 2 * np.pi, 361)
    return Line(_fixed(r * _MM * np.cos(th), r * _MM * np.sin(th)), len(th), "k", width=0.8,
                dashed=True, label=label)


def orbit_chart(results, x: str, y: str, *, angle: str | None = None,
                clearance: float | None = None, x_b: str | None = None,
                y_b: str | None = None, title: str = "") -> Chart:
    """The orbit chart of the columns named ``x``, ``y``, ... of ``results``.

    ``x``, ``y``: rotor displacement at the TDB station (m); ``angle``: rotor
    angle (rad), adds the synchronous-frame panel; ``clearance``: nominal
    radial clearance (m), drawn as a circle; ``x_b``, ``y_b``: TDB ring
    displacement (m), drawn in the stationary frame. The columns are read a
    piece at a time (:meth:`~rotorcosim.cosim.results.Results.column`).
    """
    n = len(results)
    col = results.column

    def pair(a, b):
        return lambda lo, hi: (col(a, slice(lo, hi)) * _MM, col(b, slice(lo, hi)) * _MM)

    xy = Panel(title="stationary frame (x, y)", xlabel="x (mm)", ylabel="y (mm)", equal=True,
               legend=True, lines=[Line(pair(x, y), n, "C0", label="rotor")])
    if x_b is not None and y_b is not None:
        xy.lines.append(Line(pair(x_b, y_b), n, "C1", label="TDB"))
    panels = [xy]
    if angle is not None:
        def uv(lo, hi):
            u, v = rotating_frame(col(x, slice(lo, hi)), col(y, slice(lo, hi)),
                                  col(angle, slice(lo, hi)))
            return u * _MM, v * _MM

        u, v = uv(n - 1, n)
        panels.append(Panel(title="rotating frame (u, v)", xlabel="u (mm)", ylabel="v (mm)",
                            equal=True, lines=[Line(uv, n, "C2", label="rotor"),
                                               Line(_fixed(u, v), 1, "C2", marker=4.0)]))
    if clearance is not None:
        for p in panels:
            p.lines.append(_circle(clearance))
    return Chart((5.0 * len(panels), 5.0), 1, len(panels), panels, title=title)


def contact_force_chart(results, force: str, *, x_b: str | None = None,
                        y_b: str | None = None, title: str = "") -> Chart:
    """The contact force chart of the columns named ``force``, ... of ``results``.

    Each line is reduced by :func:`decimate_rows` while its column is read a
    block at a time; for runs of more than :data:`LINE_CHUNK` rows it is drawn
    :data:`TRACE_PIECE` points at a time.
    """
    n = len(results)
    piece = TRACE_PIECE if n > LINE_CHUNK else LINE_CHUNK  # a decimated trace: one line

    def trace(name, color, scale=1.0, label=None):
        def read_y(lo, hi):
            y = results.column(name, slice(lo, hi))
            return y if scale == 1.0 else y * scale
        t, y = decimate_rows(lambda lo, hi: results.column("time", slice(lo, hi)), read_y, n)
        return Line(_fixed(t, y), len(t), color, label=label, piece=piece)

    top = Panel(title=title or "contact force", ylabel="contact force (N)",
                lines=[trace(force, "C0")])
    panels = [top]
    rings = [(name, label) for name, label in ((x_b, "x_b"), (y_b, "y_b")) if name is not None]
    if rings:
        panels.append(Panel(ylabel="TDB displacement (mm)", legend=True, sharex=0,
                            lines=[trace(name, f"C{k}", _MM, label=label)
                                   for k, (name, label) in enumerate(rings)]))
    panels[-1].xlabel = "time (s)"
    return Chart((8.0, 3.0 * len(panels)), len(panels), 1, panels)


def spectrum_chart(time, signal, *, speed: float | None = None, unit: str = "N",
                   max_order: float = 10.0, title: str = "",
                   marks: Mapping[float, float | None] | None = None) -> Chart:
    """Amplitude spectrum; with ``speed`` (rad/s) the axis is in orders of the speed.

    ``marks``: ``{order: amplitude or None}``, orders of the speed drawn as
    vertical lines, labelled with the amplitude a summary quotes for them.
    """
    f, a = amplitude_spectrum(time, signal)
    panel = Panel(title=title or "amplitude spectrum", ylabel=f"amplitude ({unit})")
    if speed:
        order = 2 * np.pi * f / speed
        keep = order <= max_order
        n_kept = int(keep.sum())
        panel.lines.append(Line(_fixed(order[keep], a[keep]), n_kept, "C0", width=0.8,
                                piece=max(n_kept, 1)))
        panel.xlabel = "frequency / rotor speed (order)"
        for k, (n, amp) in enumerate(sorted((marks or {}).items())):
            label = f"{n:g}\u03a9" + ("" if amp is None else f": {amp:.4g} {unit} (summary)")
            panel.vlines.append(VLine(n, f"C{k + 1}", dashed=True, label=label))
        panel.legend = bool(marks)
    else:
        panel.lines.append(Line(_fixed(f, a), len(f), "C0", width=0.8, piece=max(len(f), 1)))
        panel.xlabel = "frequency (Hz)"
    return Chart((8.0, 3.5), 1, 1, [panel])
