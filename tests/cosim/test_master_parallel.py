"""Parallel Jacobi: doStep calls on worker threads give bit-identical results.

The timing figures (serial vs threads, light and heavy FMUs) are printed; the
measured benefit on this machine is in ``benchmarks/bench_master_accuracy.py
--parallel``. No speed is asserted here: the machine is shared.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from rotorcosim.cosim.master.algorithms import Jacobi, StepPool
from rotorcosim.cosim.master.coupling import Iterative
from rotorcosim.cosim.run import simulate
from mock_slave import MockSlave
from rotorcosim.cosim.system import System


def test_step_pool_runs_every_step_once_and_reports_statuses_by_component():
    seen = []

    def step(i, status):
        def f(t, h, n):
            seen.append((i, t, h))
            return status
        return f

    pool = StepPool([[(step(0, 0), 0, 1), (step(1, 1), 1, 1), (step(2, 3), 2, 2)]], threads=2)
    try:
        bad = pool.run(0, 0.5, 1000)
        assert bad == [(1, 1), (3, 2)]
        assert sorted(seen) == [(0, 0.5, 1e-6), (1, 0.5, 1e-6), (2, 0.5, 2e-6)]
    finally:
        pool.close()


def test_an_exception_in_a_worker_reaches_the_caller():
    def boom(t, h, n):
        raise RuntimeError("worker failed")

    pool = StepPool([[(lambda t, h, n: 0, 0, 1), (boom, 1, 1)]], threads=2)
    try:
        with pytest.raises(RuntimeError, match="worker failed"):
            pool.run(0, 0.0, 1)
    finally:
        pool.close()


def test_a_failing_slave_on_a_worker_stops_the_run_with_its_name():
    a = MockSlave("a", outputs=["y"], states={"y": 0.0},
                  step=lambda t, h, x, u, p: x.update(y=t + h))
    b = MockSlave("b", inputs=["u"], outputs=["z"], states={"z": 0.0}, fail_at=0.45,
                  fail_message="b broke", step=lambda t, h, x, u, p: x.update(z=u["u"]),
                  feedthrough={})
    res = simulate(System({"a": a, "b": b}, [("a.y", "b.u")]),
                   Jacobi(step=0.1, parallel=True, threads=2), stop_time=1.0)
    assert res.partial
    assert res.error.startswith("component b: fmi2DoStep at t = 0.4 s returned fmi2Error")
    assert "b broke" in res.error


fmus = pytest.importorskip("rotorcosim.fmus")

from rotorcosim.models.component import ComponentBuilder  # noqa: E402
from rotorcosim.models.jeffcott import jeffcott  # noqa: E402

PARAMS = {"a": {"e": 1.5e-4, "speed": 800.0}, "b": {"e": 0.0, "speed": 800.0}}
CONNECTIONS = [("a.x", "s.xa"), ("a.y", "s.ya"), ("b.x", "s.xb"), ("b.y", "s.yb"),
               ("s.fxa", "a.fx"), ("s.fya", "a.fy"), ("s.fxb", "b.fx"), ("s.fyb", "b.fy")]


def spring():
    b = ComponentBuilder("spring_par", description="linear coupling spring")
    k = b.parameter("k_s", 1.5e5, unit="N/m", bounds=(0, 1e12))
    xa, ya = b.input("xa", unit="m"), b.input("ya", unit="m")
    xb, yb = b.input("xb", unit="m"), b.input("yb", unit="m")
    b.output("fxa", -k * (xa - xb), unit="N")
    b.output("fya", -k * (ya - yb), unit="N")
    b.output("fxb", k * (xa - xb), unit="N")
    b.output("fyb", k * (ya - yb), unit="N")
    return b.build()


@pytest.fixture(scope="module")
def paths():
    return {"light": fmus.build_fmu(jeffcott(), n_substeps=8),
            "heavy": fmus.build_fmu(jeffcott(), n_substeps=4000),
            "spring": fmus.build_fmu(spring())}


def system(paths, rotor="light", ratios=None):
    return System({"a": paths[rotor], "b": paths[rotor], "s": paths["spring"]}, CONNECTIONS,
                  parameters=PARAMS, step_ratios=ratios)


@pytest.mark.parametrize("make", [
    lambda par: Jacobi(step=2e-5, parallel=par),
    lambda par: Jacobi(step=2e-5, extrapolation="linear", parallel=par, threads=3),
    lambda par: Iterative(step=2e-5, parallel=par, tolerance=1e-10),
])
def test_parallel_results_are_bit_identical(paths, make):
    serial = simulate(system(paths), make(False), stop_time=0.01, variables=["a.x", "b.x"])
    threaded = simulate(system(paths), make(True), stop_time=0.01, variables=["a.x", "b.x"])
    assert not threaded.partial, threaded.error
    np.testing.assert_array_equal(serial.values, threaded.values)
    assert serial.metadata["statistics"] == threaded.metadata["statistics"]


def test_parallel_multirate_is_bit_identical(paths):
    kw = dict(stop_time=0.01, variables=["a.x", "b.x"])
    serial = simulate(system(paths, ratios={"b": 2}), Jacobi(step=2e-5), **kw)
    threaded = simulate(system(paths, ratios={"b": 2}), Jacobi(step=2e-5, parallel=True), **kw)
    np.testing.assert_array_equal(serial.values, threaded.values)


def test_parallel_timing_is_reported(paths):
    """Wall time of the same run, serial and on 2 threads, for cheap and costly doSteps."""
    for rotor, n in (("light", 4000), ("heavy", 200)):
        walls = {}
        for par in (False, True):
            t0 = time.perf_counter()
            res = simulate(system(paths, rotor), Jacobi(step=2e-5, parallel=par, threads=2),
                           stop_time=n * 2e-5, variables=["a.x"], interval=n * 2e-5)
            walls[par] = time.perf_counter() - t0
            assert not res.partial
        print(f"{rotor} rotors ({n} steps): serial {1e6 * walls[False] / n:.1f} us/step, "
              f"2 threads {1e6 * walls[True] / n:.1f} us/step "
              f"(speed-up {walls[False] / walls[True]:.2f})")
