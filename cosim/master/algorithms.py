"""Master algorithms: fixed-step Jacobi and Gauss-Seidel as strategy objects.

Beyond the defaults (fixed step, zero-order hold) both take options:
``extrapolation="linear"`` (first-order input extrapolation through
``fmi2SetRealInputDerivatives``, below) and, for Jacobi, ``parallel=True``
(the ``fmi2DoStep`` calls of one communication point run on worker threads).
Iterative coupling with rollback is :class:`~rotorcosim.cosim.master.coupling.Iterative`,
adaptive communication steps :class:`~rotorcosim.cosim.master.adaptive.Adaptive`.

An algorithm is given the checked :class:`~rotorcosim.cosim.system.System`
and its instantiated slaves once (:meth:`MasterAlgorithm.setup`); it then
compiles everything the inner loop needs -- preallocated ctypes buffers, the
value copies of every connection, the FMI calls per communication point --
into flat lists, so that a step is a few Python loops over bound callables.
Algorithms step; they never log, plot or record (observers read, events
write). Status codes other than fmi2OK are handed back: warnings are
collected in :attr:`MasterAlgorithm.warnings`, discard/error/fatal raise
:class:`~rotorcosim.cosim.slaves.SlaveError` with the failing tick.

Time is integer ticks (:mod:`rotorcosim.cosim.master.ticks`); the float time of
communication point ``k`` is ``(t0 + k * dt) / 1e9``, computed from integers
at every call, so there is no accumulated drift.

Semantics of one communication step ``t_k -> t_{k+1}``:

* **Jacobi**: every active slave steps from ``t_k`` with the inputs set at
  ``t_k``; then outputs are read, and inputs/feedthrough outputs are
  resolved in port order (see below) for ``t_{k+1}``.
* **Gauss-Seidel**: slaves step one after the other in
  :meth:`~rotorcosim.cosim.system.System.gauss_seidel_order`; each sets its
  inputs from the newest values (outputs at ``t_{k+1}`` of slaves already
  stepped), steps, and its outputs are read at once.

Direct feedthrough: at each communication point, connected inputs and the
outputs that depend on them directly are visited in a topological order of
the port graph, so an output is read only after the inputs it depends on
were set (algebraic loops are rejected by the system check).

Multi-rate: a component with ``step_ratio = N`` steps every N communication
steps over ``N * step``; its inputs are sampled at its own communication
points and its outputs become visible when the master reaches the end of its
step (held in between).

Input extrapolation (``extrapolation="linear"``): the slope of every
connection is the backward difference of its source over the source's last
communication step, ``du = factor * (y(t_s) - y(t_s - h_s)) / h_s``, and the
value set at time ``t`` is ``factor * y(t_s) + offset + du * (t - t_s)``,
where ``t_s`` is the time of the source's newest output. For Jacobi
(``t_s <= t``) this is linear extrapolation; for Gauss-Seidel, a source that
already stepped to ``t + h`` gives linear *interpolation* between its last
two outputs. The target FMU then extrapolates ``u(t) = u + du (t - t_k)``
over its step. Components that do not declare ``canInterpolateInputs`` keep
the zero-order hold (the value ``factor * y + offset``, no slope); they are
listed in :attr:`MasterAlgorithm.notes`. The first step has no history and
is a zero-order hold.

Engines (``engine=``): the plan of a Jacobi or Gauss-Seidel step is data
(:meth:`MasterAlgorithm.phase_entries`, :meth:`MasterAlgorithm.refresh_entries`);
the Python engine binds it to ctypes calls run by the loops below, the
compiled engine (the default where every component is an FMU instance)
translates the very same plan into a program for the C loop of
:mod:`rotorcosim.cosim.engine.fastpath` (:func:`~rotorcosim.cosim.engine.fastpath.master_program`),
which returns to Python only at events, full output buffers, warnings,
errors and the points where an observer other than a time series reads.
Both call the same FMI functions with the same arguments in the same order,
so the results agree to the bit. With the compiled engine, time-series
observers are fed with rows the loop records (:meth:`MasterAlgorithm.setup`).
The iterative and adaptive masters always run in Python.

Example
-------
>>> from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
>>> GaussSeidel(step=1e-5).step_ticks
10000
>>> Jacobi(step=0.0)
Traceback (most recent call last):
...
ValueError: Jacobi: step: expected a positive communication step, found 0.0
"""

from __future__ import annotations

from typing import Sequence

from ..scenario import ScenarioError, split_name
from .base import (
    Engine,
    Extrapolation,
    MasterAlgorithm,
    MasterStatistics,
    StepPool,
    _check_extrapolation,
    _default_threads,
)
from .ticks import TICKS_PER_SECOND
from .wiring import Wiring, can_interpolate_inputs, input_derivative_setter

__all__ = ["MasterAlgorithm", "MasterStatistics", "Jacobi", "GaussSeidel", "Wiring",
           "StepPool", "Extrapolation", "Engine", "can_interpolate_inputs",
           "input_derivative_setter"]


class Jacobi(MasterAlgorithm):
    """All slaves step in parallel from the same communication point.

    Parameters
    ----------
    step:
        Communication step (s).
    extrapolation:
        ``"none"`` (zero-order hold, default) or ``"linear"`` (first-order
        input extrapolation, second-order accurate coupling).
    parallel:
        Run the doStep calls of each communication point on worker threads
        (Python engine).
    threads:
        Number of threads with ``parallel`` (default: ``min(components, CPUs)``).
    engine:
        ``"compiled"``: the inner loop runs in C (:mod:`rotorcosim.cosim.engine.fastpath`),
        with the same FMI calls (less the reads nothing uses) and bit-identical
        results; ``"python"``: the reference loop in Python. Default
        (``None``): compiled when every component is an FMU instance and
        ``parallel`` is off, else Python (with a note).

    Example
    -------
    >>> Jacobi(step=1e-4)
    Jacobi(step=0.0001)
    >>> Jacobi(step=1e-4, extrapolation="linear", parallel=True)
    Jacobi(step=0.0001, extrapolation='linear', parallel=True)
    >>> Jacobi(step=1e-4, engine="python")
    Jacobi(step=0.0001, engine='python')
    """

    name = "jacobi"
    compiled_capable = True

    def __init__(self, *, step: float, extrapolation: Extrapolation = "none",
                 parallel: bool = False, threads: int | None = None,
                 engine: Engine | None = None):
        super().__init__(step=step, engine=engine)
        self.extrapolation = _check_extrapolation("Jacobi", extrapolation)
        self._extrapolate = extrapolation == "linear"
        if not isinstance(parallel, bool):
            raise ValueError(f"Jacobi: parallel: expected True or False, found {parallel!r}")
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                    or threads < 1):
            raise ValueError(f"Jacobi: threads: expected an integer >= 1, found {threads!r}")
        if parallel and engine == "compiled":
            raise ValueError("Jacobi: engine: the compiled engine steps the components serially; "
                             "parallel=True needs engine='python'")
        self.parallel = parallel
        self.threads = threads
        self.pool: StepPool | None = None

    def __repr__(self) -> str:
        extra = ""
        if self.extrapolation != "none":
            extra += f", extrapolation={self.extrapolation!r}"
        if self.parallel:
            extra += ", parallel=True"
        if self.threads is not None:
            extra += f", threads={self.threads!r}"
        if self.engine is not None:
            extra += f", engine={self.engine!r}"
        return f"Jacobi(step={self.step!r}{extra})"

    def options(self) -> dict:
        return {"step": self.step, "extrapolation": self.extrapolation,
                "parallel": self.parallel, "threads": self.threads, "engine": self.engine}

    def _compile(self) -> None:
        w = self.wiring
        self.steps = [tuple((self.steppers[i], i, self.h[i]) for i in range(len(w.names))
                            if i in self._active[r]) for r in range(self.period)]
        self.update = [self._plan(r, refresh=False) for r in range(self.period)]
        self.close()
        if self.parallel:
            n = self.threads or _default_threads(len(w.names))
            if n >= 2 and len(w.names) >= 2:
                phases = [[(self.steppers[i], i, w.ratios[i]) for i in range(len(w.names))
                           if i in self._active[r]] for r in range(self.period)]
                self.pool = StepPool(phases, threads=min(n, len(w.names)))
            else:
                self.notes.append(f"parallel: {n} thread(s) for {len(w.names)} component(s); "
                                  "stepping serially")

    def close(self) -> None:
        super().close()
        if self.pool is not None:
            self.pool.close()
            self.pool = None

    def _update_entries(self, r: int) -> list[tuple]:
        """Read the outputs of the components due at a point of phase ``r``, resolve ports."""
        act = self._active[r]
        w = self.wiring
        return ([("get", i, None) for i in sorted(act) if w.outputs[i]]
                + w.port_groups(act, inputs_for_all=True))

    def _plan(self, r: int, *, refresh: bool) -> list[tuple]:
        return self._bind(self._update_entries(r))

    def phase_entries(self, r: int) -> list[tuple]:
        steps = [("step", i, None, 0) for i in range(len(self.wiring.names))
                 if i in self._active[r]]
        return steps + [(kind, i, pos, 1)
                        for kind, i, pos in self._update_entries((r + 1) % self.period)]

    def refresh_entries(self, r: int) -> list[tuple]:
        return [(kind, i, pos, 0) for kind, i, pos in self._update_entries(r)]

    def advance(self, k0: int, k1: int) -> None:
        if self._loop is not None:
            return self._advance_compiled(k0, k1)
        self._count_fixed_steps(k0, k1)
        if self.pool is not None:
            return self._advance_parallel(k0, k1)
        t0, dt, tps, L = self.t0, self.dt, TICKS_PER_SECOND, self.period
        status = self._status
        clock = self.wiring.clock
        if L == 1:
            steps, update = self.steps[0], self.update[0]
            for k in range(k0, k1):
                t = (t0 + k * dt) / tps
                for step, i, h in steps:
                    s = step(t, h, 1)
                    if s:
                        status(s, i, "fmi2DoStep", k)
                clock[0] = t0 + (k + 1) * dt
                for op, i, fname in update:
                    s = op()
                    if s:
                        status(s, i, fname, k + 1)
            return
        all_steps, all_update = self.steps, self.update
        for k in range(k0, k1):
            t = (t0 + k * dt) / tps
            for step, i, h in all_steps[k % L]:
                s = step(t, h, 1)
                if s:
                    status(s, i, "fmi2DoStep", k)
            clock[0] = t0 + (k + 1) * dt
            for op, i, fname in all_update[(k + 1) % L]:
                s = op()
                if s:
                    status(s, i, fname, k + 1)

    def _advance_parallel(self, k0: int, k1: int) -> None:
        t0, dt, tps, L = self.t0, self.dt, TICKS_PER_SECOND, self.period
        status = self._status
        clock = self.wiring.clock
        run = self.pool.run
        all_update = self.update
        for k in range(k0, k1):
            bad = run(k % L, (t0 + k * dt) / tps, dt)
            for s, i in bad:
                status(s, i, "fmi2DoStep", k)
            clock[0] = t0 + (k + 1) * dt
            for op, i, fname in all_update[(k + 1) % L]:
                s = op()
                if s:
                    status(s, i, fname, k + 1)


class GaussSeidel(MasterAlgorithm):
    """Slaves step one after another, each using the newest outputs.

    Parameters
    ----------
    step:
        Communication step (s).
    order:
        Component names in stepping order; default: the system's
        :meth:`~rotorcosim.cosim.system.System.gauss_seidel_order`.
    extrapolation:
        ``"none"`` (default) or ``"linear"``: inputs from components already
        stepped are interpolated between their last two outputs, inputs from
        components not yet stepped are extrapolated.
    engine:
        ``"compiled"`` (C inner loop, bit-identical), ``"python"`` (reference
        loop) or ``None`` (compiled when every component is an FMU instance);
        see :class:`Jacobi`.

    Example
    -------
    >>> GaussSeidel(step=1e-4, order=["rotor", "tdb"]).order
    ('rotor', 'tdb')
    """

    name = "gauss-seidel"
    compiled_capable = True

    def __init__(self, *, step: float, order: Sequence[str] | None = None,
                 extrapolation: Extrapolation = "none", engine: Engine | None = None):
        super().__init__(step=step, engine=engine)
        self.order = tuple(order) if order is not None else None
        self.extrapolation = _check_extrapolation("GaussSeidel", extrapolation)
        self._extrapolate = extrapolation == "linear"

    def __repr__(self) -> str:
        extra = f", order={list(self.order)!r}" if self.order is not None else ""
        if self.extrapolation != "none":
            extra += f", extrapolation={self.extrapolation!r}"
        if self.engine is not None:
            extra += f", engine={self.engine!r}"
        return f"GaussSeidel(step={self.step!r}{extra})"

    def options(self) -> dict:
        return {"step": self.step, "extrapolation": self.extrapolation,
                "order": list(self.order) if self.order is not None else None,
                "engine": self.engine}

    def _compile(self) -> None:
        w = self.wiring
        order = list(self.order) if self.order is not None else w.system.gauss_seidel_order()
        if sorted(order) != sorted(w.names):
            raise ScenarioError(w.system.origin, "order",
                                f"expected each of {w.names} once, found {order}")
        self.sequence = [w.index[n] for n in order]
        self.sweep = []
        for r in range(self.period):
            self.sweep.append(tuple(
                (self.set_all[i] if has_set else None, self.steppers[i],
                 self.get_all[i] if has_get else None, i, self.h[i])
                for i, has_set, has_get in self._sweep_entries(r)))
        self.update = [self._plan(r, refresh=False) for r in range(self.period)]

    def _sweep_entries(self, r: int) -> list[tuple[int, bool, bool]]:
        """``(component, sets inputs, reads outputs right after its step)`` in stepping order."""
        w = self.wiring
        return [(i, bool(w.inputs[i]), bool(w.outputs[i]) and w.ratios[i] == 1)
                for i in self.sequence if i in self._active[r]]

    def _update_entries(self, r: int, *, refresh: bool) -> list[tuple]:
        act = self._active[r]
        w = self.wiring
        entries = [("get", i, None) for i in sorted(act)
                   if w.outputs[i] and (refresh or w.ratios[i] > 1)]
        if not refresh and self.period == 1:
            act = self._stale_feedthrough()
        return entries + w.port_groups(act, inputs_for_all=False)

    def _plan(self, r: int, *, refresh: bool) -> list[tuple]:
        return self._bind(self._update_entries(r, refresh=refresh))

    def phase_entries(self, r: int) -> list[tuple]:
        out: list[tuple] = []
        for i, has_set, has_get in self._sweep_entries(r):
            if has_set:
                out.append(("set", i, None, 0))
            out.append(("step", i, None, 0))
            if has_get:
                out.append(("get", i, None, 1))
        return out + [(kind, i, pos, 1) for kind, i, pos
                      in self._update_entries((r + 1) % self.period, refresh=False)]

    def refresh_entries(self, r: int) -> list[tuple]:
        return [(kind, i, pos, 0) for kind, i, pos in self._update_entries(r, refresh=True)]

    def _stale_feedthrough(self) -> set[int]:
        """Components whose feedthrough outputs are stale after a sweep (single rate).

        A component's feedthrough outputs were read right after its own step,
        with inputs taken from the components before it. They must be
        re-resolved only if such an input comes from a component stepped
        later in the sweep, or from a feedthrough output that is itself
        re-resolved.
        """
        w = self.wiring
        pos = {i: p for p, i in enumerate(self.sequence)}
        edges = w.system.feedthrough_edges()
        # inputs that feed a feedthrough output of their own component
        ft_inputs: dict[int, list[str]] = {}
        for node, succ in edges.items():
            if node[0] == "in" and any(m[0] == "out" for m in succ):
                ft_inputs.setdefault(w.index[node[1]], []).append(node[2])
        stale: set[int] = set()
        changed = True
        while changed:
            changed = False
            for i, inputs in ft_inputs.items():
                if i in stale:
                    continue
                for v in inputs:
                    src = w.system.driven[f"{w.names[i]}.{v}"]
                    j = w.index[split_name(src)[0]]
                    src_is_ft = bool(w.system.components[w.names[j]].info.feedthrough(
                        split_name(src)[1]))
                    if pos[j] >= pos[i] or (src_is_ft and j in stale):
                        stale.add(i)
                        changed = True
                        break
        return stale

    def advance(self, k0: int, k1: int) -> None:
        if self._loop is not None:
            return self._advance_compiled(k0, k1)
        self._count_fixed_steps(k0, k1)
        t0, dt, tps, L = self.t0, self.dt, TICKS_PER_SECOND, self.period
        status = self._status
        clock = self.wiring.clock
        for k in range(k0, k1):
            T = t0 + k * dt
            t = T / tps
            for setter, step, getter, i, h in self.sweep[k % L]:
                if setter is not None:
                    clock[0] = T
                    s = setter()
                    if s:
                        status(s, i, "fmi2SetReal", k)
                s = step(t, h, 1)
                if s:
                    status(s, i, "fmi2DoStep", k)
                if getter is not None:
                    clock[0] = T + dt
                    s = getter()
                    if s:
                        status(s, i, "fmi2GetReal", k + 1)
            clock[0] = T + dt
            for op, i, fname in self.update[(k + 1) % L]:
                s = op()
                if s:
                    status(s, i, fname, k + 1)
