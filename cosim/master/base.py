"""The master-algorithm interface and what every algorithm shares.

:class:`MasterAlgorithm` (setup on a system and its slaves, the step plan, engine
selection), :class:`MasterStatistics`, the :class:`StepPool` of parallel steps and
the option types. The algorithms themselves are in :mod:`.algorithms`,
:mod:`.coupling` and :mod:`.adaptive`; :mod:`.factory` makes one from a scenario.
"""

from __future__ import annotations

import ctypes
import math
import threading
from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass
from typing import Callable, Literal, Mapping, Sequence

from ..cores import usable_cores
from ..scenario import ScenarioError
from ..slaves import DISCARD, WARNING, FmuSlave, Slave, SlaveError
from .ticks import TICKS_PER_SECOND, TickError, to_ticks
from .wiring import MAX_RATIO_PERIOD, Wiring

__all__ = ["MasterAlgorithm", "MasterStatistics", "StepPool", "Extrapolation", "Engine",
           "EXTRAPOLATIONS", "ENGINES"]

Extrapolation = Literal["none", "linear"]
EXTRAPOLATIONS: tuple[str, ...] = ("none", "linear")
Engine = Literal["compiled", "python"]
ENGINES: tuple[str, ...] = ("compiled", "python")
#: ``on_rows(k, values)``: rows recorded by the compiled loop (see MasterAlgorithm.setup)
RowSink = Callable[..., None]


@dataclass
class MasterStatistics:
    """Counts of one run, kept by the algorithm (reported in summary.json).

    ``communication_steps`` are accepted steps; ``fmu_steps`` every
    ``fmi2DoStep`` call, including repeated iterations and rejected steps;
    ``iterations`` the coupling iterations summed over accepted steps (one
    per step without iteration).
    """

    communication_steps: int = 0
    fmu_steps: int = 0
    iterations: int = 0
    max_iterations: int = 0
    unconverged_steps: int = 0
    rejected_steps: int = 0
    event_rejections: int = 0
    forced_steps: int = 0
    rollbacks: int = 0
    smallest_step: float | None = None
    largest_step: float | None = None

    @property
    def mean_iterations(self) -> float:
        """Coupling iterations per accepted communication step."""
        return self.iterations / self.communication_steps if self.communication_steps else 0.0

    def as_dict(self) -> dict:
        d = asdict(self)
        d["mean_iterations"] = self.mean_iterations
        return d


class MasterAlgorithm(ABC):
    """A co-simulation master algorithm (strategy object).

    Parameters
    ----------
    step:
        Communication step (s), a whole number of nanoseconds. For
        variable-step algorithms, the grid on which events and recorded
        outputs lie.

    Attributes
    ----------
    warnings:
        fmi2Warning statuses seen during the run (as :class:`SlaveError`).
    notes:
        Remarks on how the options were applied (e.g. components that keep a
        zero-order hold because they cannot interpolate inputs).
    statistics:
        :class:`MasterStatistics` of the run.
    engine_used:
        ``"compiled"`` or ``"python"``: the loop that runs the steps (after
        :meth:`setup`).
    """

    name: str = "master"
    #: whether Wiring should track previous outputs and set input slopes
    _extrapolate: bool = False
    #: whether the algorithm's plan can be run by the compiled engine
    compiled_capable: bool = False

    def __init__(self, *, step: float, engine: Engine | None = None):
        if isinstance(step, bool) or not isinstance(step, (int, float)) \
                or not math.isfinite(step) or step <= 0:
            raise ValueError(f"{type(self).__name__}: step: expected a positive communication "
                             f"step, found {step!r}")
        try:
            self.step_ticks = to_ticks(step, what="step")
        except TickError as exc:
            raise ValueError(f"{type(self).__name__}: {exc}") from None
        if self.step_ticks == 0:
            raise ValueError(f"{type(self).__name__}: step: expected at least 1 ns, "
                             f"found {step!r}")
        if engine is not None and engine not in ENGINES:
            raise ValueError(f"{type(self).__name__}: engine: expected one of {list(ENGINES)}, "
                             f"found {engine!r}")
        if engine == "compiled" and not self.compiled_capable:
            raise ValueError(f"{type(self).__name__}: engine: 'compiled' runs the fixed-step "
                             "Jacobi and Gauss-Seidel masters only; expected 'python'")
        self.step = float(step)
        self.engine: Engine | None = engine
        self.engine_used: Engine = "python"
        self.warnings: list[SlaveError] = []
        self.notes: list[str] = []
        self.statistics = MasterStatistics()
        self.wiring: Wiring | None = None
        self._loop = None
        self._on_rows: RowSink | None = None
        self._record_every = 0
        self._pending = False

    def __repr__(self) -> str:
        return f"{type(self).__name__}(step={self.step!r})"

    def options(self) -> dict:
        """The algorithm's settings as plain values (for result metadata)."""
        return {"step": self.step}

    # -- setup ---------------------------------------------------------------
    def check(self, system) -> None:
        """Check that the algorithm can run ``system`` (before anything is instantiated).

        Raises
        ------
        ScenarioError
            Naming the component or key that does not fit.
        """

    def setup(self, system, slaves: Mapping[str, Slave], *, start_ticks: int = 0,
              record: Sequence[str] = (), record_every: int = 1,
              on_rows: RowSink | None = None) -> None:
        """Compile buffers and call lists for ``system`` with instantiated ``slaves``.

        With the compiled engine, the variables ``record`` (``"component.variable"``)
        are recorded by the loop itself at every ``record_every``-th
        communication point, as a :class:`~rotorcosim.cosim.observers.TimeSeriesObserver`
        reads them, and handed to ``on_rows(k, values)`` in blocks (rows in
        order; ``values[:, j]`` is ``record[j]``); see :meth:`finish_recording`.
        The Python engine ignores them (observers read the slaves directly).
        """
        w = Wiring(system, slaves, extrapolate=self._extrapolate)
        self.wiring = w
        self.statistics = MasterStatistics()
        self.notes = []
        if self._extrapolate:
            held = [n for i, n in enumerate(w.names) if w.inputs[i] and not w.interpolating[i]]
            for n in held:
                self.notes.append(f"component {n} does not declare canInterpolateInputs: its "
                                  "inputs are held constant over each step (zero-order hold)")
        self.t0 = int(start_ticks)
        self.dt = self.step_ticks
        period = 1
        for r in w.ratios:
            period = math.lcm(period, r)
        if period > MAX_RATIO_PERIOD:
            raise ScenarioError(system.origin, "step_ratio",
                                f"expected the least common multiple of the step ratios to be "
                                f"<= {MAX_RATIO_PERIOD}, found {period}")
        self.period = period
        self.h = [r * self.dt / TICKS_PER_SECOND for r in w.ratios]
        self.steppers = [s.stepper() for s in w.slaves]
        self.get_all = [w.get_op(i) if w.outputs[i] else None for i in range(len(w.names))]
        self.set_all = [w.set_op(i) if w.inputs[i] else None for i in range(len(w.names))]
        self._active = [{i for i, r in enumerate(w.ratios) if k % r == 0} for k in range(period)]
        self._compile()
        self.refresh_plan = [self._plan(r, refresh=True) for r in range(period)]
        self.engine_used = "python"
        self._loop = None
        self._pending = False
        if self.compiled_capable and self.engine != "python":
            self._setup_compiled(system, tuple(record), int(record_every), on_rows)

    def _setup_compiled(self, system, record: tuple[str, ...], every: int,
                        on_rows: RowSink | None) -> None:
        from ..engine import fastpath

        obstacle = self._compiled_obstacle()
        loop = None
        if on_rows is None:
            record = ()
        if obstacle is None:
            try:
                program = fastpath.master_program(self, record=record)
                n = max(1, len(record))
                loop = fastpath.make_loop(program, engine="compiled",
                                          buffer_rows=max(64, min(8192, (1 << 19) // n)),
                                          decimation=every if record else 0)
            except (fastpath.FastPathError, fastpath.FastPathSpecError) as exc:
                obstacle = f"the compiled loop cannot run this system ({exc})"
        if obstacle is not None:
            if self.engine == "compiled":
                raise ScenarioError(system.origin, "engine",
                                    f"expected a system the compiled engine can run, found: "
                                    f"{obstacle}; use engine = 'python'")
            self.notes.append(f"engine: python ({obstacle})")
            return
        self._loop, self.engine_used = loop, "compiled"
        self._on_rows = on_rows
        self._record_every = every if record else 0
        # the Wiring's output arrays mirror the loop's values after every call into it
        w = self.wiring
        self._mirror = [(w.out_vals[i], loop.address(f"{n}.{w.outputs[i][0]}"),
                         ctypes.sizeof(w.out_vals[i]))
                        for i, n in enumerate(w.names) if w.outputs[i]]

    def _compiled_obstacle(self) -> str | None:
        """Why the compiled engine cannot run the set-up system, or ``None``."""
        if getattr(self, "parallel", False):
            return "parallel = true steps the components on threads"
        for n, s in zip(self.wiring.names, self.wiring.slaves):
            if not isinstance(s, FmuSlave) and not hasattr(s, "fmi2_handle"):
                return f"component {n} is a {type(s).__name__}, not an FMI 2.0 FMU instance"
        return None

    def close(self) -> None:
        """Release resources held for the run (worker threads, the compiled loop)."""
        self._loop = None

    @abstractmethod
    def _compile(self) -> None: ...

    @abstractmethod
    def _plan(self, r: int, *, refresh: bool) -> list[tuple]: ...

    # -- the plan as data (for the compiled engine) ------------------------------
    def phase_entries(self, r: int) -> list[tuple]:
        """The operations of a communication step from a point ``k`` of phase ``r``.

        Entries ``(kind, component index, positions, clock)``: ``kind`` is
        ``"step"`` (``fmi2DoStep`` from ``k``), ``"set"`` (connected inputs
        at ``positions``, ``None`` = all, from the current connection values)
        or ``"get"`` (connected outputs); ``clock`` is the point the values
        belong to, ``0`` for ``k``, ``1`` for ``k + 1``. Exactly what
        :meth:`advance` does, in the same order.
        """
        raise NotImplementedError(f"{type(self).__name__} has no compiled plan")

    def refresh_entries(self, r: int) -> list[tuple]:
        """The operations of :meth:`refresh` at a point of phase ``r`` (clock 0)."""
        raise NotImplementedError(f"{type(self).__name__} has no compiled plan")

    def _bind(self, entries: Sequence[tuple]) -> list[tuple]:
        """``(kind, component, positions)`` entries as ``(op, component, function)`` calls."""
        w = self.wiring
        ops = []
        for kind, i, pos in entries:
            if kind == "get":
                ops.append((self.get_all[i] if pos is None else w.get_op(i, pos), i,
                            "fmi2GetReal"))
            elif kind == "set":
                ops.append((self.set_all[i] if pos is None else w.set_op(i, pos), i,
                            "fmi2SetReal"))
            else:
                raise ValueError(f"unknown plan entry {kind!r}")
        return ops

    def time(self, k: int) -> float:
        """Float time of communication point ``k``."""
        return (self.t0 + k * self.dt) / TICKS_PER_SECOND

    def _count_fixed_steps(self, k0: int, k1: int) -> None:
        """Statistics of fixed steps ``k0 -> k1`` (one iteration each)."""
        st = self.statistics
        n = k1 - k0
        st.communication_steps += n
        st.iterations += n
        st.max_iterations = max(st.max_iterations, 1 if n else 0)
        st.fmu_steps += sum(-(-k1 // r) - (-(-k0 // r)) for r in self.wiring.ratios)
        if n:
            h = self.dt / TICKS_PER_SECOND
            st.smallest_step = h
            st.largest_step = h

    # -- status --------------------------------------------------------------
    def _status(self, status: int, i: int, function: str, k: int) -> None:
        self._status_at(status, i, function, self.t0 + k * self.dt)

    def _status_at(self, status: int, i: int, function: str, ticks: int) -> None:
        """Handle a non-OK status of a call that belongs to master time ``ticks``."""
        slave = self.wiring.slaves[i]
        err = SlaveError(slave.name, function, status, ticks / TICKS_PER_SECOND,
                         slave.last_message())
        err.tick = (ticks - self.t0) // self.dt
        if status >= DISCARD:
            slave.mark_failed(status)
            raise err
        if status == WARNING:
            self.warnings.append(err)

    def _run(self, ops: list[tuple], k: int) -> None:
        self.wiring.clock[0] = self.t0 + k * self.dt
        for op, i, fname in ops:
            s = op()
            if s:
                self._status(s, i, fname, k)

    # -- stepping --------------------------------------------------------------
    def initialize(self) -> None:
        """Make outputs and inputs consistent at the first communication point."""
        if self._loop is not None:
            self._refresh_compiled(0)
            self._pending = self._record_every > 0
            return
        self._run(self.refresh_plan[0], 0)

    def refresh(self, k: int) -> None:
        """Re-read outputs and re-resolve inputs at ``k`` (after events wrote values)."""
        if self._loop is not None:
            return self._refresh_compiled(k)
        self._run(self.refresh_plan[k % self.period], k)

    @abstractmethod
    def advance(self, k0: int, k1: int) -> None:
        """Take communication steps ``k0 -> k1``; raise :class:`SlaveError` on failure."""

    def finish_recording(self, *, pending: bool = True) -> None:
        """Hand the rows the compiled loop recorded so far to ``on_rows``.

        ``pending``: also record the current point's row if it is due and not
        yet recorded (the loop leaves it until after the events of that point;
        pass False when the run stopped before the observers would have read
        it). Nothing to do with the Python engine.
        """
        if self._loop is None:
            return
        if pending:
            self._record_pending()
        self._pending = False
        self._deliver()

    # -- the compiled engine ---------------------------------------------------
    def _refresh_compiled(self, k: int) -> None:
        loop = self._loop
        if loop.k != k:
            raise RuntimeError(f"{type(self).__name__}: refresh at point {k}, but the compiled "
                               f"loop is at point {loop.k}")
        res = loop.refresh()
        self._sync()
        if res.warnings:
            self._warn(res.warnings)
        if res.reason == "error":
            self._fail(res.error)

    def _sync(self) -> None:
        memmove = ctypes.memmove
        for arr, address, nbytes in self._mirror:
            memmove(arr, address, nbytes)

    def _advance_compiled(self, k0: int, k1: int) -> None:
        self._count_fixed_steps(k0, k1)
        loop = self._loop
        if loop.k != k0:
            raise RuntimeError(f"{type(self).__name__}: advance from point {k0}, but the compiled "
                               f"loop is at point {loop.k}")
        self._record_pending()
        until = self.t0 + k1 * self.dt
        while True:
            res = loop.run(until_tick=until, record_end=False)
            self._sync()
            if res.warnings:
                self._warn(res.warnings)
            if res.reason == "done":
                break
            if res.reason == "buffer-full":
                self._deliver()
            elif res.reason == "error":
                self._deliver()
                self._fail(res.error)
        self._pending = self._record_every > 0 and k1 % self._record_every == 0

    def _record_pending(self) -> None:
        if not self._pending:
            return
        self._pending = False
        loop = self._loop
        if loop.record():
            return
        if not loop.failed:         # the buffer is full
            self._deliver()
            if loop.record():
                return
        self._deliver()
        self._fail(loop.error)

    def _deliver(self) -> None:
        ks, values = self._loop.flush()
        if len(ks) and self._on_rows is not None:
            self._on_rows(ks, values)

    def _slave_of(self, report):
        return self.wiring.slaves[self.wiring.index[report.slot]]

    def _warn(self, reports) -> None:
        for r in reports:
            self.warnings.append(r.slave_error(self._slave_of(r).last_message()))

    def _fail(self, report) -> None:
        slave = self._slave_of(report)
        slave.mark_failed(report.status)
        raise report.slave_error(slave.last_message())


def _check_extrapolation(owner: str, extrapolation) -> str:
    if extrapolation not in EXTRAPOLATIONS:
        raise ValueError(f"{owner}: extrapolation: expected one of {list(EXTRAPOLATIONS)}, "
                         f"found {extrapolation!r}")
    return extrapolation


class StepPool:
    """Worker threads that run the ``fmi2DoStep`` calls of one communication point.

    The steps of each phase are split into ``threads`` groups (round robin);
    the calling thread runs the first group, one worker thread each of the
    others. The FMUs' C functions are called through ctypes, which releases
    the GIL for the duration of each call, so the groups run concurrently.
    Each :meth:`run` costs two lock hand-overs per worker (a few to tens of
    microseconds), so threads pay only when a doStep costs clearly more.

    Parameters
    ----------
    phases:
        Per phase, the steps ``(step, component index, step ratio)``.
    threads:
        Number of threads including the caller's (>= 2).

    Example
    -------
    >>> calls = []
    >>> pool = StepPool([[(lambda t, h, n: calls.append(h) or 0, 0, 1),
    ...                   (lambda t, h, n: calls.append(2 * h) or 0, 1, 1)]], threads=2)
    >>> pool.run(0, 0.0, 1000)
    []
    >>> sorted(calls)
    [1e-06, 2e-06]
    >>> pool.close()
    """

    def __init__(self, phases: Sequence[Sequence[tuple]], *, threads: int):
        if isinstance(threads, bool) or not isinstance(threads, int) or threads < 2:
            raise ValueError(f"StepPool: threads: expected an integer >= 2, found {threads!r}")
        self.n_threads = threads
        self.groups = [[tuple(items[g::threads]) for g in range(threads)] for items in phases]
        self._phase = 0
        self._t = 0.0
        self._ticks = 0
        self._stop = False
        self._workers = []
        for w in range(1, threads):
            go, done = threading.Lock(), threading.Lock()
            go.acquire()
            done.acquire()
            worker = {"go": go, "done": done, "bad": [], "exc": None}
            th = threading.Thread(target=self._work, args=(w, worker), daemon=True,
                                  name=f"rotorcosim-step-{w}")
            worker["thread"] = th
            self._workers.append(worker)
            th.start()

    def _work(self, w: int, worker: dict) -> None:
        go, done = worker["go"], worker["done"]
        tps = TICKS_PER_SECOND
        while True:
            go.acquire()
            if self._stop:
                done.release()
                return
            bad = []
            try:
                t, H = self._t, self._ticks
                for step, i, r in self.groups[self._phase][w]:
                    s = step(t, r * H / tps, 1)
                    if s:
                        bad.append((s, i))
            except BaseException as exc:  # handed to the caller
                worker["exc"] = exc
            worker["bad"] = bad
            done.release()

    def run(self, phase: int, t: float, step_ticks: int) -> list[tuple[int, int]]:
        """Step every component of ``phase`` from ``t`` over ``ratio * step_ticks``.

        Returns ``(status, component index)`` of the calls that did not return
        fmi2OK, sorted by component.
        """
        self._phase, self._t, self._ticks = phase, t, step_ticks
        workers = self._workers
        for worker in workers:
            worker["go"].release()
        bad = []
        exc = None
        tps = TICKS_PER_SECOND
        try:
            for step, i, r in self.groups[phase][0]:
                s = step(t, r * step_ticks / tps, 1)
                if s:
                    bad.append((s, i))
        except BaseException as e:
            exc = e
        for worker in workers:
            worker["done"].acquire()
            bad.extend(worker["bad"])
            if worker["exc"] is not None and exc is None:
                exc, worker["exc"] = worker["exc"], None
        if exc is not None:
            raise exc
        if bad:
            bad.sort(key=lambda x: x[1])
        return bad

    def close(self) -> None:
        """Stop the worker threads."""
        if self._stop:
            return
        self._stop = True
        for worker in self._workers:
            worker["go"].release()
        for worker in self._workers:
            worker["done"].acquire()
            worker["thread"].join(timeout=1.0)


def _default_threads(n: int) -> int:
    return max(1, min(n, usable_cores()))


