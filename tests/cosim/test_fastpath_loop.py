"""Fast path semantics against mock FMI instances whose C-ABI functions are Python callbacks.

The programs are those the run path makes: a :class:`~rotorcosim.cosim.system.System`
of the mock slaves, a :class:`~rotorcosim.cosim.master.algorithms.Jacobi` or
:class:`~rotorcosim.cosim.master.algorithms.GaussSeidel` set up on them, and
:func:`~rotorcosim.cosim.engine.fastpath.master_program`. The same mock
functions are called by the compiled loop (through their C addresses) and by
the Python twin, so call sequences, time arguments, status handling and
buffering can be compared exactly and checked against the expected master
semantics.
"""

from __future__ import annotations

import ctypes
from functools import partial

import numpy as np
import pytest

from rotorcosim.cosim.engine import fastpath as fp
from rotorcosim.cosim.engine.build import OP_COPY, OP_GET, OP_SET
from rotorcosim.cosim.engine.program import without_dead_reads
from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
from rotorcosim.cosim.master.ticks import to_ticks
from rotorcosim.cosim.scenario import ScenarioError
from rotorcosim.cosim.slaves import ModelInfo, Slave, VariableInfo
from rotorcosim.cosim.system import AlgebraicLoopError, Connection, System

_vp, _dbl = ctypes.c_void_p, ctypes.c_double
SET_T = ctypes.CFUNCTYPE(ctypes.c_int, _vp, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                         ctypes.POINTER(_dbl))
STEP_T = ctypes.CFUNCTYPE(ctypes.c_int, _vp, _dbl, _dbl, ctypes.c_int)
DER_T = ctypes.CFUNCTYPE(ctypes.c_int, _vp, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                         ctypes.POINTER(ctypes.c_int), ctypes.POINTER(_dbl))

ENGINES = ("compiled", "python")
CAUSALITY = {"u0": "input", "u1": "input", "y": "output", "t": "output", "z": "output"}


class MockFmi(Slave):
    """A tiny FMI 2.0 CS instance: state x, x <- x + h * (1 + sum(u)) per doStep.

    Inputs ``u0, u1`` (vr 0, 1); outputs ``y = x`` (vr 10), ``t = time`` (vr 11)
    and ``z = x + u0`` (vr 12, declared direct feedthrough on ``u0``).
    ``step_status`` maps the n-th doStep (0-based) to the status it returns;
    ``get_status`` likewise for fmi2GetReal calls. ``derivatives=False``: no
    ``fmi2SetRealInputDerivatives`` (the master cannot interpolate its inputs).
    The compiled loop calls the callbacks through :meth:`fmi2_handle`.
    """

    VR = {"u0": 0, "u1": 1, "y": 10, "t": 11, "z": 12}

    def __init__(self, name: str, log: list, *, step_status=None, get_status=None,
                 derivatives: bool = True):
        variables = {n: VariableInfo(n, vr, causality=CAUSALITY[n], start=0.0)
                     for n, vr in self.VR.items()}
        super().__init__(name, ModelInfo("mock", "2.0", "", variables,
                                         {"y": (), "t": (), "z": ("u0",)}))
        self.log = log
        self.x, self.time, self.u, self.du = 0.0, 0.0, [0.0, 0.0], [0.0, 0.0]
        self.n_steps, self.n_gets = 0, 0
        self.step_status = dict(step_status or {})
        self.get_status = dict(get_status or {})
        self.step_times: list[float] = []
        self._cb = (SET_T(self._set), SET_T(self._get), STEP_T(self._step), DER_T(self._der))
        self.derivatives = derivatives
        if derivatives:    # what the master looks for in a slave that is not an FMU
            self.real_derivative_setter = self._derivative_setter

    # the FMI functions --------------------------------------------------------
    def _set(self, c, vr, n, v):
        vals = []
        for i in range(n):
            self.u[vr[i]] = v[i]
            self.du[vr[i]] = 0.0
            vals.append((vr[i], v[i]))
        self.log.append((self.name, "set", tuple(vals)))
        return 0

    def _der(self, c, vr, n, order, v):
        vals = []
        for i in range(n):
            assert order[i] == 1
            self.du[vr[i]] = v[i]
            vals.append((vr[i], v[i]))
        self.log.append((self.name, "der", tuple(vals)))
        return 0

    def _get(self, c, vr, n, v):
        out = {0: self.u[0], 1: self.u[1], 10: self.x, 11: self.time, 12: self.x + self.u[0]}
        for i in range(n):
            v[i] = out[vr[i]]
        self.log.append((self.name, "get", tuple(vr[i] for i in range(n))))
        s = self.get_status.get(self.n_gets, 0)
        self.n_gets += 1
        return s

    def _step(self, c, t, h, flag):
        self.log.append((self.name, "step", t, h))
        self.step_times.append(t)
        s = self.step_status.get(self.n_steps, 0)
        self.n_steps += 1
        if s >= 2:
            return s
        self.x += h * (1.0 + self.u[0] + self.u[1])
        self.time = t + h
        return s

    # the slave interface -------------------------------------------------------
    def instantiate(self):
        pass

    def setup_experiment(self, start_time, stop_time):
        pass

    def enter_initialization_mode(self):
        pass

    def exit_initialization_mode(self):
        pass

    def terminate(self):
        pass

    def free(self):
        pass

    def real_setter(self, vrs, values):
        return partial(self._cb[0], 1, vrs, len(vrs), values)

    def real_getter(self, vrs, values):
        return partial(self._cb[1], 1, vrs, len(vrs), values)

    def stepper(self):
        return partial(self._cb[2], 1)

    def _derivative_setter(self, vrs, values):
        orders = (ctypes.c_int * len(vrs))(*([1] * len(vrs)))
        call = partial(self._cb[3], 1, vrs, len(vrs), orders, values)
        call.orders = orders
        return call

    def fmi2_handle(self, *, name: str | None = None) -> fp.FmiHandle:
        s, g, st, d = self._cb
        return fp.FmiHandle(name or self.name, 1, s, g, st, d if self.derivatives else None,
                            owner=self)


def master(mode: str, *, step: float = 1e-5, **kw):
    """The fixed-step master ``mode`` (its Python engine: the loops under test run the plan)."""
    cls = GaussSeidel if mode == "gauss-seidel" else Jacobi
    return cls(step=step, engine="python", **kw)


def program(slaves, connections=(), *, mode, ratios=None, record=(), start_ticks=0, **kw):
    """The compiled program of master ``mode`` on a system of ``slaves``, as a run makes it."""
    system = System({s.name: s for s in slaves}, connections, step_ratios=ratios)
    alg = master(mode, **kw)
    alg.setup(system, system.instantiate(0.0, None), start_ticks=start_ticks)
    try:
        return fp.master_program(alg, record=record)
    finally:
        alg.close()


#: b.y feeds a.u0 scaled: u0 = 2 * b.y + 0.5
RING = [("a.y", "b.u0"), Connection("b.y", "a.u0", 2.0, 0.5, declared_factor=True)]


def two_slots(engine, mode, *, ratio_b=2, log=None, connections=RING, observers=("a.y", "b.y"),
              a_kw=None, b_kw=None, **loop_kw):
    log = [] if log is None else log
    a = MockFmi("a", log, **(a_kw or {}))
    b = MockFmi("b", log, **(b_kw or {}))
    prog = program([a, b], connections, mode=mode, ratios={"b": ratio_b}, record=observers)
    return fp.make_loop(prog, engine=engine, **loop_kw), a, b, log



@pytest.mark.parametrize("engine", ENGINES)
def test_gauss_seidel_call_sequence_multirate(engine):
    loop, a, b, log = two_slots(engine, "gauss-seidel")
    assert loop.refresh().reason == "done"
    assert loop.run(n_steps=2).reason == "done"
    kinds = [(n, f) for n, f, *_ in log]
    assert kinds == [
        ("a", "get"), ("b", "get"),                                  # initialization
        ("a", "set"), ("a", "step"), ("a", "get"), ("b", "set"), ("b", "step"),   # k = 0
        ("a", "set"), ("a", "step"), ("a", "get"), ("b", "get"),     # k = 1: b's step ends
    ]
    # b (ratio 2) steps over 2 h from t = 0 with a's newest output (after a's step)
    assert log[6][2:] == (0.0, 2e-5)
    assert log[5][2] == ((0, a.x - 1e-5 * (1 + 2.0 * 0.0 + 0.5)),)
    # a's input uses factor and offset: 2 * b.y + 0.5, b.y held at 0 during b's step
    assert log[7][2] == ((0, 0.5),)


@pytest.mark.parametrize("engine", ENGINES)
def test_jacobi_call_sequence_multirate(engine):
    loop, a, b, log = two_slots(engine, "jacobi")
    loop.refresh()
    loop.run(n_steps=2)
    kinds = [(n, f) for n, f, *_ in log]
    assert kinds == [
        ("a", "get"), ("b", "get"), ("a", "set"), ("b", "set"),      # initialization
        ("a", "step"), ("b", "step"), ("a", "get"), ("a", "set"),    # k = 0
        ("a", "step"), ("a", "get"), ("b", "get"), ("a", "set"), ("b", "set"),   # k = 1
    ]
    # Jacobi: b's input at k = 0 is a's output of point 0, not of point 1
    assert log[3][2] == ((0, 0.0),)


def test_both_engines_identical_logs_and_rows():
    res = {}
    for engine in ENGINES:
        for mode in ("gauss-seidel", "jacobi"):
            loop, a, b, log = two_slots(engine, mode, ratio_b=3, buffer_rows=5, decimation=2)
            rec = fp.collect(loop, n_steps=101)
            res[engine, mode] = (log, rec)
    for mode in ("gauss-seidel", "jacobi"):
        (lc, rc), (lp, rp) = res["compiled", mode], res["python", mode]
        assert lc == lp
        assert np.array_equal(rc.values, rp.values) and np.array_equal(rc.k, rp.k)
        assert list(rc.k) == list(range(0, 101, 2))
        assert rc.flushes == 10 and rc.outcome.reason == "done" and rc.outcome.steps == 101
    # the two modes really differ
    assert not np.array_equal(res["compiled", "gauss-seidel"][1].values,
                              res["compiled", "jacobi"][1].values)


@pytest.mark.parametrize("engine", ENGINES)
def test_time_is_computed_from_ticks_not_accumulated(engine):
    log = []
    a = MockFmi("a", log)
    t0 = 123_456_789
    prog = program([a], mode="jacobi", step=1e-5, start_ticks=t0)
    assert prog.step_ticks == 10_000
    loop = fp.make_loop(prog, engine=engine)
    n = 30_000
    loop.refresh()
    assert loop.run(n_steps=n).steps == n
    expected = [(t0 + k * 10_000) / 1e9 for k in range(n)]
    assert a.step_times == expected           # bit-identical doubles
    acc, t = [], t0 / 1e9
    for _ in range(n):
        acc.append(t)
        t += 1e-5
    assert acc != expected                    # accumulation would drift
    assert loop.time == (t0 + n * 10_000) / 1e9 and loop.tick == t0 + n * 10_000


@pytest.mark.parametrize("engine", ENGINES)
def test_until_tick_lands_on_the_named_step(engine):
    loop, a, b, log = two_slots(engine, "jacobi", observers=())
    loop.refresh()
    res = loop.run(until_tick=to_ticks(0.15))
    assert res.reason == "done" and res.k == 15_000 and res.time == 0.15
    with pytest.raises(fp.FastPathSpecError, match="communication point"):
        loop.run(until_tick=to_ticks(0.15) + 1)
    with pytest.raises(fp.FastPathSpecError, match="communication point >= 150000000"):
        loop.run(until_tick=to_ticks(0.1))
    with pytest.raises(fp.FastPathSpecError, match="2\\*\\*53"):
        loop.run(until_tick=(2**53 // 10_000 + 1) * 10_000)


@pytest.mark.parametrize("engine", ENGINES)
def test_warnings_are_reported_with_their_step(engine):
    loop, a, b, log = two_slots(engine, "gauss-seidel", a_kw={"step_status": {3: 1, 7: 1}},
                                b_kw={"get_status": {3: 1}})
    loop.refresh()
    r1 = loop.run(n_steps=20)
    assert r1.reason == "warning" and r1.k == 4 and r1.steps == 4
    assert [(w.slot, w.function, w.status_name, w.k) for w in r1.warnings] == [
        ("a", "fmi2DoStep", "fmi2Warning", 3)]
    rec = fp.collect(loop, n_steps=16, initialize=False, record_initial=False)
    got = [(w.slot, w.function, w.k, w.time) for w in rec.warnings]
    # b's 4th fmi2GetReal (init, then at the end of each 2-step) reads point 6
    assert got == [("b", "fmi2GetReal", 6, 6e-5), ("a", "fmi2DoStep", 7, 7e-5)]
    assert loop.n_warnings == 3 and loop.k == 20 and rec.outcome.reason == "done"


@pytest.mark.parametrize("engine", ENGINES)
def test_warnings_counted_without_stopping(engine):
    loop, a, b, log = two_slots(engine, "jacobi", a_kw={"step_status": {1: 1, 2: 1, 5: 1}},
                                stop_on_warning=False)
    loop.refresh()
    res = loop.run(n_steps=10)
    assert res.reason == "done" and res.steps == 10 and loop.n_warnings == 3
    assert [w.k for w in res.warnings] == [1, 2, 5]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("status", [2, 3, 4])
def test_discard_error_fatal_stop_at_the_failing_call(engine, status):
    loop, a, b, log = two_slots(engine, "gauss-seidel", b_kw={"step_status": {3: status}},
                                buffer_rows=4)
    rec = fp.collect(loop, n_steps=50)
    out = rec.outcome
    # b (ratio 2) takes its 4th step at k = 6
    assert out.reason == "error" and out.k == 6 and out.steps == 6
    assert (out.error.slot, out.error.function, out.error.status, out.error.k) == \
        ("b", "fmi2DoStep", status, 6)
    assert out.error.time == 6e-5 and "component b: fmi2DoStep" in str(out.error)
    assert list(rec.k) == list(range(7))       # rows up to the last completed point kept
    assert log[-1][:2] == ("b", "step")        # nothing called after the failure
    with pytest.raises(fp.FastPathError, match="earlier error"):
        loop.run(n_steps=1)


@pytest.mark.parametrize("engine", ENGINES)
def test_get_error_reported_at_the_next_point(engine):
    loop, a, b, log = two_slots(engine, "jacobi", a_kw={"get_status": {5: 3}})
    loop.refresh()
    res = loop.run(n_steps=10)
    # a's gets: init, then after each step -> the 6th get follows step k = 4
    assert res.reason == "error" and res.k == 4
    assert (res.error.function, res.error.k, res.error.time) == ("fmi2GetReal", 5, 5e-5)


def test_failure_identical_in_both_engines():
    out = []
    for engine in ENGINES:
        loop, a, b, log = two_slots(engine, "jacobi", a_kw={"step_status": {17: 3}},
                                    buffer_rows=3, decimation=2)
        rec = fp.collect(loop, n_steps=40)
        out.append((log, rec.values, rec.k, rec.outcome.error))
    assert out[0][0] == out[1][0] and out[0][3] == out[1][3]
    assert np.array_equal(out[0][1], out[1][1]) and np.array_equal(out[0][2], out[1][2])


@pytest.mark.parametrize("engine", ENGINES)
def test_input_derivative_is_backward_difference_over_source_step(engine):
    log = []
    src = MockFmi("src", log)
    dst = MockFmi("dst", log)
    conn = [Connection("src.t", "dst.u1", 3.0, declared_factor=True)]
    prog = program([src, dst], conn, mode="gauss-seidel", ratios={"src": 2},
                   extrapolation="linear")
    loop = fp.make_loop(prog, engine=engine)
    loop.refresh()
    loop.run(n_steps=6)
    ders = [e[2][0][1] for e in log if e[1] == "der"]
    # src.t is its own time, read at points 0, 2, 4, 6: the slope is the backward
    # difference of the last two reads over their ticks, once two values exist
    tps, h2 = 1e9, 20_000
    t2, t4 = 2e-5, 2e-5 + 2e-5
    assert ders == [0.0, 0.0] + [(t2 - 0.0) * 3.0 * tps / h2] * 2 \
        + [(t4 - t2) * 3.0 * tps / h2] * 2
    assert all(abs(d - 3.0) < 1e-9 for d in ders[2:])
    # each derivative follows the set of its input (fmi2SetReal resets derivatives)
    seq = [e[1] for e in log if e[0] == "dst" and e[1] in ("set", "der")]
    assert seq == ["set", "der"] * 6
    # the value set is extrapolated from the last read along the slope
    sets = [e[2][0][1] for e in log if e[0] == "dst" and e[1] == "set"]
    assert sets[:2] == [0.0, 0.0] and sets[2] == t2 * 3.0
    assert sets[3] == t2 * 3.0 + ders[3] * ((30_000 - 20_000) / tps)


@pytest.mark.parametrize("engine", ENGINES)
def test_feedthrough_resolved_in_dataflow_order(engine):
    log = []
    a, b = MockFmi("a", log), MockFmi("b", log)
    # a.z = a.x + a.u0 depends on its input directly; b consumes it (and a.y)
    prog = program([a, b], [("b.y", "a.u0"), ("a.z", "b.u0"), ("a.y", "b.u1")], mode="jacobi",
                   record=["a.z"])
    loop = fp.make_loop(prog, engine=engine)
    loop.refresh()
    loop.run(n_steps=3)
    # each point: step, read all outputs, then set a.u0 -> re-read a.z -> set b's inputs
    assert [e[:2] for e in log[-7:]] == [("a", "step"), ("b", "step"), ("a", "get"),
                                         ("b", "get"), ("a", "set"), ("a", "get"), ("b", "set")]
    assert log[-5][2] == (10, 12) and log[-2][2] == (12,)
    assert log[-1][2] == ((0, a.x + a.u[0]), (1, a.x))
    assert loop.value("a.z") == a.x + a.u[0]


@pytest.mark.parametrize("engine", ENGINES)
def test_a_read_nothing_uses_before_it_is_made_again_is_left_out(engine):
    log = []
    a, b = MockFmi("a", log), MockFmi("b", log)
    # only a.z is read, and it depends on a.u0: read after the step and again once a.u0 is set
    prog = program([a, b], [("b.y", "a.u0"), ("a.z", "b.u0")], mode="jacobi", record=["a.z"])
    loop = fp.make_loop(prog, engine=engine)
    loop.refresh()
    loop.run(n_steps=3)
    # the Python master reads a.z twice a point; the program only after a.u0 is set
    assert [e[:2] for e in log[-6:]] == [("a", "step"), ("b", "step"), ("b", "get"),
                                         ("a", "set"), ("a", "get"), ("b", "set")]
    assert log[-1][2] == ((0, a.x + a.u[0]),) and loop.value("a.z") == a.x + a.u[0]
    python_log = []
    c, d = MockFmi("a", python_log), MockFmi("b", python_log)
    system = System({"a": c, "b": d}, [("b.y", "a.u0"), ("a.z", "b.u0")])
    alg = master("jacobi")
    alg.setup(system, system.instantiate(0.0, None), start_ticks=0)
    try:
        alg.refresh(0)
        alg.advance(0, 3)
    finally:
        alg.close()
    assert [e[:2] for e in python_log[-7:]] == [("a", "step"), ("b", "step"), ("a", "get"),
                                                ("b", "get"), ("a", "set"), ("a", "get"),
                                                ("b", "set")]
    # the same values set and read
    assert [e for e in python_log if e[1] != "get"] == [e for e in log if e[1] != "get"]


def test_a_read_used_in_between_is_kept():
    g = fp.OpSpec(OP_GET, 0, n=1, vr=0, val=0)
    use = fp.OpSpec(OP_SET, 1, n=1, vr=1, val=0)       # reads pool 0, written by g
    other = fp.OpSpec(OP_SET, 1, n=1, vr=1, val=1)
    assert without_dead_reads([g, use, g]) == (g, use, g)
    dead = without_dead_reads([g, other, g])
    assert dead[0].kind == OP_COPY and dead[1:] == (other, g)
    slope = fp.OpSpec(OP_SET, 1, n=1, vr=1, val=1, pre=(fp.copy_plain(1, 0),))  # copies pool 0
    assert without_dead_reads([g, slope, g]) == (g, slope, g)


@pytest.mark.parametrize("engine", ENGINES)
def test_buffer_full_returns_and_resumes(engine):
    loop, a, b, log = two_slots(engine, "jacobi", buffer_rows=3, decimation=1)
    with pytest.raises(fp.FastPathError, match="call refresh\\(\\) before run"):
        loop.run(n_steps=10)
    loop.refresh()
    r = loop.run(n_steps=10)
    assert r.reason == "buffer-full" and r.steps == 3 and r.rows == 3
    r = loop.run(n_steps=7)                 # not flushed: returns at once
    assert r.reason == "buffer-full" and r.steps == 0
    k, v = loop.flush()
    assert list(k) == [1, 2, 3] and v.shape == (3, 2) and loop.rows == 0
    assert loop.run(n_steps=7).steps == 3


@pytest.mark.parametrize("engine", ENGINES)
def test_recorded_inputs_are_the_values_set(engine):
    log = []
    a, b = MockFmi("a", log), MockFmi("b", log)
    system = System({"a": a, "b": b}, [("a.y", "b.u0")])
    slaves = system.instantiate(0.0, None)
    slaves["b"].set_real([MockFmi.VR["u1"]], [0.75])      # an unconnected input, set once
    alg = master("jacobi")
    alg.setup(system, slaves)
    prog = fp.master_program(alg, record=["a.y", "b.u0", "b.u1"])
    rec = fp.collect(fp.make_loop(prog, engine=engine), n_steps=5)
    # a connected input is the value the master set (a.y of the same point), an
    # unconnected one is read from the FMU at each row
    assert np.array_equal(rec.column("b.u0"), rec.column("a.y"))
    assert rec.column("a.y")[-1] == a.x > 0.0
    assert np.all(rec.column("b.u1") == 0.75)
    assert ("b", "get", (1,)) in log


def test_errors_name_the_culprit():
    log = []
    a, b = MockFmi("a", log), MockFmi("b", log)
    # the system checks the connections and the port graph before anything runs
    with pytest.raises(ScenarioError, match=r"b.v: component b \(slave\) has no variable 'v'"):
        System({"a": a, "b": b}, [("a.y", "b.v")])
    with pytest.raises(ScenarioError, match="unknown component 'c' in 'c.y'"):
        System({"a": a, "b": b}, [("c.y", "b.u0")])
    with pytest.raises(ScenarioError, match="b.u0 is already driven by a.y"):
        System({"a": a, "b": b}, [("a.y", "b.u0"), ("a.t", "b.u0")])
    with pytest.raises(ScenarioError, match="step_ratios.b: expected an integer >= 1"):
        System({"a": a, "b": b}, step_ratios={"b": 0})
    with pytest.raises(AlgebraicLoopError, match="a.z -> b.u0 -> b.z -> a.u0 -> a.z"):
        System({"a": a, "b": b}, [("a.z", "b.u0"), ("b.z", "a.u0")])
    # the master checks its own options
    with pytest.raises(ValueError, match="whole number of nanoseconds"):
        Jacobi(step=1e-10 / 3)
    with pytest.raises(ScenarioError, match="order: expected each of"):
        program([a, b], mode="gauss-seidel", order=["a"])
    # the program checks the recorded variables
    with pytest.raises(fp.FastPathSpecError, match="'a.q': a has no variable 'q'"):
        program([a], mode="jacobi", record=["a.q"])
    with pytest.raises(fp.FastPathSpecError, match="no component 'c'"):
        program([a], mode="jacobi", record=["c.y"])
    with pytest.raises(fp.FastPathSpecError, match="not set up"):
        fp.master_program(Jacobi(step=1e-5))
    with pytest.raises(fp.FastPathSpecError, match="expected an fmpy FMU2Slave"):
        fp.fmi_handle(object())
    with pytest.raises(fp.FastPathSpecError, match="engine: expected"):
        fp.make_loop(program([a], mode="jacobi"), engine="fortran")


@pytest.mark.parametrize("engine", ENGINES)
def test_inputs_held_where_the_slave_cannot_interpolate(engine):
    log = []
    a, b = MockFmi("a", log), MockFmi("b", log, derivatives=False)
    system = System({"a": a, "b": b}, [("a.y", "b.u0")])
    alg = master("jacobi", extrapolation="linear")
    alg.setup(system, system.instantiate(0.0, None))
    assert alg.notes == ["component b does not declare canInterpolateInputs: its inputs are "
                         "held constant over each step (zero-order hold)"]
    loop = fp.make_loop(fp.master_program(alg), engine=engine)
    loop.refresh()
    loop.run(n_steps=4)
    assert [e for e in log if e[1] == "der"] == []
    sets = [e[2] for e in log if e[0] == "b" and e[1] == "set"]
    assert sets[-1] == ((0, a.x),)        # the value read, not extrapolated


def test_library_is_cached_by_content(fmu_cache):
    p1 = fp.library_path()
    assert p1.is_file() and p1.is_relative_to(fmu_cache / "fastloop")
    mtime = p1.stat().st_mtime_ns
    assert fp.library_path() == p1 and p1.stat().st_mtime_ns == mtime
    lib = fp.load_library()
    assert lib.rc_abi_version() == fp.ABI_VERSION
