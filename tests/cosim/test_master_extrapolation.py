"""Input extrapolation (fmi2SetRealInputDerivatives): exactness on ramps, and the order rise.

Mock slaves check the master's arithmetic exactly (a ramp is extrapolated and
interpolated without error, so an integrator of it is exact); real FMUs built
from models/ check the accuracy order against the monolithic model of the
same equations (rotorcosim.models.compose + rotorcosim.models.simulate):
Jacobi with zero-order hold is first order, with linear extrapolation second.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi, can_interpolate_inputs
from rotorcosim.cosim.run import simulate
from mock_slave import MockSlave
from rotorcosim.cosim.system import System


class RampIntegrator(MockSlave):
    """``z' = u`` integrated exactly for inputs ``u(t) = u_k + du (t - t_k)``.

    Accepts first-order input derivatives like our FMUs: ``fmi2SetReal`` on
    an input resets its derivative to zero, and the input advances by
    ``du h`` over a step.
    """

    def __init__(self, name="int", **kw):
        self.du = {"u": 0.0}

        def step(t, h, x, u, p):
            x["z"] += u["u"] * h + 0.5 * self.du["u"] * h * h
            u["u"] += self.du["u"] * h
        super().__init__(name, inputs=["u"], outputs=["z"], states={"z": 0.0}, step=step,
                         feedthrough={}, **kw)
        self.derivative_calls = []

    def real_setter(self, vrs, values):
        inner = super().real_setter(vrs, values)

        def setter():
            s = inner()
            for i in range(len(vrs)):
                self.du[self._by_vr[vrs[i]].name] = 0.0
            return s
        return setter

    def real_derivative_setter(self, vrs, values):
        def setter():
            for i in range(len(vrs)):
                self.du[self._by_vr[vrs[i]].name] = values[i]
            self.derivative_calls.append((self.time, values[0]))
            return 0
        return setter

    def get_state(self):
        return super().get_state() + (dict(self.du),)

    def set_state(self, state):
        super().set_state(state[:4])
        self.du = dict(state[4])


def clock(name="clock"):
    return MockSlave(name, outputs=["y"], states={"y": 0.0},
                     step=lambda t, h, x, u, p: x.update(y=t + h))


def run_ramp(alg, *, ratios=None, n=8, h=0.125):
    c, z = clock(), RampIntegrator()
    s = System({"clock": c, "int": z}, [("clock.y", "int.u")], step_ratios=ratios)
    res = simulate(s, alg(step=h), stop_time=n * h)
    assert not res.partial, res.error
    return res, z


def test_mock_with_derivative_setter_counts_as_interpolating():
    assert can_interpolate_inputs(RampIntegrator())
    assert not can_interpolate_inputs(clock())


def test_jacobi_extrapolates_a_ramp_exactly_after_the_first_step():
    h = 0.125
    res, z = run_ramp(lambda step: Jacobi(step=step, extrapolation="linear"))
    t = res.time
    # first step: no history, zero-order hold of u(0) = 0; exact slopes afterwards
    np.testing.assert_allclose(res["int.z"], np.where(t > 0, t ** 2 / 2 - h ** 2 / 2, 0.0),
                               rtol=0, atol=1e-15)
    # the slope passed at each of the 9 points is the backward difference of the clock:
    # none at t = 0, then 1
    assert [d for _, d in z.derivative_calls] == [0.0] + [1.0] * 8
    zoh, _ = run_ramp(lambda step: Jacobi(step=step))
    np.testing.assert_allclose(zoh["int.z"], t ** 2 / 2 - t * h / 2, rtol=0, atol=1e-15)


def test_gauss_seidel_interpolates_a_source_that_already_stepped():
    """clock steps first; the integrator's input over [t_k, t_k+1] is interpolated between
    clock(t_k) and clock(t_k+1): exact from the first step on."""
    res, _ = run_ramp(lambda step: GaussSeidel(step=step, extrapolation="linear"))
    np.testing.assert_allclose(res["int.z"], res.time ** 2 / 2, rtol=0, atol=1e-15)
    zoh, _ = run_ramp(lambda step: GaussSeidel(step=step))  # holds clock(t_k+1)
    np.testing.assert_allclose(zoh["int.z"], zoh.time ** 2 / 2 + zoh.time * 0.125 / 2,
                               rtol=0, atol=1e-15)


@pytest.mark.parametrize("ratios", [{"int": 2}, {"clock": 2}])
def test_multirate_extrapolation_is_exact_on_a_ramp(ratios):
    """A slow target samples the ramp at its own points; a fast target between the points
    of a slow source gets the ramp extrapolated over the source's hold time."""
    h = 0.125
    res, _ = run_ramp(lambda step: Jacobi(step=step, extrapolation="linear"), ratios=ratios,
                      n=8, h=h)
    t = res.time
    if "int" in ratios:
        # integrator steps over 2h; first step ZOH (u = 0): misses (2h)^2 / 2
        expected = np.where(t >= 2 * h, t ** 2 / 2 - (2 * h) ** 2 / 2, 0.0)
        observed = t % (2 * h) == 0  # values are held between its points
        np.testing.assert_allclose(res["int.z"][observed], expected[observed], atol=1e-15)
    else:
        # clock holds y(t_k) for two steps; the first two integrator steps see slope 0
        # (the clock has one point only), afterwards the ramp is exact
        dz = np.diff(res["int.z"])
        exact = np.diff(t ** 2 / 2)
        np.testing.assert_allclose(dz[2:], exact[2:], atol=1e-15)
        assert dz[0] == 0.0 and dz[1] == pytest.approx(0.0 * h)


def test_slaves_without_input_derivatives_keep_the_zero_order_hold_and_say_so():
    c = clock()
    held = MockSlave("held", inputs=["u"], outputs=["z"], states={"z": 0.0}, feedthrough={},
                     step=lambda t, h, x, u, p: x.update(z=x["z"] + u["u"] * h))
    s = System({"clock": c, "held": held}, [("clock.y", "held.u")])
    alg = Jacobi(step=0.125, extrapolation="linear")
    res = simulate(s, alg, stop_time=1.0)
    t = res.time
    np.testing.assert_allclose(res["held.z"], t ** 2 / 2 - t * 0.125 / 2, atol=1e-15)
    assert any("held does not declare canInterpolateInputs" in n for n in res.metadata["notes"])


# -- real FMUs: the accuracy order -------------------------------------------------------

fmus = pytest.importorskip("rotorcosim.fmus")

from rotorcosim.models.component import ComponentBuilder  # noqa: E402
from rotorcosim.models.compose import compose  # noqa: E402
from rotorcosim.models.jeffcott import jeffcott  # noqa: E402
from rotorcosim.models.simulate import simulate as simulate_model  # noqa: E402

T_END = 0.04
K_S = 1.5e5  # N/m
#: both rotors at 800 rad/s, b without unbalance, a stiffer coupling spring
PARAMS = {"a": {"e": 1.5e-4, "speed": 800.0}, "b": {"e": 0.0, "speed": 800.0},
          "s": {"k": K_S}}
#: one-way chain: rotor a drives rotor b through a grounded spring on a's displacement
CHAIN = [("a.x", "s.x"), ("s.f", "b.fx")]


def ground_spring():
    """``f = -k x``: the force of a spring to ground, as a stateless component."""
    b = ComponentBuilder("ground_spring", description="spring to ground")
    k = b.parameter("k_s", K_S, unit="N/m", bounds=(0, 1e12))
    x = b.input("x", unit="m")
    b.output("f", -k * x, unit="N")
    return b.build()


class Systems:
    """The two-rotor system (conftest.py) with ``PARAMS``, and the one-way chain."""

    def __init__(self, two_rotors):
        self.two_rotors = two_rotors
        self.rotor = two_rotors.fmus["jeffcott"]
        self.chain_spring = fmus.build_fmu(ground_spring())

    def system(self, key):
        if key == "spring":
            return self.two_rotors.system(parameters=PARAMS)
        params = {c: p for c, p in PARAMS.items() if c != "s"}
        return System({"a": self.rotor, "b": self.rotor, "s": self.chain_spring}, CHAIN,
                      parameters=params)

    def reference(self, key, t):
        """``(a.x, b.x)`` of the monolithic model: the same components composed, CVODES."""
        if key == "spring":
            return self.two_rotors.monolithic(t, parameters=PARAMS)
        mono = compose("two_rotors_chain", {"a": jeffcott(), "b": jeffcott(),
                                            "s": ground_spring()}, CHAIN)
        params = {f"{c}.{k}": v for c, ps in PARAMS.items() if c != "s" for k, v in ps.items()}
        res = simulate_model(mono, t, parameters=params, rtol=1e-12, atol=1e-16)
        return res.output("a.x"), res.output("b.x")


@pytest.fixture(scope="module")
def systems(two_rotors):
    return Systems(two_rotors)


@pytest.fixture(scope="module")
def reference(systems):
    """Monolithic solutions of both systems."""
    t = np.linspace(0.0, T_END, 401)
    return {key: (t, *systems.reference(key, t)) for key in ("spring", "chain")}


def deviation(systems, reference, alg, key="spring"):
    res = simulate(systems.system(key), alg, stop_time=T_END, variables=["a.x", "b.x"],
                   interval=1e-4)
    assert not res.partial, res.error
    t, xa, xb = reference[key]
    assert np.array_equal(res.time, t) or np.allclose(res.time, t, rtol=0, atol=1e-15)
    return float(np.max(np.abs(np.concatenate([res["a.x"] - xa, res["b.x"] - xb])))
                 / np.max(np.abs(xb)))


def slope(steps, errs):
    return float(np.polyfit(np.log(steps), np.log(errs), 1)[0])


def test_the_fmus_declare_can_interpolate_inputs(systems):
    from rotorcosim.cosim.slaves import FmuSlave

    assert can_interpolate_inputs(FmuSlave(systems.rotor, "a"))


@pytest.mark.parametrize("kind,key", [("jacobi", "spring"), ("gauss-seidel", "chain")])
def test_extrapolation_raises_the_accuracy_order_from_one_to_two(systems, reference, kind, key):
    """Two Jeffcott rotor FMUs coupled through a spring FMU (direct feedthrough), Jacobi;
    a one-way chain, Gauss-Seidel (b's input is interpolated between a's last outputs)."""
    steps = np.array([1e-4, 5e-5, 2.5e-5, 1.25e-5])
    cls = Jacobi if kind == "jacobi" else GaussSeidel
    zoh = np.array([deviation(systems, reference, cls(step=h), key) for h in steps])
    lin = np.array([deviation(systems, reference, cls(step=h, extrapolation="linear"), key)
                    for h in steps])
    s0, s1 = slope(steps, zoh), slope(steps, lin)
    print(f"{kind} ({key}): zero-order hold errors {zoh} (slope {s0:.3f}); linear "
          f"extrapolation {lin} (slope {s1:.3f})")
    assert 0.85 < s0 < 1.15
    assert 1.8 < s1 < 2.2
    assert lin[-1] < 0.05 * zoh[-1]
