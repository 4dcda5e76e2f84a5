"""Robust trapped-mode actuation on Fig. 9 over 9 plausible models, margins co-simulated.

Command::

    .venv/bin/python benchmarks/bench_robust.py [--out runs/bench_robust] [--workers 2]
                                                [--margin 1.2] [--phase-window 30]
                                                [--amplitudes 0.6:1:9] [--phases=-50:50:11]

Writes the builtin Fig. 9 scenario with an ``[optimization.uncertainty]`` table
(AMB ``pole_model`` in {independent, coupled, horseshoe} x TDB contact stiffness
x {0.5, 1, 2}: 9 variants) into ``--out`` and runs ``rotorcosim optimize
trapped-mode --robust`` on it with ``--workers`` local worker processes (a
process pool for the solves, a local Dask cluster for the sweep; the nominal optimum, the robust optimum over the 9 models, the verification
sweep: 9 x amplitudes x phases co-simulations). Prints the wall and CPU time of
the command and of its parts, the load average before and after, the robust
actuation and, per variant, recovery, last contact, amplitude margin and phase
window (``optimization.json``'s ``robustness``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import sys
import time
from pathlib import Path

TABLE = """[optimization.uncertainty]
"amb.pole_model" = ["independent", "coupled", "horseshoe"]
"tdb.contact_stiffness" = { factors = [0.5, 1.0, 2.0] }

"""


def _cpu() -> float:
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/bench_robust")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--margin", default="1.2")
    ap.add_argument("--phase-window", default="30")
    ap.add_argument("--amplitudes", default="0.6:1:9")
    ap.add_argument("--phases", default="-50:50:11")
    a = ap.parse_args(argv)
    from rotorcosim.cosim.loading import load_scenario
    from rotorcosim.optimization.cli import add_optimize_parser

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    text = load_scenario("fig9").text
    scn = out / "fig9_uncertain.toml"
    scn.write_text(text.replace("[summary]", TABLE + "[summary]"))
    p = argparse.ArgumentParser(prog="rotorcosim")
    add_optimize_parser(p.add_subparsers(dest="command"))
    args = p.parse_args(["optimize", "trapped-mode", str(scn), "--out", str(out / "result"),
                         "--robust", "--robust-margin", a.margin,
                         "--robust-phase-window", a.phase_window,
                         f"--robust-amplitudes={a.amplitudes}", f"--robust-phases={a.phases}",
                         "--workers", str(a.workers)])
    load0 = os.getloadavg()
    t0, c0 = time.perf_counter(), _cpu()
    rc = args.func(args)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    load1 = os.getloadavg()
    print(f"\nexit {rc}; wall {wall:.1f} s, CPU {cpu:.1f} s (this process and its finished "
          f"children); load average {load0[0]:.2f} before, {load1[0]:.2f} after "
          f"(1 min; {os.cpu_count()} cores, shared machine)")
    path = out / "result" / "optimization.json"
    if not path.exists():
        return rc
    r = json.loads(path.read_text())
    rob = r["robustness"]
    n, ra = r["actuation"], rob["actuation"]
    print(f"nominal optimum: {n['tdb_whirl_amplitude_m'] * 1e6:.2f} um at "
          f"{math.degrees(n['tdb_whirl_phase_rad']):.1f} deg (optimizer "
          f"{r['optimizer']['wall_time_s']:.1f} s)")
    print(f"robust optimum:  {ra['tdb_whirl_amplitude_m'] * 1e6:.2f} um at "
          f"{math.degrees(ra['tdb_whirl_phase_rad']):.1f} deg (optimizer "
          f"{rob['optimizer']['wall_time_s']:.1f} s, {rob['optimizer']['blocks']} blocks, "
          f"{len(rob['optimizer']['starts'])} solves); verification sweep "
          f"{rob.get('sweep_wall_time_s', math.nan):.1f} s")
    print("| variant | recovered | last contact (s) | amplitude margin | phase window (deg) | "
          "width (deg) |")
    print("|---|---|---|---|---|---|")
    for v in rob.get("variants", []):
        w = v["phase_window_deg"]
        am = v["amplitude_margin"]
        print(f"| {v['name']} | {v['recovered']} | {v['last_contact_s']} | "
              f"{'-' if am is None else f'{am:.3f}'}{' (grid edge)' if v['amplitude_margin_at_grid_edge'] else ''} | "
              f"{'-' if w is None else f'{w[0]:.1f} .. {w[1]:.1f}'}"
              f"{' (grid edge)' if v['phase_window_at_grid_edge'] else ''} | "
              f"{'-' if w is None else f'{w[1] - w[0]:.0f}'} |")
    print(f"all recovered: {rob.get('all_recovered')}; margins met: {rob.get('margins_met')}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
