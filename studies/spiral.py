r"""Thermal spiral runs: the synchronous vibration vector, its growth and spiral rates.

A rub-induced thermal bend shows up as a slow change of the synchronous (1X)
vibration vector ``X`` at a probe, ``x(t) = x0 + Re(X e^{i Omega t})``
(``Omega t`` the rotor angle, the once-per-revolution reference). Near a
thermal instability ``X(t)`` traces the classic Newkirk spiral around the
steady vector ``X_ss``::

    X(t) = X_ss + C e^{s t},      s = growth rate + i spiral rate,

with ``s`` the dominant closed-loop pole of the thermal loop (paper eq 41–45,
:func:`rotorcosim.optimization.thermal_stability.dominant_pole`).

* :func:`fit_spiral` fits ``s`` and ``X_ss`` to a uniformly sampled vector:
  ``X_{k+1} = a X_k + b`` by complex least squares, ``s = log(a) / dt``,
  ``X_ss = b / (1 - a)`` — exact for one mode plus a constant, for growing and
  decaying spirals alike.
* :func:`revolution_mean` and :func:`synchronous_vector` extract revolution
  averages and the 1X vector from a full time-domain run.
* :func:`summarize` is the ``[summary]`` hook of the ``thermal_spiral`` and
  ``thermal_short`` scenarios; :func:`spiral_figure` draws the spiral.

Example
-------
>>> import numpy as np
>>> from rotorcosim.studies.spiral import fit_spiral
>>> t = np.arange(0.0, 100.0, 0.5)
>>> z = 2e-6 + 1e-6 * np.exp((0.01 - 0.02j) * t)
>>> fit = fit_spiral(t, z)
>>> round(fit.growth_rate, 6), round(fit.spiral_rate, 6)
(0.01, -0.02)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, Sequence

import numpy as np
from matplotlib.figure import Figure

from ..cosim.scenario import Scenario, parse_scenario
from ..models.registry import split_build_options
from .components import _parameters, scenario_component

__all__ = [
    "SpiralFit",
    "fit_spiral",
    "revolution_mean",
    "synchronous_vector",
    "spiral_figure",
    "summarize",
]

Probe = Literal["x", "y", "forward"]

#: slow-time / thermal-configuration builtins and their factories in
#: :mod:`rotorcosim.models.thermal.harmonic` (used when the registry does not list them)
#: time-domain builtin -> its slow-time twin
_SLOW_TWIN = {"rotor_fe_seal": "rotor_harmonic", "rub": "rub_mean"}


@dataclass(frozen=True)
class SpiralFit:
    """Fitted spiral ``X(t) = X_ss + C e^{s t}`` on a time window.

    Attributes
    ----------
    growth_rate:
        ``Re s`` (1/s): > 0 a growing spiral.
    spiral_rate:
        ``Im s`` (rad/s): turning rate of the vector about ``X_ss``.
    steady:
        ``X_ss`` (same unit as the data).
    offset:
        ``C`` at the start of the window (``X(t_start) - X_ss`` of the model).
    window:
        ``(t_start, t_end)`` of the fit (s).
    residual:
        RMS one-step residual relative to the RMS of ``|X - X_ss|``.
    samples:
        Number of samples used.
    """

    growth_rate: float
    spiral_rate: float
    steady: complex
    offset: complex
    window: tuple[float, float]
    residual: float
    samples: int

    @property
    def pole(self) -> complex:
        return complex(self.growth_rate, self.spiral_rate)

    @property
    def amplitude(self) -> float:
        """``|C|`` at the start of the window."""
        return float(abs(self.offset))

    def model(self, t) -> np.ndarray:
        """``X_ss + C e^{s (t - t_start)}`` with the fitted ``C``."""
        t = np.asarray(t, float)
        return self.steady + self.offset * np.exp(self.pole * (t - self.window[0]))

    def as_dict(self) -> dict[str, Any]:
        return {"growth_rate_per_s": self.growth_rate, "spiral_rate_rad_s": self.spiral_rate,
                "steady_vector": [self.steady.real, self.steady.imag],
                "amplitude_at_window_start": self.amplitude, "fit_window_s": list(self.window),
                "fit_residual": self.residual, "samples": self.samples,
                "time_constant_s": (1.0 / self.growth_rate if self.growth_rate != 0 else None),
                "turns_in_window": self.spiral_rate * (self.window[1] - self.window[0])
                / (2 * math.pi)}


def fit_spiral(t, z, *, window: tuple[float, float] | None = None,
               steady: complex | None = None) -> SpiralFit:
    """Fit ``z(t) = z_ss + C e^{s t}`` to uniformly sampled complex ``z`` (module docstring).

    Parameters
    ----------
    t:
        Sample times (s), uniformly spaced within the window.
    z:
        Complex samples (e.g. the 1X vector in m).
    window:
        ``(t_start, t_end)``; default: all samples.
    steady:
        The steady vector when it is known (e.g. 0 without unbalance): then only
        ``X_{k+1} - X_ss = a (X_k - X_ss)`` is fitted. Over a window much shorter
        than ``1/|s|`` a free ``X_ss`` and the exponential are hard to tell apart,
        and signal ripple (a time-domain run) biases the free fit.

    Raises
    ------
    ValueError
        Fewer than 4 samples, non-uniform spacing, or a constant signal.

    Example
    -------
    >>> t = np.linspace(0.0, 50.0, 101)
    >>> fit_spiral(t, 1e-6 * np.exp(-0.1 * t)).growth_rate.__round__(9)
    -0.1
    """
    t = np.asarray(t, float).reshape(-1)
    z = np.asarray(z, complex).reshape(-1)
    if t.size != z.size:
        raise ValueError(f"fit_spiral: t and z: expected equal lengths, found {t.size} and "
                         f"{z.size}")
    if window is not None:
        lo, hi = (float(v) for v in window)
        if not lo < hi:
            raise ValueError(f"fit_spiral: window: expected (start, end) with start < end, "
                             f"found {window!r}")
        keep = (t >= lo - 1e-9 * max(1.0, abs(lo))) & (t <= hi + 1e-9 * max(1.0, abs(hi)))
        t, z = t[keep], z[keep]
    if t.size < 4:
        raise ValueError(f"fit_spiral: expected at least 4 samples in the window, found {t.size}")
    dt = np.diff(t)
    h = float(np.median(dt))
    if not h > 0 or np.max(np.abs(dt - h)) > 1e-6 * h:
        raise ValueError("fit_spiral: t: expected uniformly spaced, increasing sample times")
    if steady is None:
        A = np.column_stack([z[:-1], np.ones(z.size - 1)])
        (a, b), *_ = np.linalg.lstsq(A, z[1:], rcond=None)
        if a == 0 or abs(1 - a) < 1e-15:
            raise ValueError("fit_spiral: z: the samples do not determine a spiral (constant "
                             "or pure drift)")
        zss = complex(b / (1 - a))
        res = A @ np.array([a, b]) - z[1:]
    else:
        zss = complex(steady)
        d = z - zss
        a = complex(np.vdot(d[:-1], d[1:]) / np.vdot(d[:-1], d[:-1]))
        if a == 0:
            raise ValueError("fit_spiral: z: the samples do not determine a spiral")
        res = a * d[:-1] - d[1:]
    s = complex(np.log(a)) / h
    dev = z - zss
    scale = float(np.sqrt(np.mean(np.abs(dev) ** 2)))
    c0 = complex(np.mean(dev * np.exp(-s * (t - t[0]))))
    return SpiralFit(growth_rate=float(s.real), spiral_rate=float(s.imag), steady=zss,
                     offset=c0, window=(float(t[0]), float(t[-1])),
                     residual=float(np.sqrt(np.mean(np.abs(res) ** 2)) / scale) if scale > 0
                     else float("inf"), samples=int(t.size))


def revolution_mean(t, signal, angle, *, revolutions: float = 4.0,
                    end: float | None = None) -> tuple[complex, tuple[float, float]]:
    """Time average of ``signal`` over the last whole ``revolutions`` before ``end``.

    The window ``[t_a, end]`` spans exactly ``2 pi revolutions`` of ``angle``
    (its start interpolated between samples); trapezoidal rule.

    Returns
    -------
    (mean, (t_a, end))

    Example
    -------
    >>> t = np.linspace(0.0, 0.1, 2001)
    >>> phi = 1000.0 * t
    >>> m, _ = revolution_mean(t, 3.0 + np.cos(phi), phi, revolutions=2)
    >>> round(m.real, 6)
    3.0
    """
    t = np.asarray(t, float)
    f = np.asarray(signal)
    phi = np.asarray(angle, float)
    t_end = float(t[-1]) if end is None else float(end)
    k1 = int(np.searchsorted(t, t_end, side="right")) - 1
    phi_end = float(np.interp(t_end, t, phi))
    target = phi_end - 2.0 * math.pi * float(revolutions)
    if target < phi[0]:
        raise ValueError(f"revolution_mean: the record holds fewer than {revolutions} "
                         f"revolutions before t = {t_end}")
    k0 = int(np.searchsorted(phi, target, side="right"))
    ta = float(np.interp(target, phi[k0 - 1:k0 + 1], t[k0 - 1:k0 + 1]))
    fa = f[k0 - 1] + (f[k0] - f[k0 - 1]) * (ta - t[k0 - 1]) / (t[k0] - t[k0 - 1])
    fe = f[k1] if t[k1] == t_end else f[k1] + (f[k1 + 1] - f[k1]) * (t_end - t[k1]) / (
        t[k1 + 1] - t[k1])
    tt = np.concatenate([[ta], t[k0:k1 + 1], [t_end]])
    ff = np.concatenate([[fa], f[k0:k1 + 1], [fe]])
    return complex(np.trapezoid(ff, tt) / (t_end - ta)), (ta, t_end)


def synchronous_vector(t, x, angle, *, revolutions: float = 4.0,
                       end: float | None = None) -> tuple[complex, tuple[float, float]]:
    """1X vector ``X`` of ``x = x0 + Re(X e^{i angle}) + ...`` over whole revolutions.

    ``X = 2 <x e^{-i angle}>`` (:func:`revolution_mean`).

    Example
    -------
    >>> t = np.linspace(0.0, 0.05, 5001)
    >>> phi = 900.0 * t
    >>> X, _ = synchronous_vector(t, 1e-6 + 2e-6 * np.cos(phi + 0.3), phi)
    >>> round(abs(X) * 1e6, 6), round(float(np.angle(X)), 6)
    (2.0, 0.3)
    """
    x = np.asarray(x, float)
    phi = np.asarray(angle, float)
    m, win = revolution_mean(t, x * np.exp(-1j * phi), phi, revolutions=revolutions, end=end)
    return 2.0 * m, win


# ---------------------------------------------------------------------------
# scenario components


# ---------------------------------------------------------------------------
# figure


def spiral_figure(t, z, fit: SpiralFit | None = None, *, unit_scale: float = 1e6,
                  unit: str = "um", label: str = "1X vector", title: str = "") -> Figure:
    """Polar plot of the vibration vector over time and its amplitude (log scale).

    Left: ``|z|`` against ``arg z`` (polar axes; counter-clockwise = phase
    lead in ``x = Re(X e^{i Omega t})``), coloured by time, with the fitted
    steady vector. Right: ``|z|`` and ``|z - z_ss|`` against time with the
    fitted exponential.

    Example
    -------
    >>> t = np.arange(0.0, 100.0, 0.5)
    >>> z = 2e-6 + 1e-6 * np.exp((0.01 - 0.05j) * t)
    >>> len(spiral_figure(t, z, fit_spiral(t, z)).axes)
    3
    """
    t = np.asarray(t, float)
    z = np.asarray(z, complex)
    fig = Figure(figsize=(11, 4.8), layout="constrained")
    ax = fig.add_subplot(1, 2, 1, projection="polar")
    sc = ax.scatter(np.angle(z), unit_scale * np.abs(z), c=t, s=4, cmap="viridis")
    ax.plot(np.angle(z), unit_scale * np.abs(z), color="0.6", lw=0.5, zorder=0)
    ax.plot([np.angle(z[0])], [unit_scale * abs(z[0])], "o", color="C0", ms=6, label="start")
    ax.plot([np.angle(z[-1])], [unit_scale * abs(z[-1])], "s", color="C3", ms=6, label="end")
    if fit is not None:
        ax.plot([np.angle(fit.steady)], [unit_scale * abs(fit.steady)], "x", color="k", ms=8,
                mew=2, label="steady vector (fit)")
    fig.colorbar(sc, ax=ax, label="time (s)", shrink=0.8, pad=0.1)
    ax.set_rlabel_position(112.5)
    ax.set_title(f"{label} ({unit}), polar plane", fontsize=10)
    ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(-0.15, -0.15))
    a2 = fig.add_subplot(1, 2, 2)
    a2.semilogy(t, unit_scale * np.abs(z), label=f"|{label}|")
    if fit is not None:
        a2.semilogy(t, unit_scale * np.abs(z - fit.steady), "--", label="|X - X_ss|")
        tw = t[(t >= fit.window[0]) & (t <= fit.window[1])]
        a2.semilogy(tw, unit_scale * np.abs(fit.model(tw) - fit.steady), ":", color="k",
                    label=f"fit: Re s = {fit.growth_rate:.4g} 1/s, Im s = "
                          f"{fit.spiral_rate:.4g} rad/s")
    a2.set_xlabel("time (s)")
    a2.set_ylabel(f"amplitude ({unit})")
    a2.grid(True, which="both", alpha=0.3)
    a2.legend(fontsize=8)
    fig.suptitle(title or "thermal spiral", fontsize=11)
    return fig


# ---------------------------------------------------------------------------
# summary hook


def _scenario_of(results) -> Scenario:
    """The run's scenario, with the parameter values the run actually set (metadata)."""
    meta = results.metadata
    scn = parse_scenario(meta["scenario_text"], origin=meta.get("scenario_origin", "scenario"))
    used = meta.get("fmus", {})
    comps = {name: dataclasses.replace(spec, parameters={
        **spec.parameters, **used.get(name, {}).get("parameters", {})})
        for name, spec in scn.components.items()}
    return dataclasses.replace(scn, components=comps)


def _probe(X: np.ndarray, Y: np.ndarray, probe: Probe) -> np.ndarray:
    if probe == "x":
        return X
    if probe == "y":
        return Y
    if probe == "forward":
        return 0.5 * (X + 1j * Y)
    raise ValueError(f"spiral summary: probe: expected 'x', 'y' or 'forward', found {probe!r}")


def _default_window(t: np.ndarray) -> tuple[float, float]:
    span = float(t[-1] - t[0])
    return float(t[0]) + min(max(0.1 * span, 10.0), 0.5 * span), float(t[-1])


def _linear_pole(scn: Scenario, rotor: str) -> dict[str, Any]:
    """Dominant pole of the scenario's loop (eq 41–45) at its rotor speed, or why not."""
    try:
        from ..optimization.thermal_stability import dominant_pole
        from .stability import loop_from_scenario

        loop, _ = loop_from_scenario(scn)
        comp = scenario_component(scn, rotor)
        speed = _parameters(scn, rotor, comp)["speed"]
        p = dominant_pole(loop, speed)
    except (ValueError, KeyError) as exc:   # not a configuration the loop mapping knows
        return {"error": str(exc).splitlines()[0]}
    return {"speed_rad_s": speed, "growth_rate_per_s": p.growth_rate,
            "spiral_rate_rad_s": p.spiral_rate, "converged": p.converged}


def summarize(results, *, rotor: str = "rotor", station: str = "seal", rub: str = "rub",
              thermal: str = "thermal", probe: Probe = "x",
              fit_window: Sequence[float] | None = None, revolutions: float = 4.0,
              linear_pole: bool = True, out_dir: str | Path | None = None) -> dict[str, Any]:
    """Summary of a thermal spiral run (``[summary]`` hook).

    Slow-time runs (``rotor.x_<station>_re`` ... recorded): the fitted
    spiral of the 1X vector (``growth_rate_per_s``, ``spiral_rate_rad_s``,
    steady vector, residual), the vibration amplitude at the start and end,
    the final bend and heat. Full time-domain runs (``rotor.x_<station>``,
    ``rotor.angle`` recorded): the 1X vector and the rotor-frame heat moment
    averaged over the last ``revolutions`` revolutions, compared with the
    slow-time components for the same bend (``averaging_check``: the
    quasi-static rotor and the revolution-averaged rub); the spiral fit is
    added when the run is long enough (20 averaging windows or more).

    With ``out_dir`` the figure ``spiral.png`` (:func:`spiral_figure`) is written there.

    Parameters
    ----------
    results:
        The run's :class:`~rotorcosim.cosim.results.Results`.
    rotor, station, rub, thermal:
        Component names and the probe/rub station.
    probe:
        ``"x"`` or ``"y"`` probe vector, or the ``"forward"`` whirl vector.
    fit_window:
        ``(t_start, t_end)`` of the spiral fit; default: the run after
        ``max(10 s, 10 %)`` of it.
    revolutions:
        Averaging window of full time-domain runs.
    linear_pole:
        Also report the dominant pole of the scenario's linear loop
        (:func:`~rotorcosim.studies.stability.loop_from_scenario`) at the
        rotor speed, to compare with the fitted spiral (``linear_pole``).
    out_dir:
        Folder for ``spiral.png``.
    """
    meta = results.metadata
    scn = _scenario_of(results)
    t = np.asarray(results.time, float)
    out: dict[str, Any] = {"scenario": scn.name}
    re_name = f"{rotor}.x_{station}_re"
    fig_data = None
    if re_name in results:
        X = results[re_name] + 1j * results[f"{rotor}.x_{station}_im"]
        Y = results[f"{rotor}.y_{station}_re"] + 1j * results[f"{rotor}.y_{station}_im"]
        z = _probe(X, Y, probe)
        win = tuple(fit_window) if fit_window is not None else _default_window(t)
        fit = fit_spiral(t, z, window=win)
        out["model"] = "slow-time"
        out["spiral"] = fit.as_dict() | {"probe": f"{rotor}.{probe}_{station}"}
        out["vibration"] = {"initial_amplitude_m": float(abs(z[0])),
                            "final_amplitude_m": float(abs(z[-1])),
                            "amplitude_ratio": float(abs(z[-1]) / abs(z[0])) if abs(z[0]) > 0
                            else None,
                            "final_vector_m": [float(z[-1].real), float(z[-1].imag)]}
        fig_data = (t, z, fit)
    elif f"{rotor}.x_{station}" in results and f"{rotor}.angle" in results:
        out["model"] = "time-domain"
        out.update(_time_domain(results, scn, rotor=rotor, station=station, rub=rub,
                                thermal=thermal, probe=probe, revolutions=revolutions,
                                fit_window=fit_window))
        fig_data = out.pop("_spiral", None)
    else:
        raise ValueError(f"spiral summary: expected recorded {re_name} (slow time) or "
                         f"{rotor}.x_{station} and {rotor}.angle (time domain)")
    if f"{thermal}.psi_u" in results:
        psi = results[f"{thermal}.psi_u"][-1] + 1j * results[f"{thermal}.psi_v"][-1]
        out["bend"] = {"final_rad": float(abs(psi)), "final_angle_rad": float(np.angle(psi))}
    heat = {k: float(results[f"{rub}.{k}"][-1]) for k in ("Q_dot", "Q_mean", "f_peak")
            if f"{rub}.{k}" in results}
    if heat:
        out["heat_final"] = heat
    if linear_pole:
        out["linear_pole"] = _linear_pole(scn, rotor)
    out["wall_time_s"] = float(meta.get("wall_time_s", float("nan")))
    out["step_s"] = scn.experiment.step
    if out_dir is not None and fig_data is not None:
        from ..cosim.plots import save_figure

        tt, zz, fit = fig_data
        fig = spiral_figure(tt, zz, fit, label=f"{probe} 1X vector at {station}",
                            title=f"{scn.name}: synchronous vibration vector")
        out["plots"] = {"spiral": str(save_figure(fig, Path(out_dir) / "spiral.png"))}
    return out


def _time_domain(results, scn: Scenario, *, rotor: str, station: str, rub: str, thermal: str,
                 probe: Probe, revolutions: float, fit_window) -> dict[str, Any]:
    """Averaging check (and spiral fit) of a full time-domain run."""
    t = np.asarray(results.time, float)
    phi = results[f"{rotor}.angle"]
    x, y = results[f"{rotor}.x_{station}"], results[f"{rotor}.y_{station}"]
    X, win = synchronous_vector(t, x, phi, revolutions=revolutions)
    Y, _ = synchronous_vector(t, y, phi, revolutions=revolutions)
    mid = 0.5 * (win[0] + win[1])
    out: dict[str, Any] = {"averaging_window_s": list(win),
                           "vector_m": {"x": [X.real, X.imag], "y": [Y.real, Y.imag]}}
    check: dict[str, Any] = {}
    spec_r = scn.components.get(rotor)
    spec_h = scn.components.get(rub)
    if (f"{thermal}.psi_u" in results and spec_r is not None
            and spec_r.builtin in _SLOW_TWIN and spec_h is not None
            and spec_h.builtin in _SLOW_TWIN):
        psi = complex(np.interp(mid, t, results[f"{thermal}.psi_u"]),
                      np.interp(mid, t, results[f"{thermal}.psi_v"]))
        fe = scenario_component(scn, rotor)
        p_r = _parameters(scn, rotor, fe)
        from ..models.thermal import harmonic

        _, r_opts = split_build_options(spec_r.build)
        hr = getattr(harmonic, _SLOW_TWIN[spec_r.builtin])(**r_opts)
        if f"x_{station}_re" not in {o.name for o in hr.outputs}:
            hr = getattr(harmonic, _SLOW_TWIN[spec_r.builtin])(stations=[station], **r_opts)
        ph = hr.parameter_vector({k: v for k, v in p_r.items()
                                  if k in {q.name for q in hr.parameters}})
        yh = hr.outputs_dict(hr.evaluate_outputs(0.0, [], u=[psi.real, psi.imag], p=ph))
        Xq = yh[f"x_{station}_re"] + 1j * yh[f"x_{station}_im"]
        Yq = yh[f"y_{station}_re"] + 1j * yh[f"y_{station}_im"]
        nz = max(abs(Xq), abs(Yq))
        check["bend_rad"] = [psi.real, psi.imag]
        check["vector_quasi_static_m"] = {"x": [Xq.real, Xq.imag], "y": [Yq.real, Yq.imag]}
        check["vector_rel_diff"] = float(max(abs(X - Xq), abs(Y - Yq)) / nz)
        if f"{rub}.Q_dot" in results and f"{rub}.theta_q" in results:
            th = scn.components.get(thermal)
            tb = scenario_component(scn, thermal) if th is not None else None
            pt = _parameters(scn, thermal, tb) if tb is not None else {}
            arc = pt.get("heat_arc", 0.0)
            part = pt.get("heat_partition", 1.0)
            sinc = math.sin(arc) / arc if arc > 1e-8 else 1.0
            w_t = (part * sinc * results[f"{rub}.Q_dot"]
                   * np.exp(1j * (results[f"{rub}.theta_q"] - phi)))
            W, _ = revolution_mean(t, w_t, phi, revolutions=revolutions)
            rh = scenario_component(scn, rub)
            p_h = _parameters(scn, rub, rh)
            mr = getattr(harmonic, _SLOW_TWIN[spec_h.builtin])()
            pm = {k: v for k, v in p_h.items() if k in {q.name for q in mr.parameters}}
            pm["half_arc"] = max(arc, 1e-9)
            x0 = float(yh[f"x0_{station}"])
            y0 = float(yh[f"y0_{station}"])
            ym = mr.outputs_dict(mr.evaluate_outputs(
                0.0, [], u=[X.real, X.imag, Y.real, Y.imag, x0, y0, p_r.get("speed", 0.0)],
                p=mr.parameter_vector(pm)))
            Wm = part * (ym["W_u"] + 1j * ym["W_v"])
            check["heat_moment_W"] = [W.real, W.imag]
            check["heat_moment_mean_rub_W"] = [Wm.real, Wm.imag]
            check["heat_rel_diff"] = float(abs(W - Wm) / max(abs(Wm), 1e-300))
        out["averaging_check"] = check
    # spiral of the demodulated vector on a long run
    T_rev = 2 * math.pi / max(float(np.polyfit(t[-len(t) // 2:], phi[-len(t) // 2:], 1)[0]),
                              1e-12)
    block = revolutions * T_rev
    n_blocks = int((t[-1] - t[0]) // block)
    if n_blocks >= 20:
        ends = t[0] + block * np.arange(1, n_blocks + 1)
        ends = ends[ends <= t[-1]]
        Xs = np.array([synchronous_vector(t, x, phi, revolutions=revolutions, end=e)[0]
                       for e in ends])
        Ys = np.array([synchronous_vector(t, y, phi, revolutions=revolutions, end=e)[0]
                       for e in ends])
        z = _probe(Xs, Ys, probe)
        tc = ends - 0.5 * block
        win = tuple(fit_window) if fit_window is not None else _default_window(tc)
        fit = fit_spiral(tc, z, window=win)
        out["spiral"] = fit.as_dict() | {"probe": f"{rotor}.{probe}_{station}"}
        out["_spiral"] = (tc, z, fit)
    return out
