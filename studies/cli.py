"""The ``rotorcosim`` command line.

::

    rotorcosim build [COMPONENT ...] [--out DIR]   build builtin component FMUs
    rotorcosim validate FMU ...                    validate FMUs as run meets them (exit 1 on errors)
    rotorcosim info FMU                            variables, units, causality
    rotorcosim run [SCENARIO] [--out DIR]          the main job (default scenario: fig9)
    rotorcosim sweep SCENARIO --param NAME=A:B:N   parameter sweep on Dask
    rotorcosim stability [SCENARIO] [--speeds A:B:N]  thermal-bend stability map
    rotorcosim optimize trapped-mode|schedule [SCENARIO]  actuation optimization
    rotorcosim export-ssp SCENARIO OUT.ssp         export a system to SSP 1.0
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

__all__ = ["main"]

#: thread-pool sizes of the BLAS/OpenMP libraries numpy, scipy and CasADi load.
#: The package's dense algebra is small (tens of degrees of freedom: eigen- and
#: frequency-response problems of the reduced rotor, Jacobians of a few
#: hundred entries), where a BLAS pool spends more time waking and syncing its
#: threads than it saves: ``rotorcosim stability`` with a 2-thread pool took 3x
#: the CPU time (10.8 s against 3.4 s user) and 2.5x the wall time on a loaded
#: 2-core machine (``benchmarks/bench_run.py`` notes). Parallel work runs in
#: processes instead (sweep workers, one thread each). Set before numpy is
#: imported; a value already in the environment is kept.
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def pin_blas_threads() -> dict[str, str]:
    """Set :data:`BLAS_THREADS` where the environment does not; return what applies."""
    for name, value in BLAS_THREADS.items():
        os.environ.setdefault(name, value)
    return {name: os.environ[name] for name in BLAS_THREADS}


def _err(msg: str) -> int:
    print(f"rotorcosim: error: {msg}", file=sys.stderr)
    return 2


def cmd_build(args) -> int:
    from ..fmus import BuildError, build_fmu, last_build_info
    from ..models.component import ComponentError
    from ..models.registry import builtin_component, builtin_names

    names = args.components or builtin_names()
    t0 = time.perf_counter()
    for name in names:
        try:
            path = build_fmu(builtin_component(name), args.out, fmi_version=args.fmi)
        except (ComponentError, BuildError) as exc:
            return _err(str(exc))
        info = last_build_info()
        note = "cached" if info.cache_hit else f"built in {info.seconds:.1f} s"
        print(f"{path}  ({note})")
    if not args.quiet:
        print(f"{len(names)} FMU(s) in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


def cmd_validate(args) -> int:
    """Every problem with the severity ``run`` gives it and the check that found it.

    Exit 1 if some FMU has an error (``run`` would refuse it or fail on it); warnings
    alone (``run`` goes on) exit 0.
    """
    from ..fmus.validate import check_fmu

    n_bad = 0
    for fmu in args.fmus:
        problems = check_fmu(fmu)
        for p in problems:
            print(p)
        errors = sum(p.severity == "error" for p in problems)
        if errors:
            n_bad += 1
        elif problems:
            print(f"{fmu}: OK for run, {len(problems)} warning(s)")
        else:
            print(f"{fmu}: OK")
    return 1 if n_bad else 0


def cmd_info(args) -> int:
    import fmpy

    path = Path(args.fmu)
    if not path.exists():
        return _err(f"{path}: file not found")
    try:
        md = fmpy.read_model_description(str(path))
    except Exception as exc:
        return _err(f"{path}: cannot read model description: {exc}")
    print(f"model      {md.modelName}  (FMI {md.fmiVersion}, GUID {md.guid})")
    if md.description:
        print(f"           {md.description}")
    kinds = []
    if md.coSimulation:
        kinds.append("Co-Simulation")
    if md.modelExchange:
        kinds.append("Model Exchange")
    print(f"interfaces {', '.join(kinds)}")
    print(f"{'name':<28} {'causality':<10} {'variability':<11} {'type':<8} {'unit':<10} "
          f"{'start':>12}  description")
    for v in md.modelVariables:
        start = "" if v.start is None else str(v.start)
        print(f"{v.name:<28} {v.causality:<10} {v.variability:<11} {v.type:<8} "
              f"{(v.unit or ''):<10} {start:>12}  {v.description or ''}")
    return 0


def cmd_run(args) -> int:
    from .run_command import main_run

    return main_run(args)


def cmd_export_ssp(args) -> int:
    from ..cosim.loading import load_scenario
    from ..cosim.scenario import ScenarioError
    from ..cosim.ssp import export_ssd, export_ssp

    out = Path(args.out)
    if out.is_dir():
        return _err(f"{out}: is a folder; expected the path of an .ssp or .ssd file")
    try:
        scn = load_scenario(args.scenario)
        export = export_ssd if str(args.out).lower().endswith(".ssd") else export_ssp
        print(export(scn, args.out))
    except ScenarioError as exc:
        return _err(str(exc))
    except OSError as exc:
        return _err(f"{out}: cannot write ({exc.strerror or exc})")
    return 0


#: commands defined here; the others' parsers (sweep, stability, optimize) are imported
#: only when one of them (or none, for the help) is asked for
CORE_COMMANDS = ("build", "validate", "info", "run", "export-ssp")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The command line; for one of :data:`CORE_COMMANDS`, without the other modules' commands.

    ``command``: the command that will be parsed (``None``: all commands, e.g. for
    ``--help``). ``rotorcosim run`` so does not import the sweep, stability and
    optimization modules (a fifth of its start-up).
    """
    from .. import __version__

    p = argparse.ArgumentParser(
        prog="rotorcosim",
        description="FMU co-simulation of rotor/stator contact (AMB, touchdown bearings, "
                    "thermal bend).",
    )
    p.add_argument("--version", action="version", version=f"rotorcosim {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    b = sub.add_parser("build", help="build builtin component FMUs and print their paths",
                       description="Build FMI 2.0 (or, with --fmi 3, FMI 3.0) Co-Simulation "
                                   "FMUs of builtin components (all when none is named). Builds "
                                   "are cached by content hash; --out copies the FMUs into DIR "
                                   "(both versions have the same file name: use one DIR each).")
    b.add_argument("components", nargs="*", metavar="COMPONENT", help="builtin component names")
    b.add_argument("--out", metavar="DIR", help="copy the FMUs into DIR")
    b.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version of the FMUs (default 2)")
    b.add_argument("-q", "--quiet", action="store_true", help="no timing summary")
    b.set_defaults(func=cmd_build)

    v = sub.add_parser("validate", help="validate FMUs",
                       description="Validate FMUs (FMI 2.0 or 3.0) with fmpy and this "
                                   "package's own checks (units, model structure, "
                                   "instantiate/step, state rollback). Each problem is "
                                   "printed with the severity it has in `rotorcosim run` "
                                   "(error: run refuses the FMU or fails on it; warning: run "
                                   "goes on) and the check that found it ([fmpy.validation] "
                                   "or [rotorcosim: ...]). Exit status 1 if any FMU has an "
                                   "error.")
    v.add_argument("fmus", nargs="+", metavar="FMU")
    v.set_defaults(func=cmd_validate)

    i = sub.add_parser("info", help="list an FMU's variables",
                       description="Print an FMU's variables with causality, variability, "
                                   "type, unit, start value and description.")
    i.add_argument("fmu", metavar="FMU")
    i.set_defaults(func=cmd_info)

    r = sub.add_parser("run", help="run a co-simulation scenario (the main job)",
                       description="Run a scenario: a TOML file, an SSP system or a builtin "
                                   "scenario name (default: fig9). Writes results.csv, "
                                   "results.h5, summary.json (with the manifest of the run's "
                                   "files) and plots into the run folder --out, replacing an "
                                   "earlier run whole. Exit status 0 complete, 1 partial, 2 "
                                   "bad input, 130/143 interrupted (SIGINT/SIGTERM).")
    r.add_argument("scenario", nargs="?", default=None, metavar="SCENARIO")
    r.add_argument("--out", metavar="DIR", default=None,
                   help="run folder (default runs/<scenario>, runs/<scenario>-reference "
                        "with --reference, runs/<file>-ssp for an SSP file); an earlier "
                        "run there is replaced whole")
    r.add_argument("--force", action="store_true",
                   help="replace --out even if it holds files that are not a run's")
    r.add_argument("--reference", action="store_true",
                   help="run the monolithic reference model instead of the co-simulation")
    r.add_argument("--reference-method", choices=["cvodes", "fmu"], default="cvodes",
                   help="integration of --reference: cvodes (variable-step BDF, default) or fmu "
                        "(the composed model as one RK4 FMU at the scenario's step)")
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    r.add_argument("--no-plots", action="store_true",
                   help="no figures (neither the [plots] table's nor the summary hook's): "
                        "results.csv, results.h5 and summary.json only")
    r.add_argument("--plot-renderer", choices=["pillow", "matplotlib"], default="pillow",
                   help="what draws the [plots] figures: pillow (default, a fraction of "
                        "matplotlib's time) or matplotlib (the same figures as "
                        "rotorcosim.cosim.plots returns them)")
    r.add_argument("--step", type=float, default=None, metavar="SECONDS",
                   help="communication step (replaces the scenario's; required for an SSP "
                        "system that does not carry one)")
    r.add_argument("--engine", choices=["compiled", "python"], default=None,
                   help="inner loop of the fixed-step masters: compiled C (default where "
                        "possible) or the Python reference loop")
    r.set_defaults(func=cmd_run)

    e = sub.add_parser("export-ssp", help="export a scenario's system to SSP 1.0",
                       description="Write a scenario's system as an SSP 1.0 archive (.ssp, with "
                                   "the FMUs) or a bare SystemStructure description (.ssd).")
    e.add_argument("scenario", metavar="SCENARIO", help="TOML path or builtin scenario name")
    e.add_argument("out", metavar="OUT", help="output .ssp or .ssd path")
    e.set_defaults(func=cmd_export_ssp)

    if command in CORE_COMMANDS:
        return p
    from ..cosim.sweep import add_sweep_parser
    from .stability import add_stability_parser

    add_sweep_parser(sub)
    add_stability_parser(sub)
    from ..optimization.cli import add_optimize_parser

    add_optimize_parser(sub)
    return p


def _figure_worker(command: str | None, words: list[str]):
    """For ``rotorcosim run`` with figures: the figure process, forked before the imports.

    It imports the figure code while this process imports the engine and runs
    (:mod:`~rotorcosim.cosim.figure_worker`); ``None`` for any other command.
    """
    if command != "run" or any(w in ("--no-plots", "-h", "--help") for w in words):
        return None
    from ..cosim.figure_worker import FigureWorker

    return FigureWorker(renderer=_plot_renderer(words))


def _plot_renderer(words: list[str]) -> str:
    """The ``--plot-renderer`` of a command line not parsed yet (the last one given)."""
    renderer = "pillow"
    for k, w in enumerate(words):
        if w == "--plot-renderer" and k + 1 < len(words):
            renderer = words[k + 1]
        elif w.startswith("--plot-renderer="):
            renderer = w.partition("=")[2]
    return renderer


#: commands after which the console script leaves at once (:func:`entry`): what they
#: write is complete and closed when they return, and nothing they start outlives them
QUICK_EXIT = ("run",)


def _command(words: list[str]) -> str | None:
    return next((w for w in words if not w.startswith("-")), None)


def entry() -> None:
    """The ``rotorcosim`` console script: :func:`main`, then exit with its status.

    After a command of :data:`QUICK_EXIT` the process ends with ``os._exit`` once
    the standard streams and the logging handlers are flushed: the interpreter's
    teardown (releasing every module and object of numpy, CasADi, h5py and fmpy)
    costs tens of milliseconds and writes nothing.
    """
    code = main()
    if _command(sys.argv[1:]) in QUICK_EXIT:
        if "logging" in sys.modules:
            sys.modules["logging"].shutdown()
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError):  # the reader went away, or the stream is closed
                pass
        os._exit(code)
    sys.exit(code)


def main(argv: list[str] | None = None) -> int:
    pin_blas_threads()
    words = sys.argv[1:] if argv is None else argv
    command = _command(words)
    worker = _figure_worker(command, words)
    try:
        return _main(argv, command, worker)
    finally:
        if worker is not None:
            worker.abort()


def _main(argv, command, worker) -> int:
    parser = build_parser(command)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    if worker is not None:
        args.figure_worker = worker
    try:
        return args.func(args)
    except KeyboardInterrupt:
        return _err("interrupted")
    except BrokenPipeError:
        # the reader went away (``rotorcosim info X.fmu | head``): stop quietly, and keep
        # Python from complaining about the unflushed stdout at exit
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 128 + 13  # as if killed by SIGPIPE, like other command-line tools


if __name__ == "__main__":  # pragma: no cover
    entry()
