"""The PNGs of a run: the charts a scenario's ``[plots]`` table asks for, saved by a renderer.

:func:`run_figures_of` writes ``orbit.png`` and ``contact_force.png``,
:func:`spectrum_figures_of` ``contact_spectrum.png``, from results (in memory
or on disk, read a block at a time); :func:`run_figures` and
:func:`spectrum_figures` take arrays. Each builds the chart of
:mod:`~rotorcosim.cosim.charts` and saves it with :func:`save_chart` by one of
:data:`RENDERERS`: ``"pillow"`` (:mod:`~rotorcosim.cosim.raster`, the default:
it imports in about 20 ms and draws a figure in tens of milliseconds) or
``"matplotlib"`` (:mod:`~rotorcosim.cosim.plots`, about 0.45 s to import and
0.1-0.3 s a figure). The renderer's module is imported when the first figure
is saved, so a run drawn with Pillow never imports matplotlib.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from .charts import Arrays, Chart, contact_force_chart, orbit_chart, spectrum_chart
from .results import Results

__all__ = ["RENDERERS", "save_chart", "scenario_figures", "run_figures", "run_figures_of",
           "spectrum_figures", "spectrum_figures_of"]

#: the renderers of a chart (:func:`save_chart`); the first is the default
RENDERERS = ("pillow", "matplotlib")


def check_renderer(renderer: str, what: str = "plot renderer") -> None:
    """Refuse a ``renderer`` that is not one of :data:`RENDERERS` (``what`` names the setting)."""
    if renderer not in RENDERERS:
        raise ValueError(f"{what}: expected one of {', '.join(RENDERERS)}, found {renderer!r}")


def load_renderer(renderer: str) -> Callable[[Chart, Path, int], Path]:
    """``save(chart, path, dpi)`` of ``renderer``, its module (Pillow's or matplotlib's) imported."""
    check_renderer(renderer)
    if renderer == "pillow":
        from .raster import save_png

        return lambda chart, path, dpi: save_png(chart, path, dpi=dpi)
    from .plots import figure_of, save_figure

    return lambda chart, path, dpi: save_figure(figure_of(chart), path, dpi=dpi)


def save_chart(chart: Chart, path: str | os.PathLike, *, renderer: str = RENDERERS[0],
               dpi: int = 120) -> Path:
    """Write ``chart`` as PNG with ``renderer`` (one of :data:`RENDERERS`), atomically."""
    return load_renderer(renderer)(chart, Path(path), dpi)


def _columns(time, columns: Mapping[str, np.ndarray]) -> Arrays:
    return Arrays(len(np.asarray(time)), {**columns, "time": time})


def scenario_figures(results: Results, spec, out_dir: str | os.PathLike, *,
                     spectrum: Mapping[str, Any] | None = None,
                     renderer: str = RENDERERS[0]) -> dict[str, Path]:
    """The figures a scenario's ``[plots]`` table asks for, saved as PNGs.

    ``orbit.png`` (needs ``orbit``), ``contact_force.png`` and
    ``contact_spectrum.png`` (need ``force``): :func:`run_figures_of` and
    :func:`spectrum_figures_of` of the signals ``spec`` names. ``results`` may be
    kept on disk (:class:`~rotorcosim.cosim.stored.StoredResults`): the
    columns are read a block at a time.
    """
    files = run_figures_of(results, spec, out_dir, renderer=renderer)
    files.update(spectrum_figures_of(results, spec, out_dir, spectrum=spectrum,
                                     renderer=renderer))
    return files


def run_figures(time, columns: Mapping[str, np.ndarray], spec, out_dir: str | os.PathLike,
                *, renderer: str = RENDERERS[0]) -> dict[str, Path]:
    """``orbit.png`` (with ``spec.orbit``) and ``contact_force.png`` (with ``spec.force``).

    ``columns``: the recorded signals by name (at least those of
    ``spec.signals`` that were recorded), sampled at ``time``.
    """
    return run_figures_of(_columns(time, columns), spec, out_dir, renderer=renderer)


def run_figures_of(results, spec, out_dir: str | os.PathLike, *,
                   figures: tuple[str, ...] = ("orbit", "contact_force"),
                   renderer: str = RENDERERS[0]) -> dict[str, Path]:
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
        chart = orbit_chart(results, spec.orbit[0], spec.orbit[1], angle=recorded(spec.angle),
                            clearance=spec.clearance, x_b=x_b, y_b=y_b)
        files["orbit"] = save_chart(chart, out / "orbit.png", renderer=renderer)
    if spec.force is not None and "contact_force" in figures:
        chart = contact_force_chart(results, spec.force, x_b=x_b, y_b=y_b)
        files["contact_force"] = save_chart(chart, out / "contact_force.png", renderer=renderer)
    return files


def spectrum_figures(time, columns: Mapping[str, np.ndarray], spec,
                     out_dir: str | os.PathLike, *, spectrum: Mapping[str, Any] | None = None,
                     renderer: str = RENDERERS[0]) -> dict[str, Path]:
    """``contact_spectrum.png`` (with ``spec.force``).

    The spectrum covers the window the summary hook analysed when it returned
    a ``spectrum`` table (``window_s = [t0, t1]``, ``orders`` to mark,
    ``amplitudes`` it quotes for them), else the last half of the run (the
    settled part); the rotor speed is the mean slope of ``angle`` over that
    window.
    """
    return spectrum_figures_of(_columns(time, columns), spec, out_dir, spectrum=spectrum,
                               renderer=renderer)


def spectrum_figures_of(results, spec, out_dir: str | os.PathLike, *,
                        spectrum: Mapping[str, Any] | None = None,
                        renderer: str = RENDERERS[0]) -> dict[str, Path]:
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
    chart = spectrum_chart(t, results.column(spec.force, rows), speed=speed, marks=marks,
                           title=title)
    return {"contact_spectrum": save_chart(chart, Path(out_dir) / "contact_spectrum.png",
                                           renderer=renderer)}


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
