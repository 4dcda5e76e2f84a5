"""AMB PID controller: pole placement through the sampled loop, gravity, counter-force, windup."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorcosim.models.bearings.amb import amb
from rotorcosim.models.bearings.amb_controller import amb_controller, pid_gains
from rotorcosim.models.compose import compose
from rotorcosim.models.component import ComponentError
from rotorcosim.models.simulate import simulate
from rotorcosim.models.table1 import table1_parameters

from hybrid_support import HybridRun, rigid_rotor, sampled_linear_model, sampled_poles

CTRL = table1_parameters("amb_controller")
M = 3.25


def levitated(*, gravity=0.0, speed=0.0, eccentricity=0.0, amb_parameters=None,
              pole_model="coupled"):
    return compose("levitated", {"rotor": rigid_rotor(mass=M, gravity=gravity, speed=speed,
                                                      eccentricity=eccentricity),
                                 "amb": amb(parameters=amb_parameters, pole_model=pole_model)},
                   [("rotor.x_amb", "amb.x_r"), ("rotor.y_amb", "amb.y_r"),
                    ("rotor.angle", "amb.angle"),
                    ("amb.fx", "rotor.fx_amb"), ("amb.fy", "rotor.fy_amb")])


def modes(poles):
    return [(abs(s), -s.real / abs(s)) for s in poles if s.imag > 1e-6]


@pytest.mark.parametrize("pole_model", ["coupled", "horseshoe"])
def test_closed_loop_poles_of_the_sampled_loop(pole_model):
    """Exact one-period map of rotor + actuator (amplifiers) + sensor + sampled PID.

    Includes the sensor and amplifier lags, the sample-and-hold and the
    integrator: the dominant pair is at 300 rad/s, zeta 0.2 (the composed
    ``amb`` designs for the k_s of its own pole model).
    """
    sys = levitated(pole_model=pole_model)
    xd0 = sys.discrete_start_vector({"amb.controller.started": 1.0})
    s = sampled_poles(sys, xd0=xd0)
    assert np.all(s.real < 0), "closed loop must be stable"
    wn, zeta = modes(s)[0]
    assert wn == pytest.approx(300.0, rel=0.02)
    assert zeta == pytest.approx(0.2, abs=0.02)
    # the figures (placement is exact up to the aliasing terms of the sampled loop)
    assert wn == pytest.approx(300.0, rel=1e-4) and zeta == pytest.approx(0.2, abs=1e-4)
    # integrator: a slow real pole per axis near -omega_i
    real = sorted(-v.real for v in s if abs(v.imag) < 1e-6)
    assert real[0] == pytest.approx(CTRL["integral_frequency"], rel=0.1)
    assert real[0] < 0.2 * 300.0


def test_gains_that_ignore_the_lags_do_not_give_the_design():
    """The textbook PD gains (no lags, no hold) make this loop unstable: k_s = 12 m omega_n^2."""
    g = pid_gains(300.0, 0.2, 241.0, CTRL["plant_negative_stiffness"], M)
    sys = levitated(amb_parameters={"controller.kp_override": g.kp,
                                    "controller.kd_override": g.kd})
    s = sampled_poles(sys, xd0=sys.discrete_start_vector({"amb.controller.started": 1.0}))
    assert np.max(s.real) > 0


def test_pid_gains_tend_to_the_continuous_formulas():
    """kp -> (m wn^2 + k_s)/k_i, kd -> 2 zeta wn m / k_i; the hold error is first order in Ts."""
    ks = CTRL["plant_negative_stiffness"]
    ideal = pid_gains(300.0, 0.2, 241.0, ks, M)
    assert ideal.kp == pytest.approx((M * 300.0**2 + ks) / 241.0, rel=1e-12)
    assert ideal.kd == pytest.approx(2 * 0.2 * 300.0 * M / 241.0, rel=1e-12)
    periods = np.array([4e-5, 2e-5, 1e-5, 5e-6])
    err = [pid_gains(300.0, 0.2, 241.0, ks, M, sample_period=T).kd - ideal.kd for T in periods]
    slope = np.polyfit(np.log(periods), np.log(np.abs(err)), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.05)
    # with ki, the design places the same pair: kp, kd change by the integral's share only
    with_i = pid_gains(300.0, 0.2, 241.0, ks, M, integral_frequency=30.0)
    assert with_i.ki == pytest.approx(30.0 * M * 300.0**2 / 241.0, rel=1e-12)
    assert abs(with_i.kp / ideal.kp - 1) < 0.01


def test_component_gains_equal_pid_gains():
    c = amb_controller()
    y = c.outputs_dict(c.evaluate_outputs(0.0, c.start_vector()))
    g = pid_gains(CTRL["omega_n"], CTRL["zeta"], CTRL["plant_current_gain"],
                  CTRL["plant_negative_stiffness"], CTRL["plant_mass"],
                  sample_period=CTRL["sample_period"], sensor_bandwidth=CTRL["sensor_bandwidth"],
                  amplifier_bandwidth=CTRL["plant_amplifier_bandwidth"],
                  integral_frequency=CTRL["integral_frequency"])
    assert (y["kp"], y["ki"], y["kd"]) == pytest.approx((g.kp, g.ki, g.kd), rel=1e-12)
    c2 = amb_controller(parameters={"kp_override": 1.0e4, "ki_override": 0.0})
    y2 = c2.outputs_dict(c2.evaluate_outputs(0.0, c2.start_vector()))
    assert y2["kp"] == 1.0e4 and y2["ki"] == 0.0 and y2["kd"] == pytest.approx(g.kd)


def test_gravity_sag_is_removed_by_the_integrator():
    """Rotor released at the centre under gravity: sag, then the integrator brings it back.

    The nonlinear run is compared with the exact linear sampled-data response
    (matrix exponential per period), an independent method.
    """
    sys = levitated(gravity=9.81)
    xd0 = sys.discrete_start_vector()
    t, x, _ = HybridRun(sys, 1e-5).run(0.3)
    iy = sys.index("states", "rotor.pos_y")
    ypos = x[:, iy]
    mono, q = sampled_linear_model(sys, xd0=sys.discrete_start_vector(
        {"amb.controller.started": 1.0}), forcing="rotor.gravity")
    z = np.concatenate([np.zeros(sys.n_x), xd0])
    lin = [0.0]
    for _ in range(len(t) - 1):
        z = mono @ z + q
        lin.append(z[iy])
    lin = np.array(lin)
    peak = -ypos.min()
    assert peak == pytest.approx(-lin.min(), rel=0.03)
    assert np.max(np.abs(ypos - lin)) < 0.05 * peak
    # the PD static sag m g / (kp k_i - k_s) bounds the peak from below
    g = pid_gains(300.0, 0.2, 241.0, CTRL["plant_negative_stiffness"], M)
    assert g.gravity_sag == pytest.approx(1.09e-4, rel=0.01)
    assert g.gravity_sag < peak < 1.6 * g.gravity_sag
    assert abs(ypos[-1]) < 1e-3 * peak
    # a levitated start: integrator and amplifiers already carry the weight m g = k_i i_y
    i_w = M * 9.81 / 241.0
    sys2 = levitated(gravity=9.81, amb_parameters={"controller.integral_start_y": i_w})
    x0 = sys2.start_vector({"amb.actuator.di_py": i_w, "amb.actuator.di_ny": -i_w})
    _, x2, _ = HybridRun(sys2, 1e-5).run(0.05, x0=x0)
    assert np.max(np.abs(x2[:, sys2.index("states", "rotor.pos_y")])) < 1e-4 * peak


def test_hybrid_runner_agrees_with_the_reference_simulation():
    """Fixed-step RK4 runner vs CVODES (rotorcosim.models.simulate) on the clocked system."""
    sys = levitated(gravity=9.81)
    t, x, _ = HybridRun(sys, 1e-5).run(0.02)
    ref = simulate(sys, t, rtol=1e-10, atol=1e-14)
    iy = sys.index("states", "rotor.pos_y")
    scale = np.max(np.abs(ref.x[:, iy]))
    assert np.max(np.abs(x[:, iy] - ref.x[:, iy])) < 1e-5 * scale


def test_counter_force_cancels_the_unbalance_response():
    """Counter-force m e Omega^2 at phase beta + pi: the synchronous orbit shrinks to the lag residue."""
    speed, ecc = 1000.0, 1.5e-4
    base = levitated(speed=speed, eccentricity=ecc)
    _, x0, _ = HybridRun(base, 1e-5).run(0.15)
    amp0 = np.hypot(x0[-300:, 0], x0[-300:, 1]).mean()
    comp = levitated(speed=speed, eccentricity=ecc, amb_parameters={
        "controller.counter_force_amplitude": M * ecc * speed**2,
        "controller.counter_force_phase": math.pi})
    _, x1, _ = HybridRun(comp, 1e-5).run(0.15)
    amp1 = np.hypot(x1[-300:, 0], x1[-300:, 1]).mean()
    # residue: the applied force lags by the hold (Omega Ts / 2) and the amplifier
    lag = speed * CTRL["sample_period"] / 2 + math.atan(speed / CTRL["plant_amplifier_bandwidth"])
    residue = abs(1 - math.sin(speed * CTRL["sample_period"] / 2) /
                  (speed * CTRL["sample_period"] / 2) * np.exp(-1j * lag)
                  / math.sqrt(1 + (speed / CTRL["plant_amplifier_bandwidth"]) ** 2))
    assert amp1 / amp0 == pytest.approx(residue, rel=0.15)
    assert amp1 / amp0 < 0.2


def test_anti_windup_keeps_the_integrator_bounded():
    """Held 0.3 mm error with the current saturated at 2 A.

    Back-calculation settles the integrator where the unsaturated demand sits
    just beyond the limit (within ki |e| T_aw); without it the integrator
    grows like ki e t.
    """
    e = -3e-4

    def run(t_aw, n):
        c = amb_controller(parameters={"anti_windup_time": t_aw, "max_control_current": 2.0})
        xs = c.start_vector({"x_sensor": -e})
        xd = c.discrete_start_vector()
        u = c.input_vector({"x_meas": -e})
        names = [d.name for d in c.discrete_states]
        for k in range(n):
            xd = c.discrete_update(k * 1e-4, xs, xd, u)
        y = c.outputs_dict(c.evaluate_outputs(0.0, xs, xd, u))
        return dict(zip(names, xd)), y

    (a1, y), (a2, _) = run(CTRL["anti_windup_time"], 1000), run(CTRL["anti_windup_time"], 2000)
    (b1, _), (b2, _) = run(1e3, 1000), run(1e3, 2000)
    unsat = y["kp"] * e + a2["ix_integral"]
    assert a2["ix_integral"] == pytest.approx(a1["ix_integral"], rel=1e-4)  # settled
    assert abs(unsat - (-2.0)) < 1.05 * y["ki"] * abs(e) * CTRL["anti_windup_time"] + 0.02
    assert a2["ix_hold"] == pytest.approx(-2.0, rel=1e-3)
    # without anti-windup: linear growth ki e t
    assert b2["ix_integral"] - b1["ix_integral"] == pytest.approx(y["ki"] * e * 0.1, rel=0.02)


def test_every_amb_parameter_is_documented():
    from rotorcosim.models.table1 import table1_entries

    for section, comp in (("amb_controller", amb_controller()), ("amb_actuator", None)):
        if comp is None:
            from rotorcosim.models.bearings.amb_actuator import amb_actuator

            comp = amb_actuator()
        entries = table1_entries(section)
        for q in comp.parameters:
            assert entries[q.name].unit == q.unit and len(entries[q.name].source) > 10, q.name


def test_bad_controller_input_is_reported():
    with pytest.raises(ComponentError, match="zeta"):
        pid_gains(300.0, 1.5, 241.0, 3.5e6, M)
    with pytest.raises(ComponentError, match="static stiffness"):
        pid_gains(10.0, 0.2, 241.0, 3.5e6, M, sample_period=1e-3, amplifier_bandwidth=50.0)
    with pytest.raises(ComponentError, match="zeta"):
        amb_controller(parameters={"zeta": 2.0})
    with pytest.raises(ComponentError, match="controller.<name>"):
        amb(parameters={"zeta": 0.3})
    with pytest.raises(ComponentError, match="bias_current"):
        amb(parameters={"actuator.bias_current": -1.0})
