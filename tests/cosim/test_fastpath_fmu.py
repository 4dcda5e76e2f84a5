"""Compiled programs on real FMUs: accuracy against the monolithic model, failures.

System: the two-rotor system of conftest.py (two Jeffcott rotors, one with
unbalance, coupled by a massless spring component whose forces depend
directly on its inputs). The programs are those the run path makes: a
:class:`~rotorcosim.cosim.system.System` of the FMUs,
:class:`~rotorcosim.cosim.master.algorithms.Jacobi` or
:class:`~rotorcosim.cosim.master.algorithms.GaussSeidel` set up on its slaves, and
:func:`~rotorcosim.cosim.engine.fastpath.master_program`. The co-simulation must
agree with the monolithic model (the same components composed and integrated
by CVODES) with first-order convergence in the communication step, and second
order with linear input extrapolation. That the C loop and its Python twin
give the same bits is tested in test_engine.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.cosim.system import System


@pytest.fixture(scope="module")
def monolithic_end(two_rotors):
    """``a.x`` and ``b.x`` of the monolithic model at 0.02 s."""
    xa, xb = two_rotors.monolithic([0.0, 0.02])
    return np.array([xa[-1], xb[-1]])


def _errors(two_rotors, program_run, ref, *, mode, extrapolation):
    steps = np.array([4e-5, 2e-5, 1e-5])
    errs = []
    for h in steps:
        rec = program_run(two_rotors.system(), engine="compiled", mode=mode, step=float(h),
                          n_steps=round(0.02 / h), extrapolation=extrapolation,
                          record=("a.x", "b.x"))
        errs.append(np.abs(rec.values[-1] - ref))
    return steps, np.array(errs)


@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
def test_converges_to_monolithic_first_order(two_rotors, program_run, monolithic_end, mode):
    steps, errs = _errors(two_rotors, program_run, monolithic_end, mode=mode,
                          extrapolation="none")
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert np.all(np.abs(slope - 1.0) < 0.1), slope
    assert np.all(errs[-1] < 2e-3 * np.abs(monolithic_end))


def test_input_derivatives_give_second_order(two_rotors, program_run, monolithic_end):
    steps, errs = _errors(two_rotors, program_run, monolithic_end, mode="jacobi",
                          extrapolation="linear")
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert np.all(np.abs(slope - 2.0) < 0.15), slope
    assert np.all(errs[-1] < 2e-5 * np.abs(monolithic_end))


def _chain(chain_fmus, program_run, engine, source, *, mode, step, n_steps):
    system = System({source: chain_fmus[source], "lag": chain_fmus["lag"]},
                    [(f"{source}.y", "lag.u")])
    return program_run(system, engine=engine, mode=mode, step=step, n_steps=n_steps,
                       record=[f"{source}.y", "lag.z"], buffer_rows=16)


@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
def test_state_blowup_stops_both_engines_alike(chain_fmus, program_run, mode):
    out = [_chain(chain_fmus, program_run, e, "blowup", mode=mode, step=1e-4, n_steps=400)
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
def test_nan_output_rejected_by_the_next_input(chain_fmus, program_run, mode, k_report):
    out = [_chain(chain_fmus, program_run, e, "root", mode=mode, step=1e-4, n_steps=100)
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
