"""Drop scenarios: co-simulation against the monolithic model, wall time and agreement.

Command (run by hand; ~30 minutes on a 2-core machine for both full scenarios)::

    .venv/bin/python benchmarks/bench_drop.py [--scenario drop drop_backward]
        [--stop 0.6] [--json drop_bench.json] [--cvodes]

For each builtin scenario (``drop``: rotating-race TDBs, mu 0.05; ``drop_backward``:
non-rotating TDBs, mu 0.3; AMB power loss at 0.1 s, Jacobi with linear
extrapolation at 1 us):

* co-simulation: :func:`~rotorcosim.cosim.run.execute_scenario` (five FMUs, the
  compiled loop), wall time of the run from its report (the FMUs built and
  instantiated beforehand);
* monolithic FMU: :func:`~rotorcosim.cosim.reference.run_reference` with
  ``method="fmu"`` (the composed model as one RK4 FMU stepped at 1 us with the
  finest component's internal step, 0.1 us); the time of a second call is listed
  (the FMU build cached, composing the model included);
* with ``--cvodes``: the CVODES reference too (about 30 min per 0.15 s here).

Reported: wall times and their ratio, the largest distance between the two
orbits at both TDB planes over 10, 20, 30 and 50 ms after the drop (relative to
the clearance), and the summary figures (studies/drop.py) of both runs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from importlib import resources

import numpy as np

from rotorcosim.cosim.reference import run_reference
from rotorcosim.cosim.run import execute_scenario
from rotorcosim.cosim.scenario import parse_scenario
from rotorcosim.studies.drop import summarize

C_RB = 5e-4
WINDOWS = (0.01, 0.02, 0.03, 0.05)


def _scenario(name: str, stop: float | None):
    text = (resources.files("rotorcosim.studies") / "scenarios" / f"{name}.toml").read_text()
    if stop is not None:
        text = text.replace("stop_time = 0.6\n", f"stop_time = {stop}\n")
    return parse_scenario(text, origin=f"{name}.toml")


def _figures(res) -> dict:
    s = summarize(res)
    return {"tdbs": s["tdbs"], "speed_final_rad_s": s["speed_final_rad_s"],
            "energy_dissipated_J": s["energy_dissipated_J"],
            "energy_relative_residual": s["energy_balance"]["max_relative_residual"]}


def _deviation(a, b, t_drop: float) -> dict:
    out = {}
    for st in ("tdb", "tdb2"):
        d = np.hypot(a[f"rotor.x_{st}"] - b[f"rotor.x_{st}"],
                     a[f"rotor.y_{st}"] - b[f"rotor.y_{st}"]) / C_RB
        out[st] = {f"{int(w * 1e3)}ms": float(d[(a.time >= t_drop) & (a.time <= t_drop + w
                                                                       + 1e-12)].max())
                   for w in WINDOWS}
    return out


def bench(name: str, *, stop: float | None, cvodes: bool) -> dict:
    scn = _scenario(name, stop)
    t_drop = next(e.time for e in scn.events)
    execute_scenario(_scenario(name, 0.1002), quiet=True)  # builds the FMUs
    co = execute_scenario(scn, quiet=True)
    run_reference(_scenario(name, t_drop + 2e-4), method="fmu")  # composes and builds
    t0 = time.perf_counter()
    mono = run_reference(scn, method="fmu")
    t_mono = time.perf_counter() - t0
    out = {"scenario": name, "stop_time_s": scn.experiment.stop_time,
           "step_s": scn.experiment.step,
           "cosim_wall_s": float(co.metadata["wall_time_s"]), "monolithic_fmu_wall_s": t_mono,
           "deviation_over_clearance": _deviation(co, mono, t_drop),
           "cosim": _figures(co), "monolithic_fmu": _figures(mono)}
    out["ratio_cosim_to_monolithic"] = out["cosim_wall_s"] / t_mono
    if cvodes:
        t0 = time.perf_counter()
        ref = run_reference(scn, method="cvodes")
        out["cvodes_wall_s"] = time.perf_counter() - t0
        out["deviation_cvodes_over_clearance"] = _deviation(co, ref, t_drop)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", nargs="+", default=["drop", "drop_backward"])
    ap.add_argument("--stop", type=float, default=None, help="stop time (default: the scenario's)")
    ap.add_argument("--json", default=None, help="write the results to this file")
    ap.add_argument("--cvodes", action="store_true", help="also time the CVODES reference")
    args = ap.parse_args(argv)
    results = []
    for name in args.scenario:
        r = bench(name, stop=args.stop, cvodes=args.cvodes)
        results.append(r)
        print(json.dumps(r, indent=1), flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
