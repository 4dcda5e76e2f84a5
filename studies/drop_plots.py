"""Figures of a drop run: orbits at both TDB planes, contact forces, speeds, whirl.

* ``orbits.png`` -- rotor orbit at each TDB plane in the stationary frame, with
  the clearance circle, before and after the drop;
* ``contact_forces.png`` -- normal contact force at each TDB against time;
* ``speeds.png`` -- rotor speed and the race speeds against time;
* ``whirl.png`` -- whirl frequency of each TDB orbit against time with the rotor
  speed, and their ratio with the rolling value of eq 46, ``-R_b / c_rb``.

Matplotlib figures without pyplot state, written with
:func:`~rotorcosim.cosim.plots.save_figure`. Lengths in mm.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from ..cosim.plots import save_figure

__all__ = ["drop_figures"]

_MM = 1e3


def _orbits(results, rotor, stations, tdbs, clearance, t_drop) -> Figure:
    t = results.time
    fig = Figure(figsize=(10, 4.8))
    before = t < t_drop
    for k, (st, tdb, c) in enumerate(zip(stations, tdbs, clearance)):
        ax = fig.add_subplot(1, len(stations), k + 1)
        x, y = results[f"{rotor}.x_{st}"] * _MM, results[f"{rotor}.y_{st}"] * _MM
        ax.plot(x[before], y[before], lw=0.6, color="tab:green", label="levitated")
        ax.plot(x[~before], y[~before], lw=0.4, color="tab:blue", label="after the drop")
        th = np.linspace(0, 2 * np.pi, 361)
        ax.plot(c * _MM * np.cos(th), c * _MM * np.sin(th), "k--", lw=1, label="clearance")
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_title(f"orbit at {tdb} (stationary frame)")
        ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    return fig


def _forces(results, tdbs) -> Figure:
    fig = Figure(figsize=(9, 4))
    ax = fig.add_subplot(1, 1, 1)
    for tdb in tdbs:
        ax.plot(results.time, results[f"{tdb}.f_normal"], lw=0.5, label=tdb)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("normal contact force (N)")
    ax.legend()
    fig.tight_layout()
    return fig


def _speeds(results, rotor, tdbs) -> Figure:
    fig = Figure(figsize=(9, 4))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(results.time, results[f"{rotor}.speed_out"], label="rotor")
    for tdb in tdbs:
        if f"{tdb}.race_speed" in results:
            ax.plot(results.time, results[f"{tdb}.race_speed"], lw=0.8, label=f"{tdb} race")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed (rad/s)")
    ax.legend()
    fig.tight_layout()
    return fig


def _whirl(whirl, rolling: Mapping[str, float]) -> Figure:
    fig = Figure(figsize=(9, 6.5))
    top = fig.add_subplot(2, 1, 1)
    bottom = fig.add_subplot(2, 1, 2, sharex=top)
    speed_drawn = False
    for tdb, w in whirl.items():
        line, = top.plot(w.time, w.frequency, ".-", lw=0.8, label=f"{tdb} orbit")
        if not speed_drawn:
            top.plot(w.time, w.speed, "k:", lw=1, label="rotor speed")
            speed_drawn = True
        bottom.plot(w.time, w.ratio, ".-", lw=0.8, color=line.get_color(), label=tdb)
    for tdb, r in rolling.items():
        bottom.axhline(-r, color="tab:red", ls="--", lw=1, label=f"eq 46 rolling, -R_b/c_rb = {-r:.3g}")
        break
    bottom.axhline(1.0, color="k", ls=":", lw=1, label="synchronous")
    top.axhline(0.0, color="k", lw=0.5)
    top.set_ylabel("whirl frequency (rad/s, + forward)")
    top.legend(fontsize=7)
    bottom.set_xlabel("time (s)")
    bottom.set_ylabel("whirl frequency / rotor speed")
    bottom.legend(fontsize=7)
    fig.tight_layout()
    return fig


def drop_figures(results, out_dir: str | os.PathLike, *, rotor: str, tdbs: Sequence[str],
                 stations: Sequence[str], clearance: Sequence[float], whirl: Mapping,
                 rolling: Mapping[str, float], t_drop: float) -> dict[str, Path]:
    """Write the four figures of the module docstring; returns ``{name: path}``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = {
        "orbits": _orbits(results, rotor, stations, tdbs, clearance, t_drop),
        "contact_forces": _forces(results, tdbs),
        "speeds": _speeds(results, rotor, tdbs),
        "whirl": _whirl(whirl, rolling),
    }
    return {k: save_figure(f, out / f"{k}.png") for k, f in figs.items()}
