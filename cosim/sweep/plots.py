"""Sweep figures: a line plot (one swept parameter) or a heat map (two) of a metric.

Matplotlib objects only, no pyplot state. The public names are re-exported
by :mod:`rotorcosim.cosim.sweep`.

Example
-------
>>> import tempfile
>>> from rotorcosim.cosim.sweep import SweepGrid, SweepResult
>>> from rotorcosim.cosim.sweep.plots import save_sweep_plot
>>> g = SweepGrid.from_mapping({"rotor.speed": [1.0, 2.0, 3.0]})
>>> rows = [{"index": i, "status": "complete", "rotor.speed": v, "amp": 2 * v}
...         for i, v in enumerate(g.parameters[0].values)]
>>> r = SweepResult("demo", g, ("index", "status", "rotor.speed", "amp"), rows,
...                 ("amp",), "amp", out_dir=None)
>>> save_sweep_plot(r, "amp", tempfile.mkdtemp()).name
'sweep_amp.png'
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Sequence

import numpy as np

__all__ = ["sweep_figure", "save_sweep_plot"]


def _value_ticks(ax_set_ticks, ax_set_labels, values: Sequence[float]) -> None:
    n = len(values)
    every = max(1, math.ceil(n / 10))
    idx = list(range(0, n, every))
    ax_set_ticks(idx)
    ax_set_labels([f"{values[i]:.4g}" for i in idx])


def sweep_figure(result, metric: str):
    """A line plot (one parameter) or heat map (two parameters) of ``metric``.

    The heat map has one equal cell per grid point (ticks show the values, so
    uneven or logarithmic grids read alike), the first parameter along x.
    Failed or partial points are blank cells with a red ``x`` (on the line
    plot: red ``x`` on the axis). Returns a :class:`matplotlib.figure.Figure`.

    Example
    -------
    >>> from rotorcosim.cosim.sweep import SweepGrid, SweepResult, sweep_figure
    >>> g = SweepGrid.from_mapping({"rotor.speed": [1.0, 2.0]})
    >>> rows = [{"index": i, "status": "complete", "rotor.speed": v, "amp": v ** 2}
    ...         for i, v in enumerate(g.parameters[0].values)]
    >>> r = SweepResult("demo", g, ("index", "status", "rotor.speed", "amp"), rows,
    ...                 ("amp",), "amp", out_dir=None)
    >>> sweep_figure(r, "amp").axes[0].get_xlabel()
    'rotor.speed'
    """
    from matplotlib.figure import Figure

    grid = result.grid
    z = result.grid_values(metric)
    bad = np.zeros(grid.shape, dtype=bool)
    for r in result.rows:
        if r["status"] != "complete":
            bad[np.unravel_index(int(r["index"]), grid.shape)] = True
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    if len(grid.parameters) == 1:
        p = grid.parameters[0]
        x = np.asarray(p.values)
        order = np.argsort(x)
        ax.plot(x[order], z[order], "o-", color="C0", label=metric)
        if bad.any():
            y0 = np.nanmin(z) if np.isfinite(z).any() else 0.0
            ax.plot(x[bad], np.full(bad.sum(), y0), "x", color="red", ms=9,
                    label="failed / partial")
            ax.legend()
        ax.set_xlabel(p.label)
        ax.set_ylabel(metric)
    elif len(grid.parameters) == 2:
        import matplotlib

        px, py = grid.parameters
        ix, iy = np.argsort(px.values), np.argsort(py.values)
        zz = np.ma.masked_invalid(z[np.ix_(ix, iy)].T)
        cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.85")
        mesh = ax.pcolormesh(np.arange(len(ix) + 1) - 0.5, np.arange(len(iy) + 1) - 0.5, zz,
                             cmap=cmap, shading="flat")
        fig.colorbar(mesh, ax=ax, label=metric)
        bi, bj = np.nonzero(bad[np.ix_(ix, iy)])
        if bi.size:
            ax.plot(bi, bj, "x", color="red", ms=9, mew=2, ls="none", label="failed / partial")
            ax.legend(loc="upper right")
        _value_ticks(ax.set_xticks, ax.set_xticklabels, [px.values[i] for i in ix])
        _value_ticks(ax.set_yticks, ax.set_yticklabels, [py.values[i] for i in iy])
        ax.set_xlabel(px.label)
        ax.set_ylabel(py.label)
    else:
        raise ValueError(f"plots need 1 or 2 swept parameters, found {len(grid.parameters)}")
    ax.set_title(f"{result.scenario}: {metric}")
    return fig


def save_sweep_plot(result, metric: str, out_dir: str | os.PathLike) -> Path:
    """Write ``sweep_<metric>.png`` (atomically) into ``out_dir``; return its path."""
    from ..plots import save_figure

    safe = re.sub(r"[^A-Za-z0-9_.\-]+", "_", metric)
    return save_figure(sweep_figure(result, metric), Path(out_dir) / f"sweep_{safe}.png")
