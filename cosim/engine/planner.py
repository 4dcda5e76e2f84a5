"""Fixed-step Gauss-Seidel / Jacobi programs of the fast path.

:func:`build_program` plans a program from :class:`SlotSpec` slots and
:class:`Link` connections; :func:`master_program`
do that for a checked system and for a set-up master algorithm. Public names
are re-exported by :mod:`rotorcosim.cosim.engine.fastpath`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Mapping, Sequence

import numpy as np

from ..master.ticks import TickError, to_ticks
from .build import MAX_PERIOD, OP_GET, OP_SET, FastPathError, FastPathSpecError
from .program import FmiHandle, Program, ProgramBuilder, Section, _Emitter, fmi_handle

__all__ = ["SlotSpec", "slot_spec", "Link", "build_program",
           "master_program"]

Mode = Literal["gauss-seidel", "jacobi"]


# -- the fixed-step Gauss-Seidel / Jacobi program --------------------------------------
@dataclass(frozen=True)
class SlotSpec:
    """One FMU instance in :func:`build_program`.

    ``inputs`` / ``outputs`` map port names to value references. Every listed
    output is read at each of the slot's communication points; only
    connected inputs are set. ``step_ratio = N``: the slot steps every N
    communication steps over ``N * step``. ``feedthrough`` maps an output to
    the inputs it depends on directly (FMI ``ModelStructure`` dependencies);
    outputs not named there have none. :func:`slot_spec` fills all of this
    from an instance and its model description.
    """

    name: str
    handle: FmiHandle
    inputs: Mapping[str, int] = field(default_factory=dict)
    outputs: Mapping[str, int] = field(default_factory=dict)
    step_ratio: int = 1
    feedthrough: Mapping[str, Sequence[str]] = field(default_factory=dict)


def slot_spec(name: str, instance, *, inputs: Sequence[str] | None = None,
              outputs: Sequence[str] | None = None, step_ratio: int = 1,
              model_description=None) -> SlotSpec:
    """A :class:`SlotSpec` from an instantiated FMU and its variables.

    Parameters
    ----------
    name:
        Slot name (used in ``"slot.port"`` names and reports).
    instance:
        A :class:`~rotorcosim.cosim.slaves.FmuSlave` (its ``info`` supplies the
        variables) or an fmpy ``FMU2Slave`` together with ``model_description``
        (from :func:`fmpy.read_model_description`).
    inputs, outputs:
        Port names to use (default: all inputs / all outputs).
    step_ratio:
        The slot steps every ``step_ratio`` communication steps.

    Example
    -------
    >>> spec = slot_spec("rotor", fmu, model_description=md)   # doctest: +SKIP
    """
    info = getattr(instance, "info", None)
    if info is not None and hasattr(info, "variables"):
        vrs = {v.name: (v.value_reference, v.causality) for v in info.variables.values()}
        deps = {o: tuple(info.feedthrough(o)) for o in info.outputs()}
    elif model_description is not None:
        md = model_description
        vrs = {v.name: (int(v.valueReference), v.causality) for v in md.modelVariables}
        all_in = tuple(v.name for v in md.modelVariables if v.causality == "input")
        deps = {u.variable.name: (all_in if u.dependencies is None
                                  else tuple(d.name for d in u.dependencies if d.name in all_in))
                for u in md.outputs}
    else:
        raise FastPathSpecError(f"slot_spec: {name}: expected an FmuSlave, or an FMU2Slave with "
                                "model_description")

    def pick(kind, chosen):
        ports = [n for n, (_, c) in vrs.items() if c == kind]
        if chosen is None:
            return {n: vrs[n][0] for n in ports}
        bad = [n for n in chosen if n not in ports]
        if bad:
            raise FastPathSpecError(f"slot_spec: {name}: no {kind}(s) {bad}; expected some of "
                                    f"{ports}")
        return {n: vrs[n][0] for n in chosen}

    ins, outs = pick("input", inputs), pick("output", outputs)
    ft = {o: tuple(d for d in deps.get(o, ()) if d in ins) for o in outs}
    return SlotSpec(name, fmi_handle(instance, name=name), ins, outs, step_ratio,
                    {o: d for o, d in ft.items() if d})


@dataclass(frozen=True)
class Link:
    """A connection ``target = source * factor + offset`` (``"slot.port"`` names).

    ``derivative=True`` sets the input with the master's first-order input
    extrapolation (:mod:`rotorcosim.cosim.master.algorithms`, ``extrapolation =
    "linear"``): the slope is the backward difference of the source's last two
    values read at its communication points, over the source's step,
    ``du = (y - y_prev) * factor * ticks_per_second / step_ticks_source``;
    the value set at time ``t`` is ``y * factor + offset + du * (t - t_y)``
    (``t_y``: when ``y`` was read), and ``du`` follows through
    ``fmi2SetRealInputDerivatives`` right after each ``fmi2SetReal`` of the
    input. Until the source has two values read at distinct points the input
    is held (zero slope). A refresh re-reads values at the same point and
    keeps the history, as the Python master does.
    """

    source: str
    target: str
    factor: float = 1.0
    offset: float = 0.0
    derivative: bool = False


def _split(name: str, what: str) -> tuple[str, str]:
    if not isinstance(name, str) or "." not in name:
        raise FastPathSpecError(f"{what} {name!r}: expected 'slot.port'")
    a, b = name.split(".", 1)
    return a, b


def _is_int(v, lo: int) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, np.integer)) and v >= lo


def _check_slots(slots) -> dict[str, int]:
    by_name: dict[str, int] = {}
    for i, s in enumerate(slots):
        if not isinstance(s, SlotSpec):
            raise FastPathSpecError(f"slots[{i}]: expected a SlotSpec, found {type(s).__name__}")
        if not isinstance(s.name, str) or not s.name or "." in s.name or s.name in by_name:
            raise FastPathSpecError(f"slots[{i}]: name {s.name!r}: expected a unique name "
                                    "without '.'")
        if not isinstance(s.handle, FmiHandle):
            raise FastPathSpecError(f"{s.name}: handle: expected an FmiHandle, found "
                                    f"{type(s.handle).__name__}")
        if not _is_int(s.step_ratio, 1):
            raise FastPathSpecError(f"{s.name}: step_ratio: expected an integer >= 1, found "
                                    f"{s.step_ratio!r}")
        both = set(s.inputs) & set(s.outputs)
        if both:
            raise FastPathSpecError(f"{s.name}: port(s) {sorted(both)} declared as input and "
                                    "output")
        for o, deps in s.feedthrough.items():
            if o not in s.outputs:
                raise FastPathSpecError(f"{s.name}: feedthrough of {o!r}: no such output; "
                                        f"expected one of {list(s.outputs)}")
            bad = [d for d in deps if d not in s.inputs]
            if bad:
                raise FastPathSpecError(f"{s.name}.{o}: feedthrough: no input(s) {bad}; "
                                        f"expected some of {list(s.inputs)}")
        by_name[s.name] = i
    return by_name


def _check_links(links, slots, by_name) -> list[dict[str, Link]]:
    feeds: list[dict[str, Link]] = [dict() for _ in slots]
    for j, c in enumerate(links):
        if not isinstance(c, Link):
            if not isinstance(c, (tuple, list)) or not 2 <= len(c) <= 4:
                raise FastPathSpecError(f"links[{j}]: expected a Link or (source, target[, "
                                        f"factor[, offset]]), found {c!r}")
            c = Link(*c)
        sn, sp = _split(c.source, f"links[{j}] source")
        tn, tp = _split(c.target, f"links[{j}] target")
        label = f"connection {c.source} -> {c.target}"
        for n in (sn, tn):
            if n not in by_name:
                raise FastPathSpecError(f"{label}: no slot {n!r}; expected one of "
                                        f"{list(by_name)}")
        if sp not in slots[by_name[sn]].outputs:
            raise FastPathSpecError(f"{label}: {sn} has no output {sp!r}; expected one of "
                                    f"{list(slots[by_name[sn]].outputs)}")
        tslot = slots[by_name[tn]]
        if tp not in tslot.inputs:
            raise FastPathSpecError(f"{label}: {tn} has no input {tp!r}; expected one of "
                                    f"{list(tslot.inputs)}")
        if tp in feeds[by_name[tn]]:
            raise FastPathSpecError(f"{label}: input {c.target} is already driven by "
                                    f"{feeds[by_name[tn]][tp].source}")
        for what, v in (("factor", c.factor), ("offset", c.offset)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise FastPathSpecError(f"{label}: {what}: expected a finite number, found {v!r}")
        if c.derivative and tslot.handle.set_real_input_derivatives is None:
            raise FastPathSpecError(f"{label}: derivative requested but {tn} has no "
                                    "fmi2SetRealInputDerivatives")
        feeds[by_name[tn]][tp] = c
    return feeds


class _Planner:
    """Pool layout, port graph and operation emitters for :func:`build_program`."""

    def __init__(self, b: ProgramBuilder, slots, feeds, by_name, order: list[int]):
        self.b, self.slots, self.feeds, self.by_name, self.seq = b, slots, feeds, by_name, order
        self.ratio = [int(s.step_ratio) for s in slots]
        sources = {c.source for f in feeds for c in f.values()}
        self.ins, self.outs = [], []
        self.ft_nodes: list[list[int]] = []
        for i, s in enumerate(slots):
            b.add_slot(s.handle, s.name)
            ins = [p for p in s.inputs if p in feeds[i]]
            ft = [o for o in s.outputs
                  if any(d in feeds[i] for d in s.feedthrough.get(o, ()))
                  or (s.feedthrough.get(o) and f"{s.name}.{o}" in sources)]
            outs = [o for o in s.outputs if o not in ft] + ft   # feedthrough outputs last
            self.ins.append(ins)
            self.outs.append(outs)
            self.ft_nodes.append([outs.index(o) for o in ft])
        feed_items, extrapolated = [], []
        for i, s in enumerate(slots):
            row, ext = [], []
            for p in self.ins[i]:
                c = feeds[i][p]
                sn, sp = c.source.split(".", 1)
                si = by_name[sn]
                row.append((si, self.outs[si].index(sp), float(c.factor), float(c.offset)))
                ext.append(bool(c.derivative))
            feed_items.append(row)
            extrapolated.append(ext)
        self.em = _Emitter(
            b, names=[s.name for s in slots], ratios=self.ratio,
            inputs=[[(p, s.inputs[p]) for p in self.ins[i]] for i, s in enumerate(slots)],
            outputs=[[(o, s.outputs[o]) for o in self.outs[i]] for i, s in enumerate(slots)],
            feeds=feed_items, extrapolated=extrapolated)
        self._graph()

    # -- port graph (direct feedthrough) ---------------------------------------------
    def _graph(self) -> None:
        """Nodes ``("in"|"out", slot, position)``; edges along data flow; a topological order."""
        nodes: list[tuple] = []
        succ: dict[tuple, list[tuple]] = {}
        for i in range(len(self.slots)):
            nodes += [("in", i, j) for j in range(len(self.ins[i]))]
            nodes += [("out", i, j) for j in self.ft_nodes[i]]
        node_set = set(nodes)
        for n in nodes:
            succ[n] = []
        for i, s in enumerate(self.slots):
            for j in self.ft_nodes[i]:
                o = self.outs[i][j]
                for d in s.feedthrough.get(o, ()):
                    if d in self.feeds[i]:
                        succ[("in", i, self.ins[i].index(d))].append(("out", i, j))
        for i in range(len(self.slots)):
            for j, p in enumerate(self.ins[i]):
                sn, sp = self.feeds[i][p].source.split(".", 1)
                si = self.by_name[sn]
                src = ("out", si, self.outs[si].index(sp))
                if src in node_set:
                    succ[src].append(("in", i, j))
        indeg = {n: 0 for n in nodes}
        for n in nodes:
            for m in succ[n]:
                indeg[m] += 1
        ready = [n for n in nodes if indeg[n] == 0]
        order: list[tuple] = []
        last = None
        while ready:
            def score(n, last=last):
                same = last is not None and n[1] == last[1]
                return (0 if same and n[0] == last[0] else 1 if same else 2,
                        0 if n[0] == "in" else 1, n[1], n[2])
            ready.sort(key=score)
            n = ready.pop(0)
            order.append(n)
            last = n
            for m in succ[n]:
                indeg[m] -= 1
                if indeg[m] == 0:
                    ready.append(m)
        if len(order) != len(nodes):
            stuck = sorted(f"{self.slots[n[1]].name}."
                           f"{(self.ins if n[0] == 'in' else self.outs)[n[1]][n[2]]}"
                           for n in nodes if indeg[n] > 0)
            raise FastPathSpecError(f"algebraic loop through direct-feedthrough ports {stuck}")
        self.succ, self.topo = succ, order

    def resolve(self, section: Section, r: int, active: set[int], *, inputs_for_all: bool,
                clock: int) -> None:
        """Set inputs / re-read feedthrough outputs of ``active`` slots in data-flow order.

        ``inputs_for_all``: every connected input (Jacobi); otherwise only the
        ports feedthrough outputs need (Gauss-Seidel).
        """
        nodes = {n for n in self.topo if n[1] in active}
        if not inputs_for_all:
            need = {n for n in nodes if n[0] == "out"}
            pred: dict[tuple, list[tuple]] = {}
            for a, ms in self.succ.items():
                for m in ms:
                    pred.setdefault(m, []).append(a)
            stack = list(need)
            while stack:
                m = stack.pop()
                for a in pred.get(m, ()):
                    if a in nodes and a not in need:
                        need.add(a)
                        stack.append(a)
            nodes = need
        groups: list[list[tuple]] = []
        for n in self.topo:
            if n not in nodes:
                continue
            if groups and groups[-1][0][:2] == n[:2]:
                groups[-1].append(n)
            else:
                groups.append([n])
        for g in groups:
            kind, i = g[0][0], g[0][1]
            pos = sorted(n[2] for n in g)
            if kind == "in":
                self.em.set(section, r, i, pos, clock)
            else:
                self.em.get(section, r, i, pos, clock)


def build_program(slots: Sequence[SlotSpec], links: Sequence[Link | tuple] = (), *,
                  mode: Mode, step: float | None = None, step_ticks: int | None = None,
                  start_ticks: int = 0, order: Sequence[str] | None = None,
                  observers: Sequence[str] = ()) -> Program:
    """The program of a fixed-step Gauss-Seidel or Jacobi master.

    Semantics of communication step ``k -> k + 1`` (those of
    :class:`~rotorcosim.cosim.master.algorithms.GaussSeidel` and
    :class:`~rotorcosim.cosim.master.algorithms.Jacobi`):

    * ``"gauss-seidel"``: the slots due at ``k`` step one after another in
      ``order``; each first sets all its connected inputs from the newest
      values (and their derivatives), steps, and -- with step ratio 1 -- has
      its outputs read at once. Then the outputs of slots with step ratio
      ``N > 1`` whose step ended at ``k + 1`` are read (held in between), and
      the inputs that direct-feedthrough outputs need are set and those
      outputs re-read, in data-flow order.
    * ``"jacobi"``: all slots due at ``k`` step from the values of point
      ``k``; the outputs of the slots due at ``k + 1`` are read; then all
      their connected inputs are set (with their derivatives) and their
      feedthrough outputs re-read in data-flow order.

    A slot with step ratio ``N`` is due at ``k`` when ``k % N == 0`` and
    steps over ``N * step``. A refresh at point ``k``
    (:meth:`CompiledLoop.refresh`; once before the first step) reads the
    outputs of the slots due at ``k`` and resolves their ports as at a
    communication point (all their inputs for Jacobi).

    Parameters
    ----------
    slots:
        The FMU instances (:class:`SlotSpec`, see :func:`slot_spec`).
    links:
        :class:`Link` objects or ``(source, target[, factor[, offset]])`` tuples.
    mode:
        ``"gauss-seidel"`` or ``"jacobi"``.
    step, step_ticks:
        Communication step in seconds (a whole number of ticks) or in ticks.
    start_ticks:
        Ticks of communication point 0.
    order:
        Slot names in stepping order (default: as given).
    observers:
        ``"slot.port"`` names (outputs, or connected inputs) recorded in
        each row.

    Raises
    ------
    FastPathSpecError
        Naming the slot, port or connection at fault.

    Example
    -------
    >>> prog = build_program([slot_spec("a", fmu_a, model_description=md)],
    ...                      mode="jacobi", step=1e-5, observers=["a.x"])   # doctest: +SKIP
    """
    if mode not in ("gauss-seidel", "jacobi"):
        raise FastPathSpecError(f"mode: expected 'gauss-seidel' or 'jacobi', found {mode!r}")
    if (step is None) == (step_ticks is None):
        raise FastPathSpecError("build_program: give exactly one of step (s) and step_ticks")
    if step is not None:
        if isinstance(step, bool) or not isinstance(step, (int, float)) or not step > 0:
            raise FastPathSpecError(f"step: expected a positive number of seconds, found {step!r}")
        try:
            step_ticks = to_ticks(step, what="step")
        except TickError as exc:
            raise FastPathSpecError(str(exc)) from None
    if not _is_int(step_ticks, 1):
        raise FastPathSpecError(f"step: expected at least one tick, found {step_ticks!r}")
    slots = list(slots)
    if not slots:
        raise FastPathSpecError("build_program: expected at least one slot, found none")
    by_name = _check_slots(slots)
    period = 1
    for s in slots:
        period = math.lcm(period, int(s.step_ratio))
    if period > MAX_PERIOD:
        raise FastPathSpecError(f"step ratios: expected their least common multiple to be <= "
                                f"{MAX_PERIOD}, found {period}")
    if order is None:
        seq = list(range(len(slots)))
    else:
        if sorted(order) != sorted(by_name):
            raise FastPathSpecError(f"order: expected each of {list(by_name)} once, "
                                    f"found {list(order)}")
        seq = [by_name[n] for n in order]
    feeds = _check_links(links, slots, by_name)
    b = ProgramBuilder(step_ticks=int(step_ticks), start_ticks=int(start_ticks), period=period)
    plan = _Planner(b, slots, feeds, by_name, seq)
    em, ratio = plan.em, plan.ratio
    jacobi = mode == "jacobi"
    for r in range(period):
        due_next = {i for i in seq if (r + 1) % ratio[i] == 0}
        em.begin(r)
        if jacobi:
            for i in seq:
                if r % ratio[i] == 0:
                    em.step("step", r, i)
            for i in seq:
                if i in due_next:
                    em.get("step", r, i, None, 1)
            plan.resolve("step", r, due_next, inputs_for_all=True, clock=1)
        else:
            for i in seq:
                if r % ratio[i] == 0:
                    em.set("step", r, i, None, 0)
                    em.step("step", r, i)
                    if ratio[i] == 1:
                        em.get("step", r, i, None, 1)
            for i in seq:
                if ratio[i] > 1 and i in due_next:
                    em.get("step", r, i, None, 1)
            plan.resolve("step", r, due_next, inputs_for_all=False, clock=1)
        em.check_step(r)
    for r in range(period):
        due = {i for i in seq if r % ratio[i] == 0}
        em.begin(r)
        for i in seq:
            if i in due:
                em.get("refresh", r, i, None, 0)
        plan.resolve("refresh", r, due, inputs_for_all=jacobi, clock=0)
    for name in observers:
        sn, sp = _split(name, "observer")
        if sn in by_name and sp in slots[by_name[sn]].inputs and sp not in feeds[by_name[sn]]:
            raise FastPathSpecError(f"observer {name!r}: input {sp} is not connected, so the loop "
                                    "never sets it")
        b.observe(name)
    return b.build()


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
