"""The execution loop of a co-simulation: :class:`Execution` and :func:`simulate`.

:class:`Execution` owns the time loop: at each communication point it applies
the events due there, lets the observers read, then asks the algorithm to
advance to the next point where anything is due. Failures (fmi2Discard,
fmi2Error, fmi2Fatal, exceptions, Ctrl-C) stop the run cleanly: the slaves are
terminated and freed as FMI allows, and what was recorded is kept and
marked partial.

With the compiled engine (``engine="compiled"``, the default of the
fixed-step masters on FMUs) the compiled loop records the time-series
observers' variables itself; their rows are handed to the observers in
blocks (:class:`_Replay`), so the loop returns to Python only at events,
full buffers, the points other observers (the progress bar) read at,
warnings and errors. Observers see the same rows either way.

Example
-------
>>> from mock_slave import MockSlave  # tests/mock_slave.py
>>> from rotorcosim.cosim.system import System
>>> from rotorcosim.cosim.master.algorithms import Jacobi
>>> from rotorcosim.cosim.execution import simulate
>>> clock = MockSlave("clock", outputs=["t"], states={"t": 0.0},
...                   step=lambda t, h, x, u, p: x.update(t=t + h))
>>> res = simulate(System({"clock": clock}), Jacobi(step=0.25), stop_time=1.0)
>>> res["clock.t"].tolist()
[0.0, 0.25, 0.5, 0.75, 1.0]
"""

from __future__ import annotations

import logging
import math
import re
import time as _time
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from .master.base import MasterAlgorithm
from .master.events import Event, EventSchedule
from .master.ticks import TICKS_PER_SECOND, to_ticks
from .observers import Observer, ObserverContext, TimeSeriesObserver
from .results import Results
from .scenario import ScenarioError
from .slaves import ERROR, FATAL, Slave, SlaveError
from .system import System

__all__ = ["Execution", "ExecutionReport", "simulate", "parameter_values"]

log = logging.getLogger("rotorcosim.cosim")


@dataclass
class ExecutionReport:
    """How a run went."""

    completed: bool
    last_tick: int
    n_steps: int
    wall_time: float
    error: str | None = None
    error_component: str | None = None
    error_time: float | None = None
    warnings: list[str] = field(default_factory=list)
    interrupted: bool = False
    #: the algorithm's :class:`~rotorcosim.cosim.master.algorithms.MasterStatistics` as a dict
    statistics: dict[str, Any] = field(default_factory=dict)
    #: remarks of the algorithm on how its options were applied
    notes: list[str] = field(default_factory=list)
    #: the loop that ran the steps: "compiled" (C) or "python"
    engine: str = "python"
    #: set-up was done and the time loop started (an interruption before: nothing ran)
    started: bool = False

    @property
    def steps_done(self) -> int:
        return self.last_tick

    @property
    def us_per_step(self) -> float:
        return 1e6 * self.wall_time / self.last_tick if self.last_tick else float("nan")


class Execution:
    """One run of a system with a master algorithm.

    Parameters
    ----------
    system:
        The checked system.
    algorithm:
        A :class:`~rotorcosim.cosim.master.algorithms.MasterAlgorithm` (``GaussSeidel(step=...)``).
    stop_time:
        End time (s), a whole number of steps after ``start_time``.
    start_time:
        Start time (s).
    events:
        An :class:`~rotorcosim.cosim.master.events.EventSchedule` or a list of
        :class:`~rotorcosim.cosim.master.events.Event`.
    observers:
        Observers (e.g. :class:`~rotorcosim.cosim.observers.TimeSeriesObserver`).
    """

    def __init__(self, system: System, algorithm: MasterAlgorithm, *, stop_time: float,
                 start_time: float = 0.0,
                 events: EventSchedule | Sequence[Event] = (),
                 observers: Sequence[Observer] = ()):
        self.system = system
        self.algorithm = algorithm
        self.events = events if isinstance(events, EventSchedule) else EventSchedule(events)
        self.observers = list(observers)
        self.start_ticks = to_ticks(start_time, what="start_time")
        self.stop_ticks = to_ticks(stop_time, what="stop_time")
        dt = algorithm.step_ticks
        if self.stop_ticks <= self.start_ticks:
            raise ScenarioError(system.origin, "stop_time",
                                f"expected a time after start_time = {start_time!r}, found "
                                f"{stop_time!r}")
        if (self.stop_ticks - self.start_ticks) % dt:
            raise ScenarioError(system.origin, "stop_time",
                                f"expected a whole number of steps of {algorithm.step!r} s, "
                                f"found {stop_time!r}")
        self.n_steps = (self.stop_ticks - self.start_ticks) // dt
        for name, comp in system.components.items():
            if self.n_steps % comp.step_ratio:
                raise ScenarioError(system.origin, f"components.{name}.step_ratio",
                                    f"expected the run of {self.n_steps} steps to be a whole "
                                    f"number of {comp.step_ratio}-step periods")
        self.events.check(system, start_ticks=self.start_ticks, stop_ticks=self.stop_ticks,
                          step_ticks=dt)
        algorithm.check(system)
        for obs in self.observers:
            if isinstance(obs, TimeSeriesObserver):
                obs.resolve(system, step_ticks=dt)
        self.slaves: dict[str, Slave] = {}

    def run(self) -> ExecutionReport:
        """Instantiate, run to ``stop_time`` (or the first failure) and free the slaves.

        Raises
        ------
        ScenarioError
            If a slave cannot be instantiated, or the algorithm cannot be set up
            for the slaves (nothing ran).
        KeyboardInterrupt
            Never: an interruption ends the run early with ``interrupted=True``.
        """
        alg = self.algorithm
        alg.warnings = []
        t_start = self.start_ticks / TICKS_PER_SECOND
        t_stop = self.stop_ticks / TICKS_PER_SECOND
        self.slaves = self.system.instantiate(t_start, t_stop)
        wall0 = _time.perf_counter()
        k = 0
        report = ExecutionReport(False, 0, self.n_steps, 0.0)
        recorders = [o for o in self.observers if isinstance(o, TimeSeriesObserver)]
        live = list(self.observers)
        try:
            replay = _Replay(self.system, self.slaves, recorders)
            alg.setup(self.system, self.slaves, start_ticks=self.start_ticks,
                      record=replay.columns, record_every=replay.every, on_rows=replay.rows)
            report.engine = getattr(alg, "engine_used", "python")
            event_ticks = self.events.bind(self.system, self.slaves,
                                           step_ticks=alg.step_ticks,
                                           start_ticks=self.start_ticks)
            ctx = ObserverContext(self.system, self.slaves, start_ticks=self.start_ticks,
                                  step_ticks=alg.step_ticks, n_steps=self.n_steps)
            if report.engine == "compiled":
                # time series read the rows the compiled loop records
                rctx = ObserverContext(self.system, replay.slaves, start_ticks=self.start_ticks,
                                       step_ticks=alg.step_ticks, n_steps=self.n_steps)
                live = [o for o in self.observers if o not in recorders]
            for obs in self.observers:
                obs.start(rctx if report.engine == "compiled" and obs in recorders else ctx)
            report.started = True
            self._loop(event_ticks, report, live)
            if report.engine == "compiled":
                alg.finish_recording(pending=True)
            report.completed = True
        except ScenarioError:
            raise  # a configuration problem found at setup: nothing ran
        except SlaveError as exc:
            k_fail = getattr(exc, "tick", None)
            report.error = str(exc)
            report.error_component = exc.component
            traced = trace_non_finite(self.system, self.slaves, exc)
            if traced is not None:
                report.error = f"{exc}; traced: {traced[1]}"
                report.error_component = traced[0]
            report.error_time = exc.time
            report.last_tick = k_fail if k_fail is not None else report.last_tick
        except KeyboardInterrupt:
            report.error = "interrupted"
            report.interrupted = True
        except Exception as exc:
            report.error = f"{type(exc).__name__}: {exc}"
        finally:
            if report.engine == "compiled" and not report.completed:
                try:  # rows recorded before the failure are kept
                    alg.finish_recording(pending=False)
                except Exception:  # pragma: no cover - must not mask the result
                    pass
            report.wall_time = _time.perf_counter() - wall0
            report.warnings = [str(w) for w in alg.warnings]
            try:
                alg.close()
            except Exception:  # pragma: no cover - must not mask the result
                pass
            report.statistics = alg.statistics.as_dict()
            report.notes = [*getattr(self.system, "notes", ()), *alg.notes]
            for obs in self.observers:
                try:
                    obs.finish(report.last_tick, partial=not report.completed)
                except Exception:  # pragma: no cover - an observer must not mask the result
                    pass
            self._release()
        for w in report.warnings:
            log.warning("%s", w)
        for note in report.notes:
            log.info("note: %s", note)
        return report

    def _loop(self, event_ticks: list[int], report: ExecutionReport,
              observers: Sequence[Observer]) -> None:
        alg = self.algorithm
        K = self.n_steps
        # a variable-step algorithm is not made to stop for a progress display:
        # its results must not depend on whether one is shown
        from .progress import ProgressBar

        follow = [bool(getattr(alg, "variable_step", False)) and isinstance(o, ProgressBar)
                  for o in observers]
        events = iter(event_ticks + [K + 1])
        next_event = next(events)
        nexts = [0 for _ in observers]
        k = 0
        if next_event == 0:
            self.events.apply(0)
            next_event = next(events)
        alg.initialize()
        while True:
            report.last_tick = k
            if k == next_event and k > 0:
                self.events.apply(k)
                alg.refresh(k)
                next_event = next(events)
            for j, obs in enumerate(observers):
                if nexts[j] == k or (follow[j] and nexts[j] <= k):
                    obs.observe(k)
                    nexts[j] = k + obs.every
            if k >= K:
                break
            k_next = min(min((n for n, f in zip(nexts, follow) if not f), default=K),
                         next_event, K)
            alg.advance(k, k_next)
            k = k_next

    def _release(self) -> None:
        for slave in self.slaves.values():
            try:
                if slave.failed_status < ERROR:
                    slave.terminate()
            except Exception:
                pass
            try:
                if slave.failed_status < FATAL:
                    slave.free()
            except Exception:  # pragma: no cover
                pass


class _RecordedValues:
    """Stands in for a slave in a time-series observer's context (compiled engine).

    Its getters copy the values of the recorded row being replayed, so the
    observer's own :meth:`~rotorcosim.cosim.observers.TimeSeriesObserver.observe`
    runs unchanged on rows the compiled loop recorded.
    """

    def __init__(self, slave: Slave, source: "_Replay"):
        self._slave = slave
        self._source = source
        self.name = slave.name
        self.info = slave.info

    def vr(self, name: str) -> int:
        return self._slave.vr(name)

    def real_getter(self, vrs, values):
        names = {v.value_reference: v.name for v in self.info.variables.values()}
        try:
            cols = [self._source.index[f"{self.name}.{names[int(r)]}"] for r in vrs]
        except KeyError as exc:
            raise RuntimeError(f"{self.name}: value reference not among the recorded "
                               f"columns ({exc})") from None
        src = self._source
        pairs = tuple(enumerate(cols))

        def get():
            row = src.row
            for j, c in pairs:
                values[j] = row[c]
            return 0
        return get

    def mark_failed(self, status: int) -> None:
        self._slave.mark_failed(status)

    def last_message(self) -> str:
        return self._slave.last_message()


class _Replay:
    """Rows recorded by the compiled loop, handed to the time-series observers.

    ``columns``: every variable any of them records (in first-seen order);
    ``every``: the greatest common divisor of their intervals (in steps).
    Each observer gets the rows of its own points: in one call of its
    ``observe_rows(k, values)`` if it has one (``values[:, j]`` is its
    ``variables[j]``), else row by row through its own ``observe(k)``, with
    the context's slaves standing in for the FMUs (:class:`_RecordedValues`).
    """

    def __init__(self, system: System, slaves: Mapping[str, Slave],
                 observers: Sequence[TimeSeriesObserver]):
        self.observers = list(observers)
        cols: list[str] = []
        every = 0
        for obs in self.observers:
            if obs.variables is None:
                raise ScenarioError(system.origin, "outputs", "time-series observer variables "
                                    "are not resolved (internal)")
            cols += [v for v in obs.variables if v not in cols]
            every = math.gcd(every, int(obs.every))
        self.columns = tuple(cols)
        self.every = every or 1
        self.index = {name: j for j, name in enumerate(cols)}
        self.slaves = {n: _RecordedValues(s, self) for n, s in slaves.items()}
        self.row: list[float] = []

    def rows(self, ks, values) -> None:
        """Replay rows ``values[n]`` of points ``ks[n]`` to the observers due there."""
        plan = []
        for obs in self.observers:
            every = int(obs.every)
            bulk = getattr(obs, "observe_rows", None)
            if callable(bulk):
                due = ks % every == 0
                cols = [self.index[v] for v in obs.variables]
                bulk(ks[due], values[due][:, cols])
            else:
                plan.append((obs.observe, every))
        if not plan:
            return
        for k, row in zip(ks.tolist(), values.tolist()):
            self.row = row
            for observe, every in plan:
                if k % every == 0:
                    observe(k)


_SET_NON_FINITE = re.compile(r"(?:fmi2SetReal|fmi2SetRealInputDerivatives|fmi3SetFloat64): (\S+): "
                             r"expected a finite "
                             r"value, found (\S+)")


def trace_non_finite(system: System, slaves: Mapping[str, Slave],
                     exc: SlaveError) -> tuple[str, str] | None:
    """``(component, text)``: where the non-finite value an input refused came from.

    An FMU refuses a non-finite input (``fmi2SetReal: fx_tdb: expected a finite
    value``); the value was made upstream. Follow the connection into that
    input back to its source and read the source component's variables there
    and then: the first non-finite value is the source output if the source
    component made it from finite inputs (named, with its largest input), or
    the connection itself if it turned a finite value into a non-finite one.
    ``None`` if ``exc`` is not such a refusal or the source cannot be read.
    """
    m = _SET_NON_FINITE.search(exc.message or "")
    if m is None:
        return None
    target, found = f"{exc.component}.{m.group(1)}", m.group(2)
    conn = next((c for c in system.connections if c.target == target), None)
    at = f" at t = {exc.time:.9g} s" if exc.time is not None else ""
    if conn is None:
        return exc.component, (f"the first non-finite value{at} is {target} = {found}, set "
                               "by an event or initial value (no connection feeds it)")
    src, var = conn.source.split(".", 1)
    slave = slaves.get(src)
    try:
        value = slave.get_real([slave.vr(var)])[0]
        names = [n for n, v in slave.info.variables.items()
                 if v.type in ("Real", "Float64") and v.causality in ("input", "output")]
        values = dict(zip(names, slave.get_real([slave.vr(n) for n in names])))
    except Exception:  # the source is in an error state itself: nothing more to learn
        return None
    if math.isfinite(value):
        return src, (f"the first non-finite value{at} is {target} = {found}: {conn.label} "
                     f"(factor {conn.factor:g}, offset {conn.offset:g}) turned {conn.source} = "
                     f"{value:g} into it")
    causality = {n: slave.info.variables[n].causality for n in names}
    bad_out = [n for n in names if causality[n] == "output" and not math.isfinite(values[n])]
    inputs = {n: values[n] for n in names if causality[n] == "input"}
    also = [n for n in bad_out if n != var]
    text = (f"the first non-finite value{at} is {conn.source} = {value:g}"
            + (f" (also {', '.join(also)})" if also else "")
            + f", produced by component {src}")
    bad_in = [n for n, v in inputs.items() if not math.isfinite(v)]
    if bad_in:
        text += f" whose inputs are non-finite too ({', '.join(bad_in)})"
    elif inputs:
        big = max(inputs, key=lambda n: abs(inputs[n]))
        text += f" from finite inputs (largest: {big} = {inputs[big]:g})"
    return src, text + f"; it reached {target}"


def parameter_values(info, overrides: Mapping[str, float]) -> dict[str, float]:
    """Every parameter's value as run: the modelDescription start, then the overrides.

    ``parameters`` of the run metadata holds only what the scenario set; this is the
    whole set, so that readers of results need not rebuild a model to learn a default.
    """
    values = {n: float(v.start) for n, v in info.variables.items()
              if v.causality == "parameter" and v.start is not None
              and v.type in ("Real", "Integer", "Float64", "Int32", "Int64")}
    values.update({n: float(v) for n, v in overrides.items()})
    return values


def _metadata(system: System, algorithm: MasterAlgorithm, stop_time: float,
              start_time: float) -> dict[str, Any]:
    from .. import __version__

    fmus = {name: {"source": c.source, "guid": c.info.guid, "sha256": c.info.file_hash,
                   "model_name": c.info.model_name, "fmi_version": c.info.fmi_version,
                   "step_ratio": c.step_ratio, "parameters": dict(c.parameters),
                   "parameter_values": parameter_values(c.info, c.parameters)}
            for name, c in system.components.items()}
    return {"package_version": __version__, "algorithm": algorithm.name,
            "step": algorithm.step, "algorithm_options": algorithm.options(),
            "start_time": start_time, "stop_time": stop_time,
            "fmus": fmus,
            "connections": [{"from": c.source, "to": c.target, "factor": c.factor,
                             "offset": c.offset} for c in system.connections]}


def simulate(system: System, algorithm: MasterAlgorithm, *, stop_time: float,
             start_time: float = 0.0, variables: Sequence[str] | None = None,
             interval: float | None = None, events: Sequence[Event] | EventSchedule = (),
             observers: Sequence[Observer] = ()) -> Results:
    """Run ``system`` and return the recorded :class:`~rotorcosim.cosim.results.Results`.

    ``variables=None`` records every output. A failed run returns the rows
    recorded before the failure with ``partial=True`` and the error text.
    """
    ts = TimeSeriesObserver(variables, interval=interval)
    ex = Execution(system, algorithm, stop_time=stop_time, start_time=start_time,
                   events=events, observers=[ts, *observers])
    report = ex.run()
    return _results(ts, report, _metadata(system, algorithm, stop_time, start_time))


def _results(ts: TimeSeriesObserver, report: ExecutionReport, meta: dict, *,
             take: bool = True) -> Results:
    """The run's :class:`Results`; ``take``: the rows are handed over from ``ts`` (not copied)."""
    t, v = ts.take() if take else ts.arrays()
    meta = dict(meta)
    meta.update({"wall_time_s": report.wall_time, "steps_done": report.last_tick,
                 "n_steps": report.n_steps, "us_per_step": report.us_per_step,
                 "engine": report.engine, "warnings": report.warnings,
                 "statistics": report.statistics, "notes": report.notes})
    res = Results(time=t, names=ts.variables, values=v, units=ts.units,
                  partial=not report.completed, error=report.error, metadata=meta)
    res.report = report  # type: ignore[attr-defined]
    return res


