"""Figures of the trapped contact modes (matplotlib figures, no pyplot state).

* :func:`modes_uv_figure` -- Fig. 7 style: orbit A, bounce orbits B1..Bn and
  continuous rubs C1, C2... in the synchronously rotating (u, v) frame with the
  clearance circle and the unbalance direction.
* :func:`bounce_xy_figure` -- Fig. 6 style: a bounce orbit and orbit A in the
  stationary (x, y) and rotating (u, v) frames side by side.

Each function takes result objects of :mod:`rotorcosim.optimization.rub_modes`
and :mod:`rotorcosim.optimization.bounce_modes` and returns a
:class:`matplotlib.figure.Figure`.

Example
-------
>>> from rotorcosim.optimization.problem import table1_problem
>>> from rotorcosim.optimization.rub_modes import solve_rub_modes
>>> from rotorcosim.studies.plots_modes import modes_uv_figure
>>> p = table1_problem()
>>> fig = modes_uv_figure(p, rub=[solve_rub_modes(p)])
>>> fig.axes[0].get_xlabel()
'u  (mm)'
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from ..optimization.bounce_modes import BounceModesResult, BounceOrbit
from ..optimization.problem import ContactProblem
from ..optimization.rub_modes import RubModesResult

__all__ = ["modes_uv_figure", "bounce_xy_figure"]

_MM = 1e3


def _frame(ax, p: ContactProblem, *, labels: tuple[str, str]):
    th = np.linspace(0.0, 2 * np.pi, 361)
    ax.plot(_MM * p.c_rb * np.cos(th), _MM * p.c_rb * np.sin(th), color="k", lw=1.2,
            label="clearance c_rb")
    ax.axhline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.axvline(0.0, color="0.85", lw=0.6, zorder=0)
    ax.set_aspect("equal")
    lim = 1.25 * _MM * p.c_rb
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel(f"{labels[0]}  (mm)")
    ax.set_ylabel(f"{labels[1]}  (mm)")


def modes_uv_figure(problem: ContactProblem, *, rub: Sequence[RubModesResult] = (),
                    bounce: BounceModesResult | None = None,
                    title: str | None = None) -> Figure:
    """Orbit A, bounce orbits and rub modes in the (u, v) frame (unbalance along +u).

    Trapped modes are drawn solid, unstable ones dashed (rubs: filled / open
    markers); one marker style per rub ``variant``.

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> fig = modes_uv_figure(table1_problem())
    >>> len(fig.axes)
    1
    """
    p = problem
    fig = Figure(figsize=(9.0, 6.0), layout="constrained")
    ax = fig.subplots()
    _frame(ax, p, labels=("u", "v"))
    ax.annotate("", xy=(1.15 * _MM * p.c_rb, 0.0), xytext=(0.85 * _MM * p.c_rb, 0.0),
                arrowprops={"arrowstyle": "->", "color": "0.3"})
    ax.text(1.0 * _MM * p.c_rb, 0.04 * _MM * p.c_rb, "unbalance", color="0.3", fontsize=8)
    a = p.contact_free_orbit
    ax.plot(_MM * a.real, _MM * a.imag, "ks", ms=7, label="A (contact-free)")
    ax.annotate("A", (_MM * a.real, _MM * a.imag), xytext=(6, 6), textcoords="offset points")
    if bounce is not None:
        for o in bounce.orbits:
            style = "-" if o.trapped else "--"
            line, = ax.plot(_MM * o.orbit_uv[:, 0], _MM * o.orbit_uv[:, 1], style, lw=1.3,
                            label=f"{o.name} ({'trapped' if o.trapped else 'unstable'})")
            imp = o.impacts[:, 0]
            ax.plot(_MM * p.c_rb * np.cos(imp), _MM * p.c_rb * np.sin(imp), "o",
                    color=line.get_color(), ms=4)
            ax.annotate(o.name, (_MM * p.c_rb * np.cos(imp[0]), _MM * p.c_rb * np.sin(imp[0])),
                        xytext=(6, -10), textcoords="offset points", color=line.get_color())
    markers = {"paper-eq52": "o", "refined": "D"}
    for res in rub:
        for m in res.modes:
            uv = _MM * m.orbit_uv
            mk = markers.get(m.variant, "o")
            if len(uv) > 1:
                ax.plot(uv[:, 0], uv[:, 1], "-", color="C3", lw=1.0)
            u, v = uv.mean(axis=0)
            ax.plot(u, v, mk, color="C3", ms=7, mfc="C3" if m.trapped else "none",
                    label=f"{m.name} {m.variant} ({m.contact_force_N:.0f} N, "
                          f"{'trapped' if m.trapped else 'unstable'})")
            ax.annotate(m.name, (u, v), xytext=(8, 4), textcoords="offset points", color="C3")
    extent = [1.25 * p.c_rb]
    extent += [1.1 * float(np.max(np.abs(m.orbit_uv))) for res in rub for m in res.modes]
    lim = _MM * max(extent)
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    ax.set_title(title or f"Synchronous frame, Omega = {p.speed:.0f} rad/s")
    return fig


def bounce_xy_figure(orbit: BounceOrbit, *, loops: int = 1) -> Figure:
    """A bounce orbit with orbit A in the stationary and the rotating frame (Fig. 6 style).

    ``loops`` repeats the loop in the stationary frame (its impact point moves
    on by ``Omega`` times the loop time each loop).

    Example
    -------
    >>> from rotorcosim.optimization.problem import table1_problem
    >>> from rotorcosim.optimization.bounce_modes import find_bounce_orbits
    >>> res = find_bounce_orbits(table1_problem(speed=1200.0, restitution=0.5))
    >>> len(bounce_xy_figure(res.orbits[0], loops=3).axes)
    2
    """
    p = orbit.problem
    fig = Figure(figsize=(10.5, 5.0), layout="constrained")
    ax_xy, ax_uv = fig.subplots(1, 2)
    _frame(ax_xy, p, labels=("x", "y"))
    _frame(ax_uv, p, labels=("u", "v"))
    a = p.contact_free_orbit
    th = np.linspace(0.0, 2 * np.pi, 361)
    ax_xy.plot(_MM * abs(a) * np.cos(th), _MM * abs(a) * np.sin(th), "k:", label="A")
    ax_uv.plot(_MM * a.real, _MM * a.imag, "ks", label="A")
    rot = np.exp(1j * p.speed * orbit.loop_time)
    xy = orbit.orbit_xy[:, 0] + 1j * orbit.orbit_xy[:, 1]
    for k in range(int(loops)):
        seg = xy * rot**k
        ax_xy.plot(_MM * seg.real, _MM * seg.imag, "-", color="C0", lw=1.0,
                   label=orbit.name if k == 0 else None)
    ax_uv.plot(_MM * orbit.orbit_uv[:, 0], _MM * orbit.orbit_uv[:, 1], "-", color="C0",
               label=orbit.name)
    ax_xy.set_title("stationary frame (x, y)")
    ax_uv.set_title("synchronous frame (u, v)")
    ax_xy.legend(loc="lower left", fontsize=8)
    ax_uv.legend(loc="lower left", fontsize=8)
    return fig
