"""Parameter sweep speed-up: 2 local Dask worker processes vs the same points serially.

Command::

    .venv/bin/python benchmarks/bench_sweep.py [--points 16] [--stop-time 2.5] [--workers 2]
                                               [--repeat 3] [--case jeffcott|fig9-whirl]

Sweep (``--case jeffcott``, the default): the builtin Jeffcott rotor (``builtin:jeffcott``), Gauss-Seidel master,
communication step 1e-5 s, ``--stop-time`` seconds per point (2.5 s = 250 000
steps, 0.5-1 s of wall time per point here), the rotor speed swept over
``--points`` values from 100 to 1600 rad/s. Measured in the same run, each
into its own output folder (so nothing is resumed):

* ``serial``: ``sweep(..., workers=0)``, the points one after another in this
  process;
* ``dask, incl. start-up``: ``sweep(..., workers=N)``, which starts a
  ``LocalCluster`` of N worker processes, runs and closes it;
* ``dask, warm cluster``: a cluster started (and its workers' imports done)
  before the clock starts, passed as ``client=``.

``--case scale`` measures a big sweep of a cheap point instead (``--points``
points, 10 000 by default, of the Jeffcott rotor for 0.01 s at a 1e-4 s step)
on a cluster of real processes sharing nothing with the client: ``dask
scheduler`` and ``--workers`` ``dask worker`` processes started on 127.0.0.1,
each worker with an empty cache of its own. Reported: the client's resident
memory (before, peak, growth; sampled every 0.1 s), points per second, the
workers' idle time per point (``(wall x workers - sum of point times) / N``:
everything that is not running a point, scheduler, transfers, client) and the
scheduler's own cost per task (the same number of empty tasks through the
same batched submission). Command::

    .venv/bin/python benchmarks/bench_sweep.py --case scale [--points 10000] [--workers 2]

``--case fig9-whirl`` runs instead the sweep of issue 8's acceptance, the Fig. 9
scenario over 24 whirl phases x 3 amplitudes (0.05, 0.075, 0.1 mm): 72 co-simulations
of 0.3 s (``--points`` and ``--stop-time`` do not apply).

The three alternate ``--repeat`` times (medians, and minima of the first two,
reported), so that a change of load on a shared machine hits them alike.
Both must give the same metrics for every point (checked). The target is a
speed-up >= 1.7x on 2 workers (warm cluster); on a shared machine the figure
depends on what else runs (the load average is printed).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import tempfile
import time
from pathlib import Path

SCENARIO = """\
name = "bench_sweep"
[experiment]
stop_time = {stop!r}
step = 1e-5
[components.rotor]
fmu = "builtin:jeffcott"
parameters = {{ e = 1.5e-4, speed = 1000.0 }}
[outputs]
variables = ["rotor.x", "rotor.y"]
interval = 1e-4
"""


def _warm_up():
    import rotorcosim.cosim.run  # noqa: F401  (fmpy, numpy: imports a point would pay)

    return os.getpid()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=None, help="16 (10 000 for --case scale)")
    ap.add_argument("--stop-time", type=float, default=2.5)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3, help="rounds of the three runs")
    ap.add_argument("--case", choices=("jeffcott", "fig9-whirl", "scale"), default="jeffcott")
    args = ap.parse_args()
    if args.case == "scale":
        main_scale(args.points or 10_000, args.workers)
        return
    args.points = args.points or 16

    os.environ.setdefault("ROTORCOSIM_CACHE", tempfile.mkdtemp(prefix="rotorcosim-bench-"))
    import dask
    from distributed import Client, LocalCluster

    from rotorcosim.cosim.sweep import LOCAL_CLUSTER_CONFIG, read_journal, sweep

    root = Path(tempfile.mkdtemp(prefix="rotorcosim-bench-sweep-"))
    if args.case == "jeffcott":
        scn = root / "bench_sweep.toml"
        scn.write_text(SCENARIO.format(stop=args.stop_time))
        params = {"rotor.speed": f"100:1600:{args.points}"}
        warm_params = {"rotor.speed": [1000.0]}
    else:
        scn = "fig9"
        params = {"events[0].tdb.whirl_phase": [k * math.pi / 12 for k in range(24)],
                  "events[0].tdb.whirl_amplitude": [5e-5, 7.5e-5, 1e-4]}
        warm_params = {"events[0].tdb.whirl_phase": [0.0]}
    common = dict(progress=False, plot=False)

    # build the FMUs (and import everything) before any clock starts
    sweep(scn, warm_params, out_dir=root / "warmup", workers=0, **common)

    t_serial, t_warm, t_cold = [], [], []
    with dask.config.set(LOCAL_CLUSTER_CONFIG):
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=50,
                               scheduler_kwargs={"dashboard_address": ":0"})
    client = Client(cluster)
    try:
        client.run(_warm_up)
        # serial and parallel alternate, so that a change of load hits both alike
        for k in range(args.repeat):
            t0 = time.perf_counter()
            serial = sweep(scn, params, out_dir=root / f"serial{k}", workers=0, **common)
            t_serial.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            warm = sweep(scn, params, out_dir=root / f"warm{k}", client=client, **common)
            t_warm.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            cold = sweep(scn, params, out_dir=root / f"cold{k}", workers=args.workers, **common)
            t_cold.append(time.perf_counter() - t0)
    finally:
        client.close()
        cluster.close()

    def metrics(res):
        return [{k: v for k, v in r.items() if not k.endswith("wall_time_s")} for r in res.rows]

    for name, res in (("cold", cold), ("warm", warm)):  # the last pair
        assert res.complete and not res.failed, f"{name}: {res.failed}"
        assert metrics(res) == metrics(serial), f"{name}: metrics differ from the serial run"
    per_point = sorted(r["wall_time_s"] for r in serial.rows)
    busy_warm = sum(r["wall_time_s"] for r in warm.rows)
    ts, tw = statistics.median(t_serial), statistics.median(t_warm)
    if args.case == "jeffcott":
        print(f"{args.points} points x {args.stop_time} s simulated "
              f"({round(args.stop_time / 1e-5)} steps), {args.workers} worker processes, "
              f"os.cpu_count() = {os.cpu_count()}")
    else:
        print(f"fig9: {len(serial.rows)} points (24 whirl phases x 3 amplitudes), "
              f"{args.workers} worker processes, os.cpu_count() = {os.cpu_count()}")
    print(f"per point (last serial run): median {per_point[len(per_point) // 2]:.3f} s, "
          f"min {per_point[0]:.3f} s, max {per_point[-1]:.3f} s")
    print(f"{'serial':<24} {ts:7.2f} s   (runs: {', '.join(f'{t:.2f}' for t in t_serial)})")
    runs_warm = ", ".join(f"{t:.2f}" for t in t_warm)
    print(f"{'dask, warm cluster':<24} {tw:7.2f} s   (runs: {runs_warm})   speed-up {ts / tw:.2f}x (per pair: "
          f"{', '.join(f'{a / b:.2f}' for a, b in zip(t_serial, t_warm))})")
    print(f"{'fastest runs':<24} serial {min(t_serial):.2f} s, warm cluster {min(t_warm):.2f} s"
          f"   speed-up {min(t_serial) / min(t_warm):.2f}x (least disturbed by other load)")
    tc = statistics.median(t_cold)
    runs_cold = ", ".join(f"{t:.2f}" for t in t_cold)
    print(f"{'dask, incl. start-up':<24} {tc:7.2f} s   (runs: {runs_cold})   speed-up "
          f"{ts / tc:.2f}x (a new cluster started and closed by each sweep)")
    # the points' own wall time summed: above the serial sum when the cores are shared
    print(f"sum of point wall times (last pair): serial {sum(per_point):.2f} s, warm cluster "
          f"{busy_warm:.2f} s (workers busy {busy_warm / (args.workers * t_warm[-1]):.0%} "
          f"of the sweep's wall time)")
    # CPU time / wall time of the points: the share of a core each point got
    for name, res in (("serial", serial), ("warm cluster", warm)):
        recs = read_journal(res.files["journal"]).values()
        share = sum(r["cpu_time_s"] for r in recs) / sum(r["wall_time_s"] for r in recs)
        print(f"points' CPU time / wall time, {name}: {share:.0%}")
    print("metrics of every point identical to the serial run: yes")
    try:
        print(f"load average during the run: {os.getloadavg()[0]:.2f}")
    except OSError:  # pragma: no cover
        pass


CHEAP = """\
name = "bench_scale"
[experiment]
stop_time = 0.01
step = 1e-4
[components.rotor]
fmu = "builtin:jeffcott"
parameters = { e = 1.5e-4, speed = 1000.0 }
[outputs]
variables = ["rotor.x", "rotor.y"]
"""


class _Processes:
    """``dask scheduler`` and N ``dask worker`` processes on 127.0.0.1, nothing shared."""

    def __init__(self, root: Path, n_workers: int):
        import json
        import subprocess
        import sys

        dask_cli = str(Path(sys.executable).with_name("dask"))
        self.procs = []
        self.logs = []
        sched_file = root / "scheduler.json"

        def start(cmd, home: Path):
            home.mkdir(parents=True, exist_ok=True)
            env = dict(os.environ, ROTORCOSIM_CACHE=str(home / "cache"),
                       OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
            log = open(home / "log.txt", "wb")
            self.logs.append(log)
            self.procs.append(subprocess.Popen(cmd, cwd=home, env=env, stdout=log,
                                               stderr=subprocess.STDOUT,
                                               start_new_session=True))

        start([dask_cli, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
               "--scheduler-file", str(sched_file)], root / "scheduler")
        deadline = time.monotonic() + 60
        while not sched_file.exists():
            if time.monotonic() > deadline:
                raise RuntimeError("the scheduler did not start in 60 s")
            time.sleep(0.05)
        time.sleep(0.2)
        self.address = json.loads(sched_file.read_text())["address"]
        for k in range(n_workers):
            start([dask_cli, "worker", self.address, "--host", "127.0.0.1", "--nthreads", "1",
                   "--no-nanny", "--no-dashboard", "--name", f"w{k}",
                   "--local-directory", str(root / f"w{k}" / "dask")], root / f"w{k}")

    def close(self):
        import signal
        import subprocess

        for p in reversed(self.procs):
            try:
                os.killpg(p.pid, signal.SIGTERM)
                p.wait(15)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait(15)
        for log in self.logs:
            log.close()


def _noop(x):
    return x


def _rss_sampler(samples: list, stop):
    import psutil

    proc = psutil.Process()
    while not stop.is_set():
        samples.append(proc.memory_info().rss)
        stop.wait(0.1)


def main_scale(n_points: int, n_workers: int) -> None:
    """The ``--case scale`` measurement (see the module docstring)."""
    import gc
    import threading

    import psutil
    from distributed import Client

    from rotorcosim.cosim.sweep import read_journal, sweep
    from rotorcosim.cosim.sweep.ship import run_on_cluster

    root = Path(tempfile.mkdtemp(prefix="rotorcosim-bench-scale-"))
    scn = root / "bench_scale.toml"
    scn.write_text(CHEAP)
    params = {"rotor.speed": f"100:1600:{n_points}"}
    sweep(scn, {"rotor.speed": [1000.0]}, out_dir=root / "warmup", workers=0, progress=False,
          plot=False)                                    # builds the FMU, imports everything
    procs = _Processes(root / "cluster", n_workers)
    try:
        client = Client(procs.address, timeout=60)
        client.wait_for_workers(n_workers, timeout=120)
        # the workers import, fetch the FMU and run one point before the clock starts
        sweep(scn, {"rotor.speed": [1000.0, 1001.0, 1002.0, 1003.0]}, out_dir=root / "warm2",
              client=client, progress=False, plot=False)
        t0 = time.perf_counter()
        for _ in run_on_cluster(client, _noop, range(n_points)):
            pass
        t_noop = time.perf_counter() - t0
        gc.collect()
        samples: list[int] = []
        stop = threading.Event()
        base = psutil.Process().memory_info().rss
        sampler = threading.Thread(target=_rss_sampler, args=(samples, stop), daemon=True)
        sampler.start()
        t0 = time.perf_counter()
        res = sweep(scn, params, out_dir=root / "scale", client=client, progress=False,
                    plot=False)
        wall = time.perf_counter() - t0
        stop.set()
        sampler.join()
        client.close()
    finally:
        procs.close()
    assert res.complete and not res.failed, res.failed[:3]
    recs = read_journal(res.files["journal"]).values()
    busy = sum(r["wall_time_s"] for r in recs)
    peak = max(samples + [base])
    print(f"{n_points} points (builtin:jeffcott, 0.01 s at 1e-4 s: 100 steps each), "
          f"{n_workers} dask worker processes + 1 scheduler on 127.0.0.1, os.cpu_count() = "
          f"{os.cpu_count()}")
    print(f"client RSS: before {base / 2**20:.1f} MiB, peak {peak / 2**20:.1f} MiB, growth "
          f"{(peak - base) / 2**20:.1f} MiB")
    print(f"wall time {wall:.1f} s: {n_points / wall:.1f} points/s")
    print(f"point time on a worker (run_point): mean {busy / n_points * 1e3:.2f} ms")
    idle = (wall * n_workers - busy) / n_points
    print(f"workers' idle time per point: {idle * 1e3:.2f} ms "
          "(scheduler, transfers, the client's own work per point)")
    print(f"{n_points} empty tasks through the same batched submission: {t_noop:.1f} s, "
          f"{t_noop / n_points * 1e3:.2f} ms per task ({n_points / t_noop:.0f} tasks/s)")
    print(f"sweep.csv {res.files['csv'].stat().st_size / 2**20:.1f} MiB, sweep.jsonl "
          f"{res.files['journal'].stat().st_size / 2**20:.1f} MiB")
    try:
        print(f"load average: {os.getloadavg()[0]:.2f}")
    except OSError:  # pragma: no cover
        pass


if __name__ == "__main__":
    main()
