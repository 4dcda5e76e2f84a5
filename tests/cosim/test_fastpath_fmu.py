"""Compiled fast path vs its Python twin on real FMUs: bit-identity, accuracy, failures.

System: two Jeffcott rotors (one with unbalance) coupled by a massless spring
component whose forces depend directly on its inputs (direct feedthrough).
The programs are those the run path makes: a :class:`~rotorcosim.cosim.system.System`
of the FMUs, :class:`~rotorcosim.cosim.master.algorithms.Jacobi` or
:class:`~rotorcosim.cosim.master.algorithms.GaussSeidel` set up on its slaves, and
:func:`~rotorcosim.cosim.engine.fastpath.master_program`. The co-simulation must
agree with the monolithic model (the same components composed and integrated
by CVODES) with first-order convergence in the communication step, and second
order with linear input extrapolation.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.cosim.engine import fastpath as fp
from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
from rotorcosim.cosim.system import Connection, System
from rotorcosim.fmus import build_fmu
from rotorcosim.models.compose import compose
from rotorcosim.models.examples import blowup, first_order_lag, nan_after
from rotorcosim.models.examples import rotor_spring as spring
from rotorcosim.models.jeffcott import jeffcott
from rotorcosim.models.simulate import simulate

COUPLING = [("a.x", "s.x1"), ("a.y", "s.y1"), ("b.x", "s.x2"), ("b.y", "s.y2"),
            ("s.f1x", "a.fx"), ("s.f1y", "a.fy"), ("s.f2x", "b.fx"), ("s.f2y", "b.fy")]
#: the coupling with one connection scaled and offset
SCALED = COUPLING[:7] + [Connection("s.f2y", "b.fy", 1.5, 0.25, declared_factor=True)]


@pytest.fixture(scope="session")
def fmus():
    return {"a": build_fmu(jeffcott("a"), n_substeps=4),
            "b": build_fmu(jeffcott("b").with_defaults({"e": 0.0}), n_substeps=4),
            "s": build_fmu(spring()), "blowup": build_fmu(blowup(), n_substeps=1),
            "root": build_fmu(nan_after(), n_substeps=1),
            "lag": build_fmu(first_order_lag(), n_substeps=1)}


@pytest.fixture(scope="session")
def monolithic_end():
    comps = {"a": jeffcott("a"), "b": jeffcott("b").with_defaults({"e": 0.0}), "s": spring()}
    mono = compose("pair", comps, COUPLING)
    ref = simulate(mono, np.array([0.0, 0.02]), rtol=1e-12, atol=1e-16)
    names = [o.name for o in mono.outputs]
    return ref.y[-1, [names.index("a.x"), names.index("b.x")]]


def recording(fmus, components, connections, *, engine, mode, step, n_steps, record,
              ratios=None, extrapolation="none", buffer_rows=4096, decimation=1):
    """Run the compiled program of master ``mode`` on fresh instances with loop ``engine``."""
    system = System({n: fmus[n] for n in components}, connections, step_ratios=ratios)
    slaves = system.instantiate(0.0, None)
    try:
        cls = GaussSeidel if mode == "gauss-seidel" else Jacobi
        alg = cls(step=step, extrapolation=extrapolation, engine="python")
        alg.setup(system, slaves)
        prog = fp.master_program(alg, record=list(record))
        alg.close()
        loop = fp.make_loop(prog, engine=engine, buffer_rows=buffer_rows, decimation=decimation)
        return fp.collect(loop, n_steps=n_steps)
    finally:
        for s in slaves.values():
            s.free()


def pair_recording(fmus, engine, mode, *, step=1e-5, n_steps, ratios=None, connections=COUPLING,
                   extrapolation="none", buffer_rows=4096, decimation=1,
                   observers=("a.x", "a.y", "b.x", "s.f1x")):
    return recording(fmus, ("a", "b", "s"), connections, engine=engine, mode=mode, step=step,
                     n_steps=n_steps, record=observers, ratios=ratios,
                     extrapolation=extrapolation, buffer_rows=buffer_rows,
                     decimation=decimation)


@pytest.mark.parametrize("extrapolation", ["none", "linear"])
@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("ratios", [{}, {"b": 2, "s": 3}])
def test_compiled_and_python_bit_identical(fmus, mode, ratios, extrapolation):
    kw = dict(n_steps=900, ratios=ratios, connections=SCALED, extrapolation=extrapolation,
              buffer_rows=7, decimation=3)
    rc = pair_recording(fmus, "compiled", mode, **kw)
    rp = pair_recording(fmus, "python", mode, **kw)
    assert rc.outcome.reason == rp.outcome.reason == "done"
    assert rc.flushes == rp.flushes == 42          # 301 rows through a 7-row buffer
    assert np.array_equal(rc.k, rp.k) and list(rc.k) == list(range(0, 901, 3))
    assert np.array_equal(rc.values, rp.values)
    assert np.all(np.isfinite(rc.values)) and np.abs(rc.column("s.f1x")).max() > 1e-3


def test_modes_rates_and_extrapolation_change_the_answer(fmus):
    """Guard against a bit-identity test that compares a constant with itself."""
    base = pair_recording(fmus, "compiled", "gauss-seidel", n_steps=300, connections=SCALED)
    for mode, ratios, extrapolation in (("jacobi", {"b": 2}, "none"),
                                        ("gauss-seidel", {"b": 2}, "none"),
                                        ("gauss-seidel", None, "linear")):
        other = pair_recording(fmus, "compiled", mode, n_steps=300, ratios=ratios,
                               connections=SCALED, extrapolation=extrapolation)
        assert not np.array_equal(base.values, other.values)


def _errors(fmus, ref, *, mode, extrapolation):
    steps = np.array([4e-5, 2e-5, 1e-5])
    errs = []
    for h in steps:
        rec = pair_recording(fmus, "compiled", mode, step=float(h), n_steps=round(0.02 / h),
                             extrapolation=extrapolation, observers=("a.x", "b.x"))
        errs.append(np.abs(rec.values[-1] - ref))
    return steps, np.array(errs)


@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
def test_converges_to_monolithic_first_order(fmus, monolithic_end, mode):
    steps, errs = _errors(fmus, monolithic_end, mode=mode, extrapolation="none")
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert np.all(np.abs(slope - 1.0) < 0.1), slope
    assert np.all(errs[-1] < 2e-3 * np.abs(monolithic_end))


def test_input_derivatives_give_second_order(fmus, monolithic_end):
    steps, errs = _errors(fmus, monolithic_end, mode="jacobi", extrapolation="linear")
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert np.all(np.abs(slope - 2.0) < 0.15), slope
    assert np.all(errs[-1] < 2e-5 * np.abs(monolithic_end))


def _chain(fmus, engine, source, *, mode, step, n_steps):
    return recording(fmus, (source, "lag"), [(f"{source}.y", "lag.u")], engine=engine,
                     mode=mode, step=step, n_steps=n_steps, record=[f"{source}.y", "lag.z"],
                     buffer_rows=16)


@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
def test_state_blowup_stops_both_engines_alike(fmus, mode):
    out = [_chain(fmus, e, "blowup", mode=mode, step=1e-4, n_steps=400)
           for e in ("compiled", "python")]
    rc, rp = out
    for r in out:
        assert r.outcome.reason == "error"
        err = r.outcome.error
        assert (err.slot, err.function, err.status_name) == ("blowup", "fmi2DoStep", "fmi2Error")
    assert rc.outcome.error == rp.outcome.error and rc.outcome.k == rp.outcome.k
    assert np.array_equal(rc.values, rp.values) and np.array_equal(rc.k, rp.k)
    # analytic blow-up at t* = 1 / (a x0) = 0.01 s; RK4 overflows within a few steps of it
    assert abs(rc.outcome.error.time - 0.01) < 5e-4
    # rows up to the failed step are kept: last row is the point the failed step started from
    assert rc.k[-1] == rc.outcome.k and rc.ticks[-1] == rc.outcome.tick
    y = rc.column("blowup.y")
    t = rc.time
    ok = t < 0.008
    assert np.allclose(y[ok], 2.0 / (1.0 - 100.0 * t[ok]), rtol=1e-3)


@pytest.mark.parametrize("mode, k_report", [("gauss-seidel", 30), ("jacobi", 31)])
def test_nan_output_rejected_by_the_next_input(fmus, mode, k_report):
    out = [_chain(fmus, e, "root", mode=mode, step=1e-4, n_steps=100)
           for e in ("compiled", "python")]
    for r in out:
        err = r.outcome.error
        # y(t) = sqrt(T - t) is NaN from t = 3.1e-3 s, read at the end of step k = 30;
        # lag's fmi2SetReal refuses it (in its step 30, or at point 31 for Jacobi)
        assert (err.slot, err.function, err.status_name) == ("lag", "fmi2SetReal", "fmi2Error")
        assert err.k == k_report and err.tick == k_report * 100_000 and err.time == k_report / 1e4
        assert r.outcome.k == 30 and list(r.k) == list(range(31))
        assert np.all(np.isfinite(r.values))
    assert out[0].outcome.error == out[1].outcome.error
    assert np.array_equal(out[0].values, out[1].values)
