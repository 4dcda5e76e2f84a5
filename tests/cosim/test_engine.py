"""``engine="compiled"`` against ``engine="python"`` on small FMU systems.

The compiled engine translates the master's own plan into a program for the
C loop; results, failures, events and observers must come out exactly as
with the Python loop: two Jeffcott rotors coupled through a massless spring
with direct feedthrough, multi-rate, with and without input extrapolation;
components whose output turns NaN or whose state blows up mid-run.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
from rotorcosim.cosim.master.events import Event
from rotorcosim.cosim.observers import Observer, TimeSeriesObserver
from rotorcosim.cosim.run import run_scenario, simulate, with_engine
from rotorcosim.cosim.scenario import ScenarioError, parse_scenario
from rotorcosim.cosim.loading import load_scenario
from mock_slave import MockSlave
from rotorcosim.cosim.slaves import SlaveError
from rotorcosim.cosim.system import System
from rotorcosim.fmus import build_fmu
from rotorcosim.models.examples import blowup, first_order_lag, nan_after
from rotorcosim.models.examples import rotor_spring as spring
from rotorcosim.models.jeffcott import jeffcott

CONNECTIONS = [("a.x", "s.x1"), ("a.y", "s.y1"), ("b.x", "s.x2"), ("b.y", "s.y2"),
               ("s.f1x", "a.fx"), ("s.f1y", "a.fy"), ("s.f2x", "b.fx"), ("s.f2y", "b.fy", 1.5)]
# connected outputs, a feedthrough output, inputs of interpolating FMUs (read from the
# FMU after its step), an unconnected output of a 2-step component and a parameter
# changed by an event
RECORDED = ["a.x", "b.y", "s.f1x", "s.f2y", "s.x1", "a.fx", "b.vx", "a.beta"]


@pytest.fixture(scope="module")
def paths():
    return {"jeffcott": build_fmu(jeffcott(), n_substeps=2), "spring": build_fmu(spring()),
            "root": build_fmu(nan_after(), n_substeps=1),
            "blowup": build_fmu(blowup(with_input=True), n_substeps=1),
            "lag": build_fmu(first_order_lag(), n_substeps=1)}


def rotors(paths, ratios):
    return System({"s": paths["spring"], "a": paths["jeffcott"], "b": paths["jeffcott"]},
                  CONNECTIONS, parameters={"b": {"e": 0.0}}, step_ratios=ratios)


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


def run_rotors(paths, kind, engine, extrapolation, ratios, *, stop=3e-3):
    sampler = Sampler()
    coarse = TimeSeriesObserver(["b.x", "s.f2x"], interval=4e-5)
    res = simulate(rotors(paths, ratios), master(kind, engine, extrapolation), stop_time=stop,
                   variables=RECORDED, interval=2e-5,
                   events=[Event(1.2e-3, {"a.beta": 1.0}), Event(2.0e-3, {"a.beta": -0.5})],
                   observers=[sampler, coarse])
    return res, sampler.seen, coarse.arrays()


@pytest.mark.slow
@pytest.mark.parametrize("extrapolation", ["none", "linear"])
@pytest.mark.parametrize("kind", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("ratios", [{}, {"b": 2, "s": 3}], ids=["single-rate", "multi-rate"])
def test_compiled_equals_python_to_the_bit(paths, kind, extrapolation, ratios):
    rc, seen_c, coarse_c = run_rotors(paths, kind, "compiled", extrapolation, ratios)
    rp, seen_p, coarse_p = run_rotors(paths, kind, "python", extrapolation, ratios)
    assert rc.metadata["engine"] == "compiled" and rp.metadata["engine"] == "python"
    assert not rc.partial and len(rc) == 151
    for j, name in enumerate(RECORDED):
        assert np.array_equal(rc.values[:, j], rp.values[:, j]), name
    assert seen_c == seen_p and len(seen_c) == 300 // 7 + 1
    assert np.array_equal(coarse_c[1], coarse_p[1]) and len(coarse_c[0]) == 76
    assert rc.metadata["statistics"] == rp.metadata["statistics"]
    # the spring force is not trivially zero and the events reached the parameter
    assert np.abs(rc["s.f1x"]).max() > 1e-3
    beta = rc["a.beta"]
    assert beta[rc.time < 1.2e-3].max() == 0.0 and beta[-1] == -0.5


def test_the_options_change_the_answer(paths):
    """Guard: the bit-identity test compares runs that really differ between options."""
    base = run_rotors(paths, "jacobi", "compiled", "linear", {})[0]
    for kind, ext, ratios in (("jacobi", "none", {}), ("gauss-seidel", "none", {}),
                              ("jacobi", "linear", {"b": 2})):
        other = run_rotors(paths, kind, "compiled", ext, ratios)[0]
        assert not np.array_equal(base["a.x"], other["a.x"])
    # Gauss-Seidel interpolates where Jacobi extrapolates: the inputs it leaves in the FMUs differ
    gs = run_rotors(paths, "gauss-seidel", "compiled", "linear", {})[0]
    assert not np.array_equal(base["a.fx"], gs["a.fx"])


def chain(paths, source):
    conns = [(f"{source}.y", "lag.u")] + ([("lag.z", "blowup.u")] if source == "blowup" else [])
    return System({source: paths[source], "lag": paths["lag"]}, conns)


@pytest.mark.parametrize("source, function", [("root", "fmi2SetReal"),
                                              ("blowup", "fmi2DoStep")])
@pytest.mark.parametrize("kind", ["gauss-seidel", "jacobi"])
def test_failure_mid_run_is_reported_alike_and_keeps_the_rows(paths, source, function, kind):
    out = {}
    for engine in ("compiled", "python"):
        alg = (GaussSeidel if kind == "gauss-seidel" else Jacobi)(
            step=1e-4, extrapolation="linear", engine=engine)
        out[engine] = simulate(chain(paths, source), alg, stop_time=0.02,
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


def test_fmu_slave_exposes_its_handles(paths):
    slaves = System({"a": paths["lag"]}).instantiate(0.0, None)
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
