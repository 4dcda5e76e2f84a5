"""Observers: read values at fixed communication intervals, never write.

:class:`TimeSeriesObserver` records ``"component.variable"`` signals into a
preallocated numpy array, one row per output interval, with one bound
``fmi2GetReal`` per component and row. A component with ``step_ratio = N``
is read only at its own communication points (its FMU is ahead of the master
in between); its values are held for the rows in between.

:class:`StreamingObserver` records the same rows into a buffer of ``chunk``
rows and hands every full buffer to its stream writers
(:class:`~rotorcosim.cosim.results.CsvStream`,
:class:`~rotorcosim.cosim.results.Hdf5Stream`), keeping only running
statistics: its memory does not grow with simulated time.

Example
-------
>>> from rotorcosim.cosim.observers import TimeSeriesObserver
>>> obs = TimeSeriesObserver(["rotor.x", "rotor.y"], interval=1e-4)
>>> obs.variables
('rotor.x', 'rotor.y')
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Mapping, Sequence

import numpy as np

from .master.ticks import TICKS_PER_SECOND, to_ticks
from .scenario import ScenarioError, split_name
from .slaves import DISCARD, Slave, SlaveError, real_array, vr_array

__all__ = ["Observer", "TimeSeriesObserver", "StreamingObserver", "ObserverContext"]


class ObserverContext:
    """What an observer may look at: the system, the slaves, the time grid."""

    def __init__(self, system, slaves: Mapping[str, Slave], *, start_ticks: int,
                 step_ticks: int, n_steps: int):
        self.system = system
        self.slaves = slaves
        self.start_ticks = start_ticks
        self.step_ticks = step_ticks
        self.n_steps = n_steps

    def time(self, k: int) -> float:
        return (self.start_ticks + k * self.step_ticks) / TICKS_PER_SECOND


class Observer(ABC):
    """Reads at communication points ``k`` that are multiples of :attr:`every`."""

    #: observe every this many communication steps
    every: int = 1

    def start(self, context: ObserverContext) -> None:
        """Called once after the slaves are initialized."""
        self.context = context

    @abstractmethod
    def observe(self, k: int) -> None:
        """Read values at communication point ``k``."""

    def finish(self, k: int, *, partial: bool) -> None:
        """Called once at the end (``k`` = last completed communication point)."""


class TimeSeriesObserver(Observer):
    """Record signals every ``interval`` seconds (default: every communication step).

    Parameters
    ----------
    variables:
        ``"component.variable"`` names (Real variables of any causality);
        ``None`` = every output of every component.
    interval:
        Recording interval (s), a whole number of communication steps.
    """

    def __init__(self, variables: Sequence[str] | None = None, *,
                 interval: float | None = None):
        self.variables = tuple(variables) if variables is not None else None
        self.interval = interval
        self.rows = 0

    def resolve(self, system, *, step_ticks: int, origin_key: str = "outputs") -> None:
        """Check the variables and interval against the system (before anything runs)."""
        if self.variables is None:
            self.variables = tuple(f"{n}.{v}" for n, c in system.components.items()
                                   for v in c.info.outputs()
                                   if c.info.variables[v].type == "Real")
        for j, name in enumerate(self.variables):
            key = f"{origin_key}.variables[{j}]"
            v = system.variable(name, key)
            if v.type != "Real":
                raise ScenarioError(system.origin, key, f"{name} is {v.type}; only Real "
                                                        "variables can be recorded")
        if self.interval is None:
            self.every = 1
        else:
            it = to_ticks(self.interval, what="interval")
            if it <= 0 or it % step_ticks:
                raise ScenarioError(system.origin, f"{origin_key}.interval",
                                    f"expected a positive whole number of steps "
                                    f"({step_ticks / TICKS_PER_SECOND!r} s), found "
                                    f"{self.interval!r}")
            self.every = it // step_ticks
        self.units = tuple(system.variable(n, "outputs").unit for n in self.variables)

    def start(self, context: ObserverContext) -> None:
        super().start(context)
        system = context.system
        if self.variables is None or not hasattr(self, "units"):
            self.resolve(system, step_ticks=context.step_ticks)
        n_rows = context.n_steps // self.every + 1
        self.time = np.empty(n_rows)
        self.data = np.empty((n_rows, len(self.variables)))
        self.rows = 0
        self._reads = _bind_reads(self.variables, context)

    def observe(self, k: int) -> None:
        r = self.rows
        row = self.data[r]
        self.time[r] = self.context.time(k)
        for getter, view, cols, ratio, slave in self._reads:
            if ratio == 1 or k % ratio == 0 or r == 0:
                s = getter()
                if s >= DISCARD:
                    slave.mark_failed(s)
                    err = SlaveError(slave.name, "fmi2GetReal", s, self.context.time(k),
                                     slave.last_message())
                    err.tick = k
                    raise err
                row[cols] = view
            else:
                row[cols] = self.data[r - 1, cols]
        self.rows = r + 1

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(time, values)`` of the rows recorded so far (copies)."""
        if not hasattr(self, "data"):  # the run stopped before recording started
            return np.empty(0), np.empty((0, len(self.variables or ())))
        return self.time[: self.rows].copy(), self.data[: self.rows].copy()

    def take(self) -> tuple[np.ndarray, np.ndarray]:
        """``(time, values)`` of the rows recorded, handed over: the observer keeps none.

        For the end of a run: where every row was recorded these are the
        recording's own arrays (no copy, so the rows are never held twice);
        afterwards :meth:`arrays` is empty.
        """
        if not hasattr(self, "data") or self.rows != len(self.time):
            t, v = self.arrays()
        else:
            t, v = self.time, self.data
        self.time, self.data = t[:0], v[:0]
        self.rows = 0
        return t, v


class StreamingObserver(TimeSeriesObserver):
    """Record signals like :class:`TimeSeriesObserver`, streaming chunks to writers.

    Parameters
    ----------
    variables, interval:
        As for :class:`TimeSeriesObserver`.
    writers:
        :class:`~rotorcosim.cosim.results.StreamWriter` objects; each is
        opened when the run starts and receives every chunk. Closing them
        (which renames their files into place) is the caller's job, because
        the final metadata are known only after the run.
    chunk:
        Rows per chunk.

    Example
    -------
    >>> import tempfile, pathlib
    >>> from rotorcosim.cosim.results import CsvStream
    >>> w = CsvStream(pathlib.Path(tempfile.mkdtemp()) / "results.csv")
    >>> obs = StreamingObserver(["rotor.x"], writers=[w], chunk=1024)
    >>> obs.chunk
    1024
    """

    def __init__(self, variables: Sequence[str] | None = None, *,
                 interval: float | None = None, writers: Sequence = (), chunk: int = 4096):
        super().__init__(variables, interval=interval)
        if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
            raise ValueError(f"StreamingObserver: chunk: expected an integer >= 1, found "
                             f"{chunk!r}")
        self.writers = list(writers)
        self.chunk = chunk
        self.last_time: float | None = None
        self.first_time: float | None = None

    def start(self, context: ObserverContext) -> None:
        Observer.start(self, context)
        from .results import RunningStatistics

        system = context.system
        if self.variables is None or not hasattr(self, "units"):
            self.resolve(system, step_ticks=context.step_ticks)
        n = len(self.variables)
        self.time = np.empty(self.chunk)
        self.data = np.empty((self.chunk, n))
        self._last = np.zeros(n)
        self._fill = 0
        self.rows = 0
        self.stats = RunningStatistics(self.variables)
        self._reads = _bind_reads(self.variables, context)
        for w in self.writers:
            w.open(self.variables, self.units)

    def observe(self, k: int) -> None:
        r = self._fill
        row = self.data[r]
        t = self.context.time(k)
        self.time[r] = t
        for getter, view, cols, ratio, slave in self._reads:
            if ratio == 1 or k % ratio == 0 or self.rows == 0:
                s = getter()
                if s >= DISCARD:
                    slave.mark_failed(s)
                    err = SlaveError(slave.name, "fmi2GetReal", s, t, slave.last_message())
                    err.tick = k
                    raise err
                row[cols] = view
            else:
                row[cols] = self._last[cols]
        self._last[:] = row
        if self.first_time is None:
            self.first_time = t
        self.last_time = t
        self.rows += 1
        self._fill = r + 1
        if self._fill == self.chunk:
            self.flush()

    def observe_rows(self, ks: np.ndarray, values: np.ndarray) -> None:
        """Record rows ``values[n]`` of points ``ks[n]`` at once (the compiled loop's rows).

        The rows :meth:`observe` would record one by one from the same values:
        a component with ``step_ratio = N`` read only at its own communication
        points (and at the first row), its values held in between.
        """
        n = len(ks)
        if not n:
            return
        block = np.array(values, dtype=float)
        first = self.rows == 0
        for _, _, cols, ratio, _ in self._reads:
            if ratio == 1:
                continue
            read = np.asarray(ks) % ratio == 0
            read[0] |= first
            src = np.maximum.accumulate(np.where(read, np.arange(n), -1))
            held = block[np.maximum(src, 0)][:, cols]
            held[src < 0] = self._last[cols]
            block[:, cols] = held
        times = (self.context.start_ticks + np.asarray(ks, dtype=np.int64)
                 * self.context.step_ticks) / TICKS_PER_SECOND
        self._last[:] = block[-1]
        if self.first_time is None:
            self.first_time = float(times[0])
        self.last_time = float(times[-1])
        self.rows += n
        i = 0
        while i < n:  # into the chunk buffer, handed on whenever it is full
            take = min(self.chunk - self._fill, n - i)
            self.time[self._fill:self._fill + take] = times[i:i + take]
            self.data[self._fill:self._fill + take] = block[i:i + take]
            self._fill += take
            i += take
            if self._fill == self.chunk:
                self.flush()

    def flush(self) -> None:
        """Hand the buffered rows to the writers and the statistics."""
        n = self._fill
        if not n:
            return
        t, v = self.time[:n], self.data[:n]
        for w in self.writers:
            w.append(t, v)
        self.stats.update(v)
        self._fill = 0

    def finish(self, k: int, *, partial: bool) -> None:
        self.flush()

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """No rows are kept in memory: empty ``(time, values)`` arrays."""
        return np.empty(0), np.empty((0, len(self.variables or ())))

    def take(self) -> tuple[np.ndarray, np.ndarray]:
        """No rows are kept in memory: empty arrays (the counts stay as they are)."""
        return self.arrays()


def _bind_reads(variables, context) -> list[tuple]:
    """One preallocated ``getReal`` per component for the recorded ``variables``.

    Each entry is ``(read, values_view, columns, step_ratio, slave)``.
    """
    groups: dict[str, list[int]] = {}
    for j, name in enumerate(variables):
        groups.setdefault(split_name(name)[0], []).append(j)
    reads = []
    for comp, cols in groups.items():
        slave = context.slaves[comp]
        vrs = vr_array([slave.vr(split_name(variables[j])[1]) for j in cols])
        vals = real_array(len(cols))
        view = np.ctypeslib.as_array(vals)
        ratio = context.system.components[comp].step_ratio
        reads.append((slave.real_getter(vrs, vals), view, np.array(cols), ratio, slave))
    return reads
