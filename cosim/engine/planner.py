"""The compiled program of a master algorithm: its own plan, operation by operation.

:func:`master_program` translates the plan of a set-up fixed-step master
algorithm (:class:`~rotorcosim.cosim.master.algorithms.Jacobi`,
:class:`~rotorcosim.cosim.master.algorithms.GaussSeidel`:
:meth:`~rotorcosim.cosim.master.base.MasterAlgorithm.phase_entries` and
:meth:`~rotorcosim.cosim.master.base.MasterAlgorithm.refresh_entries`, on the
value layout of its :class:`~rotorcosim.cosim.master.wiring.Wiring`) into a
:class:`~rotorcosim.cosim.engine.program.Program`. The port graph, the
feedthrough order and the algebraic-loop check are the system's and the
algorithm's; nothing is planned here a second time. The public name is
re-exported by :mod:`rotorcosim.cosim.engine.fastpath`.
"""

from __future__ import annotations

from typing import Sequence

from .build import OP_GET, OP_SET, FastPathError, FastPathSpecError
from .program import Program, ProgramBuilder, _Emitter, fmi_handle

__all__ = ["master_program"]


def _split(name: str, what: str) -> tuple[str, str]:
    if not isinstance(name, str) or "." not in name:
        raise FastPathSpecError(f"{what} {name!r}: expected 'component.variable'")
    a, b = name.split(".", 1)
    return a, b


def master_program(algorithm, *, record: Sequence[str] = ()) -> Program:
    """The compiled program of a set-up fixed-step master algorithm.

    ``algorithm`` is a :class:`~rotorcosim.cosim.master.algorithms.Jacobi` or
    :class:`~rotorcosim.cosim.master.algorithms.GaussSeidel` after
    :meth:`~rotorcosim.cosim.master.algorithms.MasterAlgorithm.setup` on FMU
    slaves. Its own plan (:meth:`~rotorcosim.cosim.master.algorithms.MasterAlgorithm.phase_entries`,
    :meth:`~rotorcosim.cosim.master.algorithms.MasterAlgorithm.refresh_entries`) is
    translated operation by operation, on the value layout of its
    :class:`~rotorcosim.cosim.master.algorithms.Wiring`: the engines call the same
    FMI functions with the same value references, values and times as the
    Python loop, so the results agree to the bit, input extrapolation
    included.

    ``record``: ``"component.variable"`` columns of the recorded rows, read
    as :class:`~rotorcosim.cosim.observers.TimeSeriesObserver` reads them at
    a point (after the point's operations; components with step ratio ``N``
    only at their own points, held in between). Values the master already
    holds are taken from the pool; any other variable is read by a record
    operation.

    Example
    -------
    >>> alg = Jacobi(step=1e-5, extrapolation="linear")   # doctest: +SKIP
    >>> alg.setup(system, slaves)                         # doctest: +SKIP
    >>> prog = master_program(alg, record=["rotor.x"])    # doctest: +SKIP
    """
    w = getattr(algorithm, "wiring", None)
    if w is None:
        raise FastPathSpecError("master_program: the algorithm is not set up (call setup first)")
    b = ProgramBuilder(step_ticks=int(algorithm.dt), start_ticks=int(algorithm.t0),
                       period=int(algorithm.period))
    for n, slave in zip(w.names, w.slaves):
        b.add_slot(fmi_handle(slave, name=n), n)
    n_comp = len(w.names)
    inputs = [[(v, int(w.in_vrs[i][p])) for p, v in enumerate(w.inputs[i])]
              for i in range(n_comp)]
    outputs = [[(v, int(w.out_vrs[i][p])) for p, v in enumerate(w.outputs[i])]
               for i in range(n_comp)]
    feeds = [[(w.source_of[i][p], w.feeds[i][p][1], w.feeds[i][p][2], w.feeds[i][p][3])
              for p in range(len(w.inputs[i]))] for i in range(n_comp)]
    extrapolated = [[bool(w.extrapolate and w.interpolating[i])] * len(w.inputs[i])
                    for i in range(n_comp)]
    # the Python master reports a failing slope under its combined fmi2SetReal call
    em = _Emitter(b, names=w.names, ratios=w.ratios, inputs=inputs, outputs=outputs,
                  feeds=feeds, extrapolated=extrapolated, der_function=OP_SET)
    if [float(x) for x in algorithm.h] != em.h:
        raise FastPathError("master_program: step sizes differ from the algorithm's (internal)")

    def emit(section, r, entries):
        for kind, i, pos, clock in entries:
            if kind == "step":
                em.step(section, r, i)
            elif kind == "get":
                em.get(section, r, i, pos, clock)
            elif kind == "set":
                em.set(section, r, i, pos, clock)
            else:
                raise FastPathError(f"master_program: unknown plan entry {kind!r} (internal)")

    for r in range(algorithm.period):
        em.begin(r)
        emit("step", r, algorithm.phase_entries(r))
        em.check_step(r)
        em.begin(r)
        emit("refresh", r, algorithm.refresh_entries(r))
    _record_columns(b, em, w, record)
    return b.build()


def _record_columns(b: ProgramBuilder, em: _Emitter, w, record: Sequence[str]) -> None:
    """Observer columns of :func:`master_program`: pool values, or record-time reads."""
    reads: dict[int, list[tuple[str, str]]] = {}
    where: dict[str, str] = {}
    for name in record:
        comp, var = _split(name, "recorded variable")
        if comp not in w.index:
            raise FastPathSpecError(f"recorded variable {name!r}: no component {comp!r}; "
                                    f"expected one of {w.names}")
        i = w.index[comp]
        info = w.slaves[i].info
        if var not in info.variables:
            raise FastPathSpecError(f"recorded variable {name!r}: {comp} has no variable {var!r}")
        held_input = var in w.in_pos[i] and not (w.extrapolate and w.interpolating[i])
        if var in w.out_pos[i] or held_input:
            where[name] = name       # the master holds exactly what the FMU would return
        elif name not in where:
            reads.setdefault(i, []).append((name, var))
    for i, items in reads.items():
        off = b.alloc(len(items))
        vr = b.add_vrs([w.slaves[i].info.variables[v].value_reference for _, v in items])
        for j, (name, _) in enumerate(items):
            label = f"{name}@read"
            b.name(label, off + j)
            where[name] = label
        for r in range(b.period):
            if r % w.ratios[i] == 0:
                b.op(r, OP_GET, i, n=len(items), vr=vr, val=off, section="record")
    for name in record:
        b.observe(where[name], column=name)
