"""The engines of the fast path: the C loop and its pure-Python twin.

:class:`CompiledLoop` runs a :class:`~rotorcosim.cosim.engine.program.Program`
in the C library, :class:`PythonLoop` interprets the same tables in Python;
:func:`make_loop` makes either, :func:`collect` runs one to the end and
returns a :class:`Recording`. Public names are re-exported by
:mod:`rotorcosim.cosim.engine.fastpath`.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, replace
from functools import partial
from typing import Literal

import numpy as np

from .build import (
    _RC_BUFFER_FULL,
    _RC_DONE,
    _RC_ERROR,
    _RC_FAILED,
    _RC_WARNING,
    _STATUS_NAMES,
    COPY_AFFINE,
    COPY_DIFF,
    COPY_EXTRAP,
    COPY_PLAIN,
    COPY_SLOPE,
    FUNCTION_NAMES,
    MAX_EXACT_TICK,
    OP_GET,
    OP_SET,
    OP_SET_DER,
    OP_STEP,
    FastPathError,
    FastPathSpecError,
    _Copy,
    _dbl,
    _Engine,
    _i32,
    _i64,
    _Op,
    _Report,
    _Slot,
    load_library,
)
from .program import OpSpec, Program

__all__ = ["FmiReport", "RunResult", "Recording", "CompiledLoop", "PythonLoop", "make_loop",
           "collect"]

Engine = Literal["compiled", "python"]
StopReason = Literal["done", "buffer-full", "error", "warning"]
_REASONS: dict[int, StopReason] = {_RC_DONE: "done", _RC_BUFFER_FULL: "buffer-full",
                                   _RC_ERROR: "error", _RC_WARNING: "warning"}


# -- results -----------------------------------------------------------------------------
@dataclass(frozen=True)
class FmiReport:
    """A non-OK status of one FMI call in the loop."""

    slot: str
    function: str
    status: int
    k: int
    tick: int
    time: float

    @property
    def status_name(self) -> str:
        s = self.status
        return _STATUS_NAMES[s] if 0 <= s < len(_STATUS_NAMES) else f"status {s}"

    def __str__(self) -> str:
        return (f"component {self.slot}: {self.function} at t = {self.time:.9g} s returned "
                f"{self.status_name}")

    def slave_error(self, message: str = ""):
        """This report as the master's :class:`~rotorcosim.cosim.slaves.SlaveError`.

        ``message`` is the FMU's log text (``slave.last_message()``); the
        error's ``tick`` attribute is the communication point index, as the
        Python master algorithms set it.

        Example
        -------
        >>> r = FmiReport("tdb", "fmi2DoStep", 3, 15000, 150000000, 0.15)
        >>> str(r.slave_error("contact force not finite"))
        'component tdb: fmi2DoStep at t = 0.15 s returned fmi2Error: contact force not finite'
        """
        from ..slaves import SlaveError

        err = SlaveError(self.slot, self.function, self.status, self.time, message)
        err.tick = self.k
        return err


@dataclass(frozen=True)
class RunResult:
    """What one :meth:`CompiledLoop.run` call did and why it stopped.

    ``k``/``tick``/``time``: the communication point reached (on an error,
    the point the failed step started from). ``rows``: rows waiting in the
    observer buffer. ``warnings``: warnings seen during the call (complete
    with ``stop_on_warning``; otherwise up to the log capacity).
    """

    reason: StopReason
    steps: int
    k: int
    tick: int
    time: float
    rows: int
    error: FmiReport | None = None
    warnings: tuple[FmiReport, ...] = ()


@dataclass(frozen=True)
class Recording:
    """Observer rows of a run (:func:`collect`)."""

    columns: tuple[str, ...]
    k: np.ndarray
    ticks: np.ndarray
    time: np.ndarray
    values: np.ndarray
    outcome: RunResult
    warnings: tuple[FmiReport, ...] = ()
    flushes: int = 0

    def column(self, name: str) -> np.ndarray:
        """Values of observer ``name``."""
        if name not in self.columns:
            raise KeyError(f"no observer {name!r}; expected one of {list(self.columns)}")
        return self.values[:, self.columns.index(name)]


# -- engines -------------------------------------------------------------------------------
class _Loop:
    """Common tables and bookkeeping of both engines."""

    engine: Engine

    def __init__(self, program: Program, *, buffer_rows: int = 4096, decimation: int = 1,
                 stop_on_warning: bool = True, log_capacity: int | None = None):
        if not isinstance(program, Program):
            raise FastPathSpecError(f"expected a Program, found {type(program).__name__}")
        for label, v, lo in (("buffer_rows", buffer_rows, 1), ("decimation", decimation, 0)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise FastPathSpecError(f"{label}: expected an integer >= {lo}, found {v!r}")
        self.program = p = program
        L = p.period
        refresh = p.refresh_phases
        record = p.record_phases
        # one op table: shared refresh ops, per-phase refresh ops, step ops, record ops
        groups: list[tuple[str, int, tuple[OpSpec, ...]]] = [("init", -1, p.init_ops)]
        if refresh is not None:
            groups += [("refresh", r, ph) for r, ph in enumerate(refresh)]
        groups += [("step", r, ph) for r, ph in enumerate(p.phases)]
        if record is not None:
            groups += [("record", r, ph) for r, ph in enumerate(record)]
        ranges: dict[tuple[str, int], tuple[int, int]] = {}
        all_ops: list[OpSpec] = []
        for sec, r, ops in groups:
            ranges[sec, r] = (len(all_ops), len(all_ops) + len(ops))
            all_ops += list(ops)
        logged = [p.init_ops] + list(refresh or ()) + list(p.phases)
        max_ops = max(len(ph) for ph in logged)
        cap = max(64, max_ops) if log_capacity is None else int(log_capacity)
        if stop_on_warning and cap < max_ops:
            raise FastPathSpecError(f"log_capacity: expected >= {max_ops} (operations in one "
                                    f"step), found {cap}")
        self._slots = (_Slot * len(p.handles))()
        for i, hd in enumerate(p.handles):
            (self._slots[i].component, self._slots[i].set_real, self._slots[i].get_real,
             self._slots[i].do_step, self._slots[i].set_real_input_derivatives) = hd.addresses()
        n_copies = sum(len(o.pre) + len(o.post) for o in all_ops)
        self._ops = (_Op * max(1, len(all_ops)))()
        self._copies = (_Copy * max(1, n_copies))()
        c = 0
        for j, o in enumerate(all_ops):
            op = self._ops[j]
            op.kind, op.slot, op.n, op.vr, op.val = o.kind, o.slot, o.n, o.vr, o.val
            op.tick_offset, op.h = o.tick_offset, o.h
            op.function = o.kind if o.function is None else o.function
            op.copy_begin = c
            for cp in o.pre:
                self._copies[c] = _Copy(cp[0], cp[1], cp[2], cp[3], cp[4], 0, cp[5], cp[6], cp[7])
                c += 1
            op.copy_mid = c
            for cp in o.post:
                self._copies[c] = _Copy(cp[0], cp[1], cp[2], cp[3], cp[4], 0, cp[5], cp[6], cp[7])
                c += 1
            op.copy_end = c
        self._ranges = {}
        for sec in ("refresh", "step", "record"):
            begin, end = (_i32 * L)(), (_i32 * L)()
            for r in range(L):
                if sec == "refresh" and refresh is None:
                    a, b = ranges["init", -1]
                elif sec == "record" and record is None:
                    a = b = len(all_ops)
                else:
                    a, b = ranges[sec, r]
                begin[r], end[r] = a, b
            self._ranges[sec] = (begin, end)
        self._vrs = (ctypes.c_uint * max(1, len(p.vrs)))(*p.vrs)
        max_n = max([o.n for o in all_ops if o.kind == OP_SET_DER] + [1])
        self._orders = (ctypes.c_int * max_n)(*([1] * max_n))
        self._values = (_dbl * max(1, p.n_values))()
        n_obs = len(p.observer_index)
        self._obs = (_i32 * max(1, n_obs))(*p.observer_index)
        self._buf = (_dbl * max(1, buffer_rows * n_obs))()
        self._buf_k = (_i64 * buffer_rows)()
        self._log = (_Report * max(1, cap))()
        e = self._e = _Engine()
        e.n_slots, e.period = len(p.handles), L
        e.slots, e.ops, e.copies = self._slots, self._ops, self._copies
        e.phase_begin, e.phase_end = self._ranges["step"]
        e.refresh_begin, e.refresh_end = self._ranges["refresh"]
        e.record_begin, e.record_end = self._ranges["record"]
        e.vrs, e.orders, e.values = self._vrs, self._orders, self._values
        e.t0, e.dt, e.ticks_per_second = p.start_ticks, p.step_ticks, p.ticks_per_second
        e.n_obs, e.obs = n_obs, self._obs
        e.stop_on_warning = 1 if stop_on_warning else 0
        e.decimation = int(decimation) if n_obs else 0
        e.buf_rows, e.rows, e.buf, e.buf_k = int(buffer_rows), 0, self._buf, self._buf_k
        e.k, e.n_warnings, e.log_capacity, e.log_count, e.log = 0, 0, cap, 0, self._log
        e.failed = 0
        self._all_ops = all_ops
        self._ready = False
        self._prepare()

    def _prepare(self) -> None:
        pass

    # -- state --------------------------------------------------------------------
    @property
    def k(self) -> int:
        """Current communication point."""
        return int(self._e.k)

    @property
    def tick(self) -> int:
        return self.program.start_ticks + self.k * self.program.step_ticks

    @property
    def time(self) -> float:
        return self.program.time(self.k)

    @property
    def n_warnings(self) -> int:
        return int(self._e.n_warnings)

    @property
    def rows(self) -> int:
        """Observer rows waiting in the buffer."""
        return int(self._e.rows)

    @property
    def failed(self) -> bool:
        return bool(self._e.failed)

    @property
    def error(self) -> FmiReport | None:
        """The failure that stopped the loop, if any."""
        return self._report(self._e.error) if self._e.failed else None

    def value(self, name: str) -> float:
        """Current pool value of ``"slot.port"``."""
        if name not in self.program.names:
            raise KeyError(f"no value {name!r}; expected one of {sorted(self.program.names)}")
        return float(self._values[self.program.names[name]])

    def address(self, name: str) -> int:
        """Memory address of the pool entry ``"slot.port"`` (a double; valid while the
        loop exists), e.g. to mirror a block of values with ``ctypes.memmove``."""
        if name not in self.program.names:
            raise KeyError(f"no value {name!r}; expected one of {sorted(self.program.names)}")
        return ctypes.addressof(self._values) + ctypes.sizeof(_dbl) * self.program.names[name]

    def _report(self, r: _Report) -> FmiReport:
        k = int(r.k)
        return FmiReport(self.program.slot_names[r.slot], FUNCTION_NAMES.get(r.function, "?"),
                         int(r.status), k, self.program.start_ticks + k * self.program.step_ticks,
                         self.program.time(k))

    def _drain(self) -> tuple[FmiReport, ...]:
        e = self._e
        out = tuple(self._report(self._log[i]) for i in range(min(e.log_count, e.log_capacity)))
        e.log_count = 0
        return out

    def _result(self, code: int, steps: int) -> RunResult:
        if code == _RC_FAILED:
            raise FastPathError(f"{self.engine} loop: stopped by an earlier error "
                                f"({self._report(self._e.error)}); it cannot run again")
        err = self._report(self._e.error) if code == _RC_ERROR else None
        return RunResult(_REASONS[code], steps, self.k, self.tick, self.time, self.rows, err,
                         self._drain())

    # -- public operations ----------------------------------------------------------
    def refresh(self) -> RunResult:
        """Run the refresh operations of the current point.

        Call it once before the first :meth:`run` (it makes inputs and outputs
        consistent at the starting point) and again after anything outside the
        loop changed an FMU (an event setting a parameter).
        """
        res = self._result(self._refresh(), 0)
        self._ready = res.reason != "error"
        return res

    def record(self) -> bool:
        """Write one observer row for the current point.

        Runs the program's record operations of the point first. Returns
        False if the buffer is full (flush and call again) or if a record
        operation failed (then :attr:`failed` is true and :attr:`error` says
        why).
        """
        return self._record() == 1

    def run(self, *, n_steps: int | None = None, until_tick: int | None = None,
            record_end: bool = True) -> RunResult:
        """Take communication steps until done, the buffer is full, a warning or an error.

        Parameters
        ----------
        n_steps:
            Steps to take from the current point.
        until_tick:
            Stop at this master tick (a communication point).
        record_end:
            Record the row of the point the run stops at (if it is a
            recording point); with False the caller records it later with
            :meth:`record` (e.g. after applying an event there).

        Example
        -------
        >>> res = loop.run(n_steps=1000)   # doctest: +SKIP
        >>> res.reason, res.steps          # doctest: +SKIP
        ('done', 1000)
        """
        p = self.program
        if not self._ready:
            raise FastPathError(f"{self.engine} loop: call refresh() before run()")
        if (n_steps is None) == (until_tick is None):
            raise FastPathSpecError("run: give exactly one of n_steps and until_tick")
        if n_steps is not None:
            if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) \
                    or n_steps < 0:
                raise FastPathSpecError(f"run: n_steps: expected an integer >= 0, found "
                                        f"{n_steps!r}")
            k_end = self.k + int(n_steps)
        else:
            q, rem = divmod(int(until_tick) - p.start_ticks, p.step_ticks)
            if rem or q < self.k:
                raise FastPathSpecError(
                    f"run: until_tick: expected a communication point >= {self.tick} "
                    f"(start {p.start_ticks} + a multiple of {p.step_ticks}), found {until_tick}")
            k_end = q
        if abs(p.start_ticks + k_end * p.step_ticks) > MAX_EXACT_TICK:
            raise FastPathSpecError(f"run: tick {p.start_ticks + k_end * p.step_ticks} exceeds "
                                    f"2**53, where float time would lose exactness")
        k0 = self.k
        code = self._run(k_end, 1 if record_end else 0)
        return self._result(code, self.k - k0)

    def flush(self) -> tuple[np.ndarray, np.ndarray]:
        """Copy out the buffered rows ``(k, values)`` and empty the buffer."""
        e = self._e
        n, m = int(e.rows), int(e.n_obs)
        ks = np.ctypeslib.as_array(self._buf_k)[:n].copy()
        vals = np.ctypeslib.as_array(self._buf)[: n * m].reshape(n, m).copy() if m \
            else np.zeros((n, 0))
        e.rows = 0
        return ks, vals

    def _run(self, k_end: int, record_end: int) -> int:
        raise NotImplementedError

    def _refresh(self) -> int:
        raise NotImplementedError

    def _record(self) -> int:
        raise NotImplementedError


class CompiledLoop(_Loop):
    """The program run by the compiled C loop.

    Parameters
    ----------
    program:
        A :class:`Program` on instantiated, initialized FMUs.
    buffer_rows:
        Observer rows held before :meth:`run` returns ``"buffer-full"``.
    decimation:
        Record point ``k`` when ``k % decimation == 0`` (0: never).
    stop_on_warning:
        Return ``"warning"`` at the end of a step that produced a warning
        (so every warning is reported with its time); otherwise only count.
    log_capacity:
        Warnings held between returns (default: max(64, ops in one step)).

    Example
    -------
    >>> loop = CompiledLoop(program, buffer_rows=1024)   # doctest: +SKIP
    """

    engine: Engine = "compiled"

    def _prepare(self) -> None:
        self._lib = load_library()
        self._ref = ctypes.byref(self._e)

    def _run(self, k_end: int, record_end: int) -> int:
        return self._lib.rc_run(self._ref, k_end, record_end)

    def _refresh(self) -> int:
        return self._lib.rc_refresh(self._ref)

    def _record(self) -> int:
        return self._lib.rc_record(self._ref)


class PythonLoop(_Loop):
    """The same program interpreted in Python (the reference for the compiled loop).

    Same parameters and results as :class:`CompiledLoop`; the FMI calls go
    through the FMUs' ctypes functions with the same preallocated arrays.
    """

    engine: Engine = "python"

    def _prepare(self) -> None:
        v = self._values
        dsz, usz = ctypes.sizeof(_dbl), ctypes.sizeof(ctypes.c_uint)

        def dview(off, n):
            return (_dbl * n).from_buffer(v, off * dsz)

        def uview(off, n):
            return (ctypes.c_uint * n).from_buffer(self._vrs, off * usz)

        compiled = []
        for j, o in enumerate(self._all_ops):
            hd = self.program.handles[o.slot]
            comp = hd.component
            if o.kind == OP_SET:
                fn = partial(hd.set_real, comp, uview(o.vr, o.n), o.n, dview(o.val, o.n))
            elif o.kind == OP_SET_DER:
                fn = partial(hd.set_real_input_derivatives, comp, uview(o.vr, o.n), o.n,
                             self._orders, dview(o.val, o.n))
            elif o.kind == OP_STEP:
                fn = partial(hd.do_step, comp)
            elif o.kind == OP_GET:
                fn = partial(hd.get_real, comp, uview(o.vr, o.n), o.n, dview(o.val, o.n))
            else:
                fn = None
            compiled.append((o.kind, fn, tuple(o.pre), tuple(o.post), j, o.h))

        def sections(name):
            begin, end = self._ranges[name]
            return tuple(tuple(compiled[begin[r]:end[r]]) for r in range(self.program.period))

        self._py_refresh = sections("refresh")
        self._py_phases = sections("step")
        self._py_record = sections("record")

    @staticmethod
    def _run_copies(v, copies) -> None:
        for mode, dst, src, aux, flag, a, b, c in copies:
            if mode == COPY_PLAIN:
                v[dst] = v[src]
            elif mode == COPY_AFFINE:
                v[dst] = v[src] * a + b
            elif mode == COPY_DIFF:
                v[dst] = (v[src] - v[aux]) * a
            elif mode == COPY_SLOPE:
                v[dst] = (v[src] - v[aux]) * a * b / c if v[flag] != 0.0 else 0.0
            elif mode == COPY_EXTRAP:
                x = v[src] * a + b
                if v[flag] != 0.0:
                    x = x + v[aux] * c
                v[dst] = x
            else:
                v[dst] = a

    def _exec(self, ops, k: int, *, quiet: bool = False) -> int:
        """Run ``ops`` at point ``k``: 0, or the failing status; returns -1 on warnings."""
        e, v, copies = self._e, self._values, self._run_copies
        t = (e.t0 + k * e.dt) / e.ticks_per_second
        warned = 0
        for kind, fn, pre, post, j, h in ops:
            if pre:
                copies(v, pre)
            if kind == OP_STEP:
                s = fn(t, h, 1)
            elif fn is None:
                s = 0
            else:
                s = fn()
            if s < 2 and post:
                copies(v, post)
            if s == 0:
                continue
            if s == 1:
                if quiet:
                    continue
                e.n_warnings += 1
                if e.log_count < e.log_capacity:
                    self._log_report(self._log[e.log_count], j, s, k)
                    e.log_count += 1
                warned = 1
                continue
            self._log_report(e.error, j, s, k)
            e.failed = 1
            return s
        return -warned

    def _log_report(self, r: _Report, j: int, status: int, k: int) -> None:
        op = self._ops[j]
        r.slot, r.op, r.function, r.status = op.slot, j, op.function, status
        r.k = k + op.tick_offset

    def _record(self) -> int:
        e, v = self._e, self._values
        if e.failed:
            return -1
        if e.rows >= e.buf_rows:
            return 0
        if self._exec(self._py_record[e.k % e.period], e.k, quiet=True) > 0:
            return -1
        m = e.n_obs
        base = e.rows * m
        for j in range(m):
            self._buf[base + j] = v[self._obs[j]]
        self._buf_k[e.rows] = e.k
        e.rows += 1
        return 1

    def _refresh(self) -> int:
        e = self._e
        if e.failed:
            return _RC_FAILED
        s = self._exec(self._py_refresh[e.k % e.period], e.k)
        if s > 0:
            return _RC_ERROR
        return _RC_WARNING if s < 0 and e.stop_on_warning else _RC_DONE

    def _run(self, k_end: int, record_end: int) -> int:
        e = self._e
        if e.failed:
            return _RC_FAILED
        dec = e.decimation
        if dec > 0 and e.rows >= e.buf_rows and e.k < k_end:
            return _RC_BUFFER_FULL
        phases, L, run_ops, record = self._py_phases, e.period, self._exec, self._record
        stop_on_warning = e.stop_on_warning
        k = e.k
        while k < k_end:
            s = run_ops(phases[k % L], k)
            if s > 0:
                return _RC_ERROR
            k += 1
            e.k = k
            if dec > 0 and k % dec == 0 and (k < k_end or record_end):
                if record() < 0:
                    return _RC_ERROR
                if e.rows >= e.buf_rows and k < k_end:
                    return _RC_BUFFER_FULL
            if s < 0 and stop_on_warning:
                return _RC_WARNING
        return _RC_DONE


def make_loop(program: Program, *, engine: Engine = "compiled", buffer_rows: int = 4096,
              decimation: int = 1, stop_on_warning: bool = True,
              log_capacity: int | None = None) -> CompiledLoop | PythonLoop:
    """A :class:`CompiledLoop` or :class:`PythonLoop` for ``program``.

    Example
    -------
    >>> loop = make_loop(program, engine="python")   # doctest: +SKIP
    """
    cls = {"compiled": CompiledLoop, "python": PythonLoop}.get(engine)
    if cls is None:
        raise FastPathSpecError(f"engine: expected 'compiled' or 'python', found {engine!r}")
    return cls(program, buffer_rows=buffer_rows, decimation=decimation,
               stop_on_warning=stop_on_warning, log_capacity=log_capacity)


def collect(loop: CompiledLoop | PythonLoop, *, n_steps: int | None = None,
            until_tick: int | None = None, initialize: bool = True,
            record_initial: bool = True) -> Recording:
    """Run ``loop`` to the end (or to the first error) and gather every observer row.

    Parameters
    ----------
    loop:
        A fresh or partly run loop.
    n_steps, until_tick:
        Where to stop (as in :meth:`CompiledLoop.run`).
    initialize:
        Run the refresh operations first (:meth:`CompiledLoop.refresh`).
    record_initial:
        Record the starting point as the first row.

    Returns
    -------
    Recording
        Rows up to the end, or up to the last recorded point before an
        error; ``outcome.reason`` is ``"done"`` or ``"error"``.

    Example
    -------
    >>> rec = collect(make_loop(program), n_steps=100)   # doctest: +SKIP
    """
    p = loop.program
    if n_steps is not None:
        until_tick = p.start_ticks + (loop.k + int(n_steps)) * p.step_ticks
    chunks: list[tuple[np.ndarray, np.ndarray]] = []
    warnings: list[FmiReport] = []
    flushes = steps = 0
    res = loop.refresh() if initialize else None
    if res is not None:
        warnings.extend(res.warnings)
    outcome = res if res is not None and res.reason == "error" else None
    if outcome is None and record_initial and not loop.record():
        if not loop.failed:
            chunks.append(loop.flush())
            flushes += 1
            loop.record()
        if loop.failed:
            outcome = RunResult("error", 0, loop.k, loop.tick, loop.time, loop.rows, loop.error)
    if outcome is None:
        while True:
            res = loop.run(until_tick=until_tick)
            steps += res.steps
            warnings.extend(res.warnings)
            if res.reason == "buffer-full":
                chunks.append(loop.flush())
                flushes += 1
            elif res.reason != "warning":
                break
        outcome = replace(res, steps=steps, rows=0, warnings=())
    chunks.append(loop.flush())
    k = np.concatenate([c[0] for c in chunks]).astype(np.int64)
    return Recording(columns=p.observers, k=k, ticks=p.start_ticks + k * p.step_ticks,
                     time=np.array([p.time(int(x)) for x in k]),
                     values=np.concatenate([c[1] for c in chunks], axis=0),
                     outcome=outcome, warnings=tuple(warnings), flushes=flushes)
