"""Master algorithms against mock slaves: ordering, feedthrough, loops, ticks, rates, status."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi
from rotorcosim.cosim.master.events import Event
from rotorcosim.cosim.run import simulate
from rotorcosim.cosim.scenario import ScenarioError
from mock_slave import MockSlave
from rotorcosim.cosim.system import AlgebraicLoopError, System


def clock(name="clock", **kw):
    """Output y = the slave's own time after its last step."""
    return MockSlave(name, outputs=["y"], states={"y": 0.0},
                     step=lambda t, h, x, u, p: x.update(y=t + h), **kw)


def hold(name="hold", **kw):
    """Output y = the input it was given at its last step (sample and hold)."""
    def step(t, h, x, u, p):
        x["y"] = u["u"]
        x.setdefault("seen", []).append((t, h, u["u"]))
    return MockSlave(name, inputs=["u"], outputs=["y"], states={"y": 0.0}, step=step,
                     feedthrough={}, **kw)


def gain(name="gain", k=2.0, declare=True):
    """y = k u, direct feedthrough (declared in its description unless ``declare=False``)."""
    return MockSlave(name, inputs=["u"], outputs=["y"], parameters={"k": k},
                     output=lambda t, x, u, p: {"y": p["k"] * u["u"]},
                     feedthrough={"y": ["u"]} if declare else {})


def seen(slave):
    return slave._x.get("seen", [])


# -- Gauss-Seidel vs Jacobi ----------------------------------------------------

def test_jacobi_uses_outputs_of_the_previous_point_gauss_seidel_the_new_ones():
    h, n = 0.1, 5
    for alg, order, lag in ((Jacobi(step=h), None, 1), (GaussSeidel(step=h), None, 0),
                            (GaussSeidel(step=h, order=["hold", "clock"]), None, 1)):
        a, b = clock(), hold()
        res = simulate(System({"clock": a, "hold": b}, [("clock.y", "hold.u")]), alg,
                       stop_time=n * h)
        # hold's output after the step from t_k is clock's output at t_{k+1-lag}
        k = np.arange(n + 1)
        expected = np.where(k - lag >= 0, (k - lag) * h, 0.0)
        np.testing.assert_allclose(res["hold.y"], expected, atol=1e-12, err_msg=repr(alg))
        assert res["clock.y"] == pytest.approx(k * h)


def test_gauss_seidel_order_follows_the_connection_graph_not_the_declaration():
    a, b = clock(), hold()
    s = System({"hold": b, "clock": a}, [("clock.y", "hold.u")])
    assert s.gauss_seidel_order() == ["clock", "hold"]
    res = simulate(s, GaussSeidel(step=0.25), stop_time=1.0)
    assert res["hold.y"][1:] == pytest.approx(res["clock.y"][1:])


def test_gauss_seidel_keeps_declaration_order_inside_a_coupled_group():
    a = MockSlave("a", inputs=["u"], outputs=["y"], feedthrough={})
    b = MockSlave("b", inputs=["u"], outputs=["y"], feedthrough={})
    c = clock("c")
    s = System({"b": b, "a": a, "c": c}, [("a.y", "b.u"), ("b.y", "a.u")])
    assert s.gauss_seidel_order() == ["b", "a", "c"]


# -- direct feedthrough ------------------------------------------------------------

@pytest.mark.parametrize("algorithm", [Jacobi, GaussSeidel])
def test_feedthrough_outputs_are_read_after_their_inputs_are_set(algorithm):
    # declared "backwards" on purpose: hold <- gain <- clock
    a, g, b = clock(), gain(), hold()
    s = System({"hold": b, "gain": g, "clock": a},
               [("gain.y", "hold.u"), ("clock.y", "gain.u")])
    res = simulate(s, algorithm(step=0.5), stop_time=2.0, variables=["gain.y", "clock.y"])
    # gain.y is 2 * clock.y at every point: it was re-read after its input changed
    assert res["gain.y"] == pytest.approx(2 * res["clock.y"])
    # the hold saw gain.y = 2 * t at each step start (Jacobi) -- no extra step of lag
    if algorithm is Jacobi:
        assert [u for _, _, u in seen(b)] == pytest.approx([0.0, 1.0, 2.0, 3.0])


def test_undeclared_feedthrough_gives_a_stale_value():
    """The master trusts the modelDescription: without the dependency the value lags."""
    a, g, b = clock(), gain(declare=False), hold()
    s = System({"hold": b, "gain": g, "clock": a},
               [("gain.y", "hold.u"), ("clock.y", "gain.u")])
    simulate(s, Jacobi(step=0.5), stop_time=2.0)
    assert [u for _, _, u in seen(b)] == pytest.approx([0.0, 0.0, 1.0, 2.0])


def test_algebraic_loop_is_detected_and_named():
    with pytest.raises(AlgebraicLoopError) as ei:
        System({"a": gain("a"), "b": gain("b")}, [("a.y", "b.u"), ("b.y", "a.u")])
    msg = str(ei.value)
    assert "\n" not in msg
    assert "algebraic loop" in msg
    assert "a.y -> b.u -> b.y -> a.u -> a.y" in msg or "b.y -> a.u -> a.y -> b.u -> b.y" in msg


def test_self_loop_through_feedthrough_is_detected():
    with pytest.raises(AlgebraicLoopError, match="a.y -> a.u -> a.y"):
        System({"a": gain("a")}, [("a.y", "a.u")])


def test_coupling_through_a_state_output_is_not_a_loop():
    # hold's output depends on its state only: the cycle is broken there
    s = System({"g": gain("g"), "h": hold("h")}, [("g.y", "h.u"), ("h.y", "g.u")])
    assert s.algebraic_loop() is None


def test_component_cycle_without_a_port_loop_is_scheduled_per_port():
    """a.y1 depends on a.u1 only; b closes the component cycle through a.u2."""
    a = MockSlave("a", inputs=["u1", "u2"], outputs=["y1", "y2"],
                  output=lambda t, x, u, p: {"y1": 3.0 * u["u1"], "y2": u["u2"]},
                  feedthrough={"y1": ["u1"], "y2": ["u2"]})
    b = gain("b", k=2.0)
    c = clock("c")
    h = hold("h")
    s = System({"a": a, "b": b, "c": c, "h": h},
               [("c.y", "a.u1"), ("a.y1", "b.u"), ("b.y", "a.u2"), ("a.y2", "h.u")])
    assert s.algebraic_loop() is None
    res = simulate(s, Jacobi(step=0.5), stop_time=1.5, variables=["a.y2", "c.y"])
    # a.y2 = b.y = 2 * a.y1 = 6 * c.y, consistent at every point
    assert res["a.y2"] == pytest.approx(6 * res["c.y"])
    assert [u for _, _, u in seen(h)] == pytest.approx([0.0, 3.0, 6.0])


# -- events on exact ticks ---------------------------------------------------------

def test_event_lands_exactly_on_the_tick_it_names():
    h, t_event = 1e-5, 0.15
    log = []

    def step(t, hh, x, u, p):
        log.append((t, p["a"]))
    m = MockSlave("m", outputs=["y"], parameters={"a": 0.0}, tunable=["a"], step=step,
                  output=lambda t, x, u, p: {"y": p["a"]})
    res = simulate(System({"m": m}), GaussSeidel(step=h), stop_time=0.3, interval=1e-3,
                   events=[Event(t_event, {"m.a": 1.0})])
    first = next(i for i, (_, a) in enumerate(log) if a == 1.0)
    assert first == 15000
    assert log[first][0] == 0.15            # the float time handed to the FMU
    assert log[first - 1][1] == 0.0
    # accumulating the step in floats would have missed it
    acc = 0.0
    for _ in range(15000):
        acc += h
    assert acc != 0.15
    # the recorded output changes exactly at the event row
    row = int(round(0.15 / 1e-3))
    assert res["m.y"][row - 1] == 0.0 and res["m.y"][row] == 1.0


def test_event_updates_feedthrough_outputs_at_its_own_point():
    src = MockSlave("src", inputs=["u"], outputs=["y"], parameters={"k": 1.0}, tunable=["k"],
                    output=lambda t, x, u, p: {"y": p["k"]}, feedthrough={})
    b = hold()
    simulate(System({"src": src, "hold": b}, [("src.y", "hold.u")]), Jacobi(step=0.1),
             stop_time=0.5, events=[Event(0.2, {"src.k": 5.0})])
    assert [u for _, _, u in seen(b)] == pytest.approx([1.0, 1.0, 5.0, 5.0, 5.0])


def test_event_on_a_fixed_parameter_or_connected_input_is_rejected():
    m = MockSlave("m", inputs=["u"], outputs=["y"], parameters={"a": 0.0})
    s = System({"m": m, "c": clock("c")}, [("c.y", "m.u")])
    with pytest.raises(ScenarioError, match="variability 'fixed'"):
        simulate(s, Jacobi(step=0.1), stop_time=1.0, events=[Event(0.5, {"m.a": 1.0})])
    with pytest.raises(ScenarioError, match="driven by c.y"):
        simulate(s, Jacobi(step=0.1), stop_time=1.0, events=[Event(0.5, {"m.u": 1.0})])


# -- multi-rate ----------------------------------------------------------------------

@pytest.mark.parametrize("algorithm", [Jacobi, GaussSeidel])
def test_multirate_slow_slave_steps_every_n_and_its_outputs_appear_at_its_step_end(algorithm):
    h = 0.1
    fast, slow = clock("fast"), hold("slow")
    watcher = hold("watch")
    s = System({"fast": fast, "slow": slow, "watch": watcher},
               [("fast.y", "slow.u"), ("slow.y", "watch.u")], step_ratios={"slow": 3})
    res = simulate(s, algorithm(step=h), stop_time=1.2, variables=["slow.y"])
    steps = [(round(t, 12), round(hh, 12)) for t, hh in slow.step_times]
    assert steps == [(0.0, 0.3), (0.3, 0.3), (0.6, 0.3), (0.9, 0.3)]
    # the slow slave samples its input at its own points: fast.y at t = 0, 0.3, 0.6, 0.9
    # (Gauss-Seidel: fast already stepped, so it sees fast.y one step later)
    lag = 0.0 if algorithm is Jacobi else h
    assert [u for _, _, u in seen(slow)] == pytest.approx([lag, 0.3 + lag, 0.6 + lag,
                                                           0.9 + lag])
    # slow.y becomes visible when the master reaches the end of the slow step, held between
    watch_inputs = [u for _, _, u in seen(watcher)]
    expected = [0.0] * 3 + [lag] * 3 + [0.3 + lag] * 3 + [0.6 + lag] * 3
    assert watch_inputs == pytest.approx(expected)
    # the observer holds slow.y between its points
    assert res["slow.y"][:7] == pytest.approx([0, 0, 0, lag, lag, lag, 0.3 + lag])


def test_step_ratio_must_divide_the_run():
    s = System({"c": clock("c")}, step_ratios={"c": 3})
    with pytest.raises(ScenarioError, match="step_ratio"):
        simulate(s, Jacobi(step=0.1), stop_time=1.0)


# -- status handling ---------------------------------------------------------------

@pytest.mark.parametrize("status", ["error", "discard", "fatal"])
def test_failure_stops_cleanly_keeps_partial_results(status):
    calls = []
    bad = clock("tdb", fail_at=0.5, fail_status=status, fail_message="contact solver diverged",
                call_log=calls)
    ok = hold("rotor", call_log=calls)
    s = System({"rotor": ok, "tdb": bad}, [("tdb.y", "rotor.u")])
    res = simulate(s, GaussSeidel(step=0.1), stop_time=1.0)
    assert res.partial
    assert "component tdb" in res.error and "fmi2DoStep" in res.error
    assert "t = 0.5 s" in res.error and "contact solver diverged" in res.error
    assert f"fmi2{status.capitalize()}" in res.error
    # rows up to the failing point are kept, nothing after it
    assert res.time == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    assert res["tdb.y"] == pytest.approx(res.time)
    assert ("rotor", "terminate", 0.5) in calls  # the healthy slave was terminated
    # FMI: after fmi2Discard terminate is allowed; after fmi2Error/Fatal it is not
    assert any(c[:2] == ("tdb", "terminate") for c in calls) == (status == "discard")
    assert ok.state == "freed"
    # after fmi2Fatal no FMI function may be called at all, not even fmi2FreeInstance
    assert bad.state == ("stepping" if status == "fatal" else "freed")


def test_warning_is_logged_and_the_run_continues(caplog):
    noisy = clock("amb", fail_at=0.3, fail_status="warning", fail_message="current saturated")
    with caplog.at_level(logging.WARNING, logger="rotorcosim.cosim"):
        res = simulate(System({"amb": noisy}), Jacobi(step=0.1), stop_time=0.5)
    assert not res.partial and res.error is None
    assert res["amb.y"][-1] == pytest.approx(0.5)
    assert any("current saturated" in r.getMessage() for r in caplog.records)
    assert res.metadata["warnings"] and "fmi2Warning" in res.metadata["warnings"][0]


def test_exception_in_a_slave_is_reported_and_results_kept():
    def step(t, h, x, u, p):
        if t >= 0.2:
            raise RuntimeError("boom")
    m = MockSlave("m", outputs=["y"], step=step)
    res = simulate(System({"m": m}), Jacobi(step=0.1), stop_time=0.5)
    assert res.partial and "boom" in res.error
    assert res.time == pytest.approx([0.0, 0.1, 0.2])


# -- state and the adapter ---------------------------------------------------------------

def test_mock_get_set_state_round_trip():
    m = clock("c")
    m.instantiate(); m.setup_experiment(0.0, 1.0)
    m.enter_initialization_mode(); m.exit_initialization_mode()
    m.do_step(0.0, 0.1)
    st = m.get_state()
    m.do_step(0.1, 0.1)
    assert m.get_real([m.vr("y")]) == pytest.approx([0.2])
    m.set_state(st)
    assert m.get_real([m.vr("y")]) == pytest.approx([0.1])
    assert m.do_step(0.1, 0.1) == 0


def test_wrong_time_from_the_master_would_be_caught_by_the_mock():
    m = clock("c")
    m.instantiate(); m.setup_experiment(0.0, 1.0)
    m.enter_initialization_mode(); m.exit_initialization_mode()
    assert m.stepper()(0.05, 0.1, 1) == 3
    assert "slave is at 0.0" in m.last_message()
