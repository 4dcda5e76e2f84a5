"""Running a scenario: :func:`run_scenario` for files, :func:`execute_scenario` in memory.

:func:`run_scenario` loads and validates the scenario, checks and locks the
output folder, builds/resolves and instantiates every FMU, runs, and writes the
run's files (results.csv, results.h5, summary.json, plots) into a temporary
folder that is moved into place whole
(:class:`~rotorcosim.cosim.runfolder.RunFolder`). The rows go to disk in chunks
while the loop runs (:mod:`.stored`), so a run's memory does not grow with
simulated time. The loop itself is :class:`~rotorcosim.cosim.execution.Execution`.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import importlib
import inspect
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal, Mapping, Sequence

from .execution import Execution, ExecutionReport, _metadata, _results, simulate
from .figure_worker import FigureWorker
from .figures import RENDERERS, check_renderer
from .loading import load_scenario
from .master.base import ENGINES, Engine, MasterAlgorithm
from .master.events import EventSchedule
from .master.factory import algorithm_from_spec
from .observers import Observer, StreamingObserver, TimeSeriesObserver
from .runfolder import RunFolder, RunFolderError, blocked_signals
from .results import (
    CsvStream,
    Hdf5Stream,
    Results,
    read_hdf5,
    signal_statistics,
    write_csv_aside,
    write_hdf5,
    write_summary,
)
from .stored import ColumnSpool, SpooledResults, StoredResults
from .scenario import Scenario, ScenarioError
from .slaves import Slave
from .system import System

__all__ = ["Execution", "ExecutionReport", "RunResult", "simulate", "run_scenario",
           "execute_scenario", "with_engine", "RunInterrupted", "RunFolderError"]

log = logging.getLogger("rotorcosim.cosim")


# ---------------------------------------------------------------------------
# scenario files


@dataclass
class RunResult:
    """Outcome of :func:`run_scenario`.

    ``results`` reads its columns from the run folder's ``results.h5`` when
    asked for (:class:`~rotorcosim.cosim.stored.StoredResults`). With
    ``[outputs] stream = true`` the rows went to the files during the run:
    ``results`` then has no rows (but the metadata, ``partial`` and
    ``error``); :meth:`load` reads them back.
    """

    scenario: Scenario
    results: Results
    out_dir: Path
    files: dict[str, Path]
    summary: dict[str, Any]
    #: what the scenario's summary hook returned (also merged into ``summary``)
    figures: dict[str, Any] = field(default_factory=dict)

    @property
    def partial(self) -> bool:
        return self.results.partial

    @property
    def streamed(self) -> bool:
        """The rows went to the files during the run (``results`` then holds none)."""
        return bool(self.results.metadata.get("streamed", False)) and not len(self.results)

    def load(self) -> Results:
        """The recorded rows, read back from ``results.h5``."""
        return read_hdf5(self.files["hdf5"])

    @property
    def error(self) -> str | None:
        return self.results.error


#: summary-hook modules of earlier releases and where they live now
_MOVED_HOOKS = {"rotorcosim.cosim.fig9": "rotorcosim.studies.fig9",
                "rotorcosim.cosim.spiral": "rotorcosim.studies.spiral"}


def _summary_hook(scenario: Scenario) -> Callable[..., Mapping[str, Any]] | None:
    if scenario.summary is None:
        return None
    mod_name, _, fn_name = scenario.summary.function.partition(":")
    if mod_name in _MOVED_HOOKS:
        log.warning("%s: summary.function %r moved to %r; the old path will stop working "
                    "in the next release", scenario.origin, mod_name, _MOVED_HOOKS[mod_name])
        mod_name = _MOVED_HOOKS[mod_name]
    try:
        mod = importlib.import_module(mod_name)
    except ImportError as exc:
        raise scenario.error("summary.function", f"cannot import {mod_name!r} ({exc})") from None
    fn = getattr(mod, fn_name, None)
    if not callable(fn):
        raise scenario.error("summary.function", f"{mod_name} has no function {fn_name!r}")
    return fn


def _algorithm(scenario: Scenario) -> MasterAlgorithm:
    try:
        return algorithm_from_spec(scenario.experiment)
    except ValueError as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise scenario.error("experiment", str(exc)) from None


def with_engine(scenario: Scenario, engine: Engine | None) -> Scenario:
    """``scenario`` with ``[experiment] engine`` replaced (``None``: unchanged).

    Raises
    ------
    ScenarioError
        For an unknown engine, or ``"compiled"`` with a master that runs only
        in Python (iterative coupling, adaptive steps, parallel stepping).

    Example
    -------
    >>> from rotorcosim.cosim.loading import load_scenario
    >>> with_engine(load_scenario("jeffcott"), "python").experiment.engine
    'python'
    """
    if engine is None:
        return scenario
    if engine not in ENGINES:
        raise scenario.error("experiment.engine",
                             f"expected one of {list(ENGINES)}, found {engine!r}")
    ex = scenario.experiment
    if engine == "compiled" and (ex.coupling != "explicit" or ex.adaptive or ex.parallel):
        what = ("iterative coupling" if ex.coupling != "explicit" else
                "adaptive steps" if ex.adaptive else "parallel = true")
        raise scenario.error("experiment.engine", f"the compiled engine runs fixed-step "
                             f"explicit coupling on one thread; {what} needs 'python', "
                             "found 'compiled'")
    return dataclasses.replace(scenario, experiment=dataclasses.replace(ex, engine=engine))


def execute_scenario(scenario: Scenario, *, quiet: bool | None = None,
                     fmu_resolver: Callable[..., Path] | None = None,
                     extra_observers: Sequence[Observer] = (),
                     recorder: TimeSeriesObserver | None = None,
                     engine: Engine | None = None) -> Results:
    """Validate, instantiate and run a parsed scenario; write nothing.

    ``recorder`` replaces the default in-memory
    :class:`~rotorcosim.cosim.observers.TimeSeriesObserver` (e.g. a
    :class:`~rotorcosim.cosim.observers.StreamingObserver`, whose files are
    then the caller's to close); its variables and interval must be the
    scenario's. ``engine`` overrides the scenario's ``[experiment] engine``
    (:func:`with_engine`).

    Raises
    ------
    ScenarioError
        On any problem with the scenario or its FMUs (before anything ran).
    """
    from .progress import ProgressBar

    scenario = with_engine(scenario, engine)
    system = System.from_scenario(scenario, fmu_resolver=fmu_resolver)
    ex_spec = scenario.experiment
    alg = _algorithm(scenario)
    ts = recorder if recorder is not None else TimeSeriesObserver(
        scenario.outputs.variables, interval=scenario.outputs.interval)
    observers: list[Observer] = [ts, *extra_observers]
    bar = ProgressBar(enabled=None if quiet is None else not quiet)
    if bar.enabled:
        observers.append(bar)
    ex = Execution(system, alg, stop_time=ex_spec.stop_time, start_time=ex_spec.start_time,
                   events=EventSchedule.from_scenario(scenario), observers=observers)
    report = ex.run()
    meta = _metadata(system, alg, ex_spec.stop_time, ex_spec.start_time)
    meta.update({"scenario": scenario.name, "scenario_origin": scenario.origin,
                 "scenario_text": scenario.text})
    return _results(ts, report, meta, take=recorder is None)  # a caller's recorder keeps its rows


def _reference_results(scenario: Scenario, *, quiet: bool | None,
                       method: str = "cvodes") -> Results:
    """The monolithic reference: ``rotorcosim.cosim.reference:run_reference(scenario)``.

    For an SSP package's scenario the reference composes the builtin components its
    FMUs were exported from (``Scenario.model_text``).
    """
    if scenario.model_text is not None:
        from .scenario import parse_scenario

        scenario = parse_scenario(scenario.model_text, origin=scenario.origin,
                                  base_dir=scenario.base_dir, name=scenario.name)
    try:
        mod = importlib.import_module("rotorcosim.cosim.reference")
    except ImportError as exc:
        raise ScenarioError(scenario.origin, "", f"reference runs need "
                            f"rotorcosim.cosim.reference, which is not available ({exc})") from None
    res = mod.run_reference(scenario, quiet=quiet, method=method)
    if not isinstance(res, Results):
        raise TypeError("run_reference must return a rotorcosim.cosim.results.Results")
    return res


def run_scenario(scenario: str | Path | Scenario, *, out_dir: str | Path,
                 reference: bool = False, quiet: bool | None = None,
                 plots: bool = True,
                 fmu_resolver: Callable[..., Path | Slave] | None = None,
                 engine: Engine | None = None,
                 reference_method: Literal["cvodes", "fmu"] = "cvodes",
                 force: bool = False, figure_worker: FigureWorker | None = None,
                 plot_renderer: str = RENDERERS[0]) -> RunResult:
    """Run a scenario file (or builtin scenario name) and write its run folder.

    Parameters
    ----------
    scenario:
        A ``.toml`` path, a builtin scenario name (``rotorcosim/studies/scenarios/NAME.toml``)
        or a parsed :class:`~rotorcosim.cosim.scenario.Scenario`.
    out_dir:
        The run folder. It gets ``results.csv``, ``results.h5``, ``summary.json``
        (with the ``manifest`` of the run's files) and, with a ``[plots]`` table,
        PNGs, all written into a temporary folder beside it that is moved into
        place at the end (:class:`~rotorcosim.cosim.runfolder.RunFolder`): an
        earlier run there is replaced whole; a folder holding anything else is
        refused unless ``force``; a second run into the same folder while this
        one runs is refused.
    reference:
        Run the monolithic reference model (the same components composed and
        integrated as one model) instead of the FMU co-simulation.
    reference_method:
        How the reference integrates: ``"cvodes"`` (variable-step BDF, the
        accuracy reference) or ``"fmu"`` (the composed model as one FMU with the
        components' RK4 map, stepped at the scenario's step: no coupling error,
        much faster for stiff contact systems); see
        :func:`~rotorcosim.cosim.reference.run_reference`.
    quiet:
        ``True``: no progress bar; ``False``: always; ``None``: only on a TTY.
    plots:
        Write the figures the scenario's ``[plots]`` table asks for (drawn in a
        second process started with the run, :mod:`.figure_worker`; complete
        when this returns) and let the summary hook write its own; ``False``:
        no figure (the hook is called without ``out_dir``).
    plot_renderer:
        What draws the ``[plots]`` figures: ``"pillow"`` (default, fast) or
        ``"matplotlib"`` (:data:`~rotorcosim.cosim.figures.RENDERERS`; the same
        charts, :mod:`~rotorcosim.cosim.charts`). The summary hook's own
        figures are drawn as the hook draws them.
    figure_worker:
        A :class:`~.figure_worker.FigureWorker` started earlier (the command
        line forks it before its own imports), to draw the figures in; ended
        when this returns. ``None``: one is started here.
    fmu_resolver:
        How ``builtin:NAME`` components are made (default: build the FMU from
        ``rotorcosim.models.registry``); see
        :meth:`~rotorcosim.cosim.system.System.from_scenario`.
    engine:
        Override the scenario's ``[experiment] engine`` (``"compiled"`` or
        ``"python"``; ``None``: as the scenario says).
    force:
        Replace an output folder whose content is not a run's.

    Memory does not grow with simulated time: the rows are appended in chunks
    to a spool in the temporary folder during the run (:func:`_execute_spooled`);
    the files, the statistics, the ``[summary]`` hook (given
    :class:`~rotorcosim.cosim.stored.SpooledResults`) and the figures read it a
    column or a block of rows at a time. With ``[outputs] stream = true`` the
    result files themselves are appended to during the run, summary
    statistics are accumulated on the fly, and the hook and figures read the
    columns from ``results.h5``.

    Returns
    -------
    RunResult
        ``results.partial`` is true if the run stopped early (files are still
        written, marked partial).

    Raises
    ------
    ScenarioError
        For a bad scenario or FMU; no result file is written.
    RunFolderError
        If ``out_dir`` cannot take the run (checked before anything runs).
    RunInterrupted
        On Ctrl-C (or a signal turned into ``KeyboardInterrupt``): during set-up
        nothing is written; during the loop the partial results are written,
        marked partial (``written`` says which).

    Example
    -------
    >>> import tempfile
    >>> from rotorcosim.cosim.run import run_scenario
    >>> r = run_scenario("jeffcott", out_dir=tempfile.mkdtemp(), quiet=True)  # doctest: +SKIP
    >>> sorted(r.files)                                                        # doctest: +SKIP
    ['csv', 'hdf5', 'orbit', 'summary']
    """
    check_renderer(plot_renderer, "plot_renderer")
    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    scn = with_engine(scn, engine)
    hook = _summary_hook(scn)
    target = Path(out_dir)
    # the figure code is imported in a second process while this one runs the co-simulation
    drawing = plots and scn.plots is not None
    worker = (figure_worker if figure_worker is not None
              else FigureWorker(enabled=drawing, renderer=plot_renderer))
    if not drawing:
        worker.abort()                      # an early figure process this run does not need
    with worker, \
            RunFolder(target, force=force) as rf:
        try:
            results, streamed = _simulate(scn, rf, reference=reference, quiet=quiet,
                                          fmu_resolver=fmu_resolver,
                                          reference_method=reference_method)
        except KeyboardInterrupt:
            raise RunInterrupted(target, written=False) from None
        report = getattr(results, "report", None)
        if report is not None and report.interrupted and not report.started:
            raise RunInterrupted(target, written=False)
        try:
            out = _write_run(scn, rf, results, streamed, hook, reference=reference,
                             plots=plots, worker=worker, renderer=plot_renderer)
        except KeyboardInterrupt:  # while writing (nothing moved into place) or right after
            raise RunInterrupted(target, written=rf.committed) from None
    result = RunResult(scn, out["results"], target,
                       {k: target / p.name for k, p in out["files"].items()},
                       out["summary"], out["figures"])
    if out["interrupted"]:
        raise RunInterrupted(target, written=True, result=result)
    return result


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C or a termination signal.

    ``written``: whether the run folder was written (the partial results,
    marked partial in ``summary.json``); if not, ``out_dir`` is as it was.
    ``result``: the :class:`RunResult` of the written partial run, else ``None``.
    """

    def __init__(self, out_dir: Path, *, written: bool, result: "RunResult | None" = None):
        super().__init__(f"interrupted; {'partial results written to ' if written else ''}"
                         f"{out_dir if written else 'nothing written'}")
        self.out_dir = out_dir
        self.written = written
        self.result = result


def _simulate(scn: Scenario, rf: RunFolder, *, reference: bool, quiet: bool | None,
              fmu_resolver, reference_method: str = "cvodes"
              ) -> tuple[Results, StreamingObserver | None]:
    """The run's rows: in the spool (:func:`_execute_spooled`), streamed, or the reference's."""
    if reference:
        return _reference_results(scn, quiet=quiet, method=reference_method), None
    if scn.outputs.stream:
        files = {"csv": rf.path / "results.csv", "hdf5": rf.path / "results.h5"}
        return _execute_streamed(scn, files, quiet=quiet, fmu_resolver=fmu_resolver)
    return _execute_spooled(scn, rf.path / _SPOOL, quiet=quiet, fmu_resolver=fmu_resolver), None


#: the hidden folder of a run folder that holds the rows while the run's files are written
_SPOOL = ".rows"


def _execute_spooled(scn: Scenario, folder: Path, *, quiet: bool | None,
                     fmu_resolver) -> SpooledResults:
    """Run with the rows appended in chunks to a :class:`~.stored.ColumnSpool` in ``folder``.

    Nothing grows with simulated time in memory: the result files, the
    statistics, the summary hook and the figures read the spool (or
    ``results.h5``, written from it) a column or a block of rows at a time.
    """
    spool = ColumnSpool(folder)
    rec = StreamingObserver(scn.outputs.variables, interval=scn.outputs.interval,
                            writers=[spool], chunk=scn.outputs.chunk)
    try:
        res = execute_scenario(scn, quiet=quiet, fmu_resolver=fmu_resolver, recorder=rec)
        if spool.tmp is None:  # the run stopped before recording started
            spool.open(tuple(res.names), tuple(res.units))
        spool.finish()
    except BaseException:
        spool.remove()
        raise
    out = SpooledResults(spool, partial=res.partial, error=res.error, metadata=res.metadata)
    out.report = res.report  # type: ignore[attr-defined]
    return out


def _write_run(scn: Scenario, rf: RunFolder, results: Results, streamed, hook, *,
               reference: bool, plots: bool, worker: FigureWorker,
               renderer: str) -> dict[str, Any]:
    """Write the result files, the summary hook's figures and plots, then commit ``rf``."""
    out = rf.path
    files = {"csv": out / "results.csv", "hdf5": out / "results.h5"}
    try:
        return _write_files(scn, rf, results, streamed, hook, files, reference=reference,
                            plots=plots, jobs=(jobs := []), worker=worker, renderer=renderer)
    finally:
        worker.abort()  # no figure is drawn into the folder once it is moved or removed
        for job in jobs:  # the CSV is complete before the folder is moved or removed
            with contextlib.suppress(OSError):
                job.wait()


def _write_files(scn: Scenario, rf: RunFolder, results: Results, streamed, hook,
                 files: dict[str, Path], *, reference: bool, plots: bool,
                 jobs: list, worker: FigureWorker, renderer: str) -> dict[str, Any]:
    out = rf.path
    csv_job = None
    plotting = plots and scn.plots is not None
    spooled = isinstance(results, SpooledResults)
    # the drawers read the rows from the spool (without the run's metadata, which they do
    # not use), drawing while the files are written; else from results.h5, once written
    drawn_from = results.rows_only() if spooled else None
    if plotting and spooled:
        _submit_run_figures(worker, drawn_from, scn, out, renderer)
    if streamed is None:  # the rows are in the spool (or in memory: the reference)
        csv_job = write_csv_aside(results, files["csv"])  # formatted on another core
        jobs.append(csv_job)
        write_hdf5(results, files["hdf5"])
        reached = float(results.column("time", slice(-1, None))[0]) if len(results) else None
        signals = signal_statistics(results)
    else:
        reached, signals = streamed.last_time, streamed.stats.result()
    report = getattr(results, "report", None)
    interrupted = report is not None and report.interrupted
    summary: dict[str, Any] = {
        "scenario": scn.name, "origin": scn.origin,
        "status": "partial" if results.partial else "complete",
        "error": results.error, "reference": bool(reference),
        "reached_time": reached,
    }
    summary.update({k: v for k, v in results.metadata.items()
                    if k not in ("scenario_text", "fmus", "connections")})
    summary["fmus"] = results.metadata.get("fmus", {})
    summary["signals"] = signals
    if interrupted:
        summary["error"] = _interrupt_text()
    figures: dict[str, Any] = {}
    try:
        # post-processing reads the columns it needs (from the spool, else from results.h5),
        # never every row; the figure process reads them itself
        rows = results if spooled else _stored(files["hdf5"], results)
        if not spooled:
            drawn_from = rows
            if plotting:  # drawn while the summary is computed
                _submit_run_figures(worker, rows, scn, out, renderer)
        if hook is not None:
            figures = _run_hook(scn, hook, rows, out, summary, final=rf.target, plots=plots)
        if plotting:
            if len(rows) > 1 and scn.plots.force is not None:
                worker.submit("spectrum_figures_of", results=drawn_from, spec=scn.plots,
                              out_dir=out, spectrum=figures.get("spectrum"), renderer=renderer)
            drawn, errors = worker.finish()
            files.update(drawn)
            if errors:  # a figure must not lose the results
                summary["plot_error"] = "; ".join(errors)
    except KeyboardInterrupt:  # the results are written: keep them, say what is missing
        interrupted = True
        summary["status"] = "partial"
        summary["error"] = (f"{summary['error']}; " if summary["error"] else "") + \
            f"{_interrupt_text()} while the summary and figures were written"
    files["summary"] = out / "summary.json"
    if csv_job is not None:
        jobs.remove(csv_job)
        csv_job.wait()
    spool = getattr(results, "spool", None)
    if spool is not None:  # the rows are in results.h5 and results.csv now
        spool.remove()
    with blocked_signals():
        summary = rf.commit(summary)
    if streamed is None:  # the caller's view of the rows: results.h5 in the final folder
        results = _stored(rf.target / files["hdf5"].name, results)
    return {"results": results, "files": files, "summary": summary, "figures": figures,
            "interrupted": interrupted}


def _submit_run_figures(worker: FigureWorker, rows: Results, scn: Scenario, out: Path,
                        renderer: str) -> None:
    """Hand the orbit and the contact force figures to ``worker``, one job each."""
    if len(rows) > 1:
        for figure in ("orbit", "contact_force"):  # drawn side by side by two drawers
            worker.submit("run_figures_of", results=rows, spec=scn.plots, out_dir=out,
                          figures=(figure,), renderer=renderer)


def _interrupt_text() -> str:
    import signal

    from . import runfolder

    signum = runfolder.last_signal
    return f"interrupted by {signal.Signals(signum).name}" if signum else "interrupted"


def _relocated(value: Any, tmp: Path, final: Path) -> Any:
    """``value`` with paths into the temporary folder ``tmp`` pointing into ``final``."""
    if isinstance(value, Mapping):
        return {k: _relocated(v, tmp, final) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_relocated(v, tmp, final) for v in value)
    if isinstance(value, (str, Path)):
        p = Path(value)
        if p == tmp or tmp in p.parents:
            rel = final / p.relative_to(tmp)
            return str(rel) if isinstance(value, str) else rel
    return value


def _run_hook(scn: Scenario, hook, results: Results, out: Path,
              summary: dict[str, Any], *, final: Path, plots: bool = True) -> dict[str, Any]:
    """The scenario's own figures, merged at the top level of ``summary``.

    A hook that writes files gets the temporary run folder as ``out_dir``
    (unless ``plots`` is false); the paths it returns are made to point into
    the final run folder ``final``.
    """
    options = dict(scn.summary.options)
    if scn.model_text is not None:
        # the FMUs came from an SSP package: the hook analyses the builtin components
        # they were exported from
        results = copy.copy(results)
        results.metadata = {**results.metadata, "scenario_text": scn.model_text}
    if plots and "out_dir" in inspect.signature(hook).parameters:
        options.setdefault("out_dir", str(out))  # a hook that writes its own figures
    try:
        figures = _relocated(dict(hook(results, **options)), out, final)
    except Exception as exc:
        summary["summary_error"] = f"{type(exc).__name__}: {exc}"
        return {}
    summary.update(figures)
    return figures


def _execute_streamed(scn: Scenario, files: Mapping[str, Path], *, quiet: bool | None,
                      fmu_resolver) -> tuple[Results, StreamingObserver]:
    """Run with outputs streamed to temporary files that are renamed into place at the end."""
    chunk = scn.outputs.chunk
    writers = [CsvStream(files["csv"], chunk=chunk), Hdf5Stream(files["hdf5"], chunk=chunk)]
    rec = StreamingObserver(scn.outputs.variables, interval=scn.outputs.interval,
                            writers=writers, chunk=chunk)
    try:
        results = execute_scenario(scn, quiet=quiet, fmu_resolver=fmu_resolver, recorder=rec)
        meta = dict(results.metadata)
        meta["streamed_rows"] = rec.rows
        results.metadata["streamed"] = True
        results.metadata["streamed_rows"] = rec.rows
        for w in writers:
            if w.tmp is None:  # the run stopped before recording started
                w.open(tuple(results.names), tuple(results.units))
            w.close(partial=results.partial, error=results.error, metadata=meta)
    except BaseException:
        for w in writers:
            w.abort()
        raise
    return results, rec


def _stored(path: Path, results: Results) -> StoredResults:
    """``results.h5`` at ``path`` as results read on demand, with the run's metadata and report."""
    stored = StoredResults(path, metadata=results.metadata)
    report = getattr(results, "report", None)
    if report is not None:
        stored.report = report  # type: ignore[attr-defined]
    return stored
