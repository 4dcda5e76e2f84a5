"""Master overhead per communication step: compiled fast path vs Python loops.

Command::

    .venv/bin/python benchmarks/bench_master_overhead.py [--steps 100000] [--repeat 7]

System: 4 trivial FMUs in a ring (each a first-order lag: one state, one
input, one output, RK4 with 1 substep), Gauss-Seidel, step 1e-5 s,
u_{i+1} = y_i. The compiled programs are those a run makes: a
:class:`rotorcosim.cosim.system.System` of the FMU slaves,
:class:`rotorcosim.cosim.master.algorithms.GaussSeidel` set up on them and
:func:`rotorcosim.cosim.engine.fastpath.master_program`. Measured in the same
run, on the same FMU binary, per communication step (median and minimum over
``--repeat`` runs of ``--steps`` steps each):

* ``compiled``: :class:`rotorcosim.cosim.engine.fastpath.CompiledLoop` (set,
  doStep, get for each FMU; no observers);
* ``compiled + record``: the same, recording the 4 outputs every step into
  the observer buffer (flushed when full);
* ``doStep only (C)``: the program of the same 4 FMUs without connections,
  which only calls ``fmi2DoStep`` on them -- the FMUs' own cost of a step, so
  ``compiled - doStep only`` is the master's overhead including the set/get
  calls;
* ``python twin``: :class:`rotorcosim.cosim.engine.fastpath.PythonLoop`, the same
  program in Python with preallocated ctypes arrays;
* ``fmpy API``: a plain loop over fmpy's ``FMU2Slave`` friendly API,
  ``setReal([vr], [u])``, ``doStep(t, h)``, ``getReal([vr])``.

Targets: compiled <= 2 us/step and at least 10x below the fmpy API loop.
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import time


def lag_component():
    from rotorcosim.models.component import ComponentBuilder

    b = ComponentBuilder("lag", description="first-order lag (benchmark FMU)")
    tau = b.parameter("tau", 1e-3, unit="s", description="time constant")
    u = b.input("u", description="input")
    z = b.state("z", start=1.0, description="state")
    b.der(z, (u - z) / tau)
    b.output("y", z, description="output")
    return b.build()


def open_instances(path, n):
    """``n`` initialized fmpy instances of the FMU at ``path`` (for the fmpy API loop)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    unzip = extract(str(path))
    fmus = []
    for i in range(n):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                        modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"lag{i}")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmus.append(fmu)
    return fmus, md


def close(fmus):
    for f in fmus:
        f.terminate()
        f.freeInstance()


def ring_system(path, n, *, steps_only: bool = False):
    """The ring ``lag0 -> lag1 -> ... -> lag0`` (``steps_only``: no connections, u = 1)."""
    from rotorcosim.cosim.system import System

    names = [f"lag{i}" for i in range(n)]
    if steps_only:
        # hold u = 1 (the ring's steady value): a decaying state would hit denormals
        return System({m: path for m in names}, initial={f"{m}.u": 1.0 for m in names})
    return System({m: path for m in names},
                  [(f"lag{i}.y", f"lag{(i + 1) % n}.u") for i in range(n)])


def ring_program(system, slaves, *, observe: bool):
    """The compiled program of Gauss-Seidel on the set-up ring, as a run makes it."""
    from rotorcosim.cosim.engine import fastpath as fp
    from rotorcosim.cosim.master.algorithms import GaussSeidel

    alg = GaussSeidel(step=1e-5, engine="python")
    alg.setup(system, slaves)
    obs = [f"{m}.y" for m in system.components] if observe else []
    prog = fp.master_program(alg, record=obs)
    alg.close()
    return prog


def last_successful_time(slave) -> float:
    """``fmi2GetRealStatus(fmi2LastSuccessfulTime)`` of an FMU slave."""
    value = ctypes.c_double()
    status = slave.function("fmi2GetRealStatus")(slave.component, 2, ctypes.byref(value))
    if status:
        raise RuntimeError(f"{slave.name}: fmi2GetRealStatus returned {status}")
    return value.value


def time_loop(path, engine, steps, *, observe=False, steps_only=False):
    """Seconds per step of a fast-path loop on fresh instances."""
    from rotorcosim.cosim.engine import fastpath as fp

    system = ring_system(path, 4, steps_only=steps_only)
    slaves = system.instantiate(0.0, None)
    try:
        prog = ring_program(system, slaves, observe=observe)
        loop = fp.make_loop(prog, engine=engine, buffer_rows=4096,
                            decimation=1 if observe else 0)
        loop.refresh()
        loop.run(n_steps=100)                       # warm up
        loop.flush()
        t_start = loop.time
        t0 = time.perf_counter()
        done = 0
        while done < steps:
            res = loop.run(n_steps=steps - done)
            done += res.steps
            if res.reason == "buffer-full":
                loop.flush()
            elif res.reason != "done":
                raise RuntimeError(f"benchmark loop stopped: {res}")
        dt = time.perf_counter() - t0
        status = last_successful_time(slaves["lag0"])
        if abs(status - (t_start + steps * 1e-5)) > 1e-9:
            raise RuntimeError(f"benchmark loop: FMU time {status}, expected "
                               f"{t_start + steps * 1e-5}")
        return dt / steps
    finally:
        for s in slaves.values():
            s.terminate()
            s.free()


def time_fmpy_api(path, steps):
    """Seconds per step of a plain fmpy friendly-API Gauss-Seidel loop."""
    fmus, md = open_instances(path, 4)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    vu, vy = [vr["u"]], [vr["y"]]
    try:
        y = [f.getReal(vy)[0] for f in fmus]
        n = len(fmus)
        dt_ticks, tps = 10_000, 1_000_000_000
        h = dt_ticks / tps
        t0 = time.perf_counter()
        for k in range(steps):
            t = (k * dt_ticks) / tps
            for i, f in enumerate(fmus):
                f.setReal(vu, [y[i - 1 if i else n - 1]])
                f.doStep(t, h)
                y[i] = f.getReal(vy)[0]
        return (time.perf_counter() - t0) / steps
    finally:
        close(fmus)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000, help="steps per timed run")
    ap.add_argument("--repeat", type=int, default=7, help="timed runs per variant")
    args = ap.parse_args()

    from rotorcosim.cosim.engine import fastpath as fp
    from rotorcosim.fmus import build_fmu

    path = build_fmu(lag_component(), n_substeps=1)
    fp.load_library()
    py_steps = max(1000, args.steps // 10)          # the Python loops are slow
    variants = {
        "compiled": lambda: time_loop(path, "compiled", args.steps),
        "compiled + record": lambda: time_loop(path, "compiled", args.steps, observe=True),
        "doStep only (C)": lambda: time_loop(path, "compiled", args.steps, steps_only=True),
        "python twin": lambda: time_loop(path, "python", py_steps),
        "fmpy API": lambda: time_fmpy_api(path, py_steps),
    }
    samples: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(args.repeat):                    # interleave to share machine noise
        for name, fn in variants.items():
            samples[name].append(fn() * 1e6)
    med = {k: statistics.median(v) for k, v in samples.items()}
    print(f"4 trivial FMUs, Gauss-Seidel, {args.steps} steps (Python loops {py_steps}), "
          f"{args.repeat} repeats; microseconds per communication step")
    print(f"  {'variant':<20} {'median':>9} {'min':>9}")
    for name, v in samples.items():
        print(f"  {name:<20} {med[name]:9.3f} {min(v):9.3f}")
    overhead = med["compiled"] - med["doStep only (C)"]
    print(f"  master overhead of the compiled loop (compiled - doStep only): {overhead:.3f} us/step")
    ratio = med["fmpy API"] / med["compiled"]
    print(f"  fmpy API / compiled   = {ratio:.1f}x")
    print(f"  python twin / compiled = {med['python twin'] / med['compiled']:.1f}x")
    ok = med["compiled"] <= 2.0 and ratio >= 10.0
    print(f"  targets (compiled <= 2 us/step, >= 10x below fmpy API): {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
