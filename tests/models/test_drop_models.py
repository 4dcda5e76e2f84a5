"""Drop-machine components: free rotor spin, TDB torques and energy, AMB power loss, two planes.

Analytic checks at the component level: spin-down under a known torque, energy of
a free rotor conserved, friction torque ``mu N R``, free decay of unpowered coils,
and the energy balance of a rotor dropped onto a TDB (monolithic, CVODES).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorcosim.models.bearings.amb import amb
from rotorcosim.models.bearings.amb_actuator import amb_actuator
from rotorcosim.models.bearings.tdb import tdb
from rotorcosim.models.component import ComponentError
from rotorcosim.models.compose import compose
from rotorcosim.models.rotor.component import rigid_rotor_component
from rotorcosim.models.rotor.table1 import (TWO_PLANE_STATIONS, rotor, rotor_fe,
                                            rotor_two_plane, table1_rotor)
from rotorcosim.models.simulate import simulate
from rotorcosim.models.table1 import table1_parameters


@pytest.fixture(scope="module")
def two_plane():
    return rotor_two_plane()


def test_constant_speed_stays_the_default():
    c = rotor()
    assert [s.name for s in c.states] == ["x", "y", "vx", "vy"]
    assert "speed" in [p.name for p in c.parameters]
    assert "spin_speed" not in [s.name for s in rotor_fe().states]
    with pytest.raises(ComponentError, match="spin: expected one of"):
        rigid_rotor_component(spin="variable")


def test_rigid_spin_down_under_constant_torque():
    c = rotor(spin="free")
    J = c.parameter("polar_inertia").value
    assert J == pytest.approx(3.25 * 0.015**2 / 2, rel=1e-12)
    t = np.linspace(0.0, 0.1, 11)
    r = simulate(c, t, parameters={"unbalance_eccentricity": 0.0, "gravity": 0.0},
                 inputs={"drive_torque": -0.05, "torque_tdb": -0.02})
    alpha = -0.07 / J
    np.testing.assert_allclose(r.output("speed_out"), 1000.0 + alpha * t, rtol=1e-9)
    np.testing.assert_allclose(r.output("angle"), 1000.0 * t + 0.5 * alpha * t**2, rtol=1e-8,
                               atol=1e-9)
    # work of the torques = change of spin energy
    dE = 0.5 * J * (r.output("speed_out")[-1] ** 2 - 1000.0**2)
    W = r.output("work_drive")[-1] + r.output("work_contact_torque")[-1]
    assert W == pytest.approx(dE, rel=1e-8)
    assert r.output("work_drive")[-1] / W == pytest.approx(0.05 / 0.07, rel=1e-8)


def test_free_rigid_rotor_conserves_energy_with_unbalance_and_gravity():
    c = rotor(spin="free")
    r = simulate(c, np.linspace(0.0, 0.05, 51), x0={"vx": 0.3, "vy": -0.1})
    E = r.output("kinetic_energy") + r.output("potential_energy")
    assert np.ptp(E) < 1e-9 * E[0]
    # free body: gravity acts at the mass centre, no torque about it, constant spin
    assert np.ptp(r.output("speed_out")) < 1e-9
    # a force at the journal has a moment about the mass centre: the unbalance then
    # exchanges energy between spin and translation, and the force's work closes the balance
    r = simulate(c, np.linspace(0.0, 0.05, 51), x0={"vx": 0.3}, inputs={"fx_amb": 200.0})
    E = r.output("kinetic_energy") + r.output("potential_energy")
    W = r.output("work_amb")
    assert np.ptp(r.output("speed_out")) > 1e-3
    np.testing.assert_allclose(E - E[0], W, atol=1e-9 * E[0])
    np.testing.assert_allclose(W, 200.0 * (r.output("x_amb") - r.output("x_amb")[0]), rtol=1e-7)


def test_free_lateral_equation_equals_constant_speed_model_without_unbalance():
    const = rotor()
    free = rotor(spin="free")
    t = np.linspace(0.0, 0.02, 21)
    u = {"fx_amb": 3.0, "fy_tdb": -2.0}
    a = simulate(const, t, parameters={"unbalance_eccentricity": 0.0}, inputs=u)
    b = simulate(free, t, parameters={"unbalance_eccentricity": 0.0}, inputs=u)
    np.testing.assert_allclose(b.output("x_tdb"), a.output("x_tdb"), rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(b.output("y_tdb"), a.output("y_tdb"), rtol=1e-9, atol=1e-15)


def test_two_plane_rotor_layout_and_spin(two_plane):
    c = two_plane
    for s in TWO_PLANE_STATIONS:
        assert f"fx_{s}" in [i.name for i in c.inputs] and f"torque_{s}" in [i.name for i in c.inputs]
    assert c.parameter("polar_inertia").value == pytest.approx(
        table1_parameters("rotor.spin")["polar_inertia"], rel=1e-12)
    assert table1_rotor(drive_end="amb2").total_mass == pytest.approx(3.25, rel=1e-12)
    assert c.start_vector()[c.index("states", "spin_speed")] == table1_parameters("two_plane")["speed"]
    # spin-down by the two TDB torques, no unbalance, no gravity
    J = c.parameter("polar_inertia").value
    t = np.linspace(0.0, 0.05, 6)
    r = simulate(c, t, parameters={"unbalance_eccentricity": 0.0, "gravity": 0.0},
                 inputs={"torque_tdb": -0.02, "torque_tdb2": -0.03})
    np.testing.assert_allclose(r.output("speed_out"), 1000.0 - 0.05 / J * t, rtol=1e-9)


def test_two_plane_free_rotor_conserves_energy(two_plane):
    c = two_plane
    x0 = {"dq0": 0.1, "dq1": -0.05, "dq2": 0.02, "dq12": 0.03}
    r = simulate(c, np.linspace(0.0, 0.01, 11), x0=x0)
    E = r.output("kinetic_energy") + r.output("potential_energy") + r.output("energy_damping")
    assert np.ptp(E) < 1e-9 * E[0]
    # released at rest, the free rotor falls as a rigid body: 0.5 g t^2 at both planes
    r = simulate(c, np.linspace(0.0, 0.01, 3), parameters={"unbalance_eccentricity": 0.0})
    for s in TWO_PLANE_STATIONS:
        assert r.output(f"y_{s}")[-1] == pytest.approx(-0.5 * 9.81 * 0.01**2, rel=1e-6)


def _slipping_contact(race):
    c = tdb(race=race)
    x = c.start_vector()
    u = c.input_vector({"x_r": 5.2e-4, "speed": 1000.0})
    y = c.outputs_dict(c.evaluate_outputs(0.0, x, u=u))
    return c, y


@pytest.mark.parametrize("race", ["fixed", "rotating"])
def test_tdb_friction_torque_is_mu_n_r(race):
    c, y = _slipping_contact(race)
    p = {q.name: q.value for q in c.parameters}
    mu, r_b = p["friction_coefficient"], p["bore_radius"]
    r_r = r_b - p["clearance"]
    slip = math.tanh(1000.0 * r_r / p["friction_velocity_scale"])
    assert y["f_normal"] > 100.0
    assert y["torque_rotor"] == pytest.approx(-mu * y["f_normal"] * r_r * slip, rel=1e-12)
    assert y["torque_race"] == pytest.approx(mu * y["f_normal"] * r_b * slip, rel=1e-12)


def _drop_system(race, energy=True):
    return compose("drop1", {"rotor": rotor(spin="free"), "tdb": tdb(race=race, energy=energy)},
                   [("rotor.x_tdb", "tdb.x_r"), ("rotor.y_tdb", "tdb.y_r"),
                    ("rotor.vx_tdb", "tdb.vx_r"), ("rotor.vy_tdb", "tdb.vy_r"),
                    ("rotor.speed_out", "tdb.speed"), ("rotor.angle", "tdb.angle"),
                    ("tdb.fx", "rotor.fx_tdb"), ("tdb.fy", "rotor.fy_tdb"),
                    ("tdb.torque_rotor", "rotor.torque_tdb")])


@pytest.mark.parametrize("race", ["fixed", "rotating"])
def test_rotor_dropped_on_tdb_energy_balance(race):
    sys = _drop_system(race)
    t = np.linspace(0.0, 0.03, 301)
    r = simulate(sys, t, x0={"rotor.vx": 0.05, "rotor.vy": -0.1})
    E = (r.output("rotor.kinetic_energy") + r.output("rotor.potential_energy")
         + r.output("tdb.stored_energy"))
    D = r.output("tdb.energy_dissipated")
    W = r.output("tdb.work_base")
    assert r.output("tdb.contact").max() == 1.0
    assert D[-1] > 0.1  # friction brakes the rotor (J)
    assert r.output("rotor.speed_out")[-1] < 1000.0
    np.testing.assert_allclose(E - E[0] + D - W, 0.0, atol=1e-6 * D[-1])
    # the rotor's side: its energy changes by the work of the contact force and torque
    dE_rotor = (r.output("rotor.kinetic_energy") + r.output("rotor.potential_energy"))
    dE_rotor = dE_rotor - dE_rotor[0]
    W_rotor = r.output("rotor.work_tdb") + r.output("rotor.work_contact_torque")
    np.testing.assert_allclose(dE_rotor, W_rotor, atol=1e-6 * D[-1])
    if race == "rotating":
        assert r.output("tdb.race_speed")[-1] > 10.0  # the race spins up
        assert r.output("tdb.energy_race_drag")[-1] > 0.0


def test_amplifier_power_loss_decays_with_the_coil_time_constant():
    act = amb_actuator()
    tau = act.parameter("coil_time_constant").value
    i0 = act.parameter("bias_current").value
    assert tau == table1_parameters("amb_actuator")["coil_time_constant"]
    t = np.linspace(0.0, 3 * tau, 31)
    r = simulate(act, t, parameters={"amplifier_power": 0.0})
    np.testing.assert_allclose(r.output("i_px"), i0 * np.exp(-t / tau), rtol=1e-7)
    np.testing.assert_allclose(r.output("i_ny"), i0 * np.exp(-t / tau), rtol=1e-7)
    # powered: the currents stay at the bias for a centred rotor and zero demand
    r = simulate(act, t)
    np.testing.assert_allclose(r.output("i_px"), i0, rtol=1e-12)
    # re-powered after the loss: back to the bias with the amplifier bandwidth
    off = simulate(act, np.linspace(0.0, tau, 11), parameters={"amplifier_power": 0.0})
    w_a = act.parameter("amplifier_bandwidth").value
    t2 = np.linspace(0.0, 5.0 / w_a, 11)
    on = simulate(act, t2, x0=off.x[-1])
    gap = i0 - off.output("i_px")[-1]
    np.testing.assert_allclose(i0 - on.output("i_px"), gap * np.exp(-w_a * t2), rtol=1e-6)


def test_two_plane_amb_and_composition_of_two_clocks():
    a = amb(machine="two_plane")
    assert a.parameter("controller.plant_mass").value == 1.625
    assert a.parameter("controller.integral_start_y").value == pytest.approx(
        1.625 * 9.81 / 241.0, rel=1e-12)
    pair = compose("pair", {"a1": a, "a2": amb(machine="two_plane")}, [])
    assert pair.clock.period_parameter == "a1.controller.sample_period"
    other = amb(parameters={"controller.sample_period": 2e-4})
    with pytest.raises(ComponentError, match="share one sample period"):
        compose("pair", {"a1": a, "a2": other}, [])
    with pytest.raises(ComponentError, match="machine: expected"):
        amb(machine="three_plane")
