"""Wiring of a master: value buffers, connection copies and port order of a system.

:class:`Wiring` turns a checked system and its slaves into the preallocated ctypes
buffers and flat copy lists every master algorithm steps with; the helpers say
whether a slave interpolates its inputs and bind its input-derivative setter.
"""

from __future__ import annotations

import ctypes
from typing import Callable, Mapping, Sequence

from ..fmi3_slave import Fmu3Slave
from ..scenario import split_name
from ..slaves import DISCARD, FmuSlave, Slave, real_array, vr_array
from .ticks import TICKS_PER_SECOND

__all__ = ["Wiring", "can_interpolate_inputs", "input_derivative_setter"]

#: largest least common multiple of the step ratios (schedules are precomputed)
MAX_RATIO_PERIOD = 100_000


def _view(arr: ctypes.Array, start: int, stop: int) -> ctypes.Array:
    """A ctypes array sharing ``arr[start:stop]``'s memory."""
    base = arr._type_
    return (base * (stop - start)).from_buffer(arr, start * ctypes.sizeof(base))


_INTERPOLATES: dict[tuple[str, str | None], bool] = {}


def can_interpolate_inputs(slave: Slave) -> bool:
    """Whether ``slave`` accepts first-order input derivatives.

    FMUs: the ``canInterpolateInputs`` flag of their modelDescription. Other
    slaves: whether they provide ``real_derivative_setter(vrs, values)``.

    Example
    -------
    >>> from mock_slave import MockSlave  # tests/mock_slave.py
    >>> can_interpolate_inputs(MockSlave("m", inputs=["u"]))
    False
    """
    if isinstance(slave, Fmu3Slave):
        return slave.can_interpolate_inputs
    if isinstance(slave, FmuSlave):
        key = (str(slave.path), slave.info.file_hash)
        if key not in _INTERPOLATES:
            from fmpy import read_model_description

            md = read_model_description(str(slave.path), validate=False)
            _INTERPOLATES[key] = bool(md.coSimulation is not None
                                      and md.coSimulation.canInterpolateInputs)
        return _INTERPOLATES[key]
    return callable(getattr(slave, "real_derivative_setter", None))


def input_derivative_setter(slave: Slave, vrs: ctypes.Array,
                            values: ctypes.Array) -> Callable[[], int] | None:
    """``f()`` calling ``fmi2SetRealInputDerivatives`` (order 1) with ``values``; ``None`` if
    the slave cannot interpolate inputs.

    Example
    -------
    >>> from mock_slave import MockSlave  # tests/mock_slave.py
    >>> from rotorcosim.cosim.slaves import real_array, vr_array
    >>> input_derivative_setter(MockSlave("m", inputs=["u"]), vr_array([0]), real_array(1)) is None
    True
    """
    if not can_interpolate_inputs(slave):
        return None
    return slave.real_derivative_setter(vrs, values)


class Wiring:
    """Buffers and bound FMI calls for one system and its slaves.

    Each component has one value array for its connected inputs and one for
    its connected outputs (outputs without feedthrough first). A
    connection's value lives in the source's output array; a set operation
    copies ``factor * source + offset`` into the target's input array and
    calls ``fmi2SetReal`` on it.

    With ``extrapolate=True`` every output read remembers the previous
    values of its component and their tick (a shift when the values belong
    to a new communication point, read from :attr:`clock`), and inputs of
    components that can interpolate are set with the extrapolated value and
    slope (module docstring). :attr:`clock` holds the tick of the point the
    next operations belong to; the algorithm sets it.
    """

    def __init__(self, system, slaves: Mapping[str, Slave], *, extrapolate: bool = False):
        self.system = system
        self.names = list(system.components)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.slaves = [slaves[n] for n in self.names]
        self.ratios = [system.components[n].step_ratio for n in self.names]
        n = len(self.names)
        ins: list[list[str]] = [[] for _ in range(n)]
        outs_set: list[set] = [set() for _ in range(n)]
        for c in system.connections:
            tc, tv = split_name(c.target)
            sc, sv = split_name(c.source)
            ins[self.index[tc]].append(tv)
            outs_set[self.index[sc]].add(sv)
        outs: list[list[str]] = []
        self.n_plain_outputs: list[int] = []
        for i, name in enumerate(self.names):
            info = system.components[name].info
            declared = [v for v in info.outputs() if v in outs_set[i]]
            plain = [v for v in declared if not info.feedthrough(v)]
            ft = [v for v in declared if info.feedthrough(v)]
            outs.append(plain + ft)
            self.n_plain_outputs.append(len(plain))
        self.inputs = ins
        self.outputs = outs
        self.in_pos = [{v: j for j, v in enumerate(vs)} for vs in ins]
        self.out_pos = [{v: j for j, v in enumerate(vs)} for vs in outs]
        self.in_vrs, self.in_vals, self.out_vrs, self.out_vals = [], [], [], []
        for i, name in enumerate(self.names):
            info = system.components[name].info
            self.in_vrs.append(vr_array([info.variables[v].value_reference for v in ins[i]]))
            self.in_vals.append(real_array(len(ins[i])))
            self.out_vrs.append(vr_array([info.variables[v].value_reference for v in outs[i]]))
            self.out_vals.append(real_array(len(outs[i])))
        # copies feeding each input: (target position, source array, source position, a, b)
        self.feeds: list[dict[int, tuple]] = [dict() for _ in range(n)]
        for c in system.connections:
            tc, tv = split_name(c.target)
            sc, sv = split_name(c.source)
            ti, si = self.index[tc], self.index[sc]
            self.feeds[ti][self.in_pos[ti][tv]] = (self.out_vals[si], self.out_pos[si][sv],
                                                   float(c.factor), float(c.offset))
        self.source_of = [dict() for _ in range(n)]
        for c in system.connections:
            tc, tv = split_name(c.target)
            sc, sv = split_name(c.source)
            self.source_of[self.index[tc]][self.in_pos[self.index[tc]][tv]] = self.index[sc]
        #: tick of the communication point the next operations belong to
        self.clock = [0]
        self.extrapolate = bool(extrapolate)
        self.interpolating = [bool(extrapolate and ins[i]
                                   and can_interpolate_inputs(self.slaves[i]))
                              for i in range(n)]
        if self.extrapolate:
            self.prev_vals = [real_array(len(o)) for o in outs]
            self.tick_cur: list[int | None] = [None] * n
            self.tick_prev: list[int | None] = [None] * n
            self.der_vals = [real_array(len(v)) for v in ins]

    # -- bound operations -----------------------------------------------------
    def get_op(self, i: int, positions: Sequence[int] | None = None) -> Callable[[], int]:
        """Read connected outputs ``positions`` (default: all) of component ``i``."""
        op = self._get_op(i, positions)
        if not self.extrapolate:
            return op
        cur, prev = self.out_vals[i], self.prev_vals[i]
        nbytes = ctypes.sizeof(cur)
        clock, tick_cur, tick_prev = self.clock, self.tick_cur, self.tick_prev
        memmove = ctypes.memmove

        def get_tracked():
            T = clock[0]
            if tick_cur[i] != T:
                memmove(prev, cur, nbytes)
                tick_prev[i] = tick_cur[i]
                tick_cur[i] = T
            return op()
        return get_tracked

    def _get_op(self, i: int, positions: Sequence[int] | None = None) -> Callable[[], int]:
        slave = self.slaves[i]
        n = len(self.outputs[i])
        pos = list(range(n)) if positions is None else sorted(positions)
        if pos == list(range(pos[0], pos[-1] + 1)):
            a, b = pos[0], pos[-1] + 1
            if a == 0 and b == n:
                return slave.real_getter(self.out_vrs[i], self.out_vals[i])
            return slave.real_getter(_view(self.out_vrs[i], a, b), _view(self.out_vals[i], a, b))
        vrs = vr_array([self.out_vrs[i][p] for p in pos])
        scratch = real_array(len(pos))
        getter = slave.real_getter(vrs, scratch)
        home = self.out_vals[i]
        pairs = tuple(enumerate(pos))

        def get_scattered():
            s = getter()
            for j, p in pairs:
                home[p] = scratch[j]
            return s
        return get_scattered

    def set_op(self, i: int, positions: Sequence[int] | None = None) -> Callable[[], int]:
        """Copy connection values into inputs ``positions`` (default: all) and set them."""
        slave = self.slaves[i]
        n = len(self.inputs[i])
        pos = list(range(n)) if positions is None else sorted(positions)
        contiguous = pos == list(range(pos[0], pos[-1] + 1))
        if contiguous:
            a, b = pos[0], pos[-1] + 1
            vals = self.in_vals[i] if (a, b) == (0, n) else _view(self.in_vals[i], a, b)
            vrs = self.in_vrs[i] if (a, b) == (0, n) else _view(self.in_vrs[i], a, b)
            local = [p - a for p in pos]
        else:
            vrs = vr_array([self.in_vrs[i][p] for p in pos])
            vals = real_array(len(pos))
            local = list(range(len(pos)))
        setter = slave.real_setter(vrs, vals)
        if self.extrapolate and self.interpolating[i]:
            if contiguous:
                ders = self.der_vals[i] if (a, b) == (0, n) else _view(self.der_vals[i], a, b)
            else:
                ders = real_array(len(pos))
            dsetter = input_derivative_setter(slave, vrs, ders)
            return self._extrapolating_set(i, pos, local, vals, ders, setter, dsetter)
        plain = tuple((d, self.feeds[i][p][0], self.feeds[i][p][1])
                      for d, p in zip(local, pos)
                      if self.feeds[i][p][2] == 1.0 and self.feeds[i][p][3] == 0.0)
        scaled = tuple((d, *self.feeds[i][p]) for d, p in zip(local, pos)
                       if not (self.feeds[i][p][2] == 1.0 and self.feeds[i][p][3] == 0.0))
        if not scaled:
            def set_plain():
                for d, src, j in plain:
                    vals[d] = src[j]
                return setter()
            return set_plain

        def set_scaled():
            for d, src, j in plain:
                vals[d] = src[j]
            for d, src, j, fa, fb in scaled:
                vals[d] = src[j] * fa + fb
            return setter()
        return set_scaled

    def _extrapolating_set(self, i, pos, local, vals, ders, setter, dsetter):
        items = []
        for d, p in zip(local, pos):
            src, j, fa, fb = self.feeds[i][p]
            si = self.source_of[i][p]
            items.append((d, src, self.prev_vals[si], j, si, fa, fb))
        items = tuple(items)
        clock, tick_cur, tick_prev = self.clock, self.tick_cur, self.tick_prev
        tps = float(TICKS_PER_SECOND)

        def set_extrapolated():
            T = clock[0]
            for d, cur, prev, j, si, fa, fb in items:
                y = cur[j]
                tp = tick_prev[si]
                if tp is None:
                    vals[d] = y * fa + fb
                    ders[d] = 0.0
                else:
                    tc = tick_cur[si]
                    du = (y - prev[j]) * fa * tps / (tc - tp)
                    vals[d] = y * fa + fb + du * ((T - tc) / tps)
                    ders[d] = du
            s1 = setter()
            if s1 >= DISCARD:
                return s1
            s2 = dsetter()
            return s1 if s1 >= s2 else s2
        return set_extrapolated

    def port_groups(self, active: set[int], *, inputs_for_all: bool) -> list[tuple]:
        """The port operations of a communication point, as plan entries.

        Returns ``("set" | "get", component index, positions)`` in the order
        they run: connected inputs and the feedthrough outputs that depend on
        them, visited in a topological order of the port graph and grouped by
        component. ``inputs_for_all``: set every connected input of the active
        components (Jacobi); otherwise only the inputs that feedthrough
        outputs need (Gauss-Seidel, which sets inputs right before each step
        anyway).
        """
        edges = self.system.feedthrough_edges()
        act = {self.names[i] for i in active}
        nodes = {n for n in set(edges) | {m for ms in edges.values() for m in ms}
                 if n[1] in act}
        if not inputs_for_all:
            need = {n for n in nodes if n[0] == "out"}
            rev: dict[tuple, list[tuple]] = {}
            for a, bs in edges.items():
                for b in bs:
                    rev.setdefault(b, []).append(a)
            stack = list(need)
            while stack:
                m = stack.pop()
                for a in rev.get(m, ()):
                    if a in nodes and a not in need:
                        need.add(a)
                        stack.append(a)
            nodes = need
        order = self.system.port_schedule(nodes)
        groups: list[tuple] = []
        group: list[tuple] = []

        def flush():
            if not group:
                return
            kind, comp = group[0][0], group[0][1]
            i = self.index[comp]
            if kind == "in":
                groups.append(("set", i, tuple(self.in_pos[i][v] for _, _, v in group)))
            else:
                groups.append(("get", i, tuple(self.out_pos[i][v] for _, _, v in group)))
            group.clear()

        for node in order:
            if group and (node[0], node[1]) != (group[0][0], group[0][1]):
                flush()
            group.append(node)
        flush()
        return groups

    def port_ops(self, active: set[int], *, inputs_for_all: bool) -> list[tuple]:
        """:meth:`port_groups` bound to FMI calls: ``(op, component index, function name)``."""
        return [(self.set_op(i, pos), i, "fmi2SetReal") if kind == "set"
                else (self.get_op(i, pos), i, "fmi2GetReal")
                for kind, i, pos in self.port_groups(active, inputs_for_all=inputs_for_all)]


