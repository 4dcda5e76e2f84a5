"""Iterative (strong) coupling with rollback: fixed point, Aitken, IQN-ILS.

The physical test case: two masses joined by a stiff spring (1e7 N/m), split
across two FMUs -- mass a carries the spring and outputs its force (direct
feedthrough of b's position and velocity), mass b outputs its motion. The
two-mass mode (4472 rad/s) makes explicit Jacobi unstable at any practical
step (the hold delay is negative damping ~ w^2 h / 4 against the physical
0.45 %); iterated to convergence, the coupling is implicit and stable. The
reference is the monolithic model of the same equations
(rotorcosim.models.compose + rotorcosim.models.simulate, CVODES).
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.cosim.master.algorithms import Jacobi
from rotorcosim.cosim.master.coupling import (IQNILS, Aitken, FixedPoint, InterfaceScale, Iterative,
                                       StateStore, coupling_method)
from rotorcosim.cosim.run import simulate
from rotorcosim.cosim.scenario import ScenarioError
from mock_slave import MockSlave
from rotorcosim.cosim.system import System

# -- coupling methods on algebraic fixed-point problems ---------------------------------


def iterate(method, G, x0, n_max=50, tol=1e-12):
    method.start(len(x0))
    method.new_step()
    x = np.array(x0, float)
    for it in range(1, n_max + 1):
        xt = G(x)
        r = xt - x
        if np.max(np.abs(r)) <= tol * max(1.0, np.max(np.abs(xt))):
            return xt, it
        x = method.next(x, xt, r)
    return xt, n_max


def test_iqn_ils_solves_a_divergent_linear_fixed_point_in_n_plus_two_evaluations():
    rng = np.random.default_rng(3)
    n = 5
    A = rng.normal(size=(n, n))
    A *= 3.0 / np.max(np.abs(np.linalg.eigvals(A)))  # spectral radius 3: x <- G(x) diverges
    b = rng.normal(size=n)
    x_star = np.linalg.solve(np.eye(n) - A, b)
    x, its = iterate(IQNILS(), lambda x: A @ x + b, np.zeros(n))
    print(f"IQN-ILS: {its} evaluations for n = {n}")
    assert its <= n + 2
    np.testing.assert_allclose(x, x_star, rtol=1e-9)
    _, its_fp = iterate(FixedPoint(1.0), lambda x: A @ x + b, np.zeros(n))
    assert its_fp == 50  # plain fixed point does not converge


def test_aitken_is_exact_for_a_scalar_linear_map_after_two_iterations():
    g = lambda x: -7.0 * x + 3.0  # noqa: E731  (fixed point 3/8, |g'| = 7)
    x, its = iterate(Aitken(0.5), g, np.array([0.0]))
    assert its == 3
    assert x[0] == pytest.approx(3.0 / 8.0, rel=1e-14)


def test_coupling_method_names():
    assert isinstance(coupling_method("iqn-ils", reuse=3), IQNILS)
    assert coupling_method("iqn-ils", reuse=3).reuse == 3
    assert coupling_method("fixed-point").relaxation == 1.0
    with pytest.raises(ValueError, match="coupling: expected one of"):
        coupling_method("newton")
    with pytest.raises(ValueError, match=r"relaxation: expected a number in \(0, 2\]"):
        FixedPoint(0.0)


def test_interface_scale_ratio_handles_zero_signals():
    sc = InterfaceScale(np.array([0.0, 0.0, 1.0]))
    assert sc.ratio(np.array([0.0, 0.0, 0.5]), np.zeros(3)) == 0.5
    assert sc.ratio(np.array([1e-30, 0.0, 0.0]), np.zeros(3)) == float("inf")
    assert sc.within(np.array([0.0, 0.0, 0.5e-6]), 1e-6, np.zeros(3))


def test_state_store_rolls_mock_slaves_back():
    m = MockSlave("m", states={"x": 1.0}, outputs=["y"],
                  step=lambda t, h, x, u, p: x.update(x=x["x"] * 2))
    m.instantiate(); m.setup_experiment(0.0, 1.0)
    m.enter_initialization_mode(); m.exit_initialization_mode()
    st = StateStore([m])
    st.save()
    m.do_step(0.0, 0.5)
    assert m._x["x"] == 2.0 and m.time == 0.5
    st.restore()
    assert m._x["x"] == 1.0 and m.time == 0.0


def test_iterative_needs_fmu_state_and_a_common_rate():
    a = MockSlave("a", outputs=["y"], can_get_and_set_state=False)
    b = MockSlave("b", inputs=["u"])
    with pytest.raises(ScenarioError, match="canGetAndSetFMUstate; a .* does not declare it"):
        simulate(System({"a": a, "b": b}, [("a.y", "b.u")]), Iterative(step=0.1),
                 stop_time=1.0).report  # noqa: B018
    a = MockSlave("a", outputs=["y"])
    b = MockSlave("b", inputs=["u"])
    with pytest.raises(ScenarioError, match="expected step_ratio 1, found 2"):
        simulate(System({"a": a, "b": b}, [("a.y", "b.u")], step_ratios={"b": 2}),
                 Iterative(step=0.1), stop_time=1.0)


def test_iterations_on_mocks_repeat_steps_from_the_saved_state():
    """y_b = u_b / 2, u_a = y_b, x_a' = -x_a + u_a: every iteration restarts from the saved
    state, so the doStep log of a shows each step start several times."""
    a = MockSlave("a", inputs=["u"], outputs=["x"], states={"x": 1.0},
                  step=lambda t, h, x, u, p: x.update(x=x["x"] + h * (-x["x"] + u["u"])),
                  feedthrough={})
    b = MockSlave("b", inputs=["u"], outputs=["y"], output=lambda t, x, u, p: {"y": 0.5 * u["u"]},
                  feedthrough={"y": ["u"]})
    s = System({"a": a, "b": b}, [("a.x", "b.u"), ("b.y", "a.u")])
    res = simulate(s, Iterative(step=0.1, coupling=FixedPoint(1.0), tolerance=1e-12),
                   stop_time=0.5)
    assert not res.partial, res.error
    st = res.metadata["statistics"]
    starts = [round(t, 12) for t, _ in a.step_times]
    # the rollback probe steps each component twice from t = 0 before the run
    assert starts[:2] == [0.0, 0.0]
    starts = starts[2:]
    assert len(starts) == st["fmu_steps"] // 2 > 5
    assert sorted(set(starts)) == [0.0, 0.1, 0.2, 0.3, 0.4]
    assert all(starts.count(t) >= 2 for t in set(starts))
    # converged coupling: a (no input derivatives) holds u = x_{k+1} / 2, the end value of
    # the step, in its Euler step x_{k+1} = x_k + h (-x_k + x_{k+1} / 2)
    x = res["a.x"]
    np.testing.assert_allclose(x[1:] / x[:-1], (1 - 0.1) / (1 - 0.05), rtol=1e-10)


# -- the stiff two-mass system of real FMUs --------------------------------------------

fmus = pytest.importorskip("rotorcosim.fmus")

from rotorcosim.models.component import ComponentBuilder  # noqa: E402
from rotorcosim.models.compose import compose  # noqa: E402
from rotorcosim.models.simulate import simulate as simulate_model  # noqa: E402

K = 1e7      # N/m, the stiff spring
C = 20.0     # N.s/m, its damper (0.45 % of critical for the two-mass mode)
X0 = 1e-3    # m, both masses start displaced together (the stiff mode is hardly excited)
T_END = 0.05
CONNECTIONS = [("a.f2", "b.f"), ("b.x2", "a.x2"), ("b.v2", "a.v2")]


def mass_a():
    b = ComponentBuilder("stiff_mass_a", description="mass on a ground spring carrying the "
                                                     "stiff spring to mass b")
    m = b.parameter("m", 1.0, unit="kg", bounds=(1e-9, 1e9))
    k0 = b.parameter("k0", 1e4, unit="N/m", description="ground spring")
    k = b.parameter("k", K, unit="N/m", description="stiff coupling spring")
    c = b.parameter("c", C, unit="N.s/m", description="coupling damper")
    x2 = b.input("x2", unit="m", description="position of mass b")
    v2 = b.input("v2", unit="m/s", description="velocity of mass b")
    x = b.state("x_pos", start=X0, unit="m")
    v = b.state("x_vel", unit="m/s")
    f = k * (x - x2) + c * (v - v2)
    b.der(x, v)
    b.der(v, (-k0 * x - f) / m)
    b.output("x1", x, unit="m", description="position of mass a")
    b.output("f2", f, unit="N", description="spring force on mass b")
    return b.build()


def mass_b():
    b = ComponentBuilder("stiff_mass_b", description="free mass pulled by the stiff spring")
    m = b.parameter("m", 1.0, unit="kg", bounds=(1e-9, 1e9))
    f = b.input("f", unit="N")
    x = b.state("x_pos", start=X0, unit="m")
    v = b.state("x_vel", unit="m/s")
    b.der(x, v)
    b.der(v, f / m)
    b.output("x2", x, unit="m")
    b.output("v2", v, unit="m/s")
    return b.build()


@pytest.fixture(scope="module")
def paths():
    return {"a": fmus.build_fmu(mass_a(), n_substeps=40), "b": fmus.build_fmu(mass_b(),
                                                                               n_substeps=40)}


@pytest.fixture(scope="module")
def reference():
    mono = compose("stiff_two_mass", {"a": mass_a(), "b": mass_b()}, CONNECTIONS)
    t = np.linspace(0.0, T_END, 51)
    return t, simulate_model(mono, t, rtol=1e-12, atol=1e-16).output("a.x1")


def run(paths, alg):
    s = System({"a": paths["a"], "b": paths["b"]}, CONNECTIONS)
    return simulate(s, alg, stop_time=T_END, variables=["a.x1"], interval=1e-3)


def error(res, reference):
    t, x = reference
    n = len(res.time)
    return float(np.max(np.abs(res["a.x1"] - x[:n])) / X0)


def test_explicit_jacobi_is_unstable_where_iqn_ils_converges(paths, reference):
    h = 1e-4  # w h = 0.45 for the two-mass mode
    explicit = run(paths, Jacobi(step=h))
    grow = np.max(np.abs(explicit["a.x1"])) / X0 if len(explicit) else np.inf
    iq = run(paths, Iterative(step=h, coupling=IQNILS(), tolerance=1e-8))
    st = iq.metadata["statistics"]
    err = error(iq, reference)
    print(f"h = {h}: explicit Jacobi max|x|/x0 = {grow:.3e} (partial={explicit.partial}); "
          f"IQN-ILS error {err:.3e}, iterations mean {st['mean_iterations']:.2f} max "
          f"{st['max_iterations']}, {st['fmu_steps']} FMU steps for "
          f"{st['communication_steps']} communication steps")
    assert explicit.partial or grow > 1e3
    assert not iq.partial, iq.error
    assert st["unconverged_steps"] == 0
    assert st["communication_steps"] == round(T_END / h)
    assert st["fmu_steps"] == 2 * st["iterations"]  # two FMUs, one doStep each per iteration
    assert st["mean_iterations"] <= 6.0
    assert err < 0.02


def test_converged_coupling_is_second_order_in_the_step(paths, reference):
    steps = np.array([1e-4, 5e-5, 2.5e-5])
    errs = np.array([error(run(paths, Iterative(step=h, tolerance=1e-10)), reference)
                     for h in steps])
    slope = float(np.polyfit(np.log(steps), np.log(errs), 1)[0])
    print(f"IQN-ILS converged coupling: errors {errs}, slope {slope:.3f}")
    assert 1.8 < slope < 2.2


@pytest.mark.parametrize("h", [5e-4, 1e-3])
def test_acceleration_is_needed_at_large_steps(paths, reference, h):
    """w h = 2.2 and 4.5 for the two-mass mode: the plain fixed point is slow (2.2) or
    diverges (4.5), Aitken and IQN-ILS converge; the solution stays bounded."""
    stats = {}
    for name, method in (("fixed-point 1.0", FixedPoint(1.0)), ("fixed-point 0.3", FixedPoint(0.3)),
                         ("aitken", Aitken(0.5)), ("iqn-ils", IQNILS()),
                         ("iqn-ils reuse 2", IQNILS(reuse=2))):
        res = run(paths, Iterative(step=h, coupling=method, tolerance=1e-8, max_iterations=100))
        st = res.metadata["statistics"]
        stats[name] = st
        amp = np.max(np.abs(res["a.x1"])) / X0 if len(res) else np.inf
        print(f"h = {h}, {name}: mean {st['mean_iterations']:.1f} max {st['max_iterations']} "
              f"iterations, unconverged {st['unconverged_steps']}/{st['communication_steps']}, "
              f"max|x|/x0 {amp:.3f}, error {error(res, reference):.3f}, partial {res.partial}")
        if name.startswith("iqn"):
            assert not res.partial and st["unconverged_steps"] == 0
            assert amp < 1.05
    print()
    assert stats["iqn-ils"]["mean_iterations"] <= 6.0
    assert stats["iqn-ils reuse 2"]["mean_iterations"] <= stats["iqn-ils"]["mean_iterations"]
    fp = stats["fixed-point 1.0"]
    if h == 5e-4:
        assert stats["iqn-ils"]["mean_iterations"] < 0.25 * fp["mean_iterations"]
        assert stats["aitken"]["mean_iterations"] < 0.5 * fp["mean_iterations"]
    else:  # the plain fixed point diverges in every step it takes
        assert fp["unconverged_steps"] == fp["communication_steps"] > 0
        assert stats["fixed-point 0.3"]["unconverged_steps"] > 0
