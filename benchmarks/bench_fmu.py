"""Cold build time of the builtin FMUs and the per-doStep cost of each through fmpy.

Command::

    .venv/bin/python benchmarks/bench_fmu.py [--repeat 5] [--steps 20000]
    .venv/bin/python benchmarks/bench_fmu.py --per-step-only   # the FMU cache as it is

Builds every builtin component into an empty cache (cold), then a second time
(cache hits), and times ``doStep`` alone and ``setReal + doStep + getReal`` on
the Jeffcott FMU through fmpy's ``FMU2Slave`` (median over repeats). Then the
CPU time of one ``doStep`` (h = 10 us) of every builtin FMU at its start state
with its inputs zero (default build: 10 RK4 substeps), and of the three fig9
FMUs with the build options of the builtin fig9 scenario; the TDB out of
contact (rotor at 20 % of the clearance) and in contact (pressed 5 um into the
ring), where its contact law is skipped and evaluated
(``ComponentBuilder.dormant``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time


def fmu_slave(path):
    """An initialized fmpy ``FMU2Slave`` of the FMU at ``path`` and its value references by name."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


def step_cost(path, inputs=None, *, steps=2000, repeat=5, h=1e-5) -> float:
    """Median CPU microseconds of one ``doStep(h)`` of a fresh instance with ``inputs`` held."""
    fmu, vr = fmu_slave(path)
    if inputs:
        fmu.setReal([vr[k] for k in inputs], list(inputs.values()))
    t, out = 0.0, []
    for _ in range(repeat):
        c = time.process_time()
        for _ in range(steps):
            fmu.doStep(t, h)
            t += h
        out.append((time.process_time() - c) / steps * 1e6)
    fmu.terminate()
    fmu.freeInstance()
    return statistics.median(out)


def per_step_costs(repeat: int) -> None:
    """Print the per-doStep CPU time of every builtin FMU and of fig9's three."""
    from rotorcosim.fmus.builtin import builtin_fmu
    from rotorcosim.models.registry import builtin_names
    from rotorcosim.models.table1 import table1_parameters

    print(f"\nCPU time of one doStep (h = 10 us), median of {repeat}, "
          f"load {os.getloadavg()[0]:.1f}:")
    for name in builtin_names():
        print(f"  {name:<18} default build       {step_cost(builtin_fmu(name), repeat=repeat):7.2f} us")
    from rotorcosim.cosim.loading import load_scenario

    c = table1_parameters("tdb")["clearance"]
    build = {v.builtin: dict(v.build) for v in load_scenario("fig9").components.values()}
    fig9 = [("rotor", None, ""), ("amb", None, ""),
            ("tdb", {"x_r": 0.2 * c, "vy_r": 0.01, "speed": 1000.0}, "out of contact"),
            ("tdb", {"x_r": c + 5e-6, "speed": 1000.0}, "in contact")]
    for name, inputs, note in fig9:
        cost = step_cost(builtin_fmu(name, **build[name]), inputs, repeat=repeat)
        print(f"  {name:<18} fig9 build {note:<15} {cost:7.2f} us")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--per-step-only", action="store_true",
                    help="only the per-doStep costs, with the FMU cache as it is")
    args = ap.parse_args()
    if args.per_step_only:
        per_step_costs(args.repeat)
        return
    os.environ["ROTORCOSIM_CACHE"] = tempfile.mkdtemp(prefix="rotorcosim-bench-")

    from rotorcosim.fmus import build_fmu, last_build_info
    from rotorcosim.models.registry import builtin_component, builtin_names

    t0 = time.perf_counter()
    paths = {}
    for name in builtin_names():
        paths[name] = build_fmu(builtin_component(name))
        print(f"  cold build {name:<16} {last_build_info().seconds:6.2f} s")
    cold = time.perf_counter() - t0
    t0 = time.perf_counter()
    for name in builtin_names():
        build_fmu(builtin_component(name))
    warm = time.perf_counter() - t0
    print(f"cold build of {len(paths)} builtin FMUs: {cold:.2f} s; again (cache hits): {warm:.2f} s")

    fmu, vr = fmu_slave(paths["jeffcott"])
    h = 1e-5
    t = 0.0
    only, full = [], []
    for _ in range(args.repeat):
        t1 = time.perf_counter()
        for _ in range(args.steps):
            fmu.doStep(t, h)
            t += h
        only.append((time.perf_counter() - t1) / args.steps)
        t1 = time.perf_counter()
        for _ in range(args.steps):
            fmu.setReal([vr["fx"], vr["fy"]], [0.0, 0.0])
            fmu.doStep(t, h)
            fmu.getReal([vr["x"], vr["y"], vr["vx"], vr["vy"]])
            t += h
        full.append((time.perf_counter() - t1) / args.steps)
    n_sub = fmu.getInteger([0])[0]
    print(f"jeffcott FMU (RK4, {n_sub} substeps/step) via fmpy: doStep {statistics.median(only)*1e6:.2f} us, "
          f"setReal+doStep+getReal {statistics.median(full)*1e6:.2f} us (median of {args.repeat} x "
          f"{args.steps} steps)")
    fmu.terminate()
    fmu.freeInstance()
    per_step_costs(args.repeat)


if __name__ == "__main__":
    main()
