"""Accuracy versus cost of the master algorithms on one scenario.

For a scenario (a TOML file or builtin name; default: a small stiff contact
case defined below) this runs

* the scenario's own fixed-step master (the baseline) and fixed-step Jacobi
  with a zero-order hold at finer steps,
* fixed-step Jacobi with linear input extrapolation,
* fixed-step iterative coupling (IQN-ILS),
* adaptive steps (explicit, and iterated with IQN-ILS) at several tolerances,

and compares each with the monolithic reference of the same equations
(:func:`rotorcosim.cosim.reference.run_reference`, CVODES). The table lists
the error (largest deviation over the recorded signals, relative to each
signal's largest magnitude), the wall time, the communication steps, the
FMU steps (doStep calls, iterations and rejected steps included), rejected
steps and mean iterations; the summary names, per variant, the cheapest run
that is at least as accurate as the baseline and how many times fewer
communication steps it took.

Commands::

    .venv/bin/python benchmarks/bench_master_accuracy.py                 # contact demo
    .venv/bin/python benchmarks/bench_master_accuracy.py fig9 --interval 1e-4 \
        --signals rotor.x_tdb rotor.y_tdb --indicators tdb.gap
    .venv/bin/python benchmarks/bench_master_accuracy.py --parallel      # threads vs serial
    .venv/bin/python benchmarks/bench_master_accuracy.py --json out.json

The contact demo: a 0.1 kg mass on a 100 N/m spring moving at 1 m/s towards
a rigid wall 10 mm away (Hertz contact 1e9 N/m^1.5 with Hunt-Crossley
damping), mass and wall as separate FMUs; 30 ms with one impact of ~1 kN
lasting ~0.35 ms. Its baseline is Jacobi with a zero-order hold at 1 us.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np

DEMO = """
name = "contact_demo"
description = "mass on a spring hitting a stiff Hertz wall (mass and wall as separate FMUs)"

[experiment]
stop_time = 0.03
step = 1e-6
algorithm = "jacobi"

[components.b]
fmu = "builtin:bench_contact_body"
build = { n_substeps = 4 }

[components.w]
fmu = "builtin:bench_hertz_wall"

[[connections]]
from = "b.x"
to = "w.x"

[[connections]]
from = "b.v"
to = "w.v"

[[connections]]
from = "w.f"
to = "b.f"

[outputs]
variables = ["b.x", "b.v"]
interval = 1e-4
"""

#: nominal scales of the demo's coupling signals (inputs: w.x in m, w.v in m/s, b.f in N)
DEMO_NOMINAL = {"w.x": 1e-2, "w.v": 1.0, "b.f": 100.0}


def _register_demo() -> None:
    """Make the demo components resolvable as builtin:NAME in this process."""
    from rotorcosim.models import registry

    registry.BUILTIN.setdefault("bench_contact_body", "rotorcosim.models.examples:spring_mass_body")
    registry.BUILTIN.setdefault("bench_hertz_wall", "rotorcosim.models.examples:hertz_wall")


def _ticks_divide(a: float, b: float) -> bool:
    from rotorcosim.cosim.master.ticks import to_ticks

    try:
        return to_ticks(b) % to_ticks(a) == 0
    except ValueError:
        return False


def variants(scn, *, nominal, indicators, min_step):
    """(label, experiment spec) pairs to run, derived from the scenario's experiment."""
    ex = scn.experiment
    h0 = ex.step
    interval = scn.outputs.interval or h0
    events = [e.time - ex.start_time for e in scn.events]

    def ok(h):
        return (_ticks_divide(h, interval) and _ticks_divide(h, ex.stop_time - ex.start_time)
                and all(_ticks_divide(h, t) for t in events if t > 0))

    def fixed(h, **kw):
        return dataclasses.replace(ex, step=h, algorithm="jacobi", order=None, **kw)

    out = [("baseline (scenario)", ex)]
    for f in (0.5, 0.25):
        if ok(h0 * f):
            out.append((f"jacobi zoh h={h0 * f:.3g}", fixed(h0 * f)))
    for f in (8, 4, 2, 1):
        if ok(h0 * f):
            out.append((f"jacobi linear h={h0 * f:.3g}", fixed(h0 * f, extrapolation="linear")))
    for f in (8, 4, 2):
        if ok(h0 * f):
            out.append((f"iqn-ils h={h0 * f:.3g}",
                        fixed(h0 * f, coupling="iqn-ils", tolerance=1e-8, nominal=nominal)))
    grid = interval
    lo = min_step if min_step is not None else h0 / 1000
    for tol in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5):
        spec = dataclasses.replace(ex, step=grid, algorithm="jacobi", order=None, adaptive=True,
                                   min_step=lo, max_step=max(100 * h0, grid),
                                   error_tolerance=tol, indicators=tuple(indicators),
                                   nominal=nominal)
        out.append((f"adaptive tol={tol:g}", spec))
    for tol in (1e-3, 1e-4):
        spec = dataclasses.replace(ex, step=grid, algorithm="jacobi", order=None, adaptive=True,
                                   min_step=lo, max_step=max(100 * h0, grid),
                                   error_tolerance=tol, indicators=tuple(indicators),
                                   nominal=nominal, coupling="iqn-ils", tolerance=1e-8)
        out.append((f"adaptive+iqn tol={tol:g}", spec))
    return out


def error(res, ref, signals) -> float:
    worst = 0.0
    idx = np.searchsorted(ref.time, res.time - 1e-12)
    if len(res) != len(ref) or np.any(idx >= len(ref)):
        return math.inf
    for name in signals:
        r = ref[name][idx]
        scale = np.max(np.abs(r)) or 1.0
        worst = max(worst, float(np.max(np.abs(res[name] - r)) / scale))
    return worst


def run_table(scn, *, signals, nominal, indicators, min_step, rtol):
    from rotorcosim.cosim.reference import run_reference
    from rotorcosim.cosim.run import execute_scenario

    from rotorcosim.cosim.system import System

    System.from_scenario(scn)  # build (or find in the cache) the FMUs before timing anything
    t0 = time.perf_counter()
    ref = run_reference(scn, rtol=rtol, atol=1e-14)
    print(f"reference (monolithic CVODES, rtol {rtol:g}): {time.perf_counter() - t0:.1f} s")
    signals = list(signals or ref.names)
    rows = []
    header = (f"{'variant':<26} {'error':>10} {'wall s':>8} {'comm steps':>11} "
              f"{'FMU steps':>10} {'rejected':>8} {'iter/step':>9}")
    print(header)
    print("-" * len(header))
    for label, spec in variants(scn, nominal=nominal, indicators=indicators,
                                min_step=min_step):
        s = dataclasses.replace(scn, experiment=spec)
        t0 = time.perf_counter()
        res = execute_scenario(s, quiet=True)
        wall = time.perf_counter() - t0
        st = res.metadata["statistics"]
        err = error(res, ref, signals) if not res.partial else math.inf
        row = {"variant": label, "error": err, "wall_s": wall,
               "communication_steps": st["communication_steps"], "fmu_steps": st["fmu_steps"],
               "rejected_steps": st["rejected_steps"], "mean_iterations": st["mean_iterations"],
               "partial": res.partial}
        rows.append(row)
        print(f"{label:<26} {err:>10.3e} {wall:>8.2f} {row['communication_steps']:>11d} "
              f"{row['fmu_steps']:>10d} {row['rejected_steps']:>8d} "
              f"{row['mean_iterations']:>9.2f}" + ("  PARTIAL" if res.partial else ""))
    base = rows[0]
    print(f"\nbaseline: error {base['error']:.3e} in {base['communication_steps']} "
          "communication steps")
    for family in ("jacobi linear", "iqn-ils", "adaptive tol", "adaptive+iqn"):
        good = [r for r in rows if r["variant"].startswith(family)
                and r["error"] <= base["error"]]
        if not good:
            print(f"  {family:<14}: no run reached the baseline accuracy")
            continue
        best = min(good, key=lambda r: r["communication_steps"])
        ratio = base["communication_steps"] / max(1, best["communication_steps"])
        print(f"  {family:<14}: {best['variant']} reaches it with {ratio:.1f}x fewer "
              f"communication steps ({best['error']:.2e}, {best['wall_s']:.2f} s wall)")
    return rows


def run_parallel(repeats: int = 3):
    """Serial vs threaded Jacobi for two coupled Jeffcott FMUs of growing doStep cost."""
    import os

    from rotorcosim.cosim.master.algorithms import Jacobi
    from rotorcosim.cosim.run import simulate
    from rotorcosim.cosim.system import System
    from rotorcosim.fmus import build_fmu
    from rotorcosim.models.jeffcott import jeffcott

    print(f"parallel Jacobi, 2 Jeffcott FMUs coupled by springs; {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"{'substeps':>9} {'serial us/step':>15} {'2 threads us/step':>18} {'speed-up':>9} "
          f"{'cpu/wall (threads)':>19}")
    out = []
    conns = [("a.x", "b.fx", -1e5), ("b.x", "a.fx", -1e5)]
    for n_sub in (10, 100, 1000, 4000):
        path = build_fmu(jeffcott(), n_substeps=n_sub)
        n = max(200, int(2e6 / (n_sub * 50)))
        best = {}
        cpu = 0.0
        for par in (False, True):
            walls = []
            for _ in range(repeats):
                s = System({"a": path, "b": path}, conns)
                w0, c0 = time.perf_counter(), time.process_time()
                simulate(s, Jacobi(step=2e-5, parallel=par, threads=2), stop_time=n * 2e-5,
                         variables=["a.x"], interval=n * 2e-5)
                walls.append(time.perf_counter() - w0)
                if par:
                    cpu = (time.process_time() - c0) / walls[-1]
            best[par] = min(walls)
        us = {k: 1e6 * v / n for k, v in best.items()}
        print(f"{n_sub:>9d} {us[False]:>15.1f} {us[True]:>18.1f} "
              f"{best[False] / best[True]:>9.2f} {cpu:>19.2f}")
        out.append({"substeps": n_sub, "serial_us_per_step": us[False],
                    "threads_us_per_step": us[True], "speed_up": best[False] / best[True],
                    "cpu_per_wall_threads": cpu})
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", help="scenario TOML or builtin name (default: demo)")
    p.add_argument("--signals", nargs="*", help="signals compared (default: all recorded)")
    p.add_argument("--indicators", nargs="*", default=None,
                   help="event indicators for the adaptive runs (demo: w.gap)")
    p.add_argument("--nominal", nargs="*", default=[], metavar="NAME=SCALE",
                   help="nominal scales of coupling inputs (demo: w.x, w.v, b.f)")
    p.add_argument("--min-step", type=float, default=None,
                   help="adaptive min_step (default: scenario step / 1000)")
    p.add_argument("--rtol", type=float, default=1e-11, help="reference rtol")
    p.add_argument("--interval", type=float, default=None,
                   help="override the scenario's output interval (a multiple of its step; "
                        "coarser outputs let larger and adaptive steps run)")
    p.add_argument("--stop-time", type=float, default=None, help="override the stop time")
    p.add_argument("--parallel", action="store_true", help="measure threads vs serial")
    p.add_argument("--json", type=Path, help="write the figures as JSON")
    args = p.parse_args(argv)

    from rotorcosim.cosim.scenario import parse_scenario
    from rotorcosim.cosim.loading import load_scenario

    out: dict = {}
    if args.parallel:
        out["parallel"] = run_parallel()
    else:
        if args.scenario is None:
            _register_demo()
            scn = parse_scenario(DEMO, origin="contact_demo.toml")
            nominal = dict(DEMO_NOMINAL)
            indicators = ["w.gap"] if args.indicators is None else args.indicators
            min_step = 1e-8 if args.min_step is None else args.min_step
        else:
            scn = load_scenario(args.scenario)
            nominal = {}
            indicators = args.indicators or []
            min_step = args.min_step
        if args.interval is not None:
            scn = dataclasses.replace(scn, outputs=dataclasses.replace(
                scn.outputs, interval=args.interval))
        if args.stop_time is not None:
            scn = dataclasses.replace(scn, experiment=dataclasses.replace(
                scn.experiment, stop_time=args.stop_time),
                events=tuple(e for e in scn.events if e.time <= args.stop_time))
        for item in args.nominal:
            name, _, value = item.partition("=")
            nominal[name] = float(value)
        out["scenario"] = scn.name
        out["rows"] = run_table(scn, signals=args.signals, nominal=nominal,
                                indicators=indicators, min_step=min_step, rtol=args.rtol)
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
