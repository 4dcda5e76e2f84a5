"""End-to-end cost of ``rotorcosim run``: phase breakdown and the three whole-process figures.

Each measurement runs in a fresh subprocess (FMUs already in the cache: one
warm-up run first), repeated ``--repeat`` times; the medians are printed.

1. **Phase breakdown** of ``fig9`` and ``thermal_spiral``, timed inside the
   child around the functions :func:`rotorcosim.cosim.run.run_scenario` calls:
   ``import`` (the command line's modules), ``setup`` (scenario, FMU lookup,
   instantiation), ``loop`` (:meth:`Execution.run`), ``write`` (results.h5, and
   results.csv as far as it is not written on another core meanwhile), ``summary`` (signal statistics and the scenario's summary hook),
   ``plots`` (the PNGs) and the rest (summary.json, printing).
2. **Fixed cost**: the whole process of a 100-step fig9 (summary and plots
   included) over the whole process of ``python -c "import numpy, fmpy"``;
   goal <= 3.5.
3. **Cost per simulated second** of fig9: (wall(1.2 s) - wall(0.3 s)) / 0.9;
   goal <= 0.8 s.
4. **Memory**: peak RSS of the 1.2 s run minus that of the 0.3 s run (``wait4``
   rusage of each child); goal <= 5 MB.
5. **What the figures cost** (this checkout): the 100-step run with
   ``--no-plots``, and with ``--plot-renderer matplotlib`` (the same figures
   drawn by matplotlib instead of Pillow), both over the same base.

Before measuring, the package's modules are byte-compiled for each interpreter
measured (:func:`compile_package`), as an installed package has them: where
``PYTHONDONTWRITEBYTECODE`` is set (as on the machines this was measured on), an
editable checkout would otherwise compile every module of the package again on
every run (50-75 ms of a fig9 run).

Command::

    .venv/bin/python benchmarks/bench_run.py              # about 2 minutes on 2 cores
    .venv/bin/python benchmarks/bench_run.py --repeat 1   # one sample each
    .venv/bin/python benchmarks/bench_run.py --other ../old/.venv/bin/python  # before/after
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PHASES = ("import", "setup", "loop", "write", "summary", "plots", "rest")


def child_phases(scenario: str, out: str) -> None:
    """Run ``scenario`` in this process and print the phase times as JSON."""
    marks: dict[str, float] = {}
    spent = {k: 0.0 for k in PHASES}
    t0 = time.perf_counter()
    from rotorcosim.studies import cli  # noqa: F401  (what the command imports)
    from rotorcosim.cosim import execution, run as run_mod

    spent["import"] = time.perf_counter() - t0

    def timed(fn, phase):
        def wrapper(*a, **k):
            t = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                spent[phase] += time.perf_counter() - t
        return wrapper

    loop = execution.Execution.run

    def run_loop(self, *a, **k):
        marks.setdefault("loop_start", time.perf_counter())
        t = time.perf_counter()
        try:
            return loop(self, *a, **k)
        finally:
            spent["loop"] += time.perf_counter() - t
            marks["loop_end"] = time.perf_counter()

    execution.Execution.run = run_loop
    for name in ("write_csv", "write_csv_aside", "write_hdf5"):  # as far as the version has them
        if hasattr(run_mod, name):
            setattr(run_mod, name, timed(getattr(run_mod, name), "write"))
    from rotorcosim.cosim import results as results_mod

    if hasattr(results_mod, "CsvWrite"):  # the wait for a CSV written on another core
        results_mod.CsvWrite.wait = timed(results_mod.CsvWrite.wait, "write")
    run_mod.signal_statistics = timed(run_mod.signal_statistics, "summary")
    hook_of = run_mod._summary_hook
    run_mod._summary_hook = lambda scn: (None if (h := hook_of(scn)) is None
                                         else timed(h, "summary"))
    summary_json = run_mod.write_summary

    def write_summary(*a, **k):
        marks["summary_json"] = time.perf_counter()
        return summary_json(*a, **k)

    run_mod.write_summary = write_summary
    from rotorcosim.cosim import runfolder as runfolder_mod

    if hasattr(runfolder_mod, "write_summary"):  # summary.json written by RunFolder.commit
        runfolder_mod.write_summary = write_summary
    from rotorcosim.studies.run_command import main_run

    t1 = time.perf_counter()
    with open(os.devnull, "w") as null:
        stdout, sys.stdout = sys.stdout, null
        try:
            rc = main_run(argparse.Namespace(scenario=scenario, out=out, quiet=True))
        finally:
            sys.stdout = stdout
    t2 = time.perf_counter()
    spent["setup"] = marks["loop_start"] - t1
    after_loop = marks["summary_json"] - marks["loop_end"]
    spent["plots"] = after_loop - spent["write"] - spent["summary"]
    spent["rest"] = t2 - marks["summary_json"]
    print(json.dumps({"rc": rc, "phases": spent}))


_PACKAGES = ("rotorcosim", "rotorcosim.models", "rotorcosim.fmus", "rotorcosim.cosim",
             "rotorcosim.optimization", "rotorcosim.studies")


def compile_package(python: str) -> None:
    """Write the bytecode of the rotorcosim package that ``python`` imports."""
    code = ("import compileall, importlib, sys\n"
            f"dirs = {{p for n in {_PACKAGES!r} for p in importlib.import_module(n).__path__}}\n"
            "sys.exit(0 if all(compileall.compile_dir(d, quiet=1) for d in sorted(dirs)) "
            "else 1)\n")
    subprocess.run([python, "-c", code], check=True)


def _phases(scenario: str, folder: Path, python: str = sys.executable) -> dict:
    out = subprocess.run([python, __file__, "--child", scenario, str(folder / "out")],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["phases"]


def _process(cmd: list[str]) -> tuple[float, float, float]:
    """(wall seconds, peak RSS in MB, CPU seconds user + system) of one child process."""
    t = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    p.returncode = os.waitstatus_to_exitcode(status)
    err = p.stderr.read().decode()
    p.stderr.close()
    if p.returncode not in (0, 1):
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {err[-2000:]}")
    return wall, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime


def fig9_file(folder: Path, stop: float, python: str = sys.executable,
              label: str = "this") -> Path:
    """The builtin fig9 scenario of ``python``'s checkout with ``stop_time`` replaced.

    Each checkout runs its own fig9 (its build options may differ); the event at
    0.15 s is left out of a run that ends before it.
    """
    text = subprocess.run(
        [python, "-c", "from rotorcosim.cosim.loading import load_scenario; "
                       "print(load_scenario('fig9').text, end='')"],
        capture_output=True, text=True, check=True).stdout
    text, n = re.subn(r"(?m)^stop_time = .*$", f"stop_time = {stop!r}", text)
    if n != 1:
        raise RuntimeError("fig9.toml: expected one 'stop_time =' line")
    if stop < 0.15:  # the actuation event at 0.15 s lies beyond a short run
        text, n = re.subn(r"(?m)^\[\[events\]\]\ntime = .*\nset = .*\n", "", text)
        if n != 1:
            raise RuntimeError("fig9.toml: expected one [[events]] table (time, set)")
    path = folder / f"fig9_{label}_{stop:g}.toml"
    path.write_text(text)
    return path


def _goals(label: str, samples: dict, repeat: int) -> None:
    """Print the whole-process medians and the goal figures of one checkout."""
    wall = {k: statistics.median(x[0] for x in v) for k, v in samples.items()}
    rss = {k: statistics.median(x[1] for x in v) for k, v in samples.items()}
    cpu = {k: statistics.median(x[2] for x in v) for k, v in samples.items()}
    fixed = wall["100 steps"] / wall["base"]
    per_s = (wall["1.2 s"] - wall["0.3 s"]) / 0.9
    growth = rss["1.2 s"] - rss["0.3 s"]
    print(f"\n{label}: whole process, median of {repeat} (wall s / peak RSS MB / CPU s; "
          "CPU time depends less on the load of a shared machine):")
    for k in samples:
        print(f"  {k:<22}{wall[k]:8.3f} s {rss[k]:8.1f} MB {cpu[k]:8.3f} s CPU")
    print(f"{label}: goals (wall time; in CPU time in brackets):")
    print(f"  fixed cost            {fixed:6.2f} x import numpy, fmpy   (goal <= 3.5)"
          f"   [{cpu['100 steps'] / cpu['base']:.2f} x]")
    print(f"  cost per simulated s  {per_s:6.3f} s                      (goal <= 0.8)"
          f"   [{(cpu['1.2 s'] - cpu['0.3 s']) / 0.9:.3f} s]")
    print(f"  memory 1.2 s - 0.3 s  {growth:6.1f} MB                     (goal <= 5)")
    print(f"  whole fig9 (0.3 s)    {wall['0.3 s']:6.3f} s                      "
          "(goal <= 1.0 on a quiet machine)")
    if "100 steps, matplotlib" in wall:
        print(f"{label}: what the figures cost (over the same base):")
        for k in ("100 steps, --no-plots", "100 steps, matplotlib"):
            print(f"  {k:<22}{wall[k] / wall['base']:6.2f} x   [{cpu[k] / cpu['base']:.2f} x CPU]")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--other", metavar="PYTHON",
                    help="also measure the checkout this interpreter imports (e.g. an "
                         "earlier release's .venv/bin/python), interleaved with this one")
    ap.add_argument("--child", nargs=2, metavar=("SCENARIO", "OUT"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        child_phases(*args.child)
        return 0
    pythons = {"this": sys.executable}
    if args.other:
        pythons["other"] = args.other
    with tempfile.TemporaryDirectory(prefix="bench-run-") as tmp:
        folder = Path(tmp)
        stops = {"100 steps": 1e-3, "0.3 s": 0.3, "1.2 s": 1.2}
        runs_of = {k: {name: fig9_file(folder, stop, py, k) for name, stop in stops.items()}
                   for k, py in pythons.items()}
        cmds = {k: [str(Path(py).with_name("rotorcosim")), "run"] for k, py in pythons.items()}
        for py in pythons.values():
            compile_package(py)
        for label, cmd in cmds.items():
            _process(cmd + [str(runs_of[label]["100 steps"]), "--out", str(folder / "warm"),
                            "-q"])
        print(f"machine load (uptime): {os.getloadavg()}; cores: {os.cpu_count()}")
        for label, py in pythons.items():
            print(f"  {label}: {py}")
        print(f"\nphase breakdown, seconds (median of {args.repeat}):")
        print(f"  {'scenario':<22}" + "".join(f"{p:>9}" for p in PHASES) + f"{'total':>9}")
        for scn in ("fig9", "thermal_spiral"):
            runs: dict[str, list[dict]] = {k: [] for k in pythons}
            for _ in range(args.repeat):
                for label, py in pythons.items():
                    runs[label].append(_phases(scn, folder, py))
            for label, rs in runs.items():
                med = {p: statistics.median(r[p] for r in rs) for p in PHASES}
                total = statistics.median(sum(r.values()) for r in rs)
                print(f"  {scn + ' (' + label + ')':<22}"
                      + "".join(f"{med[p]:9.3f}" for p in PHASES) + f"{total:9.3f}")
        samples = {k: {s: [] for s in ("base", *runs_of[k])} for k in pythons}
        samples["this"].update({"100 steps, --no-plots": [], "100 steps, matplotlib": []})
        for _ in range(args.repeat):  # interleaved, so slow spells of the machine hit all
            for label in pythons:
                samples[label]["base"].append(
                    _process([sys.executable, "-c", "import numpy, fmpy"]))
                for name, path in runs_of[label].items():
                    samples[label][name].append(_process(
                        cmds[label] + [str(path), "--out", str(folder / "o"), "-q"]))
            samples["this"]["100 steps, --no-plots"].append(_process(
                cmds["this"] + [str(runs_of["this"]["100 steps"]), "--out", str(folder / "o"),
                                "-q", "--no-plots"]))
            samples["this"]["100 steps, matplotlib"].append(_process(
                cmds["this"] + [str(runs_of["this"]["100 steps"]), "--out", str(folder / "o"),
                                "-q", "--plot-renderer", "matplotlib"]))
        for label in pythons:
            _goals(label, samples[label], args.repeat)
        print(f"machine load after (uptime): {os.getloadavg()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
