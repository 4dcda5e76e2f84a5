"""Optimized actuation as scenario events, verified by co-simulating the FMUs.

An optimized actuation (:class:`~.actuation.Actuation`) or schedule becomes
``[[events]]`` of a scenario derived from the Fig. 9 scenario (or any scenario
with the same ``rotor``/``amb``/``tdb`` components): every event that set an
actuation variable is replaced by the optimized ones. The co-simulation of that
scenario, not the optimizer, says whether contact-free levitation returned:
``recovered`` is "no contact in the last ``final_window`` seconds", as in the
Fig. 9 summary (:mod:`rotorcosim.studies.fig9`).

:func:`problem_from_scenario` reads the optimization problem from the same
scenario (rotor, AMB and TDB parameters and build options), so the model that is
optimized and the FMUs that verify it share their data.

Example
-------
>>> from rotorcosim.optimization.actuation import Actuation
>>> from rotorcosim.optimization.verify import actuation_scenario
>>> text = actuation_scenario(Actuation(1e-4, 3.67))
>>> "tdb.whirl_phase" in text and "counter_force_amplitude" in text
True
"""

from __future__ import annotations

import math
import os
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from ..models.component import ComponentError

from .actuation import Actuation, ActuationProblem, assess_actuation
from .roles import (ScenarioRoles, fig9_actuation_problem, load, problem_from_scenario,
                    scenario_roles)

__all__ = ["ACTUATION_VARIABLES", "problem_from_scenario", "actuation_events",
           "scenario_with_events", "actuation_scenario", "write_scenario", "recovery_metrics",
           "Verification", "verify_events", "verify_actuation", "fig9_actuation_problem", "SweepComparison",
           "compare_sweep", "read_comparison_csv"]

#: scenario variables (relative to the component names) an actuation sets
ACTUATION_VARIABLES = ("whirl_amplitude", "whirl_phase", "whirl_start_time", "whirl_ramp_time",
                       "whirl_backward_amplitude", "whirl_frequency_offset",
                       "controller.counter_force_amplitude", "controller.counter_force_phase",
                       "counter_force_amplitude", "counter_force_phase")

ScenarioLike = Any  # str | os.PathLike | Scenario


def _scenario(scenario: ScenarioLike):
    return load(scenario.scenario if isinstance(scenario, ScenarioRoles) else scenario)


# -----------------------------------------------------------------------------
# export
# -----------------------------------------------------------------------------
def actuation_events(actuation: Actuation, *, time: float = 0.15, tdb: str = "tdb",
                     amb: str = "amb", counter: str | None = None) -> list[dict[str, Any]]:
    """``[[events]]`` tables setting ``actuation`` at ``time``.

    Example
    -------
    >>> actuation_events(Actuation(5e-5, 1.0))[0]["set"]["tdb.whirl_amplitude"]
    5e-05
    """
    return [{"time": float(time), "set": actuation.parameters(tdb=tdb, amb=amb, counter=counter)}]


def _is_actuation(name: str, tdb: str, amb: str) -> bool:
    comp, _, var = name.partition(".")
    return comp in (tdb, amb) and var in ACTUATION_VARIABLES


def _names(scenario, tdb: str | None, amb: str | None, counter: str | None):
    """``(tdb, amb, counter)`` names: given ones, else the scenario's roles."""
    if tdb is not None and amb is not None:
        return tdb, amb, counter
    try:
        r = scenario if isinstance(scenario, ScenarioRoles) else scenario_roles(scenario)
    except ComponentError:
        return tdb or "tdb", amb or "amb", counter
    own = r.amb if r.amb else r.controller
    pre = counter if counter is not None else (r.counter_prefix or "")
    return tdb or r.tdb, amb or own, pre


def scenario_with_events(scenario: ScenarioLike, events: Sequence[Mapping[str, Any]], *,
                         name: str | None = None, description: str | None = None,
                         tdb: str | None = None, amb: str | None = None) -> str:
    """TOML text of ``scenario`` with its actuation events replaced by ``events``.

    Values of other variables in the original events are kept (their events
    stay, without the actuation keys); the result is parsed again, so an
    invalid schedule raises :class:`~rotorcosim.cosim.scenario.ScenarioError`.

    Example
    -------
    >>> text = scenario_with_events("fig9", [{"time": 0.2, "set": {"tdb.whirl_amplitude": 0.0}}])
    >>> "time = 0.2" in text
    True
    """
    import tomli_w

    from ..cosim.scenario import parse_scenario

    scn = _scenario(scenario)
    tdb, amb, _ = _names(scenario, tdb, amb, None)
    data = tomllib.loads(scn.text)
    kept = []
    for ev in data.get("events", []):
        rest = {k: v for k, v in ev.get("set", {}).items() if not _is_actuation(k, tdb, amb)}
        if rest:
            kept.append({**ev, "set": rest})
    new = []
    for ev in events:
        if "time" not in ev or "set" not in ev:
            raise ComponentError(f"scenario_with_events: expected events with 'time' and 'set', "
                                 f"found {ev!r}")
        new.append({"time": float(ev["time"]),
                    "set": {k: float(v) for k, v in dict(ev["set"]).items()}})
    data["events"] = sorted(kept + new, key=lambda e: e["time"])
    data["name"] = name or f"{scn.name}_optimized"
    if description is not None:
        data["description"] = description
    text = tomli_w.dumps(data)
    parse_scenario(text, origin=f"{data['name']}.toml", base_dir=scn.base_dir)
    return text


def actuation_scenario(actuation: Actuation, scenario: ScenarioLike = "fig9", *,
                       time: float | None = None, name: str | None = None,
                       tdb: str | None = None, amb: str | None = None,
                       counter: str | None = None) -> str:
    """TOML text of ``scenario`` with ``actuation`` set at ``time``.

    ``time`` defaults to the first event of the scenario that sets an actuation
    variable (0.15 s in Fig. 9), else 0.

    Example
    -------
    >>> "counter_force_phase" in actuation_scenario(Actuation(counter_force=150.0))
    True
    """
    scn = _scenario(scenario)
    tdb, amb, counter = _names(scenario, tdb, amb, counter)
    if time is None:
        t_act = [ev.time for ev in scn.events if any(_is_actuation(k, tdb, amb)
                                                     for k in ev.values)]
        time = min(t_act) if t_act else 0.0
    desc = (f"{scn.description} -- optimized synchronous actuation from {time} s: whirl "
            f"{actuation.whirl_amplitude:.4g} m at {actuation.whirl_phase:.4f} rad, "
            f"counter-force {actuation.counter_force:.4g} N at {actuation.counter_phase:.4f} rad")
    return scenario_with_events(scn, actuation_events(actuation, time=time, tdb=tdb, amb=amb,
                                                      counter=counter),
                                name=name, description=desc, tdb=tdb, amb=amb)


def write_scenario(path: str | os.PathLike, text: str) -> Path:
    """Write scenario ``text`` atomically (parsed first: an invalid text writes nothing)."""
    from ..cosim.results import atomic_write
    from ..cosim.scenario import parse_scenario

    path = Path(path)
    parse_scenario(text, origin=str(path), base_dir=path.parent)
    with atomic_write(path) as fh:
        fh.write(text)
    return path


# -----------------------------------------------------------------------------
# verification
# -----------------------------------------------------------------------------
def recovery_metrics(results, *, actuation_time: float, force: str = "tdb.f_normal",
                     final_window: float = 0.05, horizon: float | None = None) -> dict[str, Any]:
    """Recovery figures of a run from the normal contact force.

    ``recovered``: no contact in the last ``final_window`` s;
    ``last_contact_s``; ``contact_impulse_Ns``: ``int f_n dt`` from ``actuation_time``
    to the end; ``contact_impulse_horizon_Ns``: the same over ``horizon`` s
    (``None`` without a horizon); ``contact_fraction_final``; ``peak_force_after_N``.
    """
    from ..cosim.contact_metrics import contact_fraction, last_contact_time, window

    t = np.asarray(results.time, dtype=float)
    f = np.asarray(results[force], dtype=float)
    c = f > 0.0
    fin = (float(t[-1]) - final_window, float(t[-1]))
    after = t >= actuation_time - 1e-12
    fa = f[after]

    def impulse(mask):
        ff, tt = f[mask], t[mask]
        return float(np.sum(0.5 * (ff[1:] + ff[:-1]) * np.diff(tt))) if tt.size > 1 else 0.0

    in_h = None if horizon is None else \
        impulse(after & (t <= actuation_time + horizon + 1e-12))
    return {"recovered": bool(not np.any(c[window(t, fin)])),
            "last_contact_s": last_contact_time(t, c),
            "contact_impulse_Ns": impulse(after),
            "contact_impulse_horizon_Ns": in_h,
            "contact_fraction_final": contact_fraction(t, c, fin),
            "peak_force_after_N": float(np.max(fa)) if fa.size else 0.0}


@dataclass(frozen=True)
class Verification:
    """Outcome of co-simulating an exported actuation.

    Attributes
    ----------
    recovered:
        No rotor/TDB contact in the last ``final_window`` s of the run.
    last_contact_s:
        Time of the last sample in contact (``None``: no contact at all).
    contact_impulse_Ns:
        ``int f_n dt`` from the actuation start to the end of the run.
    contact_fraction_final, peak_force_after_N:
        Contact fraction of the final window; largest force after the actuation.
    contact_impulse_horizon_Ns:
        ``int f_n dt`` over the horizon after the actuation start (``None``: no horizon).
    wall_time_s:
        Co-simulation wall time.
    scenario_text:
        The scenario that was run.
    status:
        ``"complete"`` or the run's error.
    """

    recovered: bool
    last_contact_s: float | None
    contact_impulse_Ns: float
    contact_fraction_final: float
    peak_force_after_N: float
    wall_time_s: float
    scenario_text: str = field(repr=False, default="")
    status: str = "complete"
    contact_impulse_horizon_Ns: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"recovered": self.recovered, "last_contact_s": self.last_contact_s,
                "contact_impulse_Ns": self.contact_impulse_Ns,
                "contact_fraction_final": self.contact_fraction_final,
                "peak_force_after_N": self.peak_force_after_N,
                "contact_impulse_horizon_Ns": self.contact_impulse_horizon_Ns,
                "wall_time_s": self.wall_time_s, "status": self.status}


def verify_events(text: str, *, actuation_time: float, origin: str = "optimized.toml",
                  base_dir: str | os.PathLike | None = None, final_window: float = 0.05,
                  horizon: float | None = None, run=None) -> Verification:
    """Co-simulate scenario ``text`` and measure the recovery (see :func:`recovery_metrics`).

    ``run``: ``run(scenario) -> Results`` in place of running it here
    (:class:`~rotorcosim.optimization.distributed.ClusterRunner` runs it on a
    Dask worker).
    """
    from ..cosim.scenario import parse_scenario

    scn = parse_scenario(text, origin=origin, base_dir=base_dir)
    t0 = time.perf_counter()
    res = run(scn) if run is not None else run_scenario(scn)
    wall = time.perf_counter() - t0
    m = recovery_metrics(res, actuation_time=actuation_time, final_window=final_window,
                         horizon=horizon)
    status = "complete" if not getattr(res, "error", None) else str(res.error)
    if status != "complete":
        m["recovered"] = False
    return Verification(m["recovered"], m["last_contact_s"], m["contact_impulse_Ns"],
                        m["contact_fraction_final"], m["peak_force_after_N"], wall, text, status,
                        m["contact_impulse_horizon_Ns"])


def run_scenario(scn):
    """Co-simulate a parsed scenario here, quietly (the default of :func:`verify_events`)."""
    from ..cosim.run import execute_scenario

    return execute_scenario(scn, quiet=True)


def verify_actuation(actuation: Actuation, scenario: ScenarioLike = "fig9", *,
                     time: float | None = None, final_window: float = 0.05,
                     run=None) -> Verification:
    """Export ``actuation`` into ``scenario`` (:func:`actuation_scenario`) and co-simulate it.

    ``run``: as for :func:`verify_events`.

    Example
    -------
    >>> v = verify_actuation(Actuation(1e-4, 3.6651914291880923))      # doctest: +SKIP
    >>> v.recovered                                                     # doctest: +SKIP
    True
    """
    scn = _scenario(scenario)
    text = actuation_scenario(actuation, scenario, time=time)
    from ..cosim.scenario import parse_scenario

    parsed = parse_scenario(text, origin="optimized.toml", base_dir=scn.base_dir)
    t_act = min(ev.time for ev in parsed.events
                if any(k.endswith(("whirl_amplitude", "counter_force_amplitude"))
                       for k in ev.values))
    return verify_events(text, actuation_time=t_act, base_dir=scn.base_dir,
                         final_window=final_window, run=run)


# -----------------------------------------------------------------------------
# prediction vs co-simulation over a grid
# -----------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepComparison:
    """Predicted against co-simulated recovery on an amplitude x phase grid.

    Attributes
    ----------
    kind:
        ``"tdb"`` (whirl amplitude in m, phase ``tdb.whirl_phase``) or ``"amb"``
        (counter-force in N, phase ``amb.controller.counter_force_phase``).
    amplitudes, phases:
        The grid (phases in rad).
    predicted, cosimulated:
        Boolean arrays ``(len(amplitudes), len(phases))``: recovery.
    last_contact_s:
        Co-simulated last contact time per point (NaN: none).
    prediction_wall_s, cosimulation_wall_s:
        Wall times of the two.
    """

    kind: Literal["tdb", "amb"]
    amplitudes: np.ndarray
    phases: np.ndarray
    predicted: np.ndarray
    cosimulated: np.ndarray
    last_contact_s: np.ndarray
    prediction_wall_s: float
    cosimulation_wall_s: float

    @property
    def agreement(self) -> float:
        """Fraction of grid points where prediction and co-simulation agree."""
        return float(np.mean(self.predicted == self.cosimulated))

    def rows(self) -> list[dict[str, Any]]:
        out = []
        for i, a in enumerate(self.amplitudes):
            for j, ph in enumerate(self.phases):
                out.append({"kind": self.kind, "amplitude": float(a), "phase_rad": float(ph),
                            "predicted": bool(self.predicted[i, j]),
                            "cosimulated": bool(self.cosimulated[i, j]),
                            "last_contact_s": float(self.last_contact_s[i, j])})
        return out

    def write_csv(self, path: str | os.PathLike) -> Path:
        """One row per grid point (atomic write)."""
        import csv

        from ..cosim.results import atomic_write

        path = Path(path)
        rows = self.rows()
        with atomic_write(path) as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            for r in rows:
                w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in r.items()})
        return path


def read_comparison_csv(path: str | os.PathLike) -> SweepComparison:
    """Read :meth:`SweepComparison.write_csv` back (wall times are not stored: NaN)."""
    import csv

    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ComponentError(f"{path}: no rows")
    kinds = {r["kind"] for r in rows}
    if len(kinds) != 1:
        raise ComponentError(f"{path}: expected one kind of sweep, found {sorted(kinds)}")
    amps = sorted({float(r["amplitude"]) for r in rows})
    phs = sorted({float(r["phase_rad"]) for r in rows})
    shape = (len(amps), len(phs))
    pred, cos = np.zeros(shape, bool), np.zeros(shape, bool)
    last = np.full(shape, np.nan)
    for r in rows:
        i, j = amps.index(float(r["amplitude"])), phs.index(float(r["phase_rad"]))
        pred[i, j] = r["predicted"] == "True"
        cos[i, j] = r["cosimulated"] == "True"
        last[i, j] = float(r["last_contact_s"])
    return SweepComparison(kinds.pop(), np.array(amps), np.array(phs), pred, cos, last,
                           math.nan, math.nan)


def _grid_actuation(kind: str, a: float, ph: float) -> Actuation:
    return Actuation(a, ph) if kind == "tdb" else Actuation(counter_force=a, counter_phase=ph)


def compare_sweep(amplitudes: Sequence[float], phases: Sequence[float], *,
                  kind: Literal["tdb", "amb"] = "tdb", problem: ActuationProblem | None = None,
                  scenario: ScenarioLike = "fig9", engine: Literal["loop", "sweep"] = "loop",
                  out_dir: str | os.PathLike | None = None, workers: int = 0,
                  angles: int = 180) -> SweepComparison:
    """Predict recovery on the grid and co-simulate every point.

    Parameters
    ----------
    amplitudes, phases:
        Grid values (m or N; rad).
    kind:
        Which actuator is swept (the other is off).
    problem:
        Default: :func:`problem_from_scenario` of ``scenario``.
    scenario:
        The scenario the points are derived from (its actuation events replaced).
    engine:
        ``"loop"`` runs the points one after another here; ``"sweep"`` uses
        :func:`rotorcosim.cosim.sweep.sweep` (journal and CSV in ``out_dir``,
        ``workers`` Dask processes, 0 = serial), which reads ``active.recovered``
        and ``active.last_contact_s`` from the scenario's Fig. 9 summary hook.
    angles:
        Contact angles of each prediction.

    Example
    -------
    >>> c = compare_sweep([1e-4], [3.67], kind="tdb")                    # doctest: +SKIP
    >>> c.agreement                                                     # doctest: +SKIP
    1.0
    """
    if kind not in ("tdb", "amb"):
        raise ComponentError(f"compare_sweep: kind: expected 'tdb' or 'amb', found {kind!r}")
    if engine not in ("loop", "sweep"):
        raise ComponentError(f"compare_sweep: engine: expected 'loop' or 'sweep', found "
                             f"{engine!r}")
    amps = np.asarray(amplitudes, dtype=float).reshape(-1)
    phs = np.asarray(phases, dtype=float).reshape(-1)
    if amps.size == 0 or phs.size == 0:
        raise ComponentError("compare_sweep: expected at least one amplitude and one phase")
    scn = _scenario(scenario)
    ap = problem if problem is not None else problem_from_scenario(scn)
    t0 = time.perf_counter()
    pred = np.array([[assess_actuation(ap, _grid_actuation(kind, a, ph), angles=angles).recovers
                      for ph in phs] for a in amps])
    t_pred = time.perf_counter() - t0
    t0 = time.perf_counter()
    cos = np.zeros(pred.shape, bool)
    last = np.full(pred.shape, np.nan)
    base = actuation_scenario(_grid_actuation(kind, float(amps[0]), float(phs[0])), scn)
    if engine == "loop":
        for i, a in enumerate(amps):
            for j, ph in enumerate(phs):
                v = verify_actuation(_grid_actuation(kind, float(a), float(ph)), scn)
                cos[i, j] = v.recovered
                last[i, j] = np.nan if v.last_contact_s is None else v.last_contact_s
    else:
        from ..cosim.scenario import parse_scenario
        from ..cosim.sweep import sweep

        if out_dir is None:
            raise ComponentError("compare_sweep: engine='sweep' needs out_dir")
        base_scn = parse_scenario(base, origin="optimized.toml", base_dir=scn.base_dir)
        if base_scn.summary is None or not base_scn.summary.function.endswith("fig9:summarize"):
            raise ComponentError(f"compare_sweep: engine='sweep' needs the Fig. 9 summary hook "
                                 f"(rotorcosim.studies.fig9:summarize) in {scn.origin}; found "
                                 f"{base_scn.summary}; use engine='loop'")
        k = next(i for i, ev in enumerate(base_scn.events)
                 if "tdb.whirl_amplitude" in ev.values)
        names = (("tdb.whirl_amplitude", "tdb.whirl_phase") if kind == "tdb" else
                 ("amb.controller.counter_force_amplitude", "amb.controller.counter_force_phase"))
        params = {f"events[{k}].{names[0]}": [float(a) for a in amps],
                  f"events[{k}].{names[1]}": [float(p) for p in phs]}
        res = sweep(base_scn, params, out_dir=out_dir, workers=workers, plot=False,
                    progress=False)
        if res.failed or not res.complete:
            raise ComponentError(f"compare_sweep: {len(res.failed)} co-simulation(s) failed: "
                                 f"{[r.get('error') for r in res.failed][:3]}")
        rec = res.grid_values("active.recovered")
        lc = res.grid_values("active.last_contact_s")
        cos = rec > 0.5
        last = lc
    return SweepComparison(kind, amps, phs, pred, cos, last, t_pred, time.perf_counter() - t0)
