"""The compiled loop reproduces the Python master algorithms to the bit.

The same checked :class:`~rotorcosim.cosim.system.System` (two Jeffcott
rotors, a direct-feedthrough spring, a scaled connection, multi-rate) is run
once by :class:`~rotorcosim.cosim.master.algorithms.GaussSeidel` /
:class:`~rotorcosim.cosim.master.algorithms.Jacobi` and once by the compiled loop on
fresh instances; every connected value is compared at every point.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.cosim.engine import fastpath as fp
from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
from rotorcosim.cosim.slaves import SlaveError
from rotorcosim.cosim.system import System
from rotorcosim.fmus import build_fmu
from rotorcosim.models.examples import first_order_lag, nan_after
from rotorcosim.models.examples import rotor_spring as spring
from rotorcosim.models.jeffcott import jeffcott

CONNECTIONS = [("a.x", "s.x1"), ("a.y", "s.y1"), ("b.x", "s.x2"), ("b.y", "s.y2"),
               ("s.f1x", "a.fx"), ("s.f1y", "a.fy"), ("s.f2x", "b.fx"), ("s.f2y", "b.fy", 1.5)]
OBSERVED = ["a.x", "a.y", "b.x", "b.y", "s.f1x", "s.f1y", "s.f2x", "s.f2y"]
N_STEPS = 300


def system_program(system, slaves, *, mode, step_ticks, order=None, observers=(),
                   extrapolation="none"):
    """The compiled program of the master algorithm ``mode`` set up on ``slaves``."""
    step = step_ticks / 1e9
    alg = (GaussSeidel(step=step, order=order, extrapolation=extrapolation, engine="python")
           if mode == "gauss-seidel" else
           Jacobi(step=step, extrapolation=extrapolation, engine="python"))
    assert alg.step_ticks == step_ticks
    alg.setup(system, slaves)
    try:
        return fp.master_program(alg, record=observers)
    finally:
        alg.close()


@pytest.fixture(scope="module")
def paths():
    return {"jeffcott": build_fmu(jeffcott(), n_substeps=2), "spring": build_fmu(spring())}


def make_system(paths, ratios, order):
    return System({"s": paths["spring"], "a": paths["jeffcott"], "b": paths["jeffcott"]},
                  CONNECTIONS, parameters={"b": {"e": 0.0}}, step_ratios=ratios, order=order)


def free(slaves):
    for s in slaves.values():
        s.free()


@pytest.mark.parametrize("mode, order", [("gauss-seidel", None), ("gauss-seidel", ["a", "b", "s"]),
                                         ("jacobi", None)])
@pytest.mark.parametrize("ratios", [{}, {"b": 2, "s": 3}])
def test_same_bits_as_master_algorithm(paths, mode, order, ratios):
    system = make_system(paths, ratios, order)
    slaves = system.instantiate(0.0, None)
    try:
        # the Python loop of the master is the reference the fast path must match
        alg = (GaussSeidel(step=1e-5, engine="python") if mode == "gauss-seidel"
               else Jacobi(step=1e-5, engine="python"))
        alg.setup(system, slaves)
        alg.initialize()
        w = alg.wiring
        where = []
        for name in OBSERVED:
            comp, var = name.split(".")
            i = w.index[comp]
            where.append((w.out_vals[i], w.out_pos[i][var]))
        ref = [[arr[j] for arr, j in where]]
        for k in range(N_STEPS):
            alg.advance(k, k + 1)
            ref.append([arr[j] for arr, j in where])
    finally:
        free(slaves)
    system2 = make_system(paths, ratios, order)
    slaves2 = system2.instantiate(0.0, None)
    try:
        prog = system_program(system2, slaves2, mode=mode, step_ticks=alg.step_ticks,
                                 observers=OBSERVED)
        rec = fp.collect(fp.make_loop(prog, engine="compiled", buffer_rows=64), n_steps=N_STEPS)
    finally:
        free(slaves2)
    ref = np.array(ref)
    assert rec.outcome.reason == "done" and rec.values.shape == ref.shape
    assert np.array_equal(rec.values, ref)
    assert np.abs(ref[:, 4]).max() > 1e-3       # the spring force is not trivially zero


@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
def test_failure_reported_like_master(mode):
    root, lag = (nan_after(), first_order_lag())
    comps = {"root": build_fmu(root, n_substeps=1), "lag": build_fmu(lag, n_substeps=1)}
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
