r"""Thermal spiral: 600 s of slow-time co-simulation, its stability map, the time-domain cost.

Command::

    .venv/bin/python benchmarks/bench_thermal_spiral.py [--repeat 3] [--map-speeds 200] \
        [--short]

* ``thermal_spiral`` (3 FMUs: quasi-static Table 1 rotor, revolution-averaged seal rub,
  24-mode thermal bend; 0.05 s communication step, 12 000 steps for 600 s): wall time of
  the co-simulation loop (median and minimum over ``--repeat`` runs, FMUs already built and
  cached) and of the whole ``run_scenario`` call (instantiation, result files, summary hook);
  the fitted growth and spiral rates against the dominant pole of the linear loop.
* the stability map of the same configuration over ``--map-speeds`` speeds in
  100..1000 rad/s (:func:`rotorcosim.studies.stability.stability_report`: Nyquist count,
  eq-44 bound, dominant pole and the threshold refinement). ``benchmarks/bench_thermal.py``
  times the map of the beam example rotor (``--rotor example``) and of this Table 1 rotor
  with the compliant default seal (``--rotor table1``).
* ``--short``: the full time-domain ``thermal_short`` scenario (20 us steps for 0.3 s), its
  cost per step, and the extrapolated cost of 600 s in the time domain.

BLAS runs single-threaded unless ``OPENBLAS_NUM_THREADS`` is set (see bench_thermal.py).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402


def _resolver(name, **options):
    """Builtin FMUs; the slow-time builtins straight from models/thermal/harmonic.py."""
    from rotorcosim.cosim.system import resolve_builtin_fmu
    from rotorcosim.fmus import build_fmu
    from rotorcosim.models.registry import BUILTIN, split_build_options
    from rotorcosim.models.thermal import harmonic

    if name not in BUILTIN and name in ("rotor_harmonic", "rub_mean", "rotor_fe_seal"):
        builder, model = split_build_options(options)
        return Path(build_fmu(getattr(harmonic, name)(**model), **builder))
    return resolve_builtin_fmu(name, **options)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--map-speeds", type=int, default=200)
    ap.add_argument("--short", action="store_true", help="also time thermal_short")
    args = ap.parse_args()

    from rotorcosim.cosim.run import execute_scenario, run_scenario
    from rotorcosim.cosim.loading import load_scenario
    from rotorcosim.studies.stability import loop_from_scenario, stability_report

    scn = load_scenario("thermal_spiral")
    t0 = time.perf_counter()
    execute_scenario(scn, quiet=True, fmu_resolver=_resolver)       # builds the FMUs once
    t_first = time.perf_counter() - t0
    loops, totals = [], []
    summary = None
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            r = run_scenario(scn, out_dir=out, quiet=True, fmu_resolver=_resolver)
            totals.append(time.perf_counter() - t0)
            loops.append(float(r.results.metadata["wall_time_s"]))
            summary = r.summary
    n = scn.experiment.n_steps
    sp, lin = summary["spiral"], summary["linear_pole"]
    print(f"thermal_spiral: {scn.experiment.stop_time:g} s simulated in {n} steps of "
          f"{scn.experiment.step:g} s (3 FMUs)")
    print(f"  co-simulation loop: median {statistics.median(loops):.3f} s, min {min(loops):.3f} s "
          f"({1e6 * min(loops) / n:.1f} us per step)")
    print(f"  run_scenario total (instantiate, files, summary): median "
          f"{statistics.median(totals):.2f} s; first call with FMU builds {t_first:.2f} s")
    print(f"  spiral fit: growth {sp['growth_rate_per_s']:.6g} 1/s, spiral "
          f"{sp['spiral_rate_rad_s']:.6g} rad/s; linear pole {lin['growth_rate_per_s']:.6g}, "
          f"{lin['spiral_rate_rad_s']:.6g} "
          f"(differences {abs(sp['growth_rate_per_s'] / lin['growth_rate_per_s'] - 1):.2%}, "
          f"{abs(sp['spiral_rate_rad_s'] / lin['spiral_rate_rad_s'] - 1):.2%})")
    print(f"  vibration at the seal: {1e6 * summary['vibration']['initial_amplitude_m']:.2f} um "
          f"-> {1e6 * summary['vibration']['final_amplitude_m']:.1f} um, "
          f"{sp['turns_in_window']:.2f} turns in the fit window")

    if args.map_speeds > 0:
        loop, _ = loop_from_scenario(scn)
        speeds = np.linspace(100.0, 1000.0, args.map_speeds)
        t0 = time.perf_counter()
        rec, th, m = stability_report(loop, speeds)
        t_map = time.perf_counter() - t0
        print(f"stability map of thermal_spiral's configuration, {speeds.size} speeds: "
              f"{t_map:.2f} s ({1e3 * t_map / speeds.size:.1f} ms per speed), thresholds "
              f"{np.round(th, 3).tolist()} rad/s, {int(np.sum(~m.stable))} unstable speeds, "
              f"Nyquist == pole sign: {bool(np.array_equal(m.stable, m.growth_rate < 0))}")

    if args.short:
        short = load_scenario("thermal_short")
        execute_scenario(short, quiet=True, fmu_resolver=_resolver)
        with tempfile.TemporaryDirectory() as out:
            r = run_scenario(short, out_dir=out, quiet=True, fmu_resolver=_resolver)
        wall = float(r.results.metadata["wall_time_s"])
        ns = short.experiment.n_steps
        per = wall / ns
        n600 = int(round(600.0 / short.experiment.step))
        chk = r.summary["averaging_check"]
        print(f"thermal_short: {short.experiment.stop_time:g} s in {ns} steps of "
              f"{short.experiment.step:g} s: {wall:.2f} s ({1e6 * per:.1f} us per step); "
              f"600 s in the time domain would take ~{per * n600 / 60:.0f} min "
              f"({n600:.2e} steps)")
        print(f"  averaging check: 1X vector {chk['vector_rel_diff']:.2e}, heat moment "
              f"{chk['heat_rel_diff']:.2e} relative to the slow-time components")


if __name__ == "__main__":
    main()
