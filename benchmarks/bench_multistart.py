"""Multi-start actuation optimization: serial against local Dask workers, each in its own process.

``optimize_actuation`` (fig9, both actuators) is timed in fresh child
processes, so neither side inherits the other's caches, built solvers or
threads:

* ``serial``: the plain call, in a process with no cluster (what
  ``rotorcosim optimize trapped-mode`` does without ``--workers``);
* ``pool``: the same call with ``starts_map`` a ``LocalPool`` of
  ``--workers`` processes (what ``--workers`` does);
* ``dask``: the same call with ``starts_map=ClusterMap(client)`` on a
  ``LocalCluster`` of ``--workers`` processes (what ``--scheduler`` does on a
  cluster);

  both back-ends are started and warmed before the clock starts (worker
  start-up and the round trip of an empty task are reported apart);
* ``pair`` (``--ceiling``): two serial children at the same moment. Their
  throughput against one alone is what the machine gives two independent
  solvers (shared caches, memory bandwidth, the hypervisor), the ceiling of
  any spreading over its cores.

Each case runs ``--repeat`` times, serial and the back-ends of ``--back-ends``
in turn (the order rotating); the table
gives medians, the speed-up of the medians, and Amdahl's bound: the serial
time over its serial remainder plus its first-pass solves split over the
workers. The remainder is everything but those solves: the exchange passes,
the final assessment, and the bounce threshold grid and the starts' initial
points, which are spread too (so a spread run can beat the bound).
Every spread optimum is compared bit for bit with the serial one.

Command::

    .venv/bin/python benchmarks/bench_multistart.py                      # 6 and 12, 3 repeats
    .venv/bin/python benchmarks/bench_multistart.py --back-ends pool,dask  # both back-ends
    .venv/bin/python benchmarks/bench_multistart.py --phase-starts 6 --repeat 1 --ceiling

Writes ``runs/bench_multistart/bench_multistart.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _optimize(k: int, starts_map=None) -> dict:
    from rotorcosim.optimization.actuation import ActuationOptions, optimize_actuation
    from rotorcosim.optimization.verify import problem_from_scenario

    ap = problem_from_scenario("fig9")
    c0 = time.process_time()
    r = optimize_actuation(ap, actuators="both", options=ActuationOptions(phase_starts=k),
                           starts_map=starts_map)
    first = k * len(range(0, k, 2))
    solves = [s.wall_time_s for s in r.starts]
    return {"wall_s": r.wall_time_s, "client_cpu_s": time.process_time() - c0,
            "solves_s": solves, "first_pass": first, "exchange_solves": len(solves) - first,
            "optimum": [repr(v) for v in r.actuation.vector()], "effort": repr(r.effort),
            "angles": len(r.angles_rad)}


def child(mode: str, k: int, workers: int) -> None:
    """One measurement in this (fresh) process; prints one JSON line."""
    if mode == "serial":
        out = _optimize(k)
    elif mode == "pool":
        from rotorcosim.optimization.distributed import LocalPool

        t0 = time.perf_counter()
        with LocalPool(workers) as pool:
            pool(abs, range(4))                       # started and imported
            startup = time.perf_counter() - t0
            t0 = time.perf_counter()
            pool(abs, range(200))
            empty = (time.perf_counter() - t0) / 200
            out = _optimize(k, pool)
        out.update(startup_s=startup, empty_task_s=empty)
    else:
        from rotorcosim.cosim.sweep.ship import open_client
        from rotorcosim.optimization.distributed import ClusterMap

        t0 = time.perf_counter()
        with open_client(workers=workers) as (client, _local):
            client.wait_for_workers(workers)
            startup = time.perf_counter() - t0
            cmap = ClusterMap(client)
            cmap(abs, range(4))                       # warm the connections
            t0 = time.perf_counter()
            cmap(abs, range(200))
            empty = (time.perf_counter() - t0) / 200
            out = _optimize(k, cmap)
        out.update(startup_s=startup, empty_task_s=empty)
    out["load_after"] = os.getloadavg()[0]
    print(json.dumps(out))


def _spawn(mode: str, k: int, workers: int) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, __file__, "--child", mode, str(k), str(workers)],
                            stdout=subprocess.PIPE, text=True)


def _result(p: subprocess.Popen, mode: str) -> dict:
    text, _ = p.communicate()
    if p.returncode != 0:
        raise SystemExit(f"bench_multistart: the {mode} child failed (exit {p.returncode})")
    return json.loads(text.strip().splitlines()[-1])


def _run(mode: str, k: int, workers: int) -> dict:
    return _result(_spawn(mode, k, workers), mode)


def _case(k: int, workers: int, repeat: int, ceiling: bool, back_ends: list[str]) -> dict:
    modes = ["serial", *back_ends]
    runs: dict[str, list[dict]] = {m: [] for m in modes}
    for i in range(repeat):
        for mode in modes[i % len(modes):] + modes[:i % len(modes)]:
            runs[mode].append(_run(mode, k, workers))
    serial = runs["serial"]
    s_wall = statistics.median(r["wall_s"] for r in serial)
    first = serial[0]["first_pass"]
    bounds = [r["wall_s"] / (r["wall_s"] - sum(r["solves_s"][:first])
                             + sum(r["solves_s"][:first]) / workers) for r in serial]
    row = {"phase_starts": k, "first_pass_starts": first,
           "exchange_solves": serial[0]["exchange_solves"], "angles": serial[0]["angles"],
           "serial_s": [r["wall_s"] for r in serial], "serial_median_s": s_wall,
           "speedup_bound": statistics.median(bounds),
           "serial_remainder_s": statistics.median(r["wall_s"] - sum(r["solves_s"][:first])
                                                   for r in serial),
           "solve_median_serial_s": statistics.median(
               v for r in serial for v in r["solves_s"][:first]),
           "back_ends": {}}
    for mode in back_ends:
        spread = runs[mode]
        w_wall = statistics.median(r["wall_s"] for r in spread)
        row["back_ends"][mode] = {
            "spread_s": [r["wall_s"] for r in spread], "spread_median_s": w_wall,
            "speedup": s_wall / w_wall,
            "solve_median_spread_s": statistics.median(
                v for r in spread for v in r["solves_s"][:first]),
            "identical_optimum": all(r["optimum"] == serial[0]["optimum"]
                                     and r["effort"] == serial[0]["effort"]
                                     for r in serial + spread),
            "worker_startup_s": statistics.median(r["startup_s"] for r in spread),
            "empty_task_ms": 1e3 * statistics.median(r["empty_task_s"] for r in spread)}
    row["load_after"] = [r["load_after"] for m in modes for r in runs[m]]
    if ceiling:
        a, b = _spawn("serial", k, workers), _spawn("serial", k, workers)
        pair = [_result(a, "serial"), _result(b, "serial")]
        row["pair_s"] = [r["wall_s"] for r in pair]
        row["pair_throughput"] = 2 * s_wall / max(row["pair_s"])
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--phase-starts", default="6,12", metavar="K,K",
                    help="ActuationOptions.phase_starts to time (default 6,12: 18 and 72 starts)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--back-ends", default="pool", metavar="B,B",
                    help="pool (--workers), dask (--scheduler) or both (default: pool)")
    ap.add_argument("--ceiling", action="store_true",
                    help="also run two serial children at once (the machine's ceiling)")
    ap.add_argument("--out", default="runs/bench_multistart")
    ap.add_argument("--child", nargs=3, metavar=("MODE", "K", "WORKERS"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child[0], int(args.child[1]), int(args.child[2]))
        return 0
    try:
        ks = [int(v) for v in args.phase_starts.split(",")]
    except ValueError:
        raise SystemExit(f"--phase-starts: expected integers separated by commas, found "
                         f"{args.phase_starts!r}") from None
    back_ends = args.back_ends.split(",")
    if not back_ends or any(b not in ("pool", "dask") for b in back_ends):
        raise SystemExit(f"--back-ends: expected pool, dask or both, found {args.back_ends!r}")
    print(f"load average before: {os.getloadavg()}; {os.cpu_count()} cores; "
          f"{args.workers} workers; medians of {args.repeat}")
    rows = []
    for k in ks:
        row = _case(k, args.workers, args.repeat, args.ceiling, back_ends)
        rows.append(row)
        extra = (f"; two serial at once x{row['pair_throughput']:.2f} throughput"
                 if "pair_throughput" in row else "")
        print(f"phase_starts {k:2d} ({row['first_pass_starts']} starts + "
              f"{row['exchange_solves']} exchange solves): serial {row['serial_median_s']:.2f} s "
              f"(bound x{row['speedup_bound']:.2f}; remainder {row['serial_remainder_s']:.2f} s; "
              f"median solve {row['solve_median_serial_s']:.3f} s){extra}")
        for mode, b in row["back_ends"].items():
            print(f"    {mode}: {b['spread_median_s']:.2f} s -> x{b['speedup']:.2f} (median solve "
                  f"{b['solve_median_spread_s']:.3f} s; identical optimum "
                  f"{b['identical_optimum']}; start-up {b['worker_startup_s']:.2f} s)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_multistart.json").write_text(json.dumps({"cases": rows}, indent=2) + "\n")
    print(f"load average after: {os.getloadavg()}; written: {out / 'bench_multistart.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
