"""Parameter sweeps of a co-simulation scenario, run on dask.distributed.

A sweep runs one scenario at every point of a grid of parameter values
(the Cartesian product of one value list per swept name), each point as a
separate co-simulation on a Dask worker process, and reduces every run to one
row of summary metrics in ``DIR/sweep.csv``. Full reference: ``docs/sweep.md``.

Swept names (checked against the scenario and the FMUs' model descriptions
before anything runs):

=================================  ============================================
``rotor.k``                        parameter ``k`` of component ``rotor``
``components.rotor.k``             the same (long form)
``events[0].rotor.beta``           value written by event 0 (file order)
``events[0].time``                 time of event 0
``initial.rotor.x_pos``            start value of a variable
``experiment.stop_time``           also ``experiment.step``, ``experiment.start_time``
=================================  ============================================

Every point is the base scenario with its values written into the TOML
table and parsed again, so each point is checked exactly like a scenario
file. A point that fails (a value outside a parameter's bounds, an FMU
error, an exception, a worker process that dies) is recorded with its error
and the sweep goes on. Finished points are appended to ``DIR/sweep.jsonl``,
keyed by a hash of the scenario text and the point's values; running the same
sweep again skips them (resume), and ``sweep.csv`` is rebuilt from the journal.

Example
-------
>>> from rotorcosim.cosim.sweep import SweepGrid
>>> g = SweepGrid.from_specs(["rotor.speed=500:1500:3", "rotor.e=1e-4,2e-4"])
>>> g.names, g.shape
(('rotor.speed', 'rotor.e'), (3, 2))
>>> g.points()[1]
{'rotor.speed': 500.0, 'rotor.e': 0.0002}
>>> SweepGrid.from_specs(["rotor.speed=1:2"])
Traceback (most recent call last):
...
rotorcosim.cosim.sweep.SweepError: --param rotor.speed=1:2: expected START:STOP:N or v1,v2,..., found '1:2'
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Literal, Mapping, Sequence, TextIO

import numpy as np

from ..loading import load_scenario
from ..results import atomic_write
from ..scenario import Scenario, ScenarioError
from .grid import (  # noqa: F401
    ParameterKind,
    SweepError,
    SweepGrid,
    SweepParameter,
    _close,
    parse_param,
    point_key,
    point_text,
)
from .plots import save_sweep_plot, sweep_figure
from .points import (
    PointTask,
    ShippedResolver,
    flatten_metrics,
    run_point,
    ship_scenario_fmus,
    write_point_files,
)
from .ship import LOCAL_CLUSTER_CONFIG, Shipment, open_client, run_on_cluster
from .store import (
    GENERIC_COLUMNS,
    _columns,
    _Journal,
    _row,
    read_journal,
    read_sweep_csv,
    write_sweep_csv,
)

__all__ = [
    "SweepError", "SweepParameter", "SweepGrid", "SweepResult", "PointStatus", "sweep",
    "parse_param", "point_key", "flatten_metrics", "write_sweep_csv", "read_sweep_csv",
    "read_journal", "default_metric", "LOCAL_CLUSTER_CONFIG", "sweep_figure", "save_sweep_plot",
    "add_sweep_parser", "main_sweep",
]

log = logging.getLogger("rotorcosim.cosim.sweep")

PointStatus = Literal["complete", "partial", "failed"]


# ---------------------------------------------------------------------------
# result


@dataclass
class SweepResult:
    """Outcome of :func:`sweep`: one row per finished point, in grid order.

    Attributes
    ----------
    scenario:
        Scenario name.
    grid:
        The swept parameters (with units).
    columns:
        Column names of :attr:`rows` and ``sweep.csv``: ``index``, ``point``,
        the parameters, ``status``, ``error``, ``reached_time``,
        ``wall_time_s``, then the metrics.
    rows:
        ``{column: value}`` per finished point (a point not yet run, e.g.
        after an interruption, has no row).
    metrics:
        The metric columns (after the generic ones).
    metric:
        The metric plotted (``None`` when no numeric metric exists).
    out_dir, files:
        Output folder and the files written (``csv``, ``journal``, ``spec``, ``plot``).
    n_run, n_resumed:
        Points run by this call, points taken from the journal.
    wall_time_s:
        Wall time of this call.
    notes:
        Why no plot was written (unknown or text metric, more than 2 parameters).
    """

    scenario: str
    grid: SweepGrid
    columns: tuple[str, ...]
    rows: list[dict[str, Any]]
    metrics: tuple[str, ...]
    metric: str | None
    out_dir: Path
    files: dict[str, Path] = field(default_factory=dict)
    n_run: int = 0
    n_resumed: int = 0
    wall_time_s: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def failed(self) -> list[dict[str, Any]]:
        """Rows whose status is not ``"complete"``."""
        return [r for r in self.rows if r["status"] != "complete"]

    @property
    def complete(self) -> bool:
        """Every grid point has a row."""
        return len(self.rows) == self.grid.size

    def column(self, name: str) -> np.ndarray:
        """One column over the rows: floats (NaN where missing) or, for text, objects."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r}; columns: {list(self.columns)}")
        vals = [r.get(name) for r in self.rows]
        try:
            return np.array([np.nan if v is None else float(v) for v in vals], dtype=float)
        except (TypeError, ValueError):
            return np.array(vals, dtype=object)

    def grid_values(self, metric: str) -> np.ndarray:
        """``metric`` on the grid, shape :attr:`SweepGrid.shape` (NaN: failed or not run).

        Booleans count as 0/1; a point whose status is not ``"complete"`` is NaN.
        """
        out = np.full(self.grid.shape, np.nan)
        col = self.column(metric)
        if col.dtype == object:
            raise ValueError(f"metric {metric!r} is not numeric")
        for r, v in zip(self.rows, col):
            if r["status"] == "complete":
                out[np.unravel_index(int(r["index"]), self.grid.shape)] = v
        return out


def default_metric(columns: Sequence[str], rows: Sequence[Mapping[str, Any]],
                   parameters: Sequence[str]) -> str | None:
    """The metric a plot shows when none is chosen.

    The first numeric metric column (booleans count) that varies over the
    complete points and is not a copy of a swept parameter (a summary that
    echoes the actuation it was given); timing columns (``*wall_time_s``) are
    skipped. Falls back to the first numeric metric.

    Example
    -------
    >>> rows = [{"p": 1.0, "a.const": 5.0, "a.p": 1.0, "a.ok": True},
    ...         {"p": 2.0, "a.const": 5.0, "a.p": 2.0, "a.ok": False}]
    >>> default_metric(["p", "a.const", "a.p", "a.ok"], rows, ["p"])
    'a.ok'
    """
    skip = {"index", "point", *GENERIC_COLUMNS, *parameters}
    done = [r for r in rows if r.get("status", "complete") == "complete"]
    numeric = []
    for c in columns:
        if c in skip or c.endswith("wall_time_s"):
            continue
        vals = [r.get(c) for r in done]
        if not vals or not all(v is None or isinstance(v, (bool, int, float)) for v in vals):
            continue
        x = np.array([np.nan if v is None else float(v) for v in vals])
        if not np.isfinite(x).any():
            continue
        numeric.append(c)
        finite = x[np.isfinite(x)]
        if np.ptp(finite) == 0.0:
            continue
        copy_of = any(np.array_equal(x, np.array([float(r[p]) for r in done]), equal_nan=True)
                      for p in parameters)
        if not copy_of:
            return c
    return numeric[0] if numeric else None


# ---------------------------------------------------------------------------
# progress


class _PointsBar:
    """``[####----] 5/12 points | 1 failed | 1.3 s/point | ETA 9 s`` on a TTY."""

    def __init__(self, total: int, done: int, *, enabled: bool | None, stream: TextIO):
        self.stream = stream
        if enabled is None:
            isatty = getattr(stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled and total > 0
        self.total, self.done, self.failed = total, done, 0
        self.start_done = done
        self.t0 = time.perf_counter()

    def line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        n = int(round(24 * frac))
        el = time.perf_counter() - self.t0
        ran = self.done - self.start_done
        rate = el / ran if ran else float("nan")
        eta = rate * (self.total - self.done) if ran else float("nan")
        eta_s = f"{eta:.0f} s" if math.isfinite(eta) else "--"
        rate_s = f"{rate:.2g} s/point" if math.isfinite(rate) else "-- s/point"
        return (f"[{'#' * n}{'-' * (24 - n)}] {self.done}/{self.total} points | "
                f"{self.failed} failed | {rate_s} | ETA {eta_s}")

    def update(self, status: str) -> None:
        self.done += 1
        self.failed += status != "complete"
        self.draw()

    def draw(self) -> None:
        if self.enabled:
            self.stream.write("\r" + self.line())
            self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


# ---------------------------------------------------------------------------
# execution


def _lost(task: PointTask, exc: BaseException) -> dict[str, Any]:
    """The record of a point whose task raised outside :func:`run_point` (a dead worker)."""
    name = type(exc).__name__
    what = ("the worker process died while running this point" if name == "KilledWorker"
            else "the point could not be run")
    return {"key": task.key, "index": task.index, "point": dict(task.point),
            "status": "failed", "error": f"{what} ({name}: {exc})", "reached_time": None,
            "wall_time_s": None, "metrics": {}, "finished": time.strftime("%Y-%m-%dT%H:%M:%S")}


def _dask(tasks: Callable[[str | None], Iterator[PointTask]], shipment: Shipment, client,
          workers: int | None, cache: str, cancel: list, window: int | None):
    """Yield records as points finish on Dask workers (a lost worker gives a failed record)."""
    with open_client(client, workers, env={"ROTORCOSIM_CACHE": cache}) as (client, local):
        for task, rec, exc in run_on_cluster(client, run_point, tasks(cache if local else None),
                                             shipment=shipment, window=window, cancel=cancel,
                                             key=lambda t: f"rotorcosim-point-{t.key}"):
            yield rec if exc is None else _lost(task, exc)


def sweep(scenario: str | os.PathLike | Scenario,
          params: Mapping[str, str | Sequence[float]], *,
          out_dir: str | os.PathLike,
          client=None, workers: int | None = None, keep_runs: bool = False,
          metric: str | None = None, signal_stats: bool | None = None,
          retry_failed: bool = False, plot: bool = True,
          progress: bool | None = None, progress_stream: TextIO | None = None,
          csv_interval: float = 0.5, window: int | None = None) -> SweepResult:
    """Run ``scenario`` at every point of the grid ``params`` and tabulate the results.

    Parameters
    ----------
    scenario:
        A ``.toml`` path, a builtin scenario name or a parsed scenario.
    params:
        ``{name: values}``, values a sequence or a ``"START:STOP:N"`` /
        ``"v1,v2,..."`` string; names as in the module docstring. The grid is
        the Cartesian product, the first name varying slowest.
    out_dir:
        Gets ``sweep.csv``, ``sweep.jsonl`` (journal), ``sweep.json`` (what was
        swept) and ``sweep_<metric>.png``; with ``keep_runs`` also
        ``points/<point>/`` with each run's files.
    client:
        A ``distributed.Client``, a scheduler address (``"tcp://host:8786"``),
        or ``None`` for a new local cluster of worker processes. The workers
        need no file of the client: the point's scenario text, values and FMUs
        (by content hash, fetched once per worker cache) travel with the tasks
        (:mod:`rotorcosim.cosim.sweep.ship`).
    workers:
        Worker processes of the local cluster (default: the cores this process
        may use, :func:`~rotorcosim.cosim.cores.usable_cores`, so 2 on a 2-core machine), one thread each; ``0`` runs the points one
        after another in this process, without Dask.
    keep_runs:
        Write each point's ``results.csv``, ``results.h5``, ``summary.json``
        and ``scenario.toml`` under ``out_dir/points/<point>/``.
    metric:
        Metric of the plot (default: :func:`default_metric`).
    signal_stats:
        Add ``signals.<var>.{max,min,rms,mean,final}`` of every recorded
        signal (default: only when the scenario has no ``[summary]`` hook).
    retry_failed:
        Run again points that the journal records as failed or partial.
    plot:
        Write the plot (a line for one parameter, a heat map for two).
    progress:
        Progress bar of points on ``progress_stream`` (default stderr);
        ``None``: only on a TTY.
    csv_interval:
        Least wall time (s) between two rewrites of ``sweep.csv`` while running
        (longer for a big table: at least 10 times the last rewrite's time).
    window:
        Points in flight on the cluster (submitted in batches of half as many
        as results come back; default 64 per worker thread, at least 256).

    Returns
    -------
    SweepResult

    Raises
    ------
    SweepError, ScenarioError
        Before anything runs, for a bad grid, an unknown name, or a scenario
        or FMU that cannot run at all.
    KeyboardInterrupt
        After the journal and ``sweep.csv`` hold every point finished so far.

    Example
    -------
    >>> import tempfile
    >>> from rotorcosim.cosim.sweep import sweep
    >>> r = sweep("jeffcott", {"rotor.speed": "500:1500:3"},
    ...           out_dir=tempfile.mkdtemp(), workers=0)                 # doctest: +SKIP
    >>> [row["status"] for row in r.rows]                               # doctest: +SKIP
    ['complete', 'complete', 'complete']
    """
    wall0 = time.perf_counter()
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 0):
        raise SweepError(f"workers: expected an integer >= 0, found {workers!r}")
    if client is not None and workers is not None:
        raise SweepError("workers: applies only to a local cluster; found both client and "
                         f"workers={workers}")
    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    grid = params if isinstance(params, SweepGrid) else SweepGrid.from_mapping(params)

    # everything is checked (and every FMU built) before a file is written
    from ...fmus import cache_dir
    from ..run import _summary_hook
    from ..system import System

    hook = _summary_hook(scn)
    shipment = Shipment()
    refs = ship_scenario_fmus(scn, shipment)       # builtin FMUs are built here, once
    system = System.from_scenario(scn, fmu_resolver=ShippedResolver(refs))
    grid = grid.check(scn, system)
    if signal_stats is None:
        signal_stats = hook is None
    points = grid.points()
    keys = [point_key(scn.text, p) for p in points]
    if len(set(keys)) != len(keys):  # pragma: no cover - distinct values give distinct keys
        raise SweepError("two grid points have the same key")

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {"csv": out / "sweep.csv", "journal": out / "sweep.jsonl", "spec": out / "sweep.json"}
    spec = {"scenario": scn.name, "origin": scn.origin, "n_points": grid.size,
            "parameters": [{"name": p.name, "unit": p.unit, "values": list(p.values)}
                           for p in grid.parameters],
            "keep_runs": bool(keep_runs), "signal_stats": bool(signal_stats),
            "scenario_text": scn.text}
    with atomic_write(files["spec"]) as fh:
        json.dump(spec, fh, indent=2)
        fh.write("\n")
    journal = _Journal(files["journal"])
    wanted = set(keys)
    records = {k: v for k, v in read_journal(files["journal"]).items() if k in wanted}
    del wanted
    if retry_failed:
        records = {k: v for k, v in records.items() if v.get("status") == "complete"}
    n_resumed = len(records)
    # only the rows are kept (one dict per finished point), not the journal records
    index = {k: i for i, k in enumerate(keys)}
    done: dict[str, dict[str, Any]] = {k: _row(index[k], k, points[index[k]], r)
                                       for k, r in records.items()}
    del records

    cache = str(cache_dir())
    todo = sum(k not in done for k in keys)

    def tasks(task_cache: str | None) -> Iterator[PointTask]:
        # made as they are submitted: the client never holds every point's text
        for i, (k, p) in enumerate(zip(keys, points)):
            if k not in done:
                yield PointTask(key=k, index=i, point=p, text=point_text(scn, grid, p),
                                origin=scn.origin, name=scn.name, fmus=refs, cache=task_cache,
                                keep_run=bool(keep_runs), signal_stats=bool(signal_stats))

    def table():
        rows = [done[k] for k in keys if k in done]
        return _columns(grid.names, rows), rows

    flush_cost = [0.0]

    def flush():
        t0 = time.perf_counter()
        cols, rows = table()
        write_sweep_csv(files["csv"], cols, rows)
        flush_cost[0] = time.perf_counter() - t0

    bar = _PointsBar(grid.size, n_resumed, enabled=progress,
                     stream=progress_stream if progress_stream is not None else sys.stderr)
    bar.failed = sum(r.get("status") != "complete" for r in done.values())
    flush()
    bar.draw()
    n_run = 0
    cancel: list[Callable[[], Any]] = []
    if not todo:  # everything is in the journal: no cluster to start
        stream: Iterator[dict[str, Any]] = iter(())
    elif workers == 0:
        stream = (run_point(t) for t in tasks(cache))
    else:
        stream = _dask(tasks, shipment, client, workers, cache, cancel, window)
    last_flush = time.perf_counter()
    try:
        for rec in stream:
            kept = rec.pop("files", None)
            if kept is not None:       # the run's files first: a journal line means they exist
                write_point_files(out / "points" / rec["key"], kept)
            k = rec["key"]
            done[k] = _row(index[k], k, points[index[k]], journal.append(rec))
            n_run += 1
            bar.update(rec["status"])
            now = time.perf_counter()
            # a big table costs more to rewrite: at most ~10 % of the time goes to it
            if now - last_flush >= max(csv_interval, 10.0 * flush_cost[0]):
                flush()
                last_flush = now
    except BaseException:
        for c in cancel:
            try:
                c()
            except Exception:  # pragma: no cover - best effort
                pass
        flush()
        bar.close()
        raise
    finally:
        journal.sync()
        close = getattr(stream, "close", None)
        if close is not None:
            close()
    bar.close()
    cols, rows = table()
    write_sweep_csv(files["csv"], cols, rows)
    metric_cols = tuple(cols[len(grid.names) + 2 + len(GENERIC_COLUMNS):])
    notes: list[str] = []
    chosen = metric
    if metric is not None and metric not in metric_cols:
        # the metric columns are known only once points have run: say so, keep the table
        notes.append(f"metric: no metric {metric!r} in the results; expected one of "
                     f"{list(metric_cols)}{_close(metric, metric_cols)}; no plot written")
        chosen = None
    elif metric is None:
        chosen = default_metric(cols, rows, grid.names)
    result = SweepResult(scn.name, grid, tuple(cols), rows, metric_cols, chosen, out, files,
                         n_run=n_run, n_resumed=n_resumed, notes=notes)
    if plot and chosen is not None and rows:
        if len(grid.parameters) > 2:
            notes.append(f"no plot: plots show 1 or 2 swept parameters, found "
                         f"{len(grid.parameters)}")
        else:
            try:
                files["plot"] = save_sweep_plot(result, chosen, out)
            except ValueError as exc:  # a text metric
                notes.append(f"metric {chosen!r}: not plotted ({exc})")
    for n in notes:
        log.warning("%s", n)
    result.wall_time_s = time.perf_counter() - wall0
    return result


# ---------------------------------------------------------------------------
# command line


def add_sweep_parser(subparsers) -> Any:
    """Add ``rotorcosim sweep`` to an ``argparse`` sub-parser set; return the parser."""
    s = subparsers.add_parser(
        "sweep", help="run a scenario over a grid of parameter values (Dask)",
        description="Run a scenario at every point of a parameter grid on dask.distributed "
                    "worker processes; write sweep.csv (parameters + summary metrics per "
                    "point), the journal sweep.jsonl (an interrupted sweep resumes where it "
                    "stopped) and a plot (line for 1 parameter, heat map for 2). "
                    "See docs/sweep.md.")
    s.add_argument("scenario", metavar="SCENARIO", help="scenario .toml or builtin name")
    s.add_argument("--param", action="append", default=[], metavar="NAME=START:STOP:N",
                   help="swept value: NAME=START:STOP:N (linspace) or NAME=v1,v2,...; NAME is "
                        "component.parameter, events[K].component.variable, events[K].time, "
                        "initial.component.variable or experiment.stop_time|step|start_time. "
                        "Repeat for a grid (Cartesian product).")
    s.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="address of a running Dask scheduler (default: a local cluster)")
    s.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: one per core); 0 runs the points "
                        "serially in this process")
    s.add_argument("--out", metavar="DIR", default=None,
                   help="output folder (default: sweeps/<scenario name>)")
    s.add_argument("--metric", default=None, help="metric of the plot (default: the first "
                                                  "numeric summary metric that varies)")
    s.add_argument("--keep-runs", action="store_true",
                   help="also write each point's result files under DIR/points/<point>/")
    s.add_argument("--signal-stats", action=argparse.BooleanOptionalAction, default=None,
                   help="add max/min/rms/mean/final of every recorded signal (default: only "
                        "without a [summary] hook)")
    s.add_argument("--retry-failed", action="store_true",
                   help="run again the points the journal records as failed or partial")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=main_sweep)
    return s


def main_sweep(args) -> int:
    """``rotorcosim sweep`` (called by the CLI).

    Exit code 0: every point complete; 1: some points failed or stopped early
    (recorded in sweep.csv); 2: invalid sweep or scenario (nothing ran);
    130: interrupted (finished points kept; run again to resume).
    """
    if args.workers is not None and args.scheduler is not None:
        print("error: --workers applies only to a local cluster, not with --scheduler",
              file=sys.stderr)
        return 2
    try:
        grid = SweepGrid.from_specs(args.param)
        scn = load_scenario(args.scenario)
        out = Path(args.out) if args.out else Path("sweeps") / scn.name
        result = sweep(scn, grid, out_dir=out, client=args.scheduler, workers=args.workers,
                       keep_runs=args.keep_runs, metric=args.metric,
                       signal_stats=args.signal_stats, retry_failed=args.retry_failed,
                       progress=False if args.quiet else None)
    except (SweepError, ScenarioError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: finished points are in the journal; run the same command again "
              "to resume", file=sys.stderr)
        return 130
    n_bad = len(result.failed)
    print(f"{result.scenario}: {len(result.rows)} points ({result.n_run} run, "
          f"{result.n_resumed} from the journal), {n_bad} failed or partial, "
          f"{result.wall_time_s:.1f} s; results in {result.out_dir}")
    for kind, path in result.files.items():
        print(f"  {kind:<8} {path}")
    for note in result.notes:
        print(f"note: {note}", file=sys.stderr)
    for r in result.failed[:10]:
        vals = ", ".join(f"{n}={r[n]!r}" for n in result.grid.names)
        print(f"  {r['status']}: {vals}: {r['error']}", file=sys.stderr)
    return 1 if n_bad else 0


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m rotorcosim.cosim.sweep ...`` (the same as ``rotorcosim sweep ...``)."""
    parser = argparse.ArgumentParser(prog="rotorcosim")
    sub = parser.add_subparsers(dest="command")
    add_sweep_parser(sub)
    args = parser.parse_args(["sweep", *(sys.argv[1:] if argv is None else argv)])
    return args.func(args)
