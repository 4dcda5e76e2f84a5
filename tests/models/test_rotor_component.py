"""Rotor components: ports, parameters, equations, and agreement between the two rotors."""

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.models.params import apply_parameters
from rotorcosim.models.rotor.component import (SPEED_OUTPUT, rigid_rotor_component,
                                               rotor_fe_component)
from rotorcosim.models.rotor.reduction import modal_reduction
from rotorcosim.models.rotor.response import static_deflection
from rotorcosim.models.rotor.table1 import (TABLE1_PARAMETER_FILE, rotor, rotor_fe,
                                            table1_rotor)
from rotorcosim.models.table1 import table1_defaults


def test_builtin_rotor_ports_and_parameters():
    c = rotor()
    assert [s.name for s in c.states] == ["x", "y", "vx", "vy"]
    assert [p.name for p in c.parameters] == ["mass", "unbalance_eccentricity", "unbalance_phase",
                                              "speed", "gravity"]
    assert [i.name for i in c.inputs] == ["fx_amb", "fy_amb", "fx_tdb", "fy_tdb"]
    assert [o.name for o in c.outputs] == ["x_amb", "y_amb", "vx_amb", "vy_amb", "x_tdb", "y_tdb",
                                           "vx_tdb", "vy_tdb", "angle", SPEED_OUTPUT]
    assert not any(o.direct_feedthrough for o in c.outputs)
    assert c.parameter("mass").value == 3.25
    assert c.parameter("unbalance_eccentricity").value == 1.5e-4
    assert c.parameter("speed").tunable and c.parameter("unbalance_phase").tunable
    # the [rotor] table is exactly this component's parameters
    assert apply_parameters(c, TABLE1_PARAMETER_FILE, "rotor").parameter("gravity").value == 9.81
    assert table1_defaults(c, "rotor").parameter("speed").value == 1000.0


def test_builtin_rotor_equations():
    c = rotor()
    p = c.parameter_vector({"unbalance_phase": 0.3, "speed": 900.0})
    x = np.array([1e-4, -2e-4, 0.01, 0.02])
    u = np.array([10.0, -5.0, 3.0, 7.0])
    t = 0.0123
    d = c.derivatives(t, x, u=u, p=p)
    fu = 3.25 * 1.5e-4 * 900.0**2
    assert fu == pytest.approx(394.875)
    np.testing.assert_allclose(d, [0.01, 0.02,
                                   (13.0 + fu * np.cos(900 * t + 0.3)) / 3.25,
                                   (2.0 + fu * np.sin(900 * t + 0.3)) / 3.25 - 9.81], rtol=1e-13)
    y = c.outputs_dict(c.evaluate_outputs(t, x, u=u, p=p))
    assert y["x_tdb"] == y["x_amb"] == 1e-4 and y["vy_tdb"] == 0.02
    assert y["angle"] == pytest.approx(900 * t) and y[SPEED_OUTPUT] == 900.0


def test_rigid_rotor_equals_single_plane_fe_model():
    a = rigid_rotor_component()
    b = rotor_fe_component(table1_rotor(model="single_plane"), name="sp", stations=["amb", "tdb"])
    assert [i.name for i in a.inputs] == [i.name for i in b.inputs]
    assert [o.name for o in a.outputs] == [o.name for o in b.outputs]
    rng = np.random.default_rng(1)
    pa = a.parameter_vector({"unbalance_phase": 0.7, "speed": 650.0})
    pb = b.parameter_vector({"unbalance_phase": 0.7, "speed": 650.0})
    for t in (0.0, 0.0371):
        x, u = rng.normal(size=4) * 1e-4, rng.normal(size=4) * 50
        np.testing.assert_allclose(a.derivatives(t, x, u=u, p=pa), b.derivatives(t, x, u=u, p=pb),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(a.evaluate_outputs(t, x, u=u, p=pa),
                                   b.evaluate_outputs(t, x, u=u, p=pb), rtol=1e-14)


def test_builtin_rotor_fe_ports():
    c = rotor_fe()
    names = [i.name for i in c.inputs]
    assert names == ["fx_amb", "fy_amb", "fx_tdb", "fy_tdb", "fx_seal", "fy_seal", "psi_u", "psi_v"]
    outs = [o.name for o in c.outputs]
    for s in ("amb", "tdb", "seal"):
        assert {f"x_{s}", f"y_{s}", f"vx_{s}", f"vy_{s}"} <= set(outs)
    assert outs[-2:] == ["angle", SPEED_OUTPUT]
    assert [p.name for p in c.parameters] == ["unbalance_eccentricity", "unbalance_phase",
                                              "speed", "gravity"]
    assert c.sym == "MX"
    assert not any(o.direct_feedthrough for o in c.outputs)
    assert c.n_x <= 48


def test_fe_component_equilibrium_is_the_static_deflection():
    r = table1_rotor(amb="linear")
    red = modal_reduction(r, cutoff=2e4)
    c = rotor_fe_component(red, stations=["amb", "seal"])
    st = static_deflection(red, gravity=9.81)
    q = np.linalg.solve(red.T.T @ red.T, red.T.T @ st.r)
    x = np.r_[q, np.zeros_like(q)]
    p = c.parameter_vector({"unbalance_eccentricity": 0.0, "gravity": 9.81})
    d = c.derivatives(0.0, x, p=p)
    assert np.max(np.abs(d)) < 1e-9 * 9.81
    y = c.outputs_dict(c.evaluate_outputs(0.0, x, p=p))
    assert y["y_seal"] == pytest.approx(st.y("seal"), rel=1e-10)
    assert y["y_seal"] < 0


def test_point_unbalance_parameters():
    from rotorcosim.models.rotor.geometry import (RotorGeometry, ShaftSection, bearing_at,
                                                  unbalance_at)
    from rotorcosim.models.rotor.materials import STEEL
    geo = RotorGeometry([ShaftSection(0.4, 0.01)], material=STEEL,
                        stations={"a": 0.0, "m": 0.1, "b": 0.4},
                        attachments=[bearing_at("a", kxx=1e5, kyy=1e5),
                                     bearing_at("b", kxx=1e5, kyy=1e5),
                                     unbalance_at("m", mass_eccentricity=2e-5, phase=0.5)])
    r = geo.build(max_element_length=0.05)
    c = rotor_fe_component(r, stations=["m"])
    assert {"unbalance_me_0", "unbalance_phase_0"} <= {p.name for p in c.parameters}
    # the point unbalance force pattern reaches the accelerations through M^-1
    p0 = c.parameter_vector({"gravity": 0.0})
    p1 = c.parameter_vector({"gravity": 0.0, "unbalance_me_0": 0.0})
    x = np.zeros(c.n_x)
    da, db = c.derivatives(0.0, x, p=p0), c.derivatives(0.0, x, p=p1)
    n = r.system().n
    f = np.zeros(r.n_dof)
    f[r.dof("m", "x")] = 2e-5 * 1000.0**2 * np.cos(0.5)
    f[r.dof("m", "y")] = 2e-5 * 1000.0**2 * np.sin(0.5)
    sys_ = r.system()
    np.testing.assert_allclose((da - db)[n:], np.linalg.solve(sys_.M, sys_.T.T @ f), rtol=1e-9)


def test_component_errors():
    r = table1_rotor()
    with pytest.raises(ComponentError, match="no station 'bearing'"):
        rotor_fe_component(r, stations=["bearing"])
    with pytest.raises(ComponentError, match="distinct"):
        rotor_fe_component(r, stations=["amb", "amb"])
    with pytest.raises(ComponentError, match="at least one element after it"):
        from rotorcosim.models.rotor.bend import bend_distance_vector
        bend_distance_vector(r, r.n_nodes - 1)
    with pytest.raises(ComponentError, match="mass"):
        rigid_rotor_component(mass=-1.0)
