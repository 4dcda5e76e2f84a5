"""Component API: declarations, feedthrough, numeric evaluation, TOML, composition."""

import math

import casadi as ca
import numpy as np
import pytest

from rotorcosim.models.component import ComponentBuilder, ComponentError
from rotorcosim.models.compose import compose
from rotorcosim.models.jeffcott import jeffcott
from rotorcosim.models.params import apply_parameters, load_parameters, save_parameters
from rotorcosim.models.simulate import simulate


def spring(name="spring", k=1e5):
    b = ComponentBuilder(name)
    kk = b.parameter("k", k, unit="N/m", bounds=(0, 1e12))
    x = b.input("x", unit="m")
    b.output("f", -kk * x, unit="N")
    return b.build()


def test_declarations_and_feedthrough():
    c = spring()
    assert c.outputs[0].depends_on == (0,)
    j = jeffcott()
    assert all(not o.direct_feedthrough for o in j.outputs)
    assert j.n_x == 4 and j.n_u == 2 and j.parameter("k").unit == "N/m"


def test_bad_declarations_are_named():
    b = ComponentBuilder("bad")
    b.parameter("k", 1.0)
    with pytest.raises(ComponentError, match="'k': already declared"):
        b.input("k")
    with pytest.raises(ComponentError, match="expected an identifier"):
        b.state("x[1]_start")
    x = b.state("x")
    b.output("y", x)
    with pytest.raises(ComponentError, match=r"no der\(\) given for state\(s\) \['x'\]"):
        b.build()
    with pytest.raises(ComponentError, match=r"bad.m: expected a value in \[0.1, 10.0\]"):
        ComponentBuilder("bad").parameter("m", 100.0, bounds=(0.1, 10.0))


def test_undeclared_symbol_is_an_error():
    b = ComponentBuilder("leak")
    x = b.state("x")
    b.der(x, ca.SX.sym("z") * x)
    b.output("y", x)
    with pytest.raises(ComponentError, match="not declared"):
        b.build()


def test_parameter_vector_checks_bounds_and_names():
    j = jeffcott()
    assert j.parameter_vector({"k": 2.0})[j.index("parameters", "k")] == 2.0
    with pytest.raises(ComponentError, match="no parameter named 'kk'"):
        j.parameter_vector({"kk": 1.0})
    with pytest.raises(ComponentError, match="jeffcott.m: expected a value in"):
        j.parameter_vector({"m": -1.0})
    with pytest.raises(ComponentError, match="expected a finite value"):
        j.parameter_vector({"c": math.nan})


def test_numeric_evaluation_matches_equations():
    j = jeffcott()
    p = j.parameter_vector()
    m, k, c, e, beta, W = p
    x = np.array([1e-4, -2e-4, 0.01, 0.02])
    xdot = j.derivatives(0.0, x, u=[5.0, -3.0])
    assert xdot[0] == 0.01 and xdot[1] == 0.02
    assert xdot[2] == pytest.approx((m * e * W**2 + 5.0 - c * 0.01 - k * 1e-4) / m, rel=1e-14)
    assert xdot[3] == pytest.approx((-3.0 - c * 0.02 + k * 2e-4) / m, rel=1e-14)


def test_toml_round_trip(tmp_path):
    j = jeffcott()
    path = tmp_path / "jeffcott.toml"
    save_parameters(path, j, with_units=True)
    assert load_parameters(path) == {q.name: q.value for q in j.parameters}
    save_parameters(path, {"k": 1.5e5, "c": 10.0})
    j2 = apply_parameters(j, path)
    assert j2.parameter("k").value == 1.5e5 and j2.parameter("m").value == 3.25
    (tmp_path / "bad.toml").write_text("kk = 1.0\n")
    with pytest.raises(ComponentError, match="bad.toml: .*unknown parameter"):
        apply_parameters(j, tmp_path / "bad.toml")
    (tmp_path / "broken.toml").write_text("k = \n")
    with pytest.raises(ComponentError, match="broken.toml: not valid TOML"):
        load_parameters(tmp_path / "broken.toml")
    with pytest.raises(ComponentError, match="missing.toml: parameter file not found"):
        load_parameters(tmp_path / "missing.toml")


def test_steady_unbalance_response_matches_closed_form():
    j = jeffcott()
    m, k, c, e, beta, W = j.parameter_vector()
    wn = math.sqrt(k / m)
    r, zeta = W / wn, c / (2 * math.sqrt(k * m))
    amp = e * r**2 / math.hypot(1 - r**2, 2 * zeta * r)
    t = np.linspace(0.0, 0.2, 2001)
    res = simulate(j, t)
    late = res.output("x")[t > 0.15]  # transients decay with zeta*wn ~ 60 1/s
    assert np.max(np.abs(late)) == pytest.approx(amp, rel=1e-3)


def test_compose_matches_hand_written_model():
    """Jeffcott + external spring composed == Jeffcott with the stiffness added."""
    j = jeffcott()
    sys = compose("sys", {"rotor": j, "spring": spring(k=1e5)},
                  [("rotor.x", "spring.x"), ("spring.f", "rotor.fx")])
    assert [i.name for i in sys.inputs] == ["rotor.fy"]
    assert "spring.k" in [q.name for q in sys.parameters]
    t = np.linspace(0.0, 0.05, 51)
    a = simulate(sys, t)
    ref = simulate(j.with_defaults({"k": j.parameter("k").value + 1e5}), t)
    assert np.max(np.abs(a.output("rotor.x") - ref.output("x"))) < 1e-12


def test_compose_errors():
    j = jeffcott()
    with pytest.raises(ComponentError, match="unit 'm' does not match 'N'"):
        compose("s", {"a": j, "b": jeffcott()}, [("a.x", "b.fx")])
    with pytest.raises(ComponentError, match="no instance 'c'"):
        compose("s", {"a": j}, [("c.x", "a.fx")])
    with pytest.raises(ComponentError, match="driven twice"):
        compose("s", {"a": j, "s": spring()}, [("a.x", "s.x"), ("a.y", "s.x")])
    # a direct-feedthrough loop: two gains feeding each other
    b = ComponentBuilder("gain")
    u = b.input("u", unit="m")
    b.output("y", 2 * u, unit="m")
    g = b.build()
    with pytest.raises(ComponentError, match="algebraic loop"):
        compose("s", {"g1": g, "g2": g}, [("g1.y", "g2.u"), ("g2.y", "g1.u")])


def discrete_counter():
    """x' = 0; xd counts ticks; output = xd. Sample period 1 ms."""
    b = ComponentBuilder("counter")
    b.parameter("Ts", 1e-3, unit="s", bounds=(1e-9, 1.0))
    n = b.discrete_state("n")
    b.update(n, n + 1)
    b.clock("Ts")
    b.output("count", n)
    return b.build()


def test_discrete_ticks_in_reference_simulation():
    c = discrete_counter()
    res = simulate(c, np.linspace(0.0, 0.01, 11))
    # ticks at 0, 1 ms, ... are applied at the start of each interval: after
    # [0, t_k] there have been k ticks (0, 1, ..., k-1)
    assert list(res.output("count")) == list(range(11))
