"""Figures of the thermal-bend analyses (matplotlib figures, no pyplot state).

* :func:`bend_transfer_figure` -- magnitude and phase of the rotor-frame bend per
  unit heat ``Hw(i omega)`` with its realization, steady value and skin-depth
  asymptote.
* :func:`temperature_field_figure` -- first-harmonic temperature over ``(r, z)``.
* :func:`nyquist_figure` -- loci ``L(i omega)`` around the critical point ``+1``.
* :func:`sv_bound_figure` -- ``|L|`` against the bound of eq 44.
* :func:`speed_map_figure` -- growth rate, spiral rate and encirclements over speed.
* :func:`newkirk_figure` -- high spot, hot spot and new bend angles over speed.

Each function takes result objects of :mod:`rotorcosim.optimization.thermal_stability`
(or plain arrays) and returns a :class:`matplotlib.figure.Figure`.

Example
-------
>>> import numpy as np
>>> from rotorcosim.models.thermal.section import ThermalSection
>>> from rotorcosim.studies.plots_thermal import bend_transfer_figure
>>> fig = bend_transfer_figure(ThermalSection(), np.geomspace(1e-3, 1e2, 50))
>>> len(fig.axes)
2
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from ..models.thermal.bend import (
    bend_per_heat,
    bend_per_heat_asymptote,
    steady_bend_per_heat,
)
from ..models.thermal.conduction import temperature_grid
from ..models.thermal.loop import SVBound
from ..models.thermal.realization import ThermalRealization
from ..models.thermal.section import ThermalSection
from ..optimization.nyquist import NyquistResult
from ..optimization.thermal_stability import NewkirkAngles, SpeedMap, StabilityResult

__all__ = ["bend_transfer_figure", "temperature_field_figure", "nyquist_figure",
           "sv_bound_figure", "speed_map_figure", "newkirk_figure"]


def bend_transfer_figure(section: ThermalSection, omega: np.ndarray, *,
                         realization: ThermalRealization | None = None) -> Figure:
    """``|Hw|`` (urad/W) and phase (deg) over ``omega > 0`` (rad/s, log axis).

    Example
    -------
    >>> fig = bend_transfer_figure(ThermalSection(), np.array([0.01, 0.1, 1.0]))
    >>> fig.axes[0].get_ylabel()
    '|psi / W|  (urad/W)'
    """
    w = np.asarray(omega, float)
    H = bend_per_heat(section, 1j * w)
    fig = Figure(figsize=(7, 5.5), layout="constrained")
    a1, a2 = fig.subplots(2, 1, sharex=True)
    a1.loglog(w, 1e6 * np.abs(H), label="analytic (Bessel)")
    a1.axhline(1e6 * steady_bend_per_heat(section), color="0.6", ls=":", label="steady")
    a1.loglog(w, 1e6 * np.abs(bend_per_heat_asymptote(section, 1j * w)), "--", color="0.4",
              label="skin-depth asymptote")
    a2.semilogx(w, np.degrees(np.angle(H)))
    if realization is not None:
        Hr = realization.frequency_response(1j * w)
        a1.loglog(w, 1e6 * np.abs(Hr), ".", ms=3, label=f"{realization.n_modes}-mode realization")
        a2.semilogx(w, np.degrees(np.angle(Hr)), ".", ms=3)
    a1.set_ylim(1e6 * np.abs(H).min() / 3, 1e6 * np.abs(H).max() * 3)
    a1.set_ylabel("|psi / W|  (urad/W)")
    a1.legend(fontsize=8)
    a2.set_ylabel("phase (deg)")
    a2.set_xlabel("rotor-frame frequency omega (rad/s)")
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    a1.set_title("bend per unit first-harmonic heat, n = -1")
    return fig


def temperature_field_figure(section: ThermalSection, omegas: Sequence[float], *,
                             n_axial: int = 300, n_r: int = 60, n_z: int = 120,
                             z_max: float | None = None) -> Figure:
    """``|T_{-1}(r, z, i omega)|`` per unit strip flux (mK per W/m^2), one panel per omega.

    ``z_max`` defaults to the strip half-length plus 1.5 thermal lengths
    ``sqrt(2 kappa / omega)`` of the slowest ``omega`` (at most ``L_S / 2``).

    Example
    -------
    >>> fig = temperature_field_figure(ThermalSection(), [0.05], n_axial=20, n_r=8, n_z=10)
    >>> len(fig.axes)          # panel and colour bar
    2
    """
    omegas = [float(w) for w in omegas]
    if z_max is None:
        depth = np.sqrt(2 * section.diffusivity / max(min(omegas), 1e-12))
        z_max = min(section.section_length / 2, section.strip_length / 2 + 1.5 * depth)
    r = np.linspace(section.inner_radius, section.outer_radius, n_r)
    z = np.linspace(0.0, z_max, n_z)
    T = temperature_grid(section, -1, r, z, [1j * w for w in omegas], n_axial=n_axial)
    fig = Figure(figsize=(4.2 * len(omegas), 3.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(omegas), sharey=True))
    for k, (ax, w) in enumerate(zip(axes, omegas)):
        m = ax.pcolormesh(1e3 * z, 1e3 * r, 1e3 * np.abs(T[:, :, k]), shading="auto")
        fig.colorbar(m, ax=ax, label="|T_{-1}|  (mK per W/m^2)")
        ax.axvline(1e3 * section.strip_length / 2, color="w", lw=0.8, ls="--")
        ax.set_xlabel("z (mm)")
        ax.set_title(f"omega = {w:g} rad/s (dashed: strip edge)", fontsize=9)
    axes[0].set_ylabel("r (mm)")
    return fig


def _locus(obj):
    if isinstance(obj, StabilityResult):
        if obj.nyquist is None:
            raise ValueError("nyquist_figure: the StabilityResult holds no locus "
                             "(computed with keep_curves=False)")
        return obj.nyquist, f"Omega = {obj.speed_rad_s:g} rad/s"
    if isinstance(obj, NyquistResult):
        return obj, ""
    raise ValueError(f"nyquist_figure: expected StabilityResult or NyquistResult, found "
                     f"{type(obj).__name__}")


def nyquist_figure(results: Sequence[StabilityResult | NyquistResult], *,
                   labels: Sequence[str] | None = None, zoom: float | None = 2.5) -> Figure:
    """Loci of ``L(i omega)``, ``-inf < omega < inf``, with ``+1`` and the unit circle.

    ``zoom`` limits the axes to ``|L| <= zoom`` (``None``: everything).

    Example
    -------
    >>> from rotorcosim.optimization.nyquist import nyquist
    >>> res = nyquist(lambda w: 2 / (1 + 1j * w), features=[0.0], widths=[1.0])
    >>> nyquist_figure([res]).axes[0].get_xlabel()
    'Re L'
    """
    fig = Figure(figsize=(5.5, 5.5), layout="constrained")
    ax = fig.subplots()
    th = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(th), np.sin(th), color="0.75", lw=0.8, label="unit circle (eq 44)")
    for k, obj in enumerate(results):
        nq, lab = _locus(obj)
        if labels is not None:
            lab = labels[k]
        verdict = "stable" if nq.stable else f"unstable, N = {nq.encirclements}"
        line, = ax.plot(nq.L.real, nq.L.imag, lw=1.2, label=f"{lab} ({verdict})".strip())
        i0 = np.argmin(np.abs(nq.omega))
        ax.plot(nq.L.real[i0], nq.L.imag[i0], "o", color=line.get_color(), ms=4)
        mid = nq.omega.size // 2 + nq.omega.size // 8
        if mid + 1 < nq.omega.size:
            ax.annotate("", xy=(nq.L.real[mid + 1], nq.L.imag[mid + 1]),
                        xytext=(nq.L.real[mid], nq.L.imag[mid]),
                        arrowprops=dict(arrowstyle="->", color=line.get_color()))
    ax.plot([1.0], [0.0], "r+", ms=12, mew=2, label="critical point +1")
    if zoom is not None:
        ax.set_xlim(-zoom, zoom)
        ax.set_ylim(-zoom, zoom)
    ax.set_aspect("equal")
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title("Nyquist: psi_T0 / psi_0 (eq 43); dot: omega = 0")
    return fig


def sv_bound_figure(sv: SVBound, L: np.ndarray | None = None, *,
                    floor: float = 1e-6) -> Figure:
    """Bound of eq 44 (and the two-factor bound) against ``|L|`` over ``omega``.

    Frequencies where the bound is below ``floor`` times its maximum are left out.

    Example
    -------
    >>> w = np.linspace(-1, 1, 5)
    >>> sv = SVBound(w, np.ones(5), np.ones(5), 2.0, 2 * np.ones(5), np.ones(5))
    >>> sv_bound_figure(sv, 0.5 * np.ones(5)).axes[0].get_yscale()
    'log'
    """
    w = np.asarray(sv.omega)
    keep = sv.bound >= floor * sv.maximum
    order = np.argsort(w)
    order = order[keep[order]]
    fig = Figure(figsize=(7, 3.8), layout="constrained")
    ax = fig.subplots()
    ax.semilogy(w[order], sv.bound[order], label="eq 44: sigma(B_T) sigma(B_j G_R) F_R")
    if sv.two_factor is not None:
        ax.semilogy(w[order], sv.two_factor[order], "--",
                    label="sigma(B_T) |B_j G_R K_R e|")
    if L is not None:
        ax.semilogy(w[order], np.abs(np.asarray(L))[order], label="|L| (eq 43)")
    ax.axhline(1.0, color="r", lw=0.8, ls=":")
    span = float(np.max(np.abs(w[order]))) if order.size else 1.0
    lin = 1e-2
    ax.set_xscale("symlog", linthresh=lin, linscale=0.3)
    dec = 10.0 ** np.arange(0.0, np.ceil(np.log10(max(span, 10.0))), 2)
    ax.set_xticks(np.concatenate([-dec[::-1], [0.0], dec]))
    ax.set_xlabel("rotor-frame frequency omega (rad/s)")
    ax.set_ylabel("gain")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"singular-value bound, max {sv.maximum:.3g} "
                 f"({'satisfied' if sv.satisfied else 'not satisfied'})")
    return fig


def speed_map_figure(m: SpeedMap, *, thresholds: Sequence[float] = ()) -> Figure:
    """Growth rate, spiral rate, eq-44 bound and encirclements against speed.

    Example
    -------
    >>> from rotorcosim.optimization.thermal_stability import example_loop, speed_map
    >>> fig = speed_map_figure(speed_map(example_loop(), [200.0, 400.0]))
    >>> len(fig.axes)         # three panels and the encirclement axis
    4
    """
    fig = Figure(figsize=(7.5, 7), layout="constrained")
    a1, a2, a3 = fig.subplots(3, 1, sharex=True)
    a1.plot(m.speeds, m.growth_rate, ".-", ms=3)
    a1.axhline(0.0, color="k", lw=0.6)
    a1.fill_between(m.speeds, 0, 1, where=~m.stable, color="r", alpha=0.15,
                    transform=a1.get_xaxis_transform(), label="unstable (Nyquist)")
    a1.set_ylabel("growth rate Re s (1/s)")
    a1.legend(fontsize=8)
    a2.plot(m.speeds, m.spiral_rate, ".-", ms=3)
    a2.set_ylabel("spiral rate Im s (rad/s)")
    a3.semilogy(m.speeds, m.sv_bound_max, ".-", ms=3, label="max of eq 44 bound")
    a3.axhline(1.0, color="r", lw=0.8, ls=":")
    a3b = a3.twinx()
    a3b.step(m.speeds, m.encirclements, where="mid", color="C3", lw=1, label="encirclements")
    a3b.set_ylabel("N (clockwise)", color="C3")
    a3.set_ylabel("bound")
    a3.set_xlabel("rotor speed Omega (rad/s)")
    for a in (a1, a2, a3):
        for t in thresholds:
            a.axvline(t, color="0.4", lw=0.8, ls="--")
        a.grid(True, alpha=0.3)
    a1.set_title("thermal-bend stability over speed")
    return fig


def newkirk_figure(a: NewkirkAngles, *, critical_speed: float | None = None) -> Figure:
    """High spot, hot spot and new bend (deg, relative to the bend) and the gain.

    Example
    -------
    >>> from rotorcosim.optimization.thermal_stability import example_loop, newkirk_angles
    >>> fig = newkirk_figure(newkirk_angles(example_loop(), [300.0, 900.0]))
    >>> fig.axes[0].get_ylabel()
    'angle from the bend (deg)'
    """
    fig = Figure(figsize=(7, 5), layout="constrained")
    a1, a2 = fig.subplots(2, 1, sharex=True)
    a1.plot(a.speeds, np.degrees(np.unwrap(a.high_spot)), label="high spot (orbit)")
    a1.plot(a.speeds, np.degrees(np.unwrap(a.hot_spot)), "--", label="hot spot (heat input)")
    a1.plot(a.speeds, np.degrees(np.unwrap(a.new_bend)), ":", label="new thermal bend")
    a1.set_ylabel("angle from the bend (deg)")
    a1.legend(fontsize=8)
    a2.semilogy(a.speeds, a.gain)
    a2.axhline(1.0, color="r", lw=0.8, ls=":")
    a2.set_ylabel("|L|")
    a2.set_xlabel("rotor speed Omega (rad/s)")
    for ax in (a1, a2):
        if critical_speed is not None:
            ax.axvline(critical_speed, color="0.4", lw=0.8, ls="--")
        ax.grid(True, alpha=0.3)
    a1.set_title(f"Newkirk picture at omega = {a.omega:g} rad/s (rotor frame)")
    return fig
