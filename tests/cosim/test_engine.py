"""``engine="compiled"`` against ``engine="python"`` on small FMU systems.

The compiled engine translates the master's own plan into a program for the
C loop; results, failures, events and observers must come out exactly as
with the Python loop of :class:`~rotorcosim.cosim.master.algorithms.Jacobi` /
:class:`~rotorcosim.cosim.master.algorithms.GaussSeidel`: the two-rotor system
(two Jeffcott rotors, a direct-feedthrough spring, a scaled and offset
connection; ``two_rotors`` in conftest.py), single- and multi-rate, with and
without input extrapolation, in the default and an explicit stepping order;
components whose output turns NaN or whose state blows up mid-run.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.cosim.engine import fastpath as fp
from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
from rotorcosim.cosim.master.events import Event
from rotorcosim.cosim.observers import Observer, TimeSeriesObserver
from rotorcosim.cosim.run import run_scenario, simulate, with_engine
from rotorcosim.cosim.scenario import ScenarioError, parse_scenario
from rotorcosim.cosim.loading import load_scenario
from mock_slave import MockSlave
from rotorcosim.cosim.slaves import SlaveError
from rotorcosim.cosim.system import System

# every connected output, inputs of interpolating FMUs (read from the FMU after its
# step), an unconnected output of a 2-step component and a parameter changed by an event
RECORDED = ["a.x", "a.y", "b.x", "b.y", "s.f1x", "s.f1y", "s.f2x", "s.f2y", "s.x1", "a.fx",
            "b.vx", "a.beta"]
MULTI_RATE = {"b": 2, "s": 3}
#: the union of the cases: every mode, extrapolation and rate; an explicit stepping
#: order with Gauss-Seidel (the default is s, a, b: the spring first; a, b, s is another
#: sequence of FMI calls with the same numbers, the spring being stateless)
CASES = [pytest.param(mode, None, ext, ratios, id=f"{mode}-{ext}-{rate}")
         for mode in ("gauss-seidel", "jacobi") for ext in ("none", "linear")
         for rate, ratios in (("single-rate", {}), ("multi-rate", MULTI_RATE))]
CASES += [pytest.param("gauss-seidel", ["a", "b", "s"], "none", ratios, id=f"order-abs-{rate}")
          for rate, ratios in (("single-rate", {}), ("multi-rate", MULTI_RATE))]


def master(kind, engine, extrapolation):
    if kind == "gauss-seidel":
        return GaussSeidel(step=1e-5, extrapolation=extrapolation, engine=engine)
    return Jacobi(step=1e-5, extrapolation=extrapolation, engine=engine)


class Sampler(Observer):
    """Reads a.x from the FMU itself every 7 steps (an observer that is not a time series)."""

    every = 7

    def start(self, context):
        super().start(context)
        self.slave = context.slaves["a"]
        self.seen = []

    def observe(self, k):
        self.seen.append((k, self.slave.get_real([self.slave.vr("x")])[0]))


def run_rotors(two_rotors, kind, engine, extrapolation, ratios, order=None, *, stop=3e-3):
    """Run the two rotors through :func:`simulate`: every point recorded, two events."""
    sampler = Sampler()
    coarse = TimeSeriesObserver(["b.x", "s.f2x"], interval=4e-5)
    system = two_rotors.system(two_rotors.scaled, step_ratios=ratios, order=order)
    res = simulate(system, master(kind, engine, extrapolation), stop_time=stop,
                   variables=RECORDED, interval=1e-5,
                   events=[Event(1.2e-3, {"a.beta": 1.0}), Event(2.0e-3, {"a.beta": -0.5})],
                   observers=[sampler, coarse])
    return res, sampler.seen, coarse.arrays()


@pytest.mark.parametrize("kind, order, extrapolation, ratios", CASES)
def test_compiled_engine_gives_the_same_bits(two_rotors, program_run, assert_same_bits,
                                             kind, order, extrapolation, ratios):
    """Run path: compiled engine against the master's Python loop, every value at every
    point, events and observers; program: the C loop against its Python twin through a
    7-row buffer with every third row recorded."""
    rc, seen_c, coarse_c = run_rotors(two_rotors, kind, "compiled", extrapolation, ratios, order)
    rp, seen_p, coarse_p = run_rotors(two_rotors, kind, "python", extrapolation, ratios, order)
    assert_same_bits(rc, rp)
    assert list(rc.names) == RECORDED and len(rc) == 301
    assert seen_c == seen_p and len(seen_c) == 300 // 7 + 1
    assert np.array_equal(coarse_c[1], coarse_p[1]) and len(coarse_c[0]) == 76
    # the spring force is not trivially zero and the events reached the parameter
    assert np.abs(rc["s.f1x"]).max() > 1e-3
    beta = rc["a.beta"]
    assert beta[rc.time < 1.2e-3].max() == 0.0 and beta[-1] == -0.5

    system = two_rotors.system(two_rotors.scaled, step_ratios=ratios, order=order)
    kw = dict(mode=kind, step=1e-5, n_steps=900, extrapolation=extrapolation, buffer_rows=7,
              decimation=3, record=("a.x", "a.y", "b.x", "s.f1x"))
    lc = program_run(system, engine="compiled", **kw)
    lp = program_run(system, engine="python", **kw)
    assert lc.outcome.reason == lp.outcome.reason == "done"
    assert lc.flushes == lp.flushes == 42          # 301 rows through a 7-row buffer
    assert np.array_equal(lc.k, lp.k) and list(lc.k) == list(range(0, 901, 3))
    assert np.array_equal(lc.values, lp.values)
    assert np.all(np.isfinite(lc.values)) and np.abs(lc.column("s.f1x")).max() > 1e-3


def test_the_options_change_the_answer(two_rotors, program_run):
    """Guard: the bit-identity test compares runs that really differ between its cases."""
    base = run_rotors(two_rotors, "jacobi", "compiled", "linear", {})[0]
    for kind, ext, ratios, order in (("jacobi", "none", {}, None),
                                     ("gauss-seidel", "none", {}, None),
                                     ("jacobi", "linear", {"b": 2}, None),
                                     ("gauss-seidel", "none", {"b": 2}, None)):
        other = run_rotors(two_rotors, kind, "compiled", ext, ratios, order)[0]
        assert not np.array_equal(base["a.x"], other["a.x"])
    # Gauss-Seidel interpolates where Jacobi extrapolates: the inputs it leaves in the FMUs differ
    gs = run_rotors(two_rotors, "gauss-seidel", "compiled", "linear", {})[0]
    assert not np.array_equal(base["a.fx"], gs["a.fx"])
    # the explicit stepping order is another plan of FMI calls
    plans = []
    for order in (None, ["a", "b", "s"]):
        system = two_rotors.system(two_rotors.scaled, order=order)
        slaves = system.instantiate(0.0, None)
        try:
            alg = GaussSeidel(step=1e-5, engine="python")
            alg.setup(system, slaves)
            plans.append([alg.phase_entries(0), alg.refresh_entries(0)])
        finally:
            free(slaves)
    assert plans[0] != plans[1]
    # the program runs differ between modes, rates and extrapolations too
    kw = dict(engine="compiled", step=1e-5, n_steps=300, record=("a.x", "a.y", "b.x", "s.f1x"))
    first = program_run(two_rotors.system(two_rotors.scaled), mode="gauss-seidel", **kw)
    for mode, ratios, extrapolation in (("jacobi", {"b": 2}, "none"),
                                        ("gauss-seidel", {"b": 2}, "none"),
                                        ("gauss-seidel", None, "linear")):
        other = program_run(two_rotors.system(two_rotors.scaled, step_ratios=ratios), mode=mode,
                            extrapolation=extrapolation, **kw)
        assert not np.array_equal(first.values, other.values)


def chain(chain_fmus, source):
    """``source -> lag``; the blow-up is driven back by the lag (a loop)."""
    fmu = chain_fmus["blowup_driven" if source == "blowup" else source]
    conns = [(f"{source}.y", "lag.u")] + ([("lag.z", "blowup.u")] if source == "blowup" else [])
    return System({source: fmu, "lag": chain_fmus["lag"]}, conns)


@pytest.mark.parametrize("source, function", [("root", "fmi2SetReal"),
                                              ("blowup", "fmi2DoStep")])
@pytest.mark.parametrize("kind", ["gauss-seidel", "jacobi"])
def test_failure_mid_run_is_reported_alike_and_keeps_the_rows(chain_fmus, source, function,
                                                              kind):
    out = {}
    for engine in ("compiled", "python"):
        alg = (GaussSeidel if kind == "gauss-seidel" else Jacobi)(
            step=1e-4, extrapolation="linear", engine=engine)
        out[engine] = simulate(chain(chain_fmus, source), alg, stop_time=0.02,
                               variables=[f"{source}.y", "lag.z"])
    rc, rp = out["compiled"], out["python"]
    assert rc.metadata["engine"] == "compiled"
    for r in (rc, rp):
        assert r.partial and f"fmi2Error" in r.error and function in r.error
    assert rc.error == rp.error and rc.report.error_time == rp.report.error_time
    assert rc.report.last_tick == rp.report.last_tick
    assert np.array_equal(rc.time, rp.time) and np.array_equal(rc.values, rp.values)
    assert np.all(np.isfinite(rc.values)) and len(rc) > 20
    if source == "root":   # sqrt(T - t) is NaN from 3.1e-3 s, read at the end of step 30
        assert "expected a finite value" in rc.error and 2.95e-3 < rc.report.error_time < 3.15e-3
    else:                         # analytic blow-up at 0.01 s
        assert abs(rc.report.error_time - 0.01) < 5e-4


def test_streamed_outputs_are_identical(tmp_path):
    text = load_scenario("jeffcott").text.replace("interval = 1e-4",
                                                  "interval = 3e-4\nstream = true\nchunk = 7")
    scn = parse_scenario(text, origin="jeffcott-stream.toml")
    runs = {e: run_scenario(scn, out_dir=tmp_path / e, quiet=True, plots=False, engine=e)
            for e in ("compiled", "python")}
    assert runs["compiled"].summary["engine"] == "compiled"
    assert runs["python"].summary["engine"] == "python"
    rc, rp = (runs[e].load() for e in ("compiled", "python"))
    assert len(rc) == 2000 // 3 + 1 and np.array_equal(rc.values, rp.values)
    assert runs["compiled"].summary["signals"] == runs["python"].summary["signals"]


def test_engine_option_errors_name_the_key():
    base = load_scenario("jeffcott").text
    with pytest.raises(ScenarioError, match="experiment.engine: expected one of"):
        parse_scenario(base.replace('algorithm = "gauss-seidel"',
                                    'algorithm = "gauss-seidel"\nengine = "turbo"'), origin="x")
    iqn = base.replace('algorithm = "gauss-seidel"', 'algorithm = "jacobi"\ncoupling = "iqn-ils"')
    with pytest.raises(ScenarioError, match="experiment.engine: .*iterative coupling needs "
                                            "'python'"):
        parse_scenario(iqn.replace('coupling', 'engine = "compiled"\ncoupling'), origin="x")
    assert parse_scenario(iqn.replace('coupling', 'engine = "python"\ncoupling'),
                          origin="x").experiment.engine == "python"
    with pytest.raises(ScenarioError, match="experiment.engine: .*needs 'python'"):
        with_engine(parse_scenario(iqn, origin="x"), "compiled")
    with pytest.raises(ValueError, match="parallel=True needs engine='python'"):
        Jacobi(step=1e-4, parallel=True, engine="compiled")
    with pytest.raises(ValueError, match="engine: expected one of"):
        GaussSeidel(step=1e-4, engine="fast")


def mock_system():
    clock = MockSlave("clock", outputs=["t"], states={"t": 0.0},
                      step=lambda t, h, x, u, p: x.update(t=t + h))
    return System({"clock": clock})


def test_default_engine_falls_back_to_python_with_a_note():
    res = simulate(mock_system(), Jacobi(step=0.25), stop_time=1.0)
    assert res.metadata["engine"] == "python" and res["clock.t"].tolist()[-1] == 1.0
    assert any("engine: python" in n and "MockSlave" in n for n in res.metadata["notes"])
    with pytest.raises(ScenarioError, match="engine: expected a system the compiled engine "
                                            "can run.*MockSlave"):
        simulate(mock_system(), Jacobi(step=0.25, engine="compiled"), stop_time=1.0)


def test_fmu_slave_exposes_its_handles(chain_fmus):
    slaves = System({"a": chain_fmus["lag"]}).instantiate(0.0, None)
    try:
        s = slaves["a"]
        assert s.fmu is not None and s.component
        step = s.function("fmi2DoStep")
        assert step(s.component, 0.0, 1e-4, 1) == 0
        with pytest.raises(SlaveError, match="has no fmi2NoSuchFunction"):
            s.function("fmi2NoSuchFunction")
    finally:
        slaves["a"].free()
    assert slaves["a"].fmu is None and slaves["a"].component is None


@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
def test_failure_reported_like_master(chain_fmus, mode):
    """The compiled loop's error report is the one the master's Python loop raises."""
    comps = {"root": chain_fmus["root"], "lag": chain_fmus["lag"]}
    conns = [("root.y", "lag.u")]
    system = System(comps, conns)
    slaves = system.instantiate(0.0, None)
    try:
        alg = (GaussSeidel(step=1e-4, engine="python") if mode == "gauss-seidel"
               else Jacobi(step=1e-4, engine="python"))
        alg.setup(system, slaves)
        alg.initialize()
        with pytest.raises(SlaveError) as info:
            alg.advance(0, 100)
        master = info.value
    finally:
        free(slaves)
    slaves = System(comps, conns).instantiate(0.0, None)
    try:
        prog = system_program(system, slaves, mode=mode, step_ticks=alg.step_ticks)
        loop = fp.make_loop(prog, engine="compiled")
        loop.refresh()
        res = loop.run(n_steps=100)
        message = slaves[res.error.slot].last_message()
    finally:
        free(slaves)
    err = res.error
    assert res.reason == "error"
    assert (err.slot, err.function, err.status, err.time, err.k) == \
        (master.component, master.function, master.status, master.time, master.tick)
    # the FMU's log message reached the slave through the logger callback from C
    assert "expected a finite value" in message and message in str(master)
    assert str(err.slave_error(message)) == str(master)


def system_program(system, slaves, *, mode, step_ticks):
    """The compiled program of the master algorithm ``mode`` set up on ``slaves``."""
    step = step_ticks / 1e9
    alg = (GaussSeidel(step=step, engine="python") if mode == "gauss-seidel" else
           Jacobi(step=step, engine="python"))
    assert alg.step_ticks == step_ticks
    alg.setup(system, slaves)
    try:
        return fp.master_program(alg, record=())
    finally:
        alg.close()


def free(slaves):
    for s in slaves.values():
        s.free()


class _Rows:
    """A stream writer that keeps what it is handed (to compare streamed rows)."""

    def open(self, names, units):
        self.time, self.values = [], []

    def append(self, time, values):
        self.time.append(np.array(time))
        self.values.append(np.array(values))

    def arrays(self):
        return np.concatenate(self.time), np.concatenate(self.values)


@pytest.mark.parametrize("ratios", [{}, MULTI_RATE], ids=["single-rate", "multi-rate"])
def test_streamed_rows_of_the_compiled_loop_are_those_of_the_python_loop(two_rotors, ratios):
    """StreamingObserver takes the compiled loop's rows in blocks (observe_rows): a 7-row
    chunk, every row and every third row, held values of the 2- and 3-step components."""
    from rotorcosim.cosim.observers import StreamingObserver

    rows = {}
    for engine in ("compiled", "python"):
        writers = [_Rows(), _Rows()]
        streams = [StreamingObserver(RECORDED, interval=1e-5, writers=[writers[0]], chunk=7),
                   StreamingObserver(RECORDED, interval=3e-5, writers=[writers[1]], chunk=7)]
        memory = TimeSeriesObserver(RECORDED, interval=1e-5)
        system = two_rotors.system(two_rotors.scaled, step_ratios=ratios)
        simulate(system, master("jacobi", engine, "linear"), stop_time=3e-3,
                 events=[Event(1.2e-3, {"a.beta": 1.0})], observers=[*streams, memory])
        rows[engine] = [w.arrays() for w in writers] + [memory.arrays()]
        assert streams[0].rows == 301 and streams[1].rows == 101
        assert streams[0].last_time == pytest.approx(3e-3, abs=1e-15)
    for (tc, vc), (tp, vp) in zip(rows["compiled"], rows["python"]):
        assert np.array_equal(tc, tp) and np.array_equal(vc, vp)
    (t_stream, v_stream), _, (t_mem, v_mem) = rows["compiled"]
    assert np.array_equal(t_stream, t_mem) and np.array_equal(v_stream, v_mem)
