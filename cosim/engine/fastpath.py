"""Compiled fast path of the co-simulation master, and its pure-Python twin.

Once a system is instantiated through fmpy, the inner loop -- set inputs,
``fmi2DoStep``, get outputs, copy values along connections, record observed
values -- runs in a small C library (``c/fastloop.c``) that calls the FMUs'
``fmi2*`` functions directly. It returns to Python only when it is done,
when the observer buffer is full, on a warning (if asked) and on an error.

The loop runs a :class:`Program`: per phase ``r = k % period`` a flat list of
operations (``fmi2SetReal``, ``fmi2SetRealInputDerivatives``, ``fmi2DoStep``,
``fmi2GetReal`` or a plain value copy) on one shared value pool, with the
operations of a refresh at a point of that phase and those run before a row
of that phase is recorded. Value copies along connections are entries of a
copy table run before or after an operation's FMI call::

    plain    v[dst] = v[src]                               (factor 1, offset 0)
    affine   v[dst] = v[src] * factor + offset
    diff     v[dst] = (v[src] - v[prev]) * a
    slope    v[dst] = (v[src] - v[prev]) * factor * tps / step_ticks_source
    extrap   v[dst] = v[src] * factor + offset + v[slope] * (t - t_source)
    const    v[dst] = a

``slope`` and ``extrap`` are the master's linear input extrapolation
(:mod:`rotorcosim.cosim.master.algorithms`), written exactly as the Python master
evaluates it; both fall back to a zero slope / the held value until the
source has two values read at distinct points (a history flag in the pool).

:class:`CompiledLoop` interprets a program in C; :class:`PythonLoop`
interprets the very same tables in Python with preallocated ctypes arrays and
direct calls of the FMUs' ctypes functions. Both give bit-identical results
(the C code is compiled with ``-ffp-contract=off``: no fused multiply-add).

Time is integer ticks (:mod:`rotorcosim.cosim.master.ticks`). The float time of
communication point ``k`` is ``(t0 + k * dt) / ticks_per_second`` computed
from the integer tick count at every step, never accumulated -- the same
formula as the Python master algorithms. Both engines give the correctly
rounded quotient as long as ``t0 + k * dt <= 2**53`` ticks (about 104 days at
1 ns), which :meth:`run` checks. The step of a component with step ratio
``N`` is ``(N * dt) / ticks_per_second``.

:func:`master_program` translates the plan of a set-up fixed-step master
algorithm (:class:`~rotorcosim.cosim.master.algorithms.Jacobi`,
:class:`~rotorcosim.cosim.master.algorithms.GaussSeidel`, with zero-order hold or
linear extrapolation) into a program with the very same FMI calls, but for
an ``fmi2GetReal`` whose values nothing reads before the same call is made
again (:func:`~rotorcosim.cosim.engine.program.without_dead_reads`) -- the
master's ``engine="compiled"``. It is the only planner: the port graph, the
feedthrough order and the algebraic-loop check are those of the
:class:`~rotorcosim.cosim.system.System` and the algorithm, so any FMI 2.0
(or, through a shim, 3.0) FMU runs compiled by being a component of a system.
:class:`ProgramBuilder` is the lower-level interface for masters that
schedule their own operations.

A loop is used as: :meth:`~CompiledLoop.refresh` (consistent inputs and
outputs at the start, again after an event changed an FMU), then
:meth:`~CompiledLoop.run` up to an event tick (``record_end=False`` to
record that point's row with :meth:`~CompiledLoop.record` after the event),
:meth:`~CompiledLoop.flush` when it reports ``"buffer-full"``; :func:`collect`
does all of that. The FMU instances must stay instantiated while a loop that
uses them exists.

The code lives in :mod:`~rotorcosim.cosim.engine.build` (compiling and
loading the C library, its ABI), :mod:`~rotorcosim.cosim.engine.program`
(FMU handles, program tables, :class:`ProgramBuilder`),
:mod:`~rotorcosim.cosim.engine.planner` (:func:`master_program`) and
:mod:`~rotorcosim.cosim.engine.engines` (the two engines, :func:`make_loop`,
:func:`collect`); this module re-exports their public names.

Example
-------
>>> from rotorcosim.cosim.engine.fastpath import collect, make_loop, master_program
>>> from rotorcosim.cosim.master.algorithms import GaussSeidel
>>> from rotorcosim.cosim.system import System
>>> system = System({"rotor": "rotor.fmu", "tdb": "tdb.fmu"},
...                 [("rotor.x", "tdb.x_r"), ("tdb.f", "rotor.fx")])     # doctest: +SKIP
>>> alg = GaussSeidel(step=1e-5, engine="python")
>>> alg.setup(system, system.instantiate(0.0, None))                     # doctest: +SKIP
>>> prog = master_program(alg, record=["rotor.x"])                       # doctest: +SKIP
>>> rec = collect(make_loop(prog, engine="compiled"), n_steps=1000)      # doctest: +SKIP
>>> rec.values.shape                                                     # doctest: +SKIP
(1001, 1)
"""

from __future__ import annotations

from .build import (
    ABI_VERSION,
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
    library_path,
    load_library,
)
from .engines import (
    CompiledLoop,
    Engine,
    FmiReport,
    PythonLoop,
    Recording,
    RunResult,
    StopReason,
    collect,
    make_loop,
)
from .planner import master_program
from .program import (
    Copy,
    FmiHandle,
    OpSpec,
    Program,
    ProgramBuilder,
    Section,
    copy_affine,
    copy_const,
    copy_diff,
    copy_extrapolated,
    copy_plain,
    copy_slope,
    fmi_handle,
)

__all__ = [
    "FastPathError", "FastPathSpecError", "FmiHandle", "fmi_handle", "Program",
    "ProgramBuilder", "master_program",
    "FmiReport", "RunResult", "Recording", "CompiledLoop", "PythonLoop", "make_loop", "collect",
    "library_path", "load_library", "OpSpec", "copy_plain", "copy_affine", "copy_diff",
    "copy_slope", "copy_extrapolated", "copy_const",
    "OP_SET", "OP_SET_DER", "OP_STEP", "OP_GET", "OP_COPY",
]
