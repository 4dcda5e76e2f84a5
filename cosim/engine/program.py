"""FMU instance handles and the program representation of the fast path.

:class:`FmiHandle` / :func:`fmi_handle` give the C loop an instance's
``fmi2Component`` and functions; the ``copy_*`` functions, :class:`OpSpec`
and :class:`Program` are the tables an engine runs (module docstring of
:mod:`rotorcosim.cosim.engine.fastpath`); :class:`ProgramBuilder` assembles them,
from a master algorithm's own plan in
:func:`~rotorcosim.cosim.engine.planner.master_program`. Public names are re-exported by :mod:`rotorcosim.cosim.engine.fastpath`.
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass, field
from typing import Literal, Mapping, Sequence

import numpy as np

from ..master.ticks import TICKS_PER_SECOND
from .build import (
    COPY_AFFINE,
    COPY_CONST,
    COPY_DIFF,
    COPY_EXTRAP,
    COPY_PLAIN,
    COPY_SLOPE,
    FUNCTION_NAMES,
    MAX_EXACT_TICK,
    MAX_PERIOD,
    OP_COPY,
    OP_GET,
    OP_SET,
    OP_SET_DER,
    OP_STEP,
    FastPathError,
    FastPathSpecError,
    _dbl,
    _vp,
)

__all__ = [
    "FmiHandle", "fmi_handle", "Program", "ProgramBuilder", "OpSpec", "copy_plain",
    "copy_affine", "copy_diff", "copy_slope", "copy_extrapolated", "copy_const",
]


# -- FMU instance handles --------------------------------------------------------------
_SET_REAL_T = ctypes.CFUNCTYPE(ctypes.c_int, _vp, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                               ctypes.POINTER(_dbl))
_DO_STEP_T = ctypes.CFUNCTYPE(ctypes.c_int, _vp, _dbl, _dbl, ctypes.c_int)
_SET_DER_T = ctypes.CFUNCTYPE(ctypes.c_int, _vp, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                              ctypes.POINTER(ctypes.c_int), ctypes.POINTER(_dbl))


def _address(fn) -> int:
    return int(ctypes.cast(fn, _vp).value or 0)


@dataclass(frozen=True, eq=False)
class FmiHandle:
    """One instantiated FMI 2.0 Co-Simulation FMU: its ``fmi2Component`` and functions.

    ``set_real`` ... are ctypes function objects (fmpy's, with their
    ``argtypes``); the C loop calls their addresses. ``owner`` keeps the
    object that owns the instance (and its library) alive.
    """

    name: str
    component: int
    set_real: object
    get_real: object
    do_step: object
    set_real_input_derivatives: object | None = None
    owner: object = field(default=None, repr=False)

    def addresses(self) -> tuple[int, int, int, int, int]:
        """``(component, fmi2SetReal, fmi2GetReal, fmi2DoStep, fmi2SetRealInputDerivatives)``."""
        der = self.set_real_input_derivatives
        return (self.component, _address(self.set_real), _address(self.get_real),
                _address(self.do_step), _address(der) if der is not None else 0)

    @classmethod
    def from_addresses(cls, name: str, component: int, set_real: int, get_real: int,
                       do_step: int, set_real_input_derivatives: int = 0, *,
                       owner: object = None) -> "FmiHandle":
        """A handle from raw addresses (for instances loaded without fmpy)."""
        return cls(name, int(component), _SET_REAL_T(set_real), _SET_REAL_T(get_real),
                   _DO_STEP_T(do_step),
                   _SET_DER_T(set_real_input_derivatives) if set_real_input_derivatives else None,
                   owner)


def fmi_handle(instance, *, name: str | None = None) -> FmiHandle:
    """The :class:`FmiHandle` of an instantiated FMU.

    Parameters
    ----------
    instance:
        An fmpy :class:`~fmpy.fmi2.FMU2Slave` after ``instantiate()``, or a
        :class:`~rotorcosim.cosim.slaves.FmuSlave` after ``instantiate()``.
    name:
        Slot name used in reports (default: the instance name).

    Example
    -------
    >>> h = fmi_handle(fmu)   # doctest: +SKIP
    """
    if hasattr(instance, "fmi2_handle"):  # an FMI 3.0 slave through the FMI 2.0-shaped shim
        return instance.fmi2_handle(name=name)
    fmu, comp = None, None
    if hasattr(instance, "dll") and hasattr(instance, "component"):  # fmpy FMU2Slave
        fmu, comp = instance, instance.component
    elif hasattr(instance, "fmu") and hasattr(instance, "component"):  # rotorcosim FmuSlave
        fmu, comp = instance.fmu, instance.component
    if fmu is None:
        raise FastPathSpecError(f"fmi_handle: expected an fmpy FMU2Slave or an FmuSlave, "
                                f"found {type(instance).__name__}")
    label = name or getattr(instance, "instanceName", None) or getattr(instance, "name", "?")
    if not comp:
        raise FastPathSpecError(f"fmi_handle: {label}: the FMU is not instantiated "
                                "(fmi2Component is NULL)")
    dll = fmu.dll
    try:
        der = dll.fmi2SetRealInputDerivatives
        if der.argtypes is None:
            der.argtypes = _SET_DER_T._argtypes_
            der.restype = ctypes.c_int
    except AttributeError:
        der = None
    return FmiHandle(str(label), int(comp), dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep,
                     der, instance)


# -- programs ------------------------------------------------------------------------
Copy = tuple  # (mode, dst, src, aux, flag, a, b, c)


def copy_plain(dst: int, src: int) -> Copy:
    """``v[dst] = v[src]``."""
    return (COPY_PLAIN, int(dst), int(src), 0, 0, 0.0, 0.0, 0.0)


def copy_affine(dst: int, src: int, factor: float, offset: float) -> Copy:
    """``v[dst] = v[src] * factor + offset`` (plain copy when factor 1, offset 0)."""
    if factor == 1.0 and offset == 0.0:
        return copy_plain(dst, src)
    return (COPY_AFFINE, int(dst), int(src), 0, 0, float(factor), float(offset), 0.0)


def copy_diff(dst: int, src: int, prev: int, a: float) -> Copy:
    """``v[dst] = (v[src] - v[prev]) * a``."""
    return (COPY_DIFF, int(dst), int(src), int(prev), 0, float(a), 0.0, 0.0)


def copy_slope(dst: int, src: int, prev: int, flag: int, factor: float, ticks_per_second: int,
               source_step_ticks: int) -> Copy:
    """The master's input slope: ``v[dst] = (v[src] - v[prev]) * factor * tps / step_ticks``.

    Zero while ``v[flag]`` is zero (the source has no two values yet). The
    expression is evaluated left to right, as the Python master does.
    """
    return (COPY_SLOPE, int(dst), int(src), int(prev), int(flag), float(factor),
            float(ticks_per_second), float(source_step_ticks))


def copy_extrapolated(dst: int, src: int, slope: int, flag: int, factor: float, offset: float,
                      shift: float) -> Copy:
    """``v[dst] = v[src] * factor + offset + v[slope] * shift`` (the last term once ``v[flag]``).

    ``shift`` is ``t - t_source`` in seconds: the time of the input minus the
    time of the source value it is extrapolated from.
    """
    return (COPY_EXTRAP, int(dst), int(src), int(slope), int(flag), float(factor),
            float(offset), float(shift))


def copy_const(dst: int, value: float) -> Copy:
    """``v[dst] = value``."""
    return (COPY_CONST, int(dst), 0, 0, 0, float(value), 0.0, 0.0)


def _copy_indices(c: Copy) -> tuple[int, ...]:
    mode = c[0]
    if mode == COPY_CONST:
        return (c[1],)
    if mode in (COPY_SLOPE, COPY_EXTRAP):
        return (c[1], c[2], c[3], c[4])
    if mode == COPY_DIFF:
        return (c[1], c[2], c[3])
    return (c[1], c[2])


Section = Literal["step", "refresh", "record"]


@dataclass(frozen=True)
class OpSpec:
    """One operation of a program (see the module docstring).

    ``function`` is the FMI function code reported for a non-OK status
    (default: the kind's own function).
    """

    kind: int
    slot: int
    n: int = 0
    vr: int = 0
    val: int = 0
    pre: tuple[Copy, ...] = ()
    post: tuple[Copy, ...] = ()
    tick_offset: int = 0
    h: float = 0.0
    function: int | None = None


@dataclass(frozen=True)
class Program:
    """Everything an engine needs: slots, value pool layout, operations per phase.

    Built by :class:`ProgramBuilder` (for a master algorithm's plan:
    :func:`~rotorcosim.cosim.engine.planner.master_program`); engines copy
    it into their own preallocated tables, so one program can feed several
    engines (on *different* FMU instances).

    ``phases[r]`` are the operations of a communication step from a point
    ``k`` with ``k % period == r``. A refresh at point ``k`` runs
    ``refresh_phases[k % period]`` (or ``init_ops`` at every point when
    ``refresh_phases`` is ``None``); recording a row at ``k`` first runs
    ``record_phases[k % period]`` (if any). ``observers`` are the column names
    of the recorded rows, ``observer_index`` their pool entries.
    """

    slot_names: tuple[str, ...]
    handles: tuple[FmiHandle, ...]
    n_values: int
    vrs: tuple[int, ...]
    init_ops: tuple[OpSpec, ...]
    phases: tuple[tuple[OpSpec, ...], ...]
    observers: tuple[str, ...]
    observer_index: tuple[int, ...]
    names: Mapping[str, int]
    start_ticks: int
    step_ticks: int
    ticks_per_second: int = TICKS_PER_SECOND
    refresh_phases: tuple[tuple[OpSpec, ...], ...] | None = None
    record_phases: tuple[tuple[OpSpec, ...], ...] | None = None

    @property
    def period(self) -> int:
        return len(self.phases)

    def time(self, k: int) -> float:
        """Float time of communication point ``k``: ``(t0 + k * dt) / ticks_per_second``."""
        return (self.start_ticks + k * self.step_ticks) / self.ticks_per_second


class ProgramBuilder:
    """Assemble a :class:`Program` operation by operation.

    Parameters
    ----------
    step_ticks:
        Communication step in ticks.
    start_ticks:
        Ticks of communication point 0.
    period:
        Number of phases; step ``k`` runs the operations of phase ``k % period``.

    Example
    -------
    >>> b = ProgramBuilder(step_ticks=10_000)
    >>> off = b.alloc(2)
    >>> b.name("a.y", off)
    >>> b.build().n_values
    2
    """

    def __init__(self, *, step_ticks: int, start_ticks: int = 0, period: int = 1,
                 ticks_per_second: int = TICKS_PER_SECOND):
        for label, v, lo in (("step_ticks", step_ticks, 1), ("period", period, 1),
                             ("ticks_per_second", ticks_per_second, 1),
                             ("start_ticks", start_ticks, -MAX_EXACT_TICK)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise FastPathSpecError(f"ProgramBuilder: {label}: expected an integer >= {lo}, "
                                        f"found {v!r}")
        if period > MAX_PERIOD:
            raise FastPathSpecError(f"ProgramBuilder: period: expected <= {MAX_PERIOD}, "
                                    f"found {period}")
        self.step_ticks, self.start_ticks = int(step_ticks), int(start_ticks)
        self.ticks_per_second = int(ticks_per_second)
        self.period = int(period)
        self._names: list[str] = []
        self._handles: list[FmiHandle] = []
        self._n_values = 0
        self._vrs: list[int] = []
        self._init: list[OpSpec] = []
        self._sections: dict[str, list[list[OpSpec]]] = {
            s: [[] for _ in range(self.period)] for s in ("step", "refresh", "record")}
        self._observers: list[tuple[str, int]] = []
        self._labels: dict[str, int] = {}

    def add_slot(self, handle: FmiHandle, name: str | None = None) -> int:
        """Register an FMU instance; returns its slot index."""
        if not isinstance(handle, FmiHandle):
            raise FastPathSpecError(f"add_slot: expected an FmiHandle, found "
                                    f"{type(handle).__name__}")
        self._names.append(name or handle.name)
        self._handles.append(handle)
        return len(self._handles) - 1

    def alloc(self, n: int) -> int:
        """Reserve ``n`` doubles of the value pool (zero-initialized); returns the offset."""
        off = self._n_values
        self._n_values += int(n)
        return off

    def add_vrs(self, vrs: Sequence[int]) -> int:
        """Append value references; returns their offset."""
        off = len(self._vrs)
        for v in vrs:
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v < 2**32:
                raise FastPathSpecError(f"value reference: expected an unsigned 32-bit integer, "
                                        f"found {v!r}")
            self._vrs.append(int(v))
        return off

    def name(self, label: str, index: int) -> None:
        """Name pool entry ``index`` (e.g. ``"rotor.x"``) for lookups and observers."""
        self._check_index(index, label)
        self._labels[label] = int(index)

    def _check_index(self, index: int, what: str) -> None:
        if not 0 <= int(index) < self._n_values:
            raise FastPathSpecError(f"{what}: pool index {index} outside [0, {self._n_values})")

    def op(self, phase: int | Literal["init"], kind: int, slot: int, *, n: int = 0,
           vr: int = 0, val: int = 0, pre: Sequence[Copy] = (), post: Sequence[Copy] = (),
           tick_offset: int = 0, h: float = 0.0, section: Section = "step",
           function: int | None = None) -> None:
        """Append an operation to ``phase`` of ``section``.

        ``phase="init"``: the refresh operations shared by every point (do not
        mix with per-phase ``section="refresh"`` operations). ``section``:
        ``"step"`` (a communication step), ``"refresh"`` (a refresh at a point
        of that phase) or ``"record"`` (run before a row of that phase is
        recorded; warnings are ignored there).
        """
        if kind not in FUNCTION_NAMES:
            raise FastPathSpecError(f"op: unknown kind {kind!r}")
        if not 0 <= slot < len(self._handles):
            raise FastPathSpecError(f"op: slot {slot} not registered")
        if section not in self._sections:
            raise FastPathSpecError(f"op: section: expected 'step', 'refresh' or 'record', "
                                    f"found {section!r}")
        if phase != "init" and (isinstance(phase, bool) or not isinstance(phase, (int, np.integer))
                                or not 0 <= phase < self.period):
            raise FastPathSpecError(f"op: phase: expected 'init' or an integer in "
                                    f"[0, {self.period}), found {phase!r}")
        if kind != OP_COPY and kind != OP_STEP:
            if n < 1:
                raise FastPathSpecError(f"op {FUNCTION_NAMES[kind]} of {self._names[slot]}: "
                                        f"expected n >= 1, found {n}")
            if vr + n > len(self._vrs):
                raise FastPathSpecError(f"op {FUNCTION_NAMES[kind]}: value references "
                                        f"[{vr}, {vr + n}) not allocated")
            self._check_index(val + n - 1, f"op {FUNCTION_NAMES[kind]}")
        if kind == OP_STEP and not (h > 0 and math.isfinite(h)):
            raise FastPathSpecError(f"op fmi2DoStep of {self._names[slot]}: expected a step > 0, "
                                    f"found {h!r}")
        if kind == OP_SET_DER and self._handles[slot].set_real_input_derivatives is None:
            raise FastPathSpecError(f"{self._names[slot]}: fmi2SetRealInputDerivatives is not "
                                    "available for this instance")
        if function is not None and function not in FUNCTION_NAMES:
            raise FastPathSpecError(f"op: function: unknown code {function!r}")
        for c in (*pre, *post):
            for idx in _copy_indices(c):
                self._check_index(idx, "copy")
        spec = OpSpec(kind, slot, n, vr, val, tuple(pre), tuple(post), int(tick_offset), float(h),
                      function)
        if phase == "init":
            self._init.append(spec)
        else:
            self._sections[section][phase].append(spec)

    def observe(self, label: str, *, column: str | None = None) -> None:
        """Record the named pool entry ``label`` in every observer row (as ``column``)."""
        if label not in self._labels:
            raise FastPathSpecError(f"observer {label!r}: no such value; expected one of "
                                    f"{sorted(self._labels)}")
        self._observers.append((column or label, self._labels[label]))

    def build(self) -> Program:
        refresh = self._sections["refresh"]
        record = self._sections["record"]
        if self._init and any(refresh):
            raise FastPathSpecError("ProgramBuilder: refresh operations given both for 'init' "
                                    "(every point) and per phase; use one of the two")
        return Program(
            slot_names=tuple(self._names), handles=tuple(self._handles),
            n_values=self._n_values, vrs=tuple(self._vrs), init_ops=tuple(self._init),
            phases=tuple(without_dead_reads(p) for p in self._sections["step"]),
            observers=tuple(o for o, _ in self._observers),
            observer_index=tuple(i for _, i in self._observers),
            names=dict(self._labels), start_ticks=self.start_ticks, step_ticks=self.step_ticks,
            ticks_per_second=self.ticks_per_second,
            refresh_phases=tuple(tuple(p) for p in refresh) if any(refresh) else None,
            record_phases=tuple(tuple(p) for p in record) if any(record) else None)


def _copy_reads(c: Copy) -> tuple[int, ...]:
    """The pool indices a copy reads (all but its destination)."""
    return _copy_indices(c)[1:]


def _reads(op: OpSpec, part: str) -> set[int]:
    """Pool indices ``op`` reads: in its ``pre`` copies, its FMI call or its ``post`` copies."""
    if part == "call":
        return set(range(op.val, op.val + op.n)) if op.kind in (OP_SET, OP_SET_DER) else set()
    return {i for c in (op.pre if part == "pre" else op.post) for i in _copy_reads(c)}


def without_dead_reads(ops: Sequence[OpSpec]) -> tuple[OpSpec, ...]:
    """``ops`` with each fmi2GetReal whose values nothing reads before the same call is
    made again left out (its ``pre`` copies kept, as a copy operation).

    A component with direct feedthrough is read once after the step and again
    after its inputs are set; when nothing in between uses the first read (as
    in Jacobi: its outputs feed the others only after the second), the first
    call only costs time. The values every later operation sees are the same.
    """
    out = list(ops)
    for a, g in enumerate(ops):
        if g.kind != OP_GET or g.post:
            continue
        written = set(range(g.val, g.val + g.n))
        for o in ops[a + 1:]:
            if written & _reads(o, "pre"):
                break
            if (o.kind == OP_GET and (o.slot, o.vr, o.n, o.val) == (g.slot, g.vr, g.n, g.val)):
                out[a] = OpSpec(OP_COPY, g.slot, pre=g.pre, tick_offset=g.tick_offset)
                break
            if written & (_reads(o, "call") | _reads(o, "post")):
                break
    return tuple(out)


class _Emitter:
    """Pool layout and operation emitters of a master's program (``planner.master_program``).

    Slot ``i`` has its connected inputs (``inputs[i]``: ``(port, vr)`` in value
    order) and the outputs read at its points (``outputs[i]``). ``feeds[i][p]``
    is ``(source slot, source output position, factor, offset)`` of input
    ``p``; ``extrapolated[i][p]`` whether it is set with the master's linear
    input extrapolation (value and slope, module docstring of
    :mod:`rotorcosim.cosim.master.algorithms`).

    Emission keeps track, per slot, of the point its outputs were last read
    at, relative to the current point ``k`` of the phase being emitted (the
    static image of the Python master's ``tick_cur``): a read at a new point
    first keeps the previous values and marks the history as valid, and an
    extrapolated input set at point ``k + clock`` uses the source's values of
    its last read point.
    """

    def __init__(self, b: ProgramBuilder, *, names, ratios, inputs, outputs, feeds,
                 extrapolated, der_function: int = OP_SET_DER):
        self.b = b
        self.names, self.ratios = list(names), [int(r) for r in ratios]
        self.inputs, self.outputs, self.feeds = inputs, outputs, feeds
        self.extrapolated = extrapolated
        self.der_function = der_function
        dt = b.step_ticks
        self.h = [(r * dt) / b.ticks_per_second for r in self.ratios]
        n = len(self.names)
        tracked = {feeds[i][p][0] for i in range(n) for p in range(len(inputs[i]))
                   if extrapolated[i][p]}
        self.in_off, self.out_off, self.prev_off, self.flag_off, self.der_off = [], [], [], [], []
        self.in_vr, self.out_vr = [], []
        for i, name in enumerate(self.names):
            self.in_off.append(b.alloc(len(inputs[i])))
            self.out_off.append(b.alloc(len(outputs[i])))
            self.prev_off.append(b.alloc(len(outputs[i])) if i in tracked else -1)
            self.flag_off.append(b.alloc(1) if i in tracked else -1)
            self.der_off.append(b.alloc(len(inputs[i])) if any(extrapolated[i]) else -1)
            self.in_vr.append(b.add_vrs([v for _, v in inputs[i]]))
            self.out_vr.append(b.add_vrs([v for _, v in outputs[i]]))
            for j, (p, _) in enumerate(inputs[i]):
                b.name(f"{name}.{p}", self.in_off[i] + j)
            for j, (o, _) in enumerate(outputs[i]):
                b.name(f"{name}.{o}", self.out_off[i] + j)
        self.cur: list[int] = [0] * n

    # -- tracking -----------------------------------------------------------------
    def begin(self, r: int) -> None:
        """Start emitting the operations of a point of phase ``r``."""
        self.cur = [-(r % N) for N in self.ratios]

    def check_step(self, r: int) -> None:
        """After the step operations of phase ``r``: every slot read at its due points."""
        for i, N in enumerate(self.ratios):
            if self.outputs[i] and self.cur[i] != 1 - ((r + 1) % N):
                raise FastPathError(f"program of phase {r}: the outputs of {self.names[i]} are "
                                    f"not read at its communication point (internal error)")

    # -- operations -----------------------------------------------------------------
    def step(self, section: Section, r: int, i: int) -> None:
        self.b.op(r, OP_STEP, i, h=self.h[i], section=section)

    def get(self, section: Section, r: int, i: int, positions: Sequence[int] | None,
            clock: int) -> None:
        """``fmi2GetReal`` of outputs ``positions`` (default: all) of ``i`` at ``k + clock``."""
        n = len(self.outputs[i])
        if not n:
            return
        pos = list(range(n)) if positions is None else sorted(positions)
        pre: list[Copy] = []
        if self.cur[i] != clock:
            if self.prev_off[i] >= 0:
                pre += [copy_plain(self.prev_off[i] + j, self.out_off[i] + j) for j in range(n)]
                pre.append(copy_const(self.flag_off[i], 1.0))
            self.cur[i] = clock
        if pos == list(range(pos[0], pos[-1] + 1)):
            self.b.op(r, OP_GET, i, n=len(pos), vr=self.out_vr[i] + pos[0],
                      val=self.out_off[i] + pos[0], pre=pre, tick_offset=clock, section=section)
            return
        scratch = self.b.alloc(len(pos))
        vr = self.b.add_vrs([self.outputs[i][j][1] for j in pos])
        post = [copy_plain(self.out_off[i] + j, scratch + m) for m, j in enumerate(pos)]
        self.b.op(r, OP_GET, i, n=len(pos), vr=vr, val=scratch, pre=pre, post=post,
                  tick_offset=clock, section=section)

    def set(self, section: Section, r: int, i: int, positions: Sequence[int] | None,
            clock: int) -> None:
        """``fmi2SetReal`` of inputs ``positions`` (default: all) at ``k + clock``.

        Extrapolated inputs are followed by ``fmi2SetRealInputDerivatives`` of
        their slopes (the value set first: ``fmi2SetReal`` resets derivatives).
        """
        n = len(self.inputs[i])
        if not n:
            return
        b, dt = self.b, self.b.step_ticks
        tps = float(b.ticks_per_second)
        pos = list(range(n)) if positions is None else sorted(positions)
        pre: list[Copy] = []
        for p in pos:
            si, j, fa, fb = self.feeds[i][p]
            src, dst = self.out_off[si] + j, self.in_off[i] + p
            if self.extrapolated[i][p]:
                der = self.der_off[i] + p
                pre.append(copy_slope(der, src, self.prev_off[si] + j, self.flag_off[si], fa,
                                      b.ticks_per_second, self.ratios[si] * dt))
                shift = ((clock - self.cur[si]) * dt) / tps
                pre.append(copy_extrapolated(dst, src, der, self.flag_off[si], fa, fb, shift))
            else:
                pre.append(copy_affine(dst, src, fa, fb))
        vr, val = self._values(pos, self.in_vr[i], self.in_off[i],
                               [v for _, v in self.inputs[i]], pre)
        b.op(r, OP_SET, i, n=len(pos), vr=vr, val=val, pre=pre, tick_offset=clock,
             section=section)
        dpos = [p for p in pos if self.extrapolated[i][p]]
        if dpos:
            dpre: list[Copy] = []
            vr, val = self._values(dpos, self.in_vr[i], self.der_off[i],
                                   [v for _, v in self.inputs[i]], dpre)
            b.op(r, OP_SET_DER, i, n=len(dpos), vr=vr, val=val, pre=dpre, tick_offset=clock,
                 section=section, function=self.der_function)

    def _values(self, pos, vr0, off0, vrs, pre) -> tuple[int, int]:
        """Value references and pool offset of the values at ``pos`` (scratch if scattered)."""
        if pos == list(range(pos[0], pos[-1] + 1)):
            return vr0 + pos[0], off0 + pos[0]
        scratch = self.b.alloc(len(pos))
        vr = self.b.add_vrs([vrs[p] for p in pos])
        pre += [copy_plain(scratch + m, off0 + p) for m, p in enumerate(pos)]
        return vr, scratch
