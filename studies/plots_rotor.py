"""Figures of rotor analyses (matplotlib, no pyplot state).

* :func:`campbell_figure` -- damped whirl frequencies against speed, forward
  and backward branches distinguished, with the ``k x speed`` lines.
* :func:`mode_shapes_figure` -- translation amplitude along the shaft of
  selected modes, with the stations marked.
* :func:`unbalance_response_figure` -- major semi-axis of the synchronous orbit
  at stations against speed.
* :func:`rotor_figure` -- shaft outline, stations and supports.

Functions take the result objects of :mod:`rotorcosim.models.rotor` and return
:class:`matplotlib.figure.Figure` objects. Frequencies are plotted in rad/s,
lengths in mm, amplitudes in um.

Example
-------
>>> import numpy as np
>>> from rotorcosim.models.rotor.table1 import table1_rotor
>>> from rotorcosim.models.rotor.modal import campbell
>>> from rotorcosim.studies.plots_rotor import campbell_figure
>>> fig = campbell_figure(campbell(table1_rotor(amb="linear"), np.linspace(0, 1000, 5), n_modes=4))
>>> fig.axes[0].get_xlabel()
'speed (rad/s)'
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from ..models.rotor.modal import CampbellResult, ModalResult
from ..models.rotor.model import RotorModel
from ..models.rotor.response import UnbalanceResponse

__all__ = ["campbell_figure", "mode_shapes_figure", "unbalance_response_figure", "rotor_figure"]

_MM = 1e3
_UM = 1e6
_COLORS = {"forward": "tab:red", "backward": "tab:blue", "planar": "tab:gray"}


def campbell_figure(result: CampbellResult, *, harmonics: Sequence[float] = (1.0,),
                    max_frequency: float | None = None) -> Figure:
    """Campbell diagram: branches coloured by whirl direction, critical speeds marked.

    Example
    -------
    >>> import numpy as np
    >>> from rotorcosim.models.rotor.modal import CampbellResult
    >>> c = CampbellResult(np.array([0.0, 1.0]), np.array([[1.0], [1.2]]),
    ...                    np.zeros((2, 1)), np.ones((2, 1)))
    >>> len(campbell_figure(c).axes[0].lines)
    2
    """
    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.add_subplot()
    s = result.speeds
    seen = set()
    for k in range(result.n_branches):
        w = result.branch_whirl(k)
        ax.plot(s, result.frequencies[:, k], color=_COLORS[w],
                label=w if w not in seen else None)
        seen.add(w)
    for h in harmonics:
        ax.plot(s, h * s, "k--", lw=0.8, label=f"{h:g} x speed")
        for k, sc in result.critical_speeds(h):
            ax.plot([sc], [h * sc], "ko", ms=4)
    if max_frequency is not None:
        ax.set_ylim(0.0, max_frequency)
    ax.set_xlabel("speed (rad/s)")
    ax.set_ylabel("damped natural frequency (rad/s)")
    ax.set_title("Campbell diagram")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, alpha=0.3)
    return fig


def mode_shapes_figure(result: ModalResult, modes: Sequence[int] | None = None) -> Figure:
    """Translation amplitude ``|X + iY| / 2 + |X - iY| / 2`` along the shaft per mode.

    Example
    -------
    >>> from rotorcosim.models.rotor.table1 import table1_rotor
    >>> from rotorcosim.models.rotor.modal import modal_analysis
    >>> fig = mode_shapes_figure(modal_analysis(table1_rotor(amb="linear"), 500.0, n_modes=6))
    >>> len(fig.axes[0].lines) >= 6
    True
    """
    rotor = result.rotor
    modes = list(range(len(result))) if modes is None else list(modes)
    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.add_subplot()
    z = rotor.nodes * _MM
    for k in modes:
        X, Y = result.shape_at(k, "x"), result.shape_at(k, "y")
        # signed real shape of the dominant plane at the phase of its largest entry
        major = 0.5 * np.abs(X + 1j * Y) + 0.5 * np.abs(X - 1j * Y)
        ref = X if np.max(np.abs(X)) >= np.max(np.abs(Y)) else Y
        i = int(np.argmax(np.abs(ref)))
        sign = np.sign(np.real(ref * np.exp(-1j * np.angle(ref[i]))))
        sign[sign == 0] = 1.0
        ax.plot(z, major * sign / max(np.max(major), 1e-300),
                label=f"{result.frequencies[k]:.0f} rad/s ({result.whirl[k]})")
    for name, n in rotor.stations.items():
        ax.axvline(rotor.nodes[n] * _MM, color="0.7", lw=0.8)
        ax.annotate(name, (rotor.nodes[n] * _MM, 1.02), xycoords=("data", "axes fraction"),
                    ha="center", fontsize="small")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("axial position z (mm)")
    ax.set_ylabel("normalised amplitude")
    ax.set_title(f"mode shapes at {result.speed:g} rad/s", pad=16)
    ax.legend(loc="best", fontsize="x-small")
    return fig


def unbalance_response_figure(result: UnbalanceResponse,
                              stations: Sequence[str] | None = None, *,
                              clearance: float | None = None) -> Figure:
    """Major semi-axis of the unbalance orbit at stations against speed (um, log scale).

    Example
    -------
    >>> import numpy as np
    >>> from rotorcosim.models.rotor.table1 import table1_rotor
    >>> from rotorcosim.models.rotor.response import unbalance_response
    >>> r = unbalance_response(table1_rotor(amb="linear"), np.linspace(10, 1000, 20))
    >>> unbalance_response_figure(r, ["amb"], clearance=5e-4).axes[0].get_yscale()
    'log'
    """
    stations = list(result.stations) if stations is None else list(stations)
    fig = Figure(figsize=(6.4, 4.4))
    ax = fig.add_subplot()
    for s in stations:
        ax.plot(result.speeds, result.major_semi_axis[:, result.station(s)] * _UM, label=s)
    if clearance is not None:
        ax.axhline(clearance * _UM, color="k", ls=":", label="clearance")
    ax.set_yscale("log")
    ax.set_xlabel("speed (rad/s)")
    ax.set_ylabel("orbit major semi-axis (um)")
    ax.set_title("unbalance response")
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, which="both", alpha=0.3)
    return fig


def rotor_figure(rotor: RotorModel) -> Figure:
    """Shaft outline (radius against z), stations, bearings and disks.

    Example
    -------
    >>> from rotorcosim.models.rotor.table1 import table1_rotor
    >>> rotor_figure(table1_rotor()).axes[0].get_xlabel()
    'axial position z (mm)'
    """
    fig = Figure(figsize=(6.4, 2.6))
    ax = fig.add_subplot()
    z = rotor.nodes * _MM
    for k, e in enumerate(rotor.elements):
        ro, ri = e.outer_radius * _MM, e.inner_radius * _MM
        ax.fill_between([z[k], z[k + 1]], [ri, ri], [ro, ro], color="0.75", lw=0)
        ax.fill_between([z[k], z[k + 1]], [-ro, -ro], [-ri, -ri], color="0.75", lw=0)
    rmax = max((e.outer_radius for e in rotor.elements), default=0.01) * _MM
    for b in rotor.bearings:
        ax.plot([z[b.node]], [-1.3 * rmax], "k^", ms=9)
    for d in rotor.disks:
        ax.plot([z[d.node], z[d.node]], [-1.6 * rmax, 1.6 * rmax], color="tab:brown", lw=4)
    for name, n in rotor.stations.items():
        ax.axvline(z[n], color="tab:blue", lw=0.8, ls="--")
        ax.annotate(name, (z[n], 1.4 * rmax), ha="center", fontsize="small")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("axial position z (mm)")
    ax.set_ylabel("r (mm)")
    ax.set_title(f"{rotor.name}: {rotor.total_mass:.3g} kg, {len(rotor.elements)} elements")
    return fig
