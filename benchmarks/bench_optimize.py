"""Actuation optimization against the trapped rub: wall times, co-simulated checks, agreement.

Command::

    .venv/bin/python benchmarks/bench_optimize.py [--out runs/bench_optimize] [--amb]
                                                  [--engine sweep|loop] [--workers 0]
                                                  [--skip-schedule]

On the builtin Fig. 9 scenario (Table 1 rotor, 8-pole AMB with the independent
pole circuit, active TDB), measured in one run:

1. ``optimize_actuation`` for the TDB whirl, the AMB counter-force and both
   (refined formulation, describing-function AMB): wall time, IPOPT statistics
   of the starts; each optimum exported into the scenario and co-simulated
   (``recovered`` from the FMUs).
2. Prediction vs co-simulation over 24 whirl phases x 3 amplitudes (0.05, 0.075,
   0.1 mm, within the 0.1 mm stroke): 72 co-simulations; the agreement of the
   steady-state prediction with the describing-function AMB and, on the same
   co-simulations, with the AMB linearized at the centre. ``--amb`` adds the same
   for the counter-force (150, 300, 500 N).
3. ``optimize_schedule`` (20 ms horizon, 4 segments, 40 shooting intervals)
   and the co-simulation of the exported schedule.
4. ``--commands``: ``rotorcosim optimize trapped-mode`` and ``optimize schedule``
   with their full default settings on fig9, on fig9 with the AMB split into
   ``builtin:amb_controller`` + ``builtin:amb_actuator``
   (tests/optimization/scenarios/fig9_split.toml) and on fig9 with the
   controller replaced by a user PID FMU made with PythonFMU
   (tests/optimization/third_party; needs ``pythonfmu``): exit status, wall and
   CPU time of the optimizer and of the whole command, ``verification.recovered``.
   ``--only-commands`` runs this part alone.

The multi-start serial against Dask workers is timed by ``bench_multistart.py``.

Files in ``--out``: ``sweep_tdb.csv`` (and ``sweep_amb.csv``; one row per grid
point: amplitude, phase, predicted, co-simulated), ``sweep_tdb_linear.csv``,
``bench_optimize.json`` (every figure printed). The notebook
``notebooks/trapped_modes.ipynb`` draws its heat map from ``sweep_tdb.csv``.
About 3 minutes here (5 with ``--amb``); ``--engine sweep`` runs the
co-simulations through :func:`rotorcosim.cosim.sweep.sweep` (``--workers``
Dask processes, 0 = serial in this process), ``loop`` one after another.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import time
from dataclasses import replace
from pathlib import Path

import numpy as np


def _starts_summary(starts) -> dict:
    return {"starts": len(starts), "succeeded": sum(s.success for s in starts),
            "iterations_median": statistics.median(s.iterations for s in starts),
            "wall_per_start_median_s": statistics.median(s.wall_time_s for s in starts),
            "statuses": sorted({s.return_status for s in starts})}


def _sweep(kind, amps, phases, ap, ap_lin, args, out):
    from rotorcosim.optimization.actuation import Actuation, assess_actuation
    from rotorcosim.optimization.verify import compare_sweep

    def act(a, ph):
        return Actuation(a, ph) if kind == "tdb" else Actuation(counter_force=a, counter_phase=ph)

    engine = args.engine
    if engine == "sweep":
        try:
            import rotorcosim.cosim.sweep  # noqa: F401
        except ImportError:
            engine = "loop"
    import shutil

    shutil.rmtree(out / f"cosim_sweep_{kind}", ignore_errors=True)  # no resume: fresh runs
    c = compare_sweep(amps, phases, kind=kind, problem=ap, engine=engine,
                      out_dir=out / f"cosim_sweep_{kind}", workers=args.workers)
    c.write_csv(out / f"sweep_{kind}.csv")
    t0 = time.perf_counter()
    lin = np.array([[assess_actuation(ap_lin, act(a, ph), angles=180).recovers
                     for ph in phases] for a in amps])
    c_lin = replace(c, predicted=lin, prediction_wall_s=time.perf_counter() - t0)
    c_lin.write_csv(out / f"sweep_{kind}_linear.csv")
    return c, c_lin, engine


def _table(c, unit_scale, unit):
    lines = []
    for i, a in enumerate(c.amplitudes):
        p = "".join("#" if v else "." for v in c.predicted[i])
        s = "".join("#" if v else "." for v in c.cosimulated[i])
        lines.append(f"    {a * unit_scale:7.3f} {unit}  predicted {p}")
        lines.append(f"    {'':7} {' ' * len(unit)}  co-sim.   {s}")
    return "\n".join(lines)


def main() -> int:
    ap_ = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap_.add_argument("--out", default="runs/bench_optimize")
    ap_.add_argument("--amb", action="store_true", help="also sweep the AMB counter-force")
    ap_.add_argument("--engine", choices=("sweep", "loop"), default="sweep")
    ap_.add_argument("--workers", type=int, default=0)
    ap_.add_argument("--skip-schedule", action="store_true")
    ap_.add_argument("--commands", action="store_true",
                     help="also run both optimize commands on the three scenarios (part 4)")
    ap_.add_argument("--only-commands", action="store_true", help="run part 4 alone")
    args = ap_.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.only_commands:
        report = {"commands": _commands(out)}
        _write(out, report)
        return 0

    from rotorcosim.optimization.actuation import optimize_actuation
    from rotorcosim.optimization.verify import problem_from_scenario, verify_actuation

    print(f"load average {os.getloadavg()[0]:.2f} (2-core machine shared with others)")
    report: dict = {}
    t0 = time.perf_counter()
    ap = problem_from_scenario("fig9")
    ap_lin = problem_from_scenario("fig9", amb_model="linear")
    report["problem_build_s"] = time.perf_counter() - t0
    print(f"problem (fig9, refined, describing-function AMB) built in "
          f"{report['problem_build_s']:.2f} s")

    print("\n1. least-effort actuation (IPOPT, multi-start) and its co-simulation")
    report["optimize"] = {}
    for acts in ("tdb", "amb", "both"):
        r = optimize_actuation(ap, actuators=acts)
        v = verify_actuation(r.actuation)
        a = r.actuation
        report["optimize"][acts] = {
            "wall_time_s": r.wall_time_s, **_starts_summary(r.starts),
            "whirl_amplitude_m": a.whirl_amplitude, "whirl_phase_rad": a.whirl_phase,
            "counter_force_N": a.counter_force, "counter_phase_rad": a.counter_phase,
            "effort": r.effort, "predicted_recovery": r.predicted_recovery,
            "verification": v.as_dict()}
        print(f"  {acts:<5} {r.wall_time_s:6.2f} s  {len(r.starts):2d} starts "
              f"({sum(s.success for s in r.starts)} ok, median "
              f"{statistics.median(s.iterations for s in r.starts):.0f} it)  "
              f"whirl {a.whirl_amplitude * 1e6:6.2f} um @ {math.degrees(a.whirl_phase):6.1f} deg  "
              f"counter {a.counter_force:6.1f} N @ {math.degrees(a.counter_phase):6.1f} deg  "
              f"-> co-sim recovered={v.recovered} (last contact {v.last_contact_s} s)")

    phases = np.arange(24) * 2 * math.pi / 24
    print("\n2. prediction vs co-simulation, TDB whirl, 24 phases x 3 amplitudes")
    c, c_lin, engine = _sweep("tdb", [5e-5, 7.5e-5, 1e-4], phases, ap, ap_lin, args, out)
    print(f"  engine {engine}: {c.cosimulation_wall_s:.1f} s for {c.predicted.size} "
          f"co-simulations; prediction {c.prediction_wall_s:.1f} s")
    print(_table(c, 1e3, "mm") + "    (phase 0..345 deg, '#' = recovers)")
    print(f"  agreement: describing-function AMB {c.agreement:.1%}, "
          f"linearized AMB {c_lin.agreement:.1%}")
    report["sweep_tdb"] = {"agreement": c.agreement, "agreement_linear_amb": c_lin.agreement,
                           "points": int(c.predicted.size), "engine": engine,
                           "cosimulation_wall_s": c.cosimulation_wall_s,
                           "prediction_wall_s": c.prediction_wall_s,
                           "csv": str(out / "sweep_tdb.csv")}
    if args.amb:
        print("\n   AMB counter-force, 24 phases x 3 amplitudes")
        c, c_lin, engine = _sweep("amb", [150.0, 300.0, 500.0], phases, ap, ap_lin, args, out)
        print(_table(c, 1.0, "N"))
        print(f"  agreement: describing-function AMB {c.agreement:.1%}, "
              f"linearized AMB {c_lin.agreement:.1%}")
        report["sweep_amb"] = {"agreement": c.agreement, "agreement_linear_amb": c_lin.agreement,
                               "points": int(c.predicted.size), "engine": engine,
                               "cosimulation_wall_s": c.cosimulation_wall_s}

    if not args.skip_schedule:
        from rotorcosim.optimization.schedule import ScheduleOptions, optimize_schedule
        from rotorcosim.optimization.verify import scenario_with_events, verify_events

        print("\n3. actuation schedule (multiple shooting, reduced rotating-frame model)")
        opt = ScheduleOptions()
        r = optimize_schedule(ap, options=opt)
        v = verify_events(scenario_with_events("fig9", r.schedule.events()),
                          actuation_time=0.15, horizon=opt.horizon)
        s = r.schedule
        runs = ", ".join(f"{st.name}: {st.return_status}, {st.iterations} it, "
                         f"{st.wall_time_s:.1f} s" for st in r.starts)
        print(f"  {r.wall_time_s:.1f} s ({runs})")
        print(f"  start +{s.start_delay * 1e3:.2f} ms, ramp {s.ramp_time * 1e3:.2f} ms, segments "
              + ", ".join(f"{a * 1e6:.1f} um @ {math.degrees(p):.1f} deg"
                          for a, p in zip(s.whirl_amplitudes, s.whirl_phases)))
        print(f"  contact impulse over {opt.horizon * 1e3:.0f} ms: model "
              f"{r.contact_impulse_Ns:.2f} N s, co-simulation {v.contact_impulse_horizon_Ns:.2f} "
              f"N s (passive {r.passive_impulse_Ns:.2f} N s); co-sim recovered={v.recovered}")
        report["schedule"] = {"wall_time_s": r.wall_time_s, "objective": r.objective,
                              "schedule": s.as_dict(),
                              "model_contact_impulse_Ns": r.contact_impulse_Ns,
                              "passive_impulse_Ns": r.passive_impulse_Ns,
                              "starts": [{"name": st.name, "status": st.return_status,
                                          "iterations": st.iterations,
                                          "wall_time_s": st.wall_time_s} for st in r.starts],
                              "verification": v.as_dict()}
    if args.commands:
        report["commands"] = _commands(out)
    _write(out, report)
    return 0


def _write(out: Path, report: dict) -> None:
    from rotorcosim.cosim.results import atomic_write

    with atomic_write(out / "bench_optimize.json") as fh:
        json.dump(report, fh, indent=2, default=float)
    print(f"\nwritten: {out / 'bench_optimize.json'}")


def _commands(out: Path) -> list[dict]:
    """Part 4: both commands, full settings, on the three scenarios (wall and CPU times)."""
    import resource
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    sys.path.insert(0, str(root / "tests" / "optimization" / "third_party"))
    from build import fig9_user_pid

    print("\n4. rotorcosim optimize, full settings, on the three scenarios")
    scenarios = {"fig9": "fig9",
                 "fig9_split": str(root / "tests/optimization/scenarios/fig9_split.toml"),
                 "fig9_user_pid": str(fig9_user_pid(out / "user_pid"))}
    exe = Path(sys.executable).with_name("rotorcosim")
    rows = []
    for name, scn in scenarios.items():
        for cmd in ("trapped-mode", "schedule"):
            folder = out / f"{name}-{cmd}"
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            proc = subprocess.run([str(exe), "optimize", cmd, scn, "--out", str(folder),
                                   "--quiet"], capture_output=True, text=True)
            wall = time.perf_counter() - t0
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            rep = folder / ("optimization.json" if cmd == "trapped-mode" else "schedule.json")
            r = json.loads(rep.read_text()) if rep.is_file() else {}
            row = {"scenario": name, "command": cmd, "exit": proc.returncode,
                   "wall_time_s": wall, "cpu_time_s": cpu,
                   "optimizer_wall_time_s": r.get("optimizer", {}).get("wall_time_s"),
                   "recovered": r.get("verification", {}).get("recovered"),
                   "last_contact_s": r.get("verification", {}).get("last_contact_s"),
                   "load_average": os.getloadavg()[0],
                   "error": proc.stderr.strip().splitlines()[-1] if proc.returncode else None}
            rows.append(row)
            opt_s = row["optimizer_wall_time_s"]
            print(f"  {name:<14} {cmd:<13} exit {proc.returncode}  wall {wall:6.1f} s  "
                  f"cpu {cpu:6.1f} s  optimizer {opt_s if opt_s is None else round(opt_s, 1)} s"
                  f"  recovered={row['recovered']}  (load {row['load_average']:.1f})")
    return rows


if __name__ == "__main__":
    raise SystemExit(main())
