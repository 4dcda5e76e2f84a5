"""Monolithic reference: a scenario's components composed into one model and integrated.

The same ``models/`` equations that the FMUs are built from are connected
with :func:`rotorcosim.models.compose.compose` (scenario connections become
``connect`` statements) and integrated as one system, so any co-simulation
result can be compared with it:

- ``method="cvodes"`` (default): variable-order BDF with tight tolerances, the
  accuracy reference;
- ``method="fmu"``: the composed model built into a single FMU with the same
  one-step map (RK4) and internal step as the component FMUs, stepped by
  fmpy at the scenario's output interval -- the like-for-like speed reference.

Events set parameters or unconnected inputs at their time; the integration is
restarted there. Only ``builtin:`` components can take part (the equations of
a third-party FMU are not available).

Example
-------
>>> from rotorcosim.cosim.loading import load_scenario
>>> from rotorcosim.cosim.reference import run_reference
>>> res = run_reference(load_scenario("jeffcott"))   # doctest: +SKIP
"""

from __future__ import annotations

import time as _time
from typing import Literal

import numpy as np

from ..models.component import Component, ComponentError
from ..models.compose import compose
from ..models.registry import builtin_component, split_build_options
from ..models.simulate import simulate
from .results import Results
from .scenario import Scenario

__all__ = ["monolithic_component", "run_reference"]


def monolithic_component(scenario: Scenario) -> Component:
    """The scenario's system as one composed component (parameters applied)."""
    comps = {}
    for name, spec in scenario.components.items():
        if spec.builtin is None:
            raise scenario.error(f"components.{name}.fmu",
                                 f"the monolithic reference needs builtin components, found "
                                 f"{spec.fmu!r} (its equations are not available)")
        try:
            comps[name] = builtin_component(spec.builtin, **split_build_options(spec.build)[1])
        except ComponentError as exc:
            raise scenario.error(f"components.{name}.fmu", str(exc)) from None
    for c in scenario.connections:
        if (c.factor not in (None, 1.0)) or c.offset:
            raise scenario.error(f"connections[{c.index}]",
                                 "the monolithic reference does not support factor/offset "
                                 "conversions")
    try:
        sys = compose(scenario.name.replace("-", "_") or "system", comps,
                      [(c.source, c.target) for c in scenario.connections])
    except ComponentError as exc:
        raise scenario.error("connections", str(exc)) from None
    values = {f"{n}.{k}": v for n, spec in scenario.components.items()
              for k, v in spec.parameters.items()}
    try:
        return sys.with_defaults(values)
    except ComponentError as exc:
        raise scenario.error("components", str(exc)) from None


def _classify(sys: Component, name: str):
    for kind in ("outputs", "states", "discrete_states", "parameters", "inputs"):
        try:
            return kind, sys.index(kind, name)
        except ComponentError:
            continue
    return None, None


def run_reference(scenario: Scenario, *, quiet: bool | None = None,
                  method: Literal["cvodes", "fmu"] = "cvodes",
                  rtol: float = 1e-9, atol: float = 1e-13) -> Results:
    """Integrate the scenario's monolithic model; same recorded signals as the co-simulation."""
    del quiet  # no progress display for the reference
    t_wall = _time.perf_counter()
    sys = monolithic_component(scenario)
    ex = scenario.experiment
    dt_out = scenario.outputs.interval or ex.step
    n_out = int(round((ex.stop_time - ex.start_time) / dt_out))
    t_out = ex.start_time + dt_out * np.arange(n_out + 1)

    x0 = sys.start_vector()
    xd0 = sys.discrete_start_vector()
    params = {q.name: q.value for q in sys.parameters}
    inputs = {i.name: i.start for i in sys.inputs}
    for name, v in scenario.initial.items():
        kind, i = _classify(sys, name)
        if kind == "states":
            x0[i] = v
        elif kind == "discrete_states":
            xd0[i] = v
        elif kind == "parameters":
            params[name] = v
        elif kind == "inputs":
            inputs[name] = v
        else:
            raise scenario.error(f"initial.{name}", "not a state, parameter or unconnected "
                                 "input of the composed model")

    as_run = _parameter_values(scenario, params)
    variables = scenario.outputs.variables or tuple(o.name for o in sys.outputs)
    cols = []
    for name in variables:
        kind, i = _classify(sys, name)
        if kind is None:
            raise scenario.error("outputs.variables", f"{name}: not a variable of the composed "
                                 "model (connected inputs: record their source output)")
        cols.append((kind, i))

    events = sorted(scenario.events, key=lambda e: e.time)
    bounds = [ex.start_time] + [e.time for e in events] + [ex.stop_time]
    if method == "fmu":
        return _run_fmu(scenario, sys, t_out, x0, xd0, params, inputs, events, variables, cols,
                        t_wall, as_run)
    if method != "cvodes":
        raise ValueError(f"run_reference: method must be 'cvodes' or 'fmu', found {method!r}")
    rows = np.empty((t_out.size, len(cols)))
    x, xd = x0, xd0
    for seg, (ta, tb) in enumerate(zip(bounds[:-1], bounds[1:])):
        if seg > 0:
            for k, v in events[seg - 1].values.items():
                kind, _ = _classify(sys, k)
                (params if kind == "parameters" else inputs)[k] = v
        if tb <= ta:
            continue
        inside = (t_out > ta + 1e-12) & (t_out < tb - 1e-12)
        grid = np.concatenate([[ta], t_out[inside], [tb]])
        res = simulate(sys, grid, x0=x, xd0=xd, parameters=params, inputs=inputs,
                       rtol=rtol, atol=atol)
        x, xd = res.x[-1], res.xd[-1]
        p_vec = sys.parameter_vector(params)
        u_vec = sys.input_vector(inputs)
        # events act before the observers read (as in the co-simulation): an event
        # time is recorded by the segment it starts, the end point by the next one
        on_grid = np.abs(grid / dt_out - np.round(grid / dt_out)) < 1e-6
        take = on_grid.copy()
        take[-1] = on_grid[-1] and seg == len(bounds) - 2
        idx = np.round((grid[take] - ex.start_time) / dt_out).astype(int)
        for j, (kind, i) in enumerate(cols):
            if kind == "outputs":
                col = res.y[take, i]
            elif kind == "states":
                col = res.x[take, i]
            elif kind == "discrete_states":
                col = res.xd[take, i]
            elif kind == "parameters":
                col = np.full(idx.size, p_vec[i])
            else:
                col = np.full(idx.size, u_vec[i])
            rows[idx, j] = col
    return _results(scenario, sys, t_out, variables, rows, f"monolithic-{method}", t_wall,
                    {"rtol": rtol, "atol": atol, "fmus": as_run})


def _units(sys, variables):
    out = []
    for name in variables:
        kind, i = _classify(sys, name)
        out.append(getattr(sys, kind)[i].unit)
    return tuple(out)


def _results(scenario, sys, t, variables, rows, algorithm, t_wall, extra):
    meta = {"scenario": scenario.name, "scenario_origin": scenario.origin,
            "scenario_text": scenario.text, "algorithm": algorithm,
            "step_s": scenario.experiment.step, "steps": int(t.size - 1),
            "wall_time_s": _time.perf_counter() - t_wall, **extra}
    return Results(time=t, names=tuple(variables), values=rows, units=_units(sys, variables),
                   metadata=meta)


def _parameter_values(scenario, params: dict[str, float]) -> dict[str, dict]:
    """Every component's parameter values at the start of the run (as the co-simulation's
    metadata gives them: ``{component: {"parameter_values": {name: value}}}``)."""
    out: dict[str, dict] = {name: {"parameter_values": {}} for name in scenario.components}
    for full, value in params.items():
        comp, _, name = full.partition(".")
        if comp in out:
            out[comp]["parameter_values"][name] = float(value)
    return out


def _run_fmu(scenario, sys, t_out, x0, xd0, params, inputs, events, variables, cols, t_wall,
             as_run):
    """Step the composed model as one FMU (same RK4 one-step map as the component FMUs)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from ..fmus import build_fmu

    subs = {spec.build.get("n_substeps") for spec in scenario.components.values()}
    subs.discard(None)
    dt = scenario.experiment.step
    n_sub = max(subs) if subs else 10
    path = build_fmu(sys, n_substeps=n_sub)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="reference")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=float(t_out[0]))
        names = [s.name for s in sys.states]
        fmu.setReal([vr[n] for n in names], list(x0))
        if sys.n_xd:
            fmu.setReal([vr[s.name] for s in sys.discrete_states], list(xd0))
        fmu.setReal([vr[k] for k in params], list(params.values()))
        fmu.setReal([vr[k] for k in inputs], list(inputs.values()))
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        rec = [vr[n] for n in variables]
        rows = np.empty((t_out.size, len(variables)))
        rows[0] = fmu.getReal(rec)
        ev = {round(e.time / dt): e for e in events}
        out_every = max(1, int(round((t_out[1] - t_out[0]) / dt))) if t_out.size > 1 else 1
        n = int(round((t_out[-1] - t_out[0]) / dt))
        t0 = float(t_out[0])
        for k in range(n):
            if k in ev:
                items = ev[k].values
                fmu.setReal([vr[a] for a in items], list(items.values()))
            fmu.doStep(t0 + k * dt, dt)
            if (k + 1) % out_every == 0:
                rows[(k + 1) // out_every] = fmu.getReal(rec)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return _results(scenario, sys, t_out, variables, rows, "monolithic-fmu", t_wall,
                    {"n_substeps": n_sub, "fmus": as_run})

