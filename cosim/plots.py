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

from .contact_metrics import window
from .results import Results, amplitude_spectrum, atomic_write

__all__ = ["orbit_figure", "contact_force_figure", "spectrum_figure", "save_figure",
           "rotating_frame", "scenario_figures", "run_figures", "spectrum_figures",
           "min_max_decimate"]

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
    starts = np.unique(np.concatenate(([0], edges)))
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
    idx = np.unique(np.concatenate(keep))
    return (t[idx], *(y[idx] for y in ys))


def _circle(ax, r, **kw):
    th = np.linspace(0, 2 * np.pi, 361)
    ax.plot(r * _MM * np.cos(th), r * _MM * np.sin(th), **kw)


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
    """
    panels = 2 if angle is not None else 1
    fig = Figure(figsize=(5.0 * panels, 5.0), layout="constrained")
    axes = [fig.add_subplot(1, panels, i + 1) for i in range(panels)]
    x, y = np.asarray(x), np.asarray(y)
    ax = axes[0]
    ax.plot(x * _MM, y * _MM, lw=0.6, label="rotor")
    if x_b is not None and y_b is not None:
        ax.plot(np.asarray(x_b) * _MM, np.asarray(y_b) * _MM, lw=0.6, label="TDB")
    ax.set_title("stationary frame (x, y)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if angle is not None:
        u, v = rotating_frame(x, y, angle)
        ax2 = axes[1]
        ax2.plot(u * _MM, v * _MM, lw=0.6, color="C2", label="rotor")
        ax2.plot(u[-1:] * _MM, v[-1:] * _MM, "o", color="C2", ms=4)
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
    rows = 2 if x_b is not None or y_b is not None else 1
    fig = Figure(figsize=(8.0, 3.0 * rows), layout="constrained")
    ax = fig.add_subplot(rows, 1, 1)
    t = np.asarray(time)
    ax.plot(*min_max_decimate(t, force), lw=0.6)
    ax.set_ylabel("contact force (N)")
    ax.grid(True, lw=0.3)
    ax.set_title(title or "contact force")
    if rows == 2:
        ax2 = fig.add_subplot(rows, 1, 2, sharex=ax)
        if x_b is not None:
            ax2.plot(*min_max_decimate(t, np.asarray(x_b) * _MM), lw=0.6, label="x_b")
        if y_b is not None:
            ax2.plot(*min_max_decimate(t, np.asarray(y_b) * _MM), lw=0.6, label="y_b")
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
    :func:`spectrum_figures` of the signals ``spec`` names.
    """
    columns = {n: results[n] for n in spec.signals if n in results}
    files = run_figures(results.time, columns, spec, out_dir)
    files.update(spectrum_figures(results.time, columns, spec, out_dir, spectrum=spectrum))
    return files


def run_figures(time, columns: Mapping[str, np.ndarray], spec,
                out_dir: str | os.PathLike) -> dict[str, Path]:
    """``orbit.png`` (with ``spec.orbit``) and ``contact_force.png`` (with ``spec.force``).

    ``columns``: the recorded signals by name (at least those of
    ``spec.signals`` that were recorded), sampled at ``time``.
    """
    out = Path(out_dir)
    files: dict[str, Path] = {}
    col = columns.get
    tb = spec.tdb or (None, None)
    if spec.orbit is not None:
        fig = orbit_figure(col(spec.orbit[0]), col(spec.orbit[1]), angle=col(spec.angle),
                           clearance=spec.clearance, x_b=col(tb[0]), y_b=col(tb[1]))
        files["orbit"] = save_figure(fig, out / "orbit.png")
    if spec.force is not None:
        fig = contact_force_figure(time, col(spec.force), x_b=col(tb[0]), y_b=col(tb[1]))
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
    if spec.force is None:
        return {}
    t = np.asarray(time)
    angle = columns.get(spec.angle) if spec.angle is not None else None
    span, marks, title = _spectrum_window(t, spectrum)
    speed = None
    if angle is not None and np.count_nonzero(span) > 2:
        speed = float(np.polyfit(t[span], angle[span], 1)[0])
    fig = spectrum_figure(t[span], columns[spec.force][span], speed=speed, marks=marks,
                          title=title)
    return {"contact_spectrum": save_figure(fig, Path(out_dir) / "contact_spectrum.png")}


def _spectrum_window(t: np.ndarray, spectrum: Mapping[str, Any] | None):
    """``(rows, marks, title)`` of the spectrum: the summary's window, else the last half."""
    if spectrum and spectrum.get("window_s") is not None:
        t0, t1 = (float(x) for x in spectrum["window_s"])
        rows = window(t, (t0, t1))  # the samples the summary's figures used
        orders = [float(n) for n in spectrum.get("orders", ())]
        amps = list(spectrum.get("amplitudes", ())) + [None] * len(orders)
        title = f"contact force spectrum, {t0:g}-{t1:g} s (the summary's window)"
        return rows, dict(zip(orders, amps)), title
    rows = np.zeros(len(t), dtype=bool)
    rows[len(t) // 2:] = True
    title = f"contact force spectrum, {t[len(t) // 2]:g}-{t[-1]:g} s" if len(t) else ""
    return rows, None, title
