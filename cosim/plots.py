"""Figures of runs (matplotlib, no pyplot state): orbits, contact force, spectra.

* :func:`orbit_figure` -- the rotor orbit in the stationary frame (x, y) and
  in the synchronously rotating frame (u, v), ``u + i v = (x + i y)
  exp(-i angle)``, with the clearance circle (paper Fig. 6); optionally the
  TDB ring motion.
* :func:`contact_force_figure` -- contact force against time over the TDB
  ring displacements (paper Fig. 9); long lines are reduced by
  :func:`min_max_decimate` to what the panel's pixel columns can show
  (minimum and maximum per column, so peaks stay).
* :func:`spectrum_figure` -- amplitude spectrum of the contact force, with the
  frequency axis in multiples of the rotor speed when it is given.

Functions take arrays (or :class:`~rotorcosim.cosim.results.Results`), return
:class:`matplotlib.figure.Figure` objects and never touch global pyplot
state; :func:`save_figure` writes a PNG atomically. Lengths are plotted in
mm, forces in N.

Example
-------
>>> import numpy as np
>>> from rotorcosim.cosim.plots import orbit_figure
>>> t = np.linspace(0, 0.01, 200); w = 1000.0
>>> fig = orbit_figure(3e-4 * np.cos(w * t), 3e-4 * np.sin(w * t), angle=w * t,
...                    clearance=5e-4)
>>> [ax.get_title() for ax in fig.axes]
['stationary frame (x, y)', 'rotating frame (u, v)']
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .results import ROW_BLOCK, Results, amplitude_spectrum, atomic_write

__all__ = ["orbit_figure", "contact_force_figure", "spectrum_figure", "save_figure",
           "rotating_frame", "scenario_figures", "run_figures", "spectrum_figures",
           "min_max_decimate", "decimate_rows", "orbit_figure_of", "contact_force_figure_of",
           "run_figures_of", "spectrum_figures_of"]

_MM = 1e3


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


#: points per panel width a time-series line is reduced to (2 per pixel column
#: of an 8-inch panel at 120 dpi, twice over)
TRACE_COLUMNS = 2000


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


def _circle(ax, r, **kw):
    th = np.linspace(0, 2 * np.pi, 361)
    ax.plot(r * _MM * np.cos(th), r * _MM * np.sin(th), **kw)


#: points of an orbit line drawn at a time: a longer line is drawn in pieces of this many
#: points, each read when it is drawn, so that a figure's memory does not grow with the run
LINE_CHUNK = ROW_BLOCK
#: points of a decimated time trace of a run longer than LINE_CHUNK rows drawn at a time:
#: the antialiasing rasterizer's memory grows with the length of the strokes it fills at
#: once, and the min/max strokes of a decimated trace get longer as each pixel column
#: covers more of a longer run
TRACE_PIECE = 1024


class _Arrays:
    """Named arrays with the ``column``, ``len`` and ``in`` of :class:`Results`."""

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


class _PiecewiseLine(Line2D):
    """A line of ``n`` points drawn ``piece`` points at a time (joined end to end).

    It holds only the corners of its bounding box (what the axes' data
    limits and the legend use); ``read(lo, hi)`` gives points ``lo:hi`` as
    ``(x, y)`` when the figure is drawn.
    """

    def __init__(self, read, n: int, corners, piece: int = LINE_CHUNK):
        super().__init__(*corners)
        self._read, self._n, self._piece = read, n, piece

    def draw(self, renderer):
        corners = self.get_data()
        try:
            for lo in range(0, self._n - 1, self._piece):
                if lo:  # the last piece's points (and their path) go before the next come
                    self.set_data(*corners)
                    self.recache(always=True)
                self.set_data(*self._read(lo, min(lo + self._piece + 1, self._n)))
                super().draw(renderer)
        finally:
            self.set_data(*corners)
            self.stale = False


def _line(ax, read, n: int, *, piece: int = LINE_CHUNK, **kw) -> Line2D:
    """``ax.plot`` of the points ``read(lo, hi) -> (x, y)``, ``0 <= lo < hi <= n``.

    Up to ``piece`` points: one ordinary line. A longer line is drawn
    piecewise (:class:`_PiecewiseLine`, the same style and data limits), so
    its points are never all in memory; its pixels may differ from those of
    one line where the pieces join and overlap (antialiased edges).
    """
    if n <= piece:
        return ax.plot(*read(0, n), **kw)[0]
    low, high = np.full(2, np.inf), np.full(2, -np.inf)
    for lo in range(0, n, piece):
        for k, c in enumerate(read(lo, min(lo + piece, n))):
            c = c[np.isfinite(c)]
            if c.size:
                low[k], high[k] = min(low[k], c.min()), max(high[k], c.max())
    finite = bool(np.all(np.isfinite(low)))
    corners = ([low[0], high[0]], [low[1], high[1]]) if finite else ([np.nan], [np.nan])
    proto = ax.plot(*corners, **kw)[0]  # the style (and colour) ax.plot gives this line
    line = _PiecewiseLine(read, n, corners, piece)
    line.update_from(proto)
    proto.remove()
    return ax.add_line(line)


def orbit_figure(x, y, *, angle=None, clearance: float | None = None, x_b=None, y_b=None,
                 title: str = "") -> Figure:
    """Rotor orbit in the stationary and (with ``angle``) the rotating frame.

    Parameters
    ----------
    x, y:
        Rotor displacement at the TDB station (m).
    angle:
        Rotor angle (rad); adds the synchronous-frame panel.
    clearance:
        Nominal radial clearance (m), drawn as a circle.
    x_b, y_b:
        TDB ring displacement (m), drawn in the stationary frame.

    Lines of more than :data:`LINE_CHUNK` points are drawn in pieces
    (:func:`orbit_figure_of` draws them from results kept on disk).
    """
    src = _Arrays(len(np.asarray(x)), {"x": x, "y": y, "angle": angle, "x_b": x_b, "y_b": y_b})
    return orbit_figure_of(src, "x", "y", angle="angle" if angle is not None else None,
                           clearance=clearance, x_b="x_b" if x_b is not None else None,
                           y_b="y_b" if y_b is not None else None, title=title)


def orbit_figure_of(results, x: str, y: str, *, angle: str | None = None,
                    clearance: float | None = None, x_b: str | None = None,
                    y_b: str | None = None, title: str = "") -> Figure:
    """:func:`orbit_figure` of the columns named ``x``, ``y``, ... of ``results``.

    The columns are read a piece at a time
    (:meth:`~rotorcosim.cosim.results.Results.column`), so results kept on
    disk (:class:`~rotorcosim.cosim.stored.StoredResults`) are never loaded whole.
    """
    n = len(results)
    col = results.column
    panels = 2 if angle is not None else 1
    fig = Figure(figsize=(5.0 * panels, 5.0), layout="constrained")
    axes = [fig.add_subplot(1, panels, i + 1) for i in range(panels)]
    ax = axes[0]

    def pair(a, b):
        return lambda lo, hi: (col(a, slice(lo, hi)) * _MM, col(b, slice(lo, hi)) * _MM)

    _line(ax, pair(x, y), n, lw=0.6, label="rotor")
    if x_b is not None and y_b is not None:
        _line(ax, pair(x_b, y_b), n, lw=0.6, label="TDB")
    ax.set_title("stationary frame (x, y)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if angle is not None:
        def uv(lo, hi):
            u, v = rotating_frame(col(x, slice(lo, hi)), col(y, slice(lo, hi)),
                                  col(angle, slice(lo, hi)))
            return u * _MM, v * _MM

        ax2 = axes[1]
        line = _line(ax2, uv, n, lw=0.6, color="C2", label="rotor")
        u, v = line.get_data() if n <= LINE_CHUNK else uv(n - 1, n)
        ax2.plot(u[-1:], v[-1:], "o", color="C2", ms=4)
        ax2.set_title("rotating frame (u, v)")
        ax2.set_xlabel("u (mm)")
        ax2.set_ylabel("v (mm)")
    for a in axes:
        if clearance is not None:
            _circle(a, clearance, color="k", lw=0.8, ls="--", label="clearance")
        a.set_aspect("equal", adjustable="datalim")
        a.grid(True, lw=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def contact_force_figure(time, force, *, x_b=None, y_b=None, title: str = "") -> Figure:
    """Contact force against time, with the TDB ring displacements below (Fig. 9)."""
    src = _Arrays(len(np.asarray(time)), {"time": time, "force": force, "x_b": x_b, "y_b": y_b})
    return contact_force_figure_of(src, "force", x_b="x_b" if x_b is not None else None,
                                   y_b="y_b" if y_b is not None else None, title=title)


def contact_force_figure_of(results, force: str, *, x_b: str | None = None,
                            y_b: str | None = None, title: str = "") -> Figure:
    """:func:`contact_force_figure` of the columns named ``force``, ... of ``results``.

    Each line is reduced by :func:`decimate_rows` while its column is read a
    block at a time; for runs of more than :data:`LINE_CHUNK` rows it is drawn
    :data:`TRACE_PIECE` points at a time.
    """
    n = len(results)
    piece = TRACE_PIECE if n > LINE_CHUNK else LINE_CHUNK  # a decimated trace: one line

    def plot(ax, name, scale=1.0, **kw):
        def read_y(lo, hi):
            y = results.column(name, slice(lo, hi))
            return y if scale == 1.0 else y * scale
        t, y = decimate_rows(lambda lo, hi: results.column("time", slice(lo, hi)), read_y, n)
        _line(ax, lambda lo, hi: (t[lo:hi], y[lo:hi]), len(t), piece=piece, **kw)

    rows = 2 if x_b is not None or y_b is not None else 1
    fig = Figure(figsize=(8.0, 3.0 * rows), layout="constrained")
    ax = fig.add_subplot(rows, 1, 1)
    plot(ax, force, lw=0.6)
    ax.set_ylabel("contact force (N)")
    ax.grid(True, lw=0.3)
    ax.set_title(title or "contact force")
    if rows == 2:
        ax2 = fig.add_subplot(rows, 1, 2, sharex=ax)
        if x_b is not None:
            plot(ax2, x_b, _MM, lw=0.6, label="x_b")
        if y_b is not None:
            plot(ax2, y_b, _MM, lw=0.6, label="y_b")
        ax2.set_ylabel("TDB displacement (mm)")
        ax2.legend(loc="upper right", fontsize=8)
        ax2.grid(True, lw=0.3)
        ax2.set_xlabel("time (s)")
    else:
        ax.set_xlabel("time (s)")
    return fig


def spectrum_figure(time, signal, *, speed: float | None = None, unit: str = "N",
                    max_order: float = 10.0, title: str = "",
                    marks: Mapping[float, float | None] | None = None) -> Figure:
    """Amplitude spectrum; with ``speed`` (rad/s) the axis is in orders of the speed.

    ``marks``: ``{order: amplitude or None}``, orders of the speed drawn as
    vertical lines, labelled with the amplitude a summary quotes for them.
    """
    f, a = amplitude_spectrum(time, signal)
    fig = Figure(figsize=(8.0, 3.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    if speed:
        order = 2 * np.pi * f / speed
        keep = order <= max_order
        ax.plot(order[keep], a[keep], lw=0.8)
        ax.set_xlabel("frequency / rotor speed (order)")
        for k, (n, amp) in enumerate(sorted((marks or {}).items())):
            label = f"{n:g}\u03a9" + ("" if amp is None else f": {amp:.4g} {unit} (summary)")
            ax.axvline(n, color=f"C{k + 1}", lw=0.8, ls="--", label=label)
        if marks:
            ax.legend(loc="upper right", fontsize=8)
    else:
        ax.plot(f, a, lw=0.8)
        ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"amplitude ({unit})")
    ax.grid(True, lw=0.3)
    ax.set_title(title or "amplitude spectrum")
    return fig


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: int = 120) -> Path:
    """Write ``fig`` as PNG atomically; return the path."""
    path = Path(path)
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=dpi)
    return path


def scenario_figures(results: Results, spec, out_dir: str | os.PathLike, *,
                     spectrum: Mapping[str, Any] | None = None) -> dict[str, Path]:
    """The figures a scenario's ``[plots]`` table asks for, saved as PNGs.

    ``orbit.png`` (needs ``orbit``), ``contact_force.png`` and
    ``contact_spectrum.png`` (need ``force``): :func:`run_figures` and
    :func:`spectrum_figures` of the signals ``spec`` names. ``results`` may be
    kept on disk (:class:`~rotorcosim.cosim.stored.StoredResults`): the
    columns are read a block at a time.
    """
    files = run_figures_of(results, spec, out_dir)
    files.update(spectrum_figures_of(results, spec, out_dir, spectrum=spectrum))
    return files


def _columns(time, columns: Mapping[str, np.ndarray]) -> _Arrays:
    return _Arrays(len(np.asarray(time)), {**columns, "time": time})


def run_figures(time, columns: Mapping[str, np.ndarray], spec,
                out_dir: str | os.PathLike) -> dict[str, Path]:
    """``orbit.png`` (with ``spec.orbit``) and ``contact_force.png`` (with ``spec.force``).

    ``columns``: the recorded signals by name (at least those of
    ``spec.signals`` that were recorded), sampled at ``time``.
    """
    return run_figures_of(_columns(time, columns), spec, out_dir)


def run_figures_of(results, spec, out_dir: str | os.PathLike, *,
                   figures: tuple[str, ...] = ("orbit", "contact_force")) -> dict[str, Path]:
    """:func:`run_figures` of the signals of ``results`` (read a block at a time).

    ``figures``: which of the two to draw (each is drawn only if ``spec`` names its
    signals).
    """
    out = Path(out_dir)
    files: dict[str, Path] = {}

    def recorded(name):
        return name if name is not None and name in results else None

    tb = spec.tdb or (None, None)
    x_b, y_b = recorded(tb[0]), recorded(tb[1])
    if spec.orbit is not None and "orbit" in figures:
        fig = orbit_figure_of(results, spec.orbit[0], spec.orbit[1], angle=recorded(spec.angle),
                              clearance=spec.clearance, x_b=x_b, y_b=y_b)
        files["orbit"] = save_figure(fig, out / "orbit.png")
    if spec.force is not None and "contact_force" in figures:
        fig = contact_force_figure_of(results, spec.force, x_b=x_b, y_b=y_b)
        files["contact_force"] = save_figure(fig, out / "contact_force.png")
    return files


def spectrum_figures(time, columns: Mapping[str, np.ndarray], spec,
                     out_dir: str | os.PathLike, *,
                     spectrum: Mapping[str, Any] | None = None) -> dict[str, Path]:
    """``contact_spectrum.png`` (with ``spec.force``).

    The spectrum covers the window the summary hook analysed when it returned
    a ``spectrum`` table (``window_s = [t0, t1]``, ``orders`` to mark,
    ``amplitudes`` it quotes for them), else the last half of the run (the
    settled part); the rotor speed is the mean slope of ``angle`` over that
    window.
    """
    return spectrum_figures_of(_columns(time, columns), spec, out_dir, spectrum=spectrum)


def spectrum_figures_of(results, spec, out_dir: str | os.PathLike, *,
                        spectrum: Mapping[str, Any] | None = None) -> dict[str, Path]:
    """:func:`spectrum_figures` of ``results``: only the rows of the window are read."""
    if spec.force is None:
        return {}
    rows, marks, title = _spectrum_window(results, spectrum)
    t = results.column("time", rows)
    angle = (results.column(spec.angle, rows)
             if spec.angle is not None and spec.angle in results else None)
    speed = None
    if angle is not None and len(t) > 2:
        speed = float(np.polyfit(t, angle, 1)[0])
    fig = spectrum_figure(t, results.column(spec.force, rows), speed=speed, marks=marks,
                          title=title)
    return {"contact_spectrum": save_figure(fig, Path(out_dir) / "contact_spectrum.png")}


def _spectrum_window(results, spectrum: Mapping[str, Any] | None):
    """``(rows, marks, title)`` of the spectrum: the summary's window, else the last half.

    ``rows`` is a slice of the rows of ``results``.
    """
    n = len(results)
    if spectrum and spectrum.get("window_s") is not None:
        t0, t1 = (float(x) for x in spectrum["window_s"])
        rows = results.rows((t0, t1))  # the samples the summary's figures used
        orders = [float(n) for n in spectrum.get("orders", ())]
        amps = list(spectrum.get("amplitudes", ())) + [None] * len(orders)
        title = f"contact force spectrum, {t0:g}-{t1:g} s (the summary's window)"
        return rows, dict(zip(orders, amps)), title
    rows = slice(n // 2, n)
    if not n:
        return rows, None, ""
    t_mid = float(results.column("time", slice(n // 2, n // 2 + 1))[0])
    t_end = float(results.column("time", slice(n - 1, n))[0])
    return rows, None, f"contact force spectrum, {t_mid:g}-{t_end:g} s"
