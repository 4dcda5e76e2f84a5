"""Margins of a robust actuation measured by co-simulation, on the sweep engine.

For every variant of the uncertainty set (:mod:`.uncertainty`) the answer is
exported into the variant scenario and that scenario is swept
(:func:`rotorcosim.cosim.sweep.sweep`, so on local Dask workers or any
scheduler) over an amplitude x phase grid around the answer: amplitudes
``f a*`` for the factors ``f``, phases ``phi* + d`` for the offsets ``d``. A
point *recovers* when its run has no rotor/TDB contact in the last
``final_window`` s (:func:`recovery_summary`, the ``[summary]`` hook the
points run with; :func:`~.verify.recovery_metrics`).

Per variant:

``recovered``, ``last_contact_s``
    the point ``(1, 0)``: the answer itself;
``amplitude_margin``
    ``1 / f_min``, ``f_min`` the smallest grid factor such that every grid
    factor from ``f_min`` to 1 recovers at the answer's phase. With the true
    least recovering amplitude between ``f_min`` and the next factor below, this
    is a lower bound of ``a* / a_min`` to the grid's resolution; it is flagged
    ``amplitude_margin_at_grid_edge`` when ``f_min`` is the smallest factor of
    the grid (the true margin may be larger);
``phase_window_deg``
    ``[phi* + d_lo, phi* + d_hi]`` (degrees), the contiguous run of recovering
    grid phases at the answer's amplitude that contains ``phi*``
    (``phase_window_at_grid_edge`` when it reaches an end of the grid);

and a heat map ``robust/<variant>.png`` of the grid. A variant whose answer
does not recover has no margins (``None``).
"""

from __future__ import annotations

import math
import os
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..models.component import ComponentError

from .actuation import Actuation

__all__ = ["recovery_summary", "VariantMargins", "grid_margins", "variant_sweep_scenario",
           "robustness_sweep", "heat_map"]

HOOK = "rotorcosim.optimization.robust_verify:recovery_summary"


def recovery_summary(results, *, force: str = "tdb.f_normal",
                     final_window: float = 0.05) -> dict[str, Any]:
    """``[summary]`` hook: recovery figures of a run after its first actuation event.

    The actuation time is that of the first event that sets a whirl or
    counter-force amplitude (0 without one); see :func:`~.verify.recovery_metrics`.
    """
    from ..cosim.scenario import parse_scenario

    from .verify import recovery_metrics

    scn = parse_scenario(results.metadata["scenario_text"], origin="point")
    t_act = min((ev.time for ev in scn.events
                 if any(k.endswith(("whirl_amplitude", "counter_force_amplitude"))
                        for k in ev.values)), default=0.0)
    m = recovery_metrics(results, actuation_time=t_act, force=force, final_window=final_window)
    return {"actuation_start_s": t_act, **m}


@dataclass(frozen=True)
class VariantMargins:
    """Co-simulated margins of one variant (see the module docstring)."""

    name: str
    recovered: bool
    last_contact_s: float | None
    amplitude_margin: float | None
    amplitude_margin_at_grid_edge: bool
    phase_window_deg: tuple[float, float] | None
    phase_window_at_grid_edge: bool
    failed_points: int
    heat_map: str | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "recovered": self.recovered,
                "last_contact_s": self.last_contact_s,
                "amplitude_margin": self.amplitude_margin,
                "amplitude_margin_at_grid_edge": self.amplitude_margin_at_grid_edge,
                "phase_window_deg": (None if self.phase_window_deg is None
                                     else list(self.phase_window_deg)),
                "phase_window_at_grid_edge": self.phase_window_at_grid_edge,
                "failed_points": self.failed_points, "heat_map": self.heat_map}


def grid_margins(name: str, factors: Sequence[float], offsets_deg: Sequence[float],
                 recovered: np.ndarray, last_contact: np.ndarray, phase_deg: float,
                 failed: int = 0) -> VariantMargins:
    """:class:`VariantMargins` of a recovery grid ``[factor, offset]`` (NaN: failed point).

    Example
    -------
    >>> rec = np.array([[0, 1, 1, 0], [1, 1, 1, 1]], float)   # factors 0.8, 1; offsets -10..20
    >>> m = grid_margins("v", [0.8, 1.0], [-10, 0, 10, 20], rec, np.zeros((2, 4)), 200.0)
    >>> m.amplitude_margin, m.phase_window_deg, m.phase_window_at_grid_edge
    (1.25, (190.0, 220.0), True)
    """
    f = np.asarray(factors, float)
    d = np.asarray(offsets_deg, float)
    ok = np.nan_to_num(np.asarray(recovered, float), nan=0.0) > 0.5
    i1 = np.flatnonzero(np.isclose(f, 1.0))
    j0 = np.flatnonzero(np.isclose(d, 0.0))
    if not (i1.size and j0.size) or np.any(np.diff(f) <= 0) or np.any(np.diff(d) <= 0):
        raise ComponentError(f"grid_margins: expected increasing factors containing 1 and "
                             f"increasing offsets containing 0, found {list(f)} and {list(d)}")
    i1, j0 = int(i1[0]), int(j0[0])
    lc = last_contact[i1, j0]
    last = None if not np.isfinite(lc) else float(lc)
    if not ok[i1, j0]:
        return VariantMargins(name, False, last, None, False, None, False, failed)
    i = i1
    while i > 0 and ok[i - 1, j0]:
        i -= 1
    lo = hi = j0
    while lo > 0 and ok[i1, lo - 1]:
        lo -= 1
    while hi < d.size - 1 and ok[i1, hi + 1]:
        hi += 1
    return VariantMargins(name, True, last, float(1.0 / f[i]), i == 0,
                          (float(phase_deg + d[lo]), float(phase_deg + d[hi])),
                          lo == 0 or hi == d.size - 1, failed)


def variant_sweep_scenario(actuation: Actuation, variant, *, final_window: float = 0.05):
    """``(scenario, event index, kind)``: the variant with the answer, its points' hook."""
    import tomli_w

    from ..cosim.scenario import parse_scenario

    from .roles import scenario_roles
    from .verify import actuation_scenario

    scn = variant.scenario
    roles = scenario_roles(scn)
    data = tomllib.loads(actuation_scenario(actuation, roles))
    force = f"{roles.tdb}.f_normal"
    out = data.setdefault("outputs", {})
    if force not in out.setdefault("variables", []):
        out["variables"].append(force)
    data["summary"] = {"function": HOOK, "options": {"force": force,
                                                     "final_window": final_window}}
    data.pop("plots", None)
    text = tomli_w.dumps(data)
    base = parse_scenario(text, origin=f"{variant.slug}.toml", base_dir=scn.base_dir,
                          name=variant.slug)
    kind = "tdb" if actuation.whirl_amplitude > 0 else "amb"
    key = (f"{roles.tdb}.whirl_amplitude" if kind == "tdb"
           else f"{roles.counter_prefix}.counter_force_amplitude")
    k = next(i for i, ev in enumerate(base.events) if key in ev.values)
    return base, k, kind, roles


def _grid_params(actuation: Actuation, k: int, kind: str, roles, factors, offsets_deg):
    if kind == "tdb":
        a, ph = actuation.whirl_amplitude, actuation.whirl_phase
        names = (f"{roles.tdb}.whirl_amplitude", f"{roles.tdb}.whirl_phase")
    else:
        a, ph = actuation.counter_force, actuation.counter_phase
        names = (f"{roles.counter_prefix}.counter_force_amplitude",
                 f"{roles.counter_prefix}.counter_force_phase")
    return {f"events[{k}].{names[0]}": [float(a * f) for f in factors],
            f"events[{k}].{names[1]}": [float(ph + math.radians(d)) for d in offsets_deg]}


def heat_map(path: str | os.PathLike, margins: VariantMargins, factors, offsets_deg,
             recovered: np.ndarray, phase_deg: float) -> Path:
    """Recovering (green) and trapped (red) points; failed points grey; the answer circled."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.0), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    val = np.where(np.isnan(recovered), 0.5, np.asarray(recovered, float))
    ax.imshow(val, origin="lower", aspect="auto", vmin=0, vmax=1,
              cmap=ListedColormap(["#d7301f", "#bdbdbd", "#1a9850"]), interpolation="nearest")
    ph = [phase_deg + d for d in offsets_deg]
    every = max(1, math.ceil(len(ph) / 10))
    ax.set_xticks(range(0, len(ph), every))
    ax.set_xticklabels([f"{ph[j]:.0f}" for j in range(0, len(ph), every)])
    ax.set_yticks(range(len(factors)))
    ax.set_yticklabels([f"{f:.3g}" for f in factors])
    i1 = int(np.flatnonzero(np.isclose(factors, 1.0))[0])
    j0 = int(np.flatnonzero(np.isclose(offsets_deg, 0.0))[0])
    ax.plot([j0], [i1], "o", mfc="none", mec="k", ms=12)
    ax.set_xlabel("whirl / counter-force phase (deg)")
    ax.set_ylabel("amplitude / answer")
    m = margins
    sub = ("does not recover" if not m.recovered else
           f"amplitude margin {m.amplitude_margin:.3g}, phase window "
           f"{m.phase_window_deg[0]:.0f}..{m.phase_window_deg[1]:.0f} deg")
    ax.set_title(f"{m.name}\n{sub}", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _variant_margins(actuation, variant, factors, offsets_deg, out_dir, client, workers,
                     final_window) -> VariantMargins:
    from ..cosim.sweep import sweep

    base, k, kind, roles = variant_sweep_scenario(actuation, variant,
                                                  final_window=final_window)
    params = _grid_params(actuation, k, kind, roles, factors, offsets_deg)
    kw = {"client": client} if client is not None else {"workers": workers}
    res = sweep(base, params, out_dir=Path(out_dir) / "sweeps" / variant.slug, plot=False,
                progress=False, **kw)
    rec = res.grid_values("recovered")
    last = res.grid_values("last_contact_s")
    phase = math.degrees(actuation.whirl_phase if kind == "tdb" else actuation.counter_phase)
    m = grid_margins(variant.name, factors, offsets_deg, rec, last, phase,
                     failed=len(res.failed))
    png = heat_map(Path(out_dir) / "robust" / f"{variant.slug}.png", m, factors, offsets_deg,
                   rec, phase)
    return VariantMargins(**{**m.__dict__, "heat_map": str(png.relative_to(out_dir))})


def robustness_sweep(actuation: Actuation, variants, *, factors: Sequence[float],
                     offsets_deg: Sequence[float], out_dir: str | os.PathLike, client=None,
                     workers: int | None = None, final_window: float = 0.05,
                     progress=None) -> list[VariantMargins]:
    """Co-simulate ``actuation`` in every variant over the grid; margins per variant.

    Parameters
    ----------
    actuation:
        The answer.
    variants:
        :class:`~.uncertainty.Variant` s.
    factors, offsets_deg:
        Amplitude factors (increasing, containing 1) and phase offsets in
        degrees (increasing, containing 0).
    out_dir:
        Gets ``sweeps/<variant>/`` (each variant's sweep: table, journal) and
        ``robust/<variant>.png``.
    client, workers:
        Where the points run (:func:`~rotorcosim.cosim.sweep.sweep`): a
        ``distributed.Client`` or scheduler address, else a local cluster of
        ``workers`` processes (0: here, one after another).
    """
    f = sorted({float(x) for x in factors} | {1.0})
    d = sorted({float(x) for x in offsets_deg} | {0.0})
    out = []
    for i, v in enumerate(variants):
        if progress is not None:
            progress(f"robustness sweep {i + 1}/{len(variants)}: {v.name} "
                     f"({len(f)} x {len(d)} co-simulations)")
        out.append(_variant_margins(actuation, v, f, d, out_dir, client, workers,
                                    final_window))
    return out


# -----------------------------------------------------------------------------
# the robust answer of ``rotorcosim optimize trapped-mode --robust``
# -----------------------------------------------------------------------------
@dataclass(frozen=True)
class RobustSettings:
    """What ``--robust`` asks for (docs/optimization.md, "Robust actuation").

    Attributes
    ----------
    margin, phase_window_deg:
        Imposed on every model (:func:`~.robust.probes`) and compared with the
        co-simulated margins (``margins_met``).
    factors, offsets_deg:
        The verification grid: amplitude factors and phase offsets (deg).
    sweep_workers:
        Local worker processes of the verification sweep when no client is
        given (``None``: one per core; 0: here, one point after another).
    """

    margin: float = 1.2
    phase_window_deg: float = 30.0
    factors: tuple[float, ...] = tuple(float(f"{v:.15g}") for v in np.linspace(0.6, 1.0, 9))
    offsets_deg: tuple[float, ...] = tuple(float(v) for v in np.linspace(-50.0, 50.0, 11))
    sweep_workers: int | None = None
    final_window: float = 0.05


def _sweep(actuation, variants, settings, out_dir, client, say):
    from contextlib import ExitStack

    from ..cosim.sweep.ship import open_client

    with ExitStack() as stack:
        if client is None and settings.sweep_workers != 0:
            client, _local = stack.enter_context(open_client(None, settings.sweep_workers))
        return robustness_sweep(actuation, variants, factors=settings.factors,
                                offsets_deg=settings.offsets_deg, out_dir=out_dir,
                                client=client, workers=settings.sweep_workers,
                                final_window=settings.final_window, progress=say)


def robust_section(roles, actuators: str, settings: RobustSettings, *, amb_model: str,
                   limits=None, out_dir=None, verify: bool = True, client=None,
                   starts_map=None, say=None) -> tuple[dict[str, Any], Actuation]:
    """``(report["robustness"], robust actuation)``: optimize over the set, then measure.

    Raises
    ------
    RobustInfeasible
        No actuation within the actuator limits covers the set (names the variant).
    """
    from .robust import optimize_robust
    from .roles import problem_from_scenario
    from .uncertainty import uncertainty_set

    say = say or (lambda _line: None)
    uset = uncertainty_set(roles.scenario)
    models = [(v.model_key, problem_from_scenario(v.scenario, amb_model=amb_model,
                                                  limits=limits)) for v in uset.models]
    say(f"robust actuation ({actuators}): {len(models)} model(s), margin {settings.margin:g}, "
        f"phase window {settings.phase_window_deg:g} deg: IPOPT multi-start")
    r = optimize_robust(models, actuators=actuators, margin=settings.margin,
                        phase_window_deg=settings.phase_window_deg, starts_map=starts_map)
    a = r.actuation
    say(f"robust optimum: whirl {a.whirl_amplitude:.4g} m at {math.degrees(a.whirl_phase):.2f} "
        f"deg, counter-force {a.counter_force:.4g} N ({len(r.starts)} solves, "
        f"{r.wall_time_s:.1f} s)")
    sec: dict[str, Any] = {
        "uncertainty": uset.as_dict(), "margin": settings.margin,
        "phase_window_deg": settings.phase_window_deg,
        "actuation": {"tdb_whirl_amplitude_m": a.whirl_amplitude,
                      "tdb_whirl_phase_rad": a.whirl_phase,
                      "amb_counter_force_N": a.counter_force,
                      "amb_counter_phase_rad": a.counter_phase, "effort": r.effort,
                      "predicted_recovery": r.predicted_recovery},
        "scenario_file": "robust.toml",
        "probes": [{"scale": s, "phase_offset_deg": math.degrees(d)} for s, d in r.probes],
        "predicted": [{"model": m.name, "recovers": list(m.predicted),
                       "min_tangential_deficit": list(m.min_tangential_deficit)}
                      for m in r.models],
        "optimizer": {"solver": "ipopt", "wall_time_s": r.wall_time_s, "blocks": r.blocks,
                      "constraints": r.constraints,
                      "starts": [{"return_status": s.return_status, "success": s.success,
                                  "iterations": s.iterations, "wall_time_s": s.wall_time_s,
                                  "effort": s.effort} for s in r.starts]},
        "grid": {"amplitude_factors": sorted(set(settings.factors) | {1.0}),
                 "phase_offsets_deg": sorted(set(settings.offsets_deg) | {0.0})},
    }
    if verify:
        t0 = time.perf_counter()
        ms = _sweep(a, uset.variants, settings, out_dir, client, say)
        sec["variants"] = [m.as_dict() for m in ms]
        sec["all_recovered"] = all(m.recovered for m in ms)
        sec["margins_met"] = all(
            m.recovered and m.amplitude_margin >= settings.margin - 1e-9
            and m.phase_window_deg[1] - m.phase_window_deg[0] >= settings.phase_window_deg
            - 1e-9 for m in ms)
        sec["sweep_wall_time_s"] = time.perf_counter() - t0
    return sec, a
