"""Fig. 9: co-simulation speed against the monolithic model, master overhead, accuracy vs cost.

Command (run by hand; a few minutes on a 2-core machine)::

    .venv/bin/python benchmarks/bench_fig9.py [--repeat 3] [--json fig9_bench.json]
        [--skip-speed] [--skip-overhead] [--skip-accuracy]

1. Speed: the whole Fig. 9 scenario (0.3 s, 30 000 communication steps of
   1e-5 s, Jacobi with linear input extrapolation, the actuation event at
   0.15 s, 13 signals recorded every step), medians over ``--repeat`` runs,
   interleaved so that machine noise is shared:

   * co-simulation, ``engine="compiled"`` and ``engine="python"``: the wall
     time of the run (:class:`~rotorcosim.cosim.run.ExecutionReport`: master
     set-up, stepping, recording; the FMUs already instantiated);
   * monolithic FMU: the same components composed into one model
     (:func:`rotorcosim.cosim.reference.monolithic_component`) and built into
     one FMU with the same one-step map (RK4) and the same internal step as
     the finest component. :func:`rotorcosim.cosim.reference.run_reference`
     with ``method="fmu"`` builds it with ``n_substeps`` = the largest of the
     components' (10, the TDB's), i.e. 1e-5 s / 10 = 1 us, the finest internal
     step (rotor and AMB use 4 substeps, 2.5 us). It is stepped here at the
     communication step by the compiled loop (a system of that one FMU, no
     connections, Jacobi's program from ``master_program``), the
     event applied at its tick, the same 13 signals recorded every step: the
     like-for-like reference. ``run_reference(method="fmu")`` itself (fmpy's
     list-based API, composing the model included) is listed too;
   * CVODES (``run_reference(method="cvodes")``, rtol 1e-9): the accuracy
     reference.

   Ratio co-simulation (compiled) / monolithic FMU; target <= 1.5. Each run's
   orbit error against CVODES is given as the RMS distance of the rotor orbit
   at the TDB plane, relative to the clearance c_rb = 5e-4 m.

2. Master overhead per communication step, same system and master, no
   recording, on fresh instances: the compiled loop of the master's program;
   the same program without its value copies (the very same FMI calls with
   the same arguments, the values never moved: the FMUs' own cost of the
   step); the program reduced to its ``fmi2DoStep`` calls on the three FMUs;
   the program reduced to ``fmi2DoStep`` and the ``fmi2GetReal`` of the
   connected outputs (the FMUs evaluate their outputs inside ``fmi2GetReal``,
   again after an input changed a direct-feedthrough output); the program with
   every FMI call removed (its value copies, the extrapolation arithmetic and
   the loop: the compiled master's own work, measured directly); the Python loop.
   Overheads: the copies-only loop; loop - its FMI calls (a cross-check, noisy:
   without value copies the dynamics differ and the FMUs' cost shifts a
   little); loop - doStep only (an upper bound that counts the FMUs' work
   inside ``fmi2GetReal``/``fmi2SetReal``); python - compiled.

3. Accuracy versus cost on the passive phase 0-0.15 s (no event), outputs every
   1e-4 s (so steps up to 1e-4 s fit the output grid): fixed-step Jacobi with
   a zero-order hold (the baseline: 1e-5 s), with linear extrapolation,
   Gauss-Seidel, iterative IQN-ILS, adaptive steps (``tdb.gap`` as event
   indicator, nominal scales of the coupling signals: 5e-4 m, 0.5 m/s,
   500 N AMB, 1000 N TDB) and adaptive with IQN-ILS. Per family, the cheapest
   run at least as accurate as the baseline and how many times fewer
   communication steps it needs; target >= 3x.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

C_RB = 5e-4
ORBIT = ("rotor.x_tdb", "rotor.y_tdb")
#: absolute scales of the Fig. 9 coupling signals (inputs, their units)
NOMINAL = {"amb.x_r": 5e-4, "amb.y_r": 5e-4, "tdb.x_r": 5e-4, "tdb.y_r": 5e-4,
           "tdb.vx_r": 0.5, "tdb.vy_r": 0.5, "rotor.fx_amb": 500.0, "rotor.fy_amb": 500.0,
           "rotor.fx_tdb": 1000.0, "rotor.fy_tdb": 1000.0}


def scenario(*, stop: float | None = None, interval: float | None = None, events: bool = True):
    from rotorcosim.cosim.loading import load_scenario

    scn = load_scenario("fig9")
    ex = scn.experiment if stop is None else dataclasses.replace(scn.experiment, stop_time=stop)
    kept = tuple(e for e in scn.events if e.time <= ex.stop_time) if events else ()
    out = scn.outputs if interval is None else dataclasses.replace(scn.outputs,
                                                                   interval=interval)
    return dataclasses.replace(scn, experiment=ex, events=kept, outputs=out)


def orbit_error(res, ref, t_end: float) -> float:
    """RMS distance of the orbits on the common points up to ``t_end``, relative to c_rb."""
    if res.partial or len(res) != len(ref) or not np.allclose(res.time, ref.time, atol=1e-12):
        return math.inf
    m = res.time <= t_end + 1e-12
    d2 = sum((res[n][m] - ref[n][m]) ** 2 for n in ORBIT)
    return float(np.sqrt(np.mean(d2))) / C_RB


# -- 1. speed ---------------------------------------------------------------------------
def monolithic_fmu(scn):
    """The composed model's FMU (as run_reference(method="fmu") builds it) and its model."""
    from rotorcosim.cosim.reference import monolithic_component
    from rotorcosim.fmus import build_fmu

    model = monolithic_component(scn)
    subs = [s.build.get("n_substeps") for s in scn.components.values()]
    n_sub = max(s for s in subs if s is not None)
    return build_fmu(model, n_substeps=n_sub), model, n_sub


def run_monolithic(path, model, scn):
    """Step the monolithic FMU with the compiled loop; returns (wall s, Results-like).

    The FMU is the one component of a :class:`~rotorcosim.cosim.system.System`
    (no connections) stepped by :class:`~rotorcosim.cosim.master.algorithms.Jacobi`
    through :func:`~rotorcosim.cosim.engine.fastpath.master_program`, as a run
    would; the wall time counts the master's set-up and the loop, as the
    co-simulation's does.
    """
    from rotorcosim.cosim.engine import fastpath as fp
    from rotorcosim.cosim.master.algorithms import Jacobi
    from rotorcosim.cosim.master.ticks import to_ticks
    from rotorcosim.cosim.results import Results
    from rotorcosim.cosim.system import System

    initial = {s.name: v for s, v in zip(model.states, model.start_vector())}
    initial.update({s.name: v for s, v in zip(model.discrete_states,
                                              model.discrete_start_vector())})
    initial.update({u.name: u.start for u in model.inputs})
    initial.update(scn.initial)
    system = System({"m": path}, parameters={"m": {q.name: q.value for q in model.parameters}},
                    initial={f"m.{k}": v for k, v in initial.items()})
    slaves = system.instantiate(scn.experiment.start_time, None)
    fmu = slaves["m"]
    try:
        rec = list(scn.outputs.variables)
        t0 = time.perf_counter()
        alg = Jacobi(step=scn.experiment.step, engine="python")
        alg.setup(system, slaves, start_ticks=to_ticks(scn.experiment.start_time))
        prog = fp.master_program(alg, record=[f"m.{v}" for v in rec])
        loop = fp.make_loop(prog, decimation=1)
        chunks = []

        def record():
            if not loop.record():
                chunks.append(loop.flush())
                loop.record()

        loop.refresh()
        record()
        stops = [(to_ticks(e.time), e) for e in scn.events]
        stops.append((to_ticks(scn.experiment.stop_time), None))
        for tick, event in stops:
            while True:           # an event's row is recorded after the event, as in the master
                res = loop.run(until_tick=tick, record_end=event is None)
                if res.reason == "buffer-full":
                    chunks.append(loop.flush())
                    continue
                if res.reason != "done":
                    raise RuntimeError(f"monolithic loop stopped: {res}")
                break
            if event is not None:
                fmu.set_real([fmu.vr(k) for k in event.values], list(event.values.values()))
                loop.refresh()
                record()
        chunks.append(loop.flush())
        wall = time.perf_counter() - t0
        fmu.terminate()
    finally:
        fmu.free()
    k = np.concatenate([c[0] for c in chunks])
    vals = np.concatenate([c[1] for c in chunks])
    return wall, Results(time=np.array([prog.time(int(x)) for x in k]), names=tuple(rec),
                         values=vals, units=("",) * len(rec))


def bench_speed(repeat: int) -> dict:
    from rotorcosim.cosim.reference import run_reference
    from rotorcosim.cosim.run import execute_scenario
    from rotorcosim.cosim.system import System

    scn = scenario()
    System.from_scenario(scn)                         # build / find the FMUs first
    path, model, n_sub = monolithic_fmu(scn)
    t = time.perf_counter()
    ref = run_reference(scn, rtol=1e-9, atol=1e-13)
    cvodes_wall = time.perf_counter() - t
    walls: dict[str, list[float]] = {"compiled": [], "python": [], "monolithic FMU (C loop)": [],
                                     "run_reference fmu (fmpy API)": []}
    errors: dict[str, tuple[float, float]] = {}
    execute_scenario(scn, quiet=True, engine="compiled")  # warm up
    for _ in range(repeat):
        for engine in ("compiled", "python"):
            res = execute_scenario(scn, quiet=True, engine=engine)
            walls[engine].append(res.report.wall_time)
            errors[engine] = (orbit_error(res, ref, 0.15), orbit_error(res, ref, 0.3))
        w, mono = run_monolithic(path, model, scn)
        walls["monolithic FMU (C loop)"].append(w)
        errors["monolithic FMU (C loop)"] = (orbit_error(mono, ref, 0.15),
                                             orbit_error(mono, ref, 0.3))
        t = time.perf_counter()
        api = run_reference(scn, method="fmu")
        walls["run_reference fmu (fmpy API)"].append(time.perf_counter() - t)
        errors["run_reference fmu (fmpy API)"] = (orbit_error(api, ref, 0.15),
                                                  orbit_error(api, ref, 0.3))
    med = {k: statistics.median(v) for k, v in walls.items()}
    n = scn.experiment.n_steps
    print(f"\n1. Fig. 9 speed: {n} steps of {scn.experiment.step:g} s, "
          f"{len(scn.outputs.variables)} signals every step; medians of {repeat} runs")
    print(f"   monolithic FMU: RK4, {n_sub} substeps per step = "
          f"{scn.experiment.step / n_sub * 1e6:g} us internal step (the TDB's, the finest)")
    print(f"   {'run':<30} {'wall s':>8} {'min s':>8} {'us/step':>8} "
          f"{'orbit err 0-0.15 s':>19} {'0-0.3 s':>9}")
    for k, v in walls.items():
        e = errors[k]
        print(f"   {k:<30} {med[k]:8.3f} {min(v):8.3f} {1e6 * med[k] / n:8.2f} "
              f"{100 * e[0]:18.4f}% {100 * e[1]:8.4f}%")
    print(f"   {'CVODES reference':<30} {cvodes_wall:8.3f}")
    ratio = med["compiled"] / med["monolithic FMU (C loop)"]
    print(f"   co-simulation (compiled) / monolithic FMU = {ratio:.2f} "
          f"(target <= 1.5: {'met' if ratio <= 1.5 else 'NOT met'}); "
          f"python / compiled = {med['python'] / med['compiled']:.2f}")
    return {"steps": n, "median_wall_s": med, "walls_s": walls, "cvodes_wall_s": cvodes_wall,
            "orbit_error_fraction_of_c_rb": errors, "ratio_compiled_to_monolithic": ratio,
            "monolithic_substeps": n_sub}


# -- 2. master overhead -------------------------------------------------------------------
def _loop_time(loop, n_steps: int) -> float:
    loop.refresh()
    loop.run(n_steps=200)                     # warm up
    t = time.perf_counter()
    res = loop.run(n_steps=n_steps)
    dt = time.perf_counter() - t
    if res.reason != "done" or res.steps != n_steps:
        raise RuntimeError(f"overhead loop stopped: {res}")
    return dt / n_steps


def bench_overhead(repeat: int, n_steps: int = 10_000) -> dict:
    from rotorcosim.cosim.engine import fastpath as fp
    from rotorcosim.cosim.master.algorithms import Jacobi
    from rotorcosim.cosim.system import System

    scn = scenario(stop=0.15, events=False)
    system = System.from_scenario(scn)
    step = scn.experiment.step

    def with_slaves(fn):
        slaves = system.instantiate(0.0, None)
        try:
            return fn(slaves)
        finally:
            for s in slaves.values():
                s.free()

    def compiled(slaves, *, keep: str = "all"):
        alg = Jacobi(step=step, extrapolation="linear", engine="python")
        alg.setup(system, slaves)
        prog = fp.master_program(alg)
        if keep == "calls":     # the same FMI calls with the same arguments, values never moved
            def strip(o):
                return dataclasses.replace(o, pre=(), post=())
        elif keep == "copies":  # the master's own work: every value copy, no FMI call
            def strip(o):
                return dataclasses.replace(o, kind=fp.OP_COPY)
        if keep != "all":
            prog = dataclasses.replace(
                prog, phases=tuple(tuple(map(strip, ph)) for ph in prog.phases),
                refresh_phases=tuple(tuple(map(strip, ph)) for ph in prog.refresh_phases))
        return _loop_time(fp.make_loop(prog, decimation=0), n_steps)

    def steps_only(slaves, *, reads: bool):
        # the master's program reduced to its fmi2DoStep calls and, with ``reads``, the first
        # fmi2GetReal of each component after them (all its connected outputs); no copies
        alg = Jacobi(step=step, extrapolation="linear", engine="python")
        alg.setup(system, slaves)
        prog = fp.master_program(alg)
        kinds = (fp.OP_STEP, fp.OP_GET) if reads else (fp.OP_STEP,)

        def reduce(ops):
            kept, read = [], set()
            for o in ops:
                if o.kind not in kinds or (o.kind == fp.OP_GET and o.slot in read):
                    continue
                if o.kind == fp.OP_GET:
                    read.add(o.slot)
                kept.append(dataclasses.replace(o, pre=(), post=()))
            return tuple(kept)
        refresh = prog.refresh_phases or (prog.init_ops,) * len(prog.phases)
        prog = dataclasses.replace(prog, phases=tuple(map(reduce, prog.phases)),
                                   refresh_phases=tuple(map(reduce, refresh)))
        return _loop_time(fp.make_loop(prog, decimation=0), n_steps)

    def python(slaves):
        alg = Jacobi(step=step, extrapolation="linear", engine="python")
        alg.setup(system, slaves)
        alg.initialize()
        alg.advance(0, 200)
        t = time.perf_counter()
        alg.advance(200, 200 + n_steps)
        return (time.perf_counter() - t) / n_steps

    variants = {"compiled loop": compiled,
                "its copies only (C)": lambda s: compiled(s, keep="copies"),
                "its FMI calls only (C)": lambda s: compiled(s, keep="calls"),
                "doStep only (C)": lambda s: steps_only(s, reads=False),
                "doStep + fmi2GetReal (C)": lambda s: steps_only(s, reads=True),
                "python loop": python}
    samples = {k: [] for k in variants}
    for _ in range(repeat):
        for k, fn in variants.items():
            samples[k].append(1e6 * with_slaves(fn))
    med = {k: statistics.median(v) for k, v in samples.items()}
    print(f"\n2. master overhead, Fig. 9 system (Jacobi, linear extrapolation), {n_steps} steps, "
          f"medians of {repeat}; us per communication step")
    for k, v in samples.items():
        print(f"   {k:<26} {med[k]:8.3f}  (min {min(v):.3f})")
    over = {"compiled: its copies only": med["its copies only (C)"],
            "compiled - its FMI calls": med["compiled loop"] - med["its FMI calls only (C)"],
            "compiled - doStep only": med["compiled loop"] - med["doStep only (C)"],
            "python - compiled": med["python loop"] - med["compiled loop"]}
    for k, v in over.items():
        print(f"   {k:<26} {v:8.3f}")
    return {"us_per_step": med, "overhead_us_per_step": over}


# -- 3. accuracy versus cost ------------------------------------------------------------------
def accuracy_variants():
    fixed = []
    for h in (5e-6, 1e-5, 2e-5):
        fixed.append((f"jacobi zoh h={h:g}", dict(step=h, extrapolation="none")))
    fixed.append(("gauss-seidel zoh h=1e-05", dict(algorithm="gauss-seidel", step=1e-5,
                                                   extrapolation="none")))
    for h in (1e-5, 2e-5, 2.5e-5, 5e-5, 1e-4):
        fixed.append((f"jacobi linear h={h:g}", dict(step=h, extrapolation="linear")))
    for h in (2.5e-5, 5e-5, 1e-4):
        fixed.append((f"iqn-ils h={h:g}", dict(step=h, coupling="iqn-ils", tolerance=1e-6,
                                                nominal=NOMINAL)))
    for tol in (3e-1, 1e-1, 3e-2, 1e-2):
        fixed.append((f"adaptive tol={tol:g}",
                      dict(step=1e-4, adaptive=True, min_step=1e-6, max_step=1e-4,
                           error_tolerance=tol, indicators=("tdb.gap",), nominal=NOMINAL)))
    for tol in (3e-1, 1e-1):
        fixed.append((f"adaptive+iqn tol={tol:g}",
                      dict(step=1e-4, adaptive=True, min_step=1e-6, max_step=1e-4,
                           error_tolerance=tol, indicators=("tdb.gap",), nominal=NOMINAL,
                           coupling="iqn-ils", tolerance=1e-6)))
    return fixed


def bench_accuracy() -> dict:
    from rotorcosim.cosim.reference import run_reference
    from rotorcosim.cosim.run import execute_scenario

    scn = scenario(stop=0.15, interval=1e-4, events=False)
    t = time.perf_counter()
    ref = run_reference(scn, rtol=1e-9, atol=1e-13)
    print(f"\n3. accuracy vs cost, passive phase 0-0.15 s, outputs every 1e-4 s; CVODES reference "
          f"(rtol 1e-9) {time.perf_counter() - t:.1f} s")
    head = (f"   {'variant':<28} {'orbit RMS/c_rb':>14} {'wall s':>7} {'comm steps':>10} "
            f"{'FMU steps':>9} {'rejected':>8} {'iter/step':>9} {'engine':>8}")
    print(head)
    rows = []
    execute_scenario(scn, quiet=True)       # warm up
    for label, kw in accuracy_variants():
        ex = dataclasses.replace(scn.experiment, **{"algorithm": "jacobi", **kw})
        t = time.perf_counter()
        res = execute_scenario(dataclasses.replace(scn, experiment=ex), quiet=True)
        wall = time.perf_counter() - t
        st = res.metadata["statistics"]
        row = {"variant": label, "error": orbit_error(res, ref, 0.15), "wall_s": wall,
               "communication_steps": st["communication_steps"], "fmu_steps": st["fmu_steps"],
               "rejected_steps": st["rejected_steps"], "mean_iterations": st["mean_iterations"],
               "engine": res.metadata["engine"], "partial": res.partial}
        rows.append(row)
        print(f"   {label:<28} {100 * row['error']:13.3f}% {wall:7.2f} "
              f"{row['communication_steps']:10d} {row['fmu_steps']:9d} "
              f"{row['rejected_steps']:8d} {row['mean_iterations']:9.2f} {row['engine']:>8}"
              + ("  PARTIAL" if res.partial else ""), flush=True)
    base = next(r for r in rows if r["variant"] == "jacobi zoh h=1e-05")
    print(f"   baseline (fixed step, zero-order hold, 1e-5 s): {100 * base['error']:.3f} % of c_rb "
          f"in {base['communication_steps']} communication steps")
    summary = {}
    for family in ("jacobi linear", "iqn-ils", "adaptive tol", "adaptive+iqn"):
        good = [r for r in rows if r["variant"].startswith(family) and r["error"] <= base["error"]]
        if not good:
            print(f"   {family:<14}: no run reached the baseline accuracy")
            summary[family] = None
            continue
        best = min(good, key=lambda r: r["communication_steps"])
        factor = base["communication_steps"] / best["communication_steps"]
        summary[family] = {"variant": best["variant"], "fewer_communication_steps": factor,
                           "fmu_steps_vs_baseline": best["fmu_steps"] / base["fmu_steps"],
                           "wall_vs_baseline": best["wall_s"] / base["wall_s"]}
        print(f"   {family:<14}: {best['variant']} ({100 * best['error']:.2f} %) with "
              f"{factor:.1f}x fewer communication steps (target >= 3x: "
              f"{'met' if factor >= 3 else 'NOT met'}); doStep calls "
              f"{best['fmu_steps'] / base['fmu_steps']:.2f}x, wall time "
              f"{best['wall_s'] / base['wall_s']:.2f}x the baseline's")
    return {"rows": rows, "baseline": base, "best": summary}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=3, help="timed repeats (medians)")
    p.add_argument("--json", type=Path, help="write the figures as JSON")
    p.add_argument("--skip-speed", action="store_true")
    p.add_argument("--skip-overhead", action="store_true")
    p.add_argument("--skip-accuracy", action="store_true")
    args = p.parse_args(argv)
    import os

    print(f"rotorcosim Fig. 9 benchmark; {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.2f}")
    out: dict = {}
    if not args.skip_speed:
        out["speed"] = bench_speed(args.repeat)
    if not args.skip_overhead:
        out["overhead"] = bench_overhead(args.repeat)
    if not args.skip_accuracy:
        out["accuracy"] = bench_accuracy()
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
