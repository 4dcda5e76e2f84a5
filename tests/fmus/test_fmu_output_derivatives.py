"""fmi2GetRealOutputDerivatives of the builtin FMUs: exact time derivatives of the outputs.

Three checks:

- at random states, inputs and input slopes, every builtin FMU's output derivatives
  equal central finite differences of the component's own outputs ``g`` along the
  direction ``(dt, dx, du) = (1, f, du)``, to 1e-5 of the sum of the terms' sizes (a
  missing or wrong term is of the order of that sum; the differences themselves lose
  digits to cancellation inside g, e.g. the stiff TDB actuator forces);
- stepping the FMU itself: a one-sided second-order difference of the outputs over
  two tiny communication steps equals the derivative reported before them;
- the rotor's position outputs have the velocity outputs as derivatives.
"""

import shutil

import casadi as ca
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       free)

from rotorcosim.fmus import build_fmu
from rotorcosim.models.registry import builtin_component, builtin_names

#: typical magnitude of a variable per unit, to draw random operating points;
#: metres are drawn across the TDB clearances so that contact and free flight both occur
SCALE = {"m": 4e-4, "m/s": 2e-2, "rad": 1.0, "rad/s": 300.0, "N": 50.0, "A": 0.5, "K": 5.0,
         "W": 20.0}


def _draw(rng, decl):
    return np.array([getattr(v, "start", 0.0) + SCALE.get(v.unit, 1e-2) * rng.uniform(-1, 1)
                     for v in decl])


class Instance:
    """An initialized FMI 2.0 instance of a builtin component with states set."""

    def __init__(self, component, x, xd, u, du, logger=None):
        self.path = str(build_fmu(component))
        self.md = read_model_description(self.path)
        self.dir = extract(self.path)
        cs = self.md.coSimulation
        assert cs.maxOutputDerivativeOrder >= 1
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=cs.modelIdentifier, instanceName="dydt")
        vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.out = [vr[o.name] for o in component.outputs]
        f = self.fmu
        if logger is None:
            f.instantiate()
        else:
            self.callbacks = fmi2CallbackFunctions()
            self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
            self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            f.instantiate(callbacks=self.callbacks, loggingOn=True)
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.setReal([vr[s.name] for s in component.states], list(x))
        f.setReal([vr[s.name] for s in component.discrete_states], list(xd))
        f.setReal([vr[i.name] for i in component.inputs], list(u))
        f.exitInitializationMode()
        ins = [vr[i.name] for i in component.inputs]
        f.setRealInputDerivatives(ins, [1] * len(ins), list(du))

    def dydt(self):
        return np.array(self.fmu.getRealOutputDerivatives(self.out, [1] * len(self.out)))

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def _jacobians(c, x, xd, u, p):
    """Numeric dg/dt, dg/dx, dg/du at one point (dense, one row per output)."""
    t, X, XD, U, P = c.symbols()
    y = c.g(t, X, XD, U, P)
    jac = ca.Function("j", [t, X, XD, U, P], [ca.jacobian(y, t), ca.jacobian(y, X),
                                               ca.jacobian(y, U)])
    return [np.asarray(m, float).reshape(c.n_y, -1) for m in jac(0.0, x, xd, u, p)]


def _finite_differences(c, x, xd, u, du, p):
    """Per output: central differences of g along (1, f, du), and the cancellation scale.

    Each output gets its own time scale T: the variables it depends on move by at
    most their scale over T. Differences are taken with h = T * 10**-k, k = 2..9
    (truncation error falls and rounding error grows with k; the best h depends on
    the output's curvature). The scale is the sum of |terms| of
    dg/dt + dg/dx f + dg/du du.
    """
    jt, jx, ju = _jacobians(c, x, xd, u, p)
    f = c.derivatives(0.0, x, xd, u, p)
    x_rate = np.abs(f) / np.array([SCALE.get(s.unit, 1e-2) for s in c.states])
    u_rate = np.abs(du) / np.array([SCALE.get(i.unit, 1e-2) for i in c.inputs])
    fd = np.empty((10, c.n_y))
    for k in range(c.n_y):
        T = 1.0 / np.concatenate([x_rate[jx[k] != 0], u_rate[ju[k] != 0], [1.0]]).max()
        for i, h in enumerate(T * 10.0 ** -np.arange(0, 10)):
            yp = c.evaluate_outputs(h, x + h * f, xd, u + h * du, p)[k]
            ym = c.evaluate_outputs(-h, x - h * f, xd, u - h * du, p)[k]
            fd[i, k] = (yp - ym) / (2 * h)
    return fd, np.abs(jt[:, 0]) + np.abs(jx) @ np.abs(f) + np.abs(ju) @ np.abs(du)


@pytest.mark.slow
@pytest.mark.parametrize("name", builtin_names())
def test_output_derivatives_equal_finite_differences_of_g(name):
    c = builtin_component(name)
    rng = np.random.default_rng(15)
    p = c.parameter_vector()
    u_scale = np.array([SCALE.get(i.unit, 1e-2) for i in c.inputs])
    for trial in range(3):
        x, xd, u = _draw(rng, c.states), _draw(rng, c.discrete_states), _draw(rng, c.inputs)
        du = 100.0 * u_scale * rng.uniform(-1, 1, c.n_u)
        inst = Instance(c, x, xd, u, du)
        try:
            dy = inst.dydt()
        finally:
            inst.close()
        fd, scale = _finite_differences(c, x, xd, u, du, p)
        assert np.all(np.isfinite(dy)), (name, trial)
        err = np.min(np.abs(dy - fd), axis=0)  # at each output's best h
        bad = err > 1e-5 * scale
        assert not bad.any(), (name, trial, [o.name for o, b in zip(c.outputs, bad) if b],
                               dy[bad], err[bad], scale[bad])


@pytest.mark.parametrize("name", ["rotor", "jeffcott", "amb_actuator"])
def test_output_derivatives_equal_differences_of_fmu_steps(name):
    """The derivative at the communication point, with the input slopes then set.

    (Components without a clock: a tick inside the two steps would make the outputs jump.)
    """
    c = builtin_component(name)
    rng = np.random.default_rng(7)
    x, xd, u = _draw(rng, c.states), _draw(rng, c.discrete_states), _draw(rng, c.inputs)
    du = np.array([SCALE.get(i.unit, 1e-2) * 10.0 * rng.uniform(-1, 1) for i in c.inputs])
    inst = Instance(c, x, xd, u, du)
    try:
        f = inst.fmu
        dy = inst.dydt()
        h = 1e-7
        y0 = np.array(f.getReal(inst.out))
        f.doStep(0.0, h)
        y1 = np.array(f.getReal(inst.out))
        f.doStep(h, h)
        y2 = np.array(f.getReal(inst.out))
    finally:
        inst.close()
    fd = (-3 * y0 + 4 * y1 - y2) / (2 * h)
    scale = np.max(np.abs(dy))
    np.testing.assert_allclose(dy, fd, rtol=1e-5, atol=1e-7 * scale)


def test_rotor_position_derivative_is_the_velocity_output():
    c = builtin_component("rotor")
    rng = np.random.default_rng(3)
    x, u = _draw(rng, c.states), _draw(rng, c.inputs)
    inst = Instance(c, x, [], u, np.zeros(c.n_u))
    try:
        dy = dict(zip((o.name for o in c.outputs), inst.dydt()))
        y = dict(zip((o.name for o in c.outputs), inst.fmu.getReal(inst.out)))
    finally:
        inst.close()
    pairs = [(p, "v" + p) for p in ("x_amb", "y_amb", "x_tdb", "y_tdb")]
    for pos, vel in pairs:
        assert y[vel] != 0.0
        assert dy[pos] == pytest.approx(y[vel], rel=1e-12, abs=0.0), pos


def test_nonsmooth_point_gives_a_warning_and_zero_not_nan():
    """rub_mean at zero orbit: d|r|/dt does not exist; no NaN reaches the master."""
    c = builtin_component("rub_mean")
    messages = []

    def logger(env, name, status, category, message):
        messages.append((status, message.decode()))

    inst = Instance(c, [], [], np.zeros(c.n_u), np.ones(c.n_u) * 1e-3, logger=logger)
    try:
        dy = inst.dydt()
    finally:
        inst.close()
    assert np.all(np.isfinite(dy))
    assert any("is not defined at t=0" in m for _, m in messages), messages
