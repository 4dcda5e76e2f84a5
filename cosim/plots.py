"""Figures of runs as matplotlib figures (no pyplot state): orbits, contact force, spectra.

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

Each draws the chart of :mod:`~rotorcosim.cosim.charts` (what the figure
shows) with :func:`figure_of`. Functions take arrays (or
:class:`~rotorcosim.cosim.results.Results`), return
:class:`matplotlib.figure.Figure` objects and never touch global pyplot
state; :func:`save_figure` writes a PNG atomically. The PNGs of a run
(:mod:`~rotorcosim.cosim.figures`) are drawn by Pillow unless the matplotlib
renderer is asked for. Lengths are plotted in mm, forces in N.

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

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .charts import (Arrays, Chart, Line, contact_force_chart, decimate_rows, min_max_decimate,
                     orbit_chart, rotating_frame, spectrum_chart)
from .results import atomic_write

__all__ = ["orbit_figure", "contact_force_figure", "spectrum_figure", "save_figure",
           "figure_of", "rotating_frame", "min_max_decimate", "decimate_rows", "orbit_figure_of",
           "contact_force_figure_of"]


class _PiecewiseLine(Line2D):
    """A :class:`~rotorcosim.cosim.charts.Line` drawn a piece at a time (joined end to end).

    It holds only the corners of its bounding box (what the axes' data
    limits and the legend use); the pieces are read when the figure is drawn.
    """

    def __init__(self, line: Line, corners):
        super().__init__(*corners)
        self._line = line

    def draw(self, renderer):
        corners = self.get_data()
        try:
            for k, points in enumerate(self._line.pieces()):
                if k:  # the last piece's points (and their path) go before the next come
                    self.set_data(*corners)
                    self.recache(always=True)
                self.set_data(*points)
                super().draw(renderer)
        finally:
            self.set_data(*corners)
            self.stale = False


def _line(ax, line: Line, **kw) -> Line2D:
    """``ax.plot`` of the points of ``line``, styled by ``kw``.

    Up to ``line.piece`` points: one ordinary line. A longer line is drawn
    piecewise (:class:`_PiecewiseLine`, the same style and data limits), so
    its points are never all in memory; its pixels may differ from those of
    one line where the pieces join and overlap (antialiased edges).
    """
    if line.n <= line.piece:
        return ax.plot(*line.read(0, line.n), **kw)[0]
    lim = line.limits()
    corners = ([lim[0][0], lim[0][1]], [lim[1][0], lim[1][1]]) if lim else ([np.nan], [np.nan])
    proto = ax.plot(*corners, **kw)[0]  # the style (and colour) ax.plot gives this line
    drawn = _PiecewiseLine(line, corners)
    drawn.update_from(proto)
    proto.remove()
    return ax.add_line(drawn)


def figure_of(chart: Chart) -> Figure:
    """The matplotlib figure of ``chart`` (constrained layout)."""
    fig = Figure(figsize=chart.size, layout="constrained")
    axes = []
    for i, p in enumerate(chart.panels):
        share = axes[p.sharex] if p.sharex is not None else None
        axes.append(fig.add_subplot(chart.rows, chart.cols, i + 1, sharex=share))
    for ax, p in zip(axes, chart.panels):
        for line in p.lines:
            kw = {"color": line.color, **({"label": line.label} if line.label else {})}
            if line.marker is not None:
                ax.plot(*line.read(0, line.n), "o", ms=line.marker, **kw)
            else:
                _line(ax, line, lw=line.width, **({"ls": "--"} if line.dashed else {}), **kw)
        for v in p.vlines:
            ax.axvline(v.x, color=v.color, lw=v.width, **({"ls": "--"} if v.dashed else {}),
                       **({"label": v.label} if v.label else {}))
        if p.title:
            ax.set_title(p.title)
        if p.xlabel:
            ax.set_xlabel(p.xlabel)
        if p.ylabel:
            ax.set_ylabel(p.ylabel)
        if p.equal:
            ax.set_aspect("equal", adjustable="datalim")
        if p.grid is not None:
            ax.grid(True, lw=p.grid)
        if p.legend:
            ax.legend(loc="upper right", fontsize=8)
    if chart.title:
        fig.suptitle(chart.title)
    return fig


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

    Lines of more than :data:`~rotorcosim.cosim.charts.LINE_CHUNK` points are
    drawn in pieces (:func:`orbit_figure_of` draws them from results kept on disk).
    """
    src = Arrays(len(np.asarray(x)), {"x": x, "y": y, "angle": angle, "x_b": x_b, "y_b": y_b})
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
    return figure_of(orbit_chart(results, x, y, angle=angle, clearance=clearance, x_b=x_b,
                                 y_b=y_b, title=title))


def contact_force_figure(time, force, *, x_b=None, y_b=None, title: str = "") -> Figure:
    """Contact force against time, with the TDB ring displacements below (Fig. 9)."""
    src = Arrays(len(np.asarray(time)), {"time": time, "force": force, "x_b": x_b, "y_b": y_b})
    return contact_force_figure_of(src, "force", x_b="x_b" if x_b is not None else None,
                                   y_b="y_b" if y_b is not None else None, title=title)


def contact_force_figure_of(results, force: str, *, x_b: str | None = None,
                            y_b: str | None = None, title: str = "") -> Figure:
    """:func:`contact_force_figure` of the columns named ``force``, ... of ``results``.

    Each line is reduced by :func:`decimate_rows` while its column is read a
    block at a time, and drawn in pieces for long runs
    (:func:`~rotorcosim.cosim.charts.contact_force_chart`).
    """
    return figure_of(contact_force_chart(results, force, x_b=x_b, y_b=y_b, title=title))


def spectrum_figure(time, signal, *, speed: float | None = None, unit: str = "N",
                    max_order: float = 10.0, title: str = "",
                    marks=None) -> Figure:
    """Amplitude spectrum; with ``speed`` (rad/s) the axis is in orders of the speed.

    ``marks``: ``{order: amplitude or None}``, orders of the speed drawn as
    vertical lines, labelled with the amplitude a summary quotes for them.
    """
    return figure_of(spectrum_chart(time, signal, speed=speed, unit=unit, max_order=max_order,
                                    title=title, marks=marks))


def save_figure(fig: Figure, path: str | os.PathLike, *, dpi: int = 120) -> Path:
    """Write ``fig`` as PNG atomically; return the path."""
    path = Path(path)
    with atomic_write(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=dpi)
    return path
