"""AMB magnetic circuit and actuator: linearization, 8-pole anisotropy, force limits."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from rotorcosim.models.bearings.amb_actuator import amb_actuator
from rotorcosim.models.bearings.amb_magnetics import (AMBMagnetics, amb_force, amb_linearization,
                                                      pair_currents, pole_flux_densities,
                                                      size_amb)
from rotorcosim.models.component import ComponentError
from rotorcosim.models.table1 import table1_parameters

ACT = table1_parameters("amb_actuator")
CTRL = table1_parameters("amb_controller")


def magnetics(**over):
    kw = dict(gap=ACT["gap"], pole_area=ACT["pole_area"], turns=ACT["turns"],
              pole_half_angle=ACT["pole_half_angle"],
              saturation_flux_density=ACT["saturation_flux_density"],
              saturation_sharpness=ACT["saturation_sharpness"], minimum_gap=ACT["minimum_gap"])
    kw.update(over)
    return AMBMagnetics(**kw)


def force(x, y, ix, iy, *, model="coupled", i0=ACT["bias_current"], mag=None):
    fx, fy = amb_force(x, y, pair_currents(i0, ix, iy), mag or magnetics(), model=model)
    return np.array([float(fx), float(fy)])


def test_table_values_are_the_sizing_result():
    s = size_amb(current_gain=241.0, max_force=2500.0, gap=ACT["gap"], bias_flux_density=0.6,
                 saturation_flux_density=ACT["saturation_flux_density"],
                 saturation_sharpness=ACT["saturation_sharpness"],
                 pole_half_angle=ACT["pole_half_angle"])
    for key, v in (("pole_area", s.pole_area), ("bias_current", s.bias_current),
                   ("turns", s.turns), ("max_coil_current", s.max_coil_current)):
        assert ACT[key] == pytest.approx(v, rel=1e-12), key
    assert CTRL["max_control_current"] == pytest.approx(s.bias_current, rel=1e-12)
    assert s.bias_flux_density == pytest.approx(0.6, rel=1e-3)


@pytest.mark.parametrize("model", ["coupled", "independent", "horseshoe"])
def test_linearization_by_finite_differences_of_the_actuator_component(model):
    """k_i = 241 N/A and the documented k_s from central differences of the built component."""
    act = amb_actuator(pole_model=model)

    def fx(x=0.0, di=0.0):
        # coil-current states: +x pair at bias + di, -x pair at bias - di
        xs = act.start_vector({"di_px": di, "di_nx": -di})
        return act.outputs_dict(act.evaluate_outputs(0.0, xs, u=[0.0, 0.0, x, 0.0]))["fx"]

    k_i = (fx(di=1e-3) - fx(di=-1e-3)) / 2e-3
    k_s = (fx(x=1e-8) - fx(x=-1e-8)) / 2e-8
    assert k_i == pytest.approx(241.0, rel=1e-4)
    lin = amb_linearization(magnetics(), ACT["bias_current"], model=model)
    assert k_i == pytest.approx(lin.current_gain, rel=1e-6)
    assert k_s == pytest.approx(lin.negative_stiffness, rel=1e-5)
    if model == "horseshoe":
        # series gaps of the other axis do not change to first order: k_i i0 cos(a) / g0
        expect = 241.0 * ACT["bias_current"] * math.cos(ACT["pole_half_angle"]) / ACT["gap"]
    else:
        # documented value (controller design model) = k_i i0 / (g0 cos a)
        expect = CTRL["plant_negative_stiffness"]
        assert expect == pytest.approx(
            241.0 * ACT["bias_current"] / (ACT["gap"] * math.cos(ACT["pole_half_angle"])),
            rel=1e-5)
    assert k_s == pytest.approx(expect, rel=1e-4)
    assert abs(lin.cross_stiffness) < 1e-6 * lin.negative_stiffness


def _radial_force_vs_direction(r, model, restoring_gain=0.0, n=72):
    th = np.arange(n) * 2 * math.pi / n
    out = []
    for a in th:
        x, y = r * math.cos(a), r * math.sin(a)
        f = force(x, y, -restoring_gain * x, -restoring_gain * y, model=model)
        out.append(np.hypot(*f))
    return th, np.array(out)


@pytest.mark.parametrize("model", ["coupled", "horseshoe", "independent"])
def test_large_displacement_force_has_the_8_pole_anisotropy(model):
    """|F| for the same |x| varies with direction with period 90 deg (4 theta harmonic)."""
    kp = (3.25 * 300.0**2 + CTRL["plant_negative_stiffness"]) / 241.0  # PD restoring current
    for r in (3e-4, 5e-4):
        for gain in (0.0, kp):
            th, f = _radial_force_vs_direction(r, model, gain)
            spec = np.abs(np.fft.rfft(f)) / len(f)
            not_4 = [k for k in range(1, len(spec)) if k % 4]
            assert np.max(spec[not_4]) < 1e-9 * spec[0], "only multiples of 4 theta"
            shifted = np.roll(f, -18)  # +90 deg
            assert np.max(np.abs(shifted - f)) < 1e-9 * np.max(f)
            if model == "independent" and gain == 0.0:
                # bias only: every pole identical, the period is 45 deg
                assert spec[4] < 1e-9 * spec[0]
                continue
            variation = (f.max() - f.min()) / f.mean()
            assert variation > 0.02, f"{model} r={r} gain={gain}: {variation:.3f}"
            assert spec[4] == pytest.approx(np.max(spec[1:]), rel=1e-12)


def test_anisotropy_figures_of_the_default_model():
    """Document the size of the effect (rotor at the TDB clearance, PD restoring current)."""
    kp = (3.25 * 300.0**2 + CTRL["plant_negative_stiffness"]) / 241.0
    _, f = _radial_force_vs_direction(5e-4, "coupled", kp)
    # along a pair axis the restoring force is largest, between pairs smallest
    assert f[0] == pytest.approx(f.max(), rel=1e-12)
    assert f[9] == pytest.approx(f.min(), rel=1e-12)
    assert 150.0 < f.min() < f.max() < 300.0


def test_current_limits_cap_the_force_at_2500_N():
    """Huge demands: the amplifier limits give the rated 2500 N along an axis, never more."""
    act = amb_actuator()
    pv = act.parameter_vector()
    for demand in (1e3, 60.0, ACT["bias_current"] * 1.5):
        uu = [demand, 0.0, 0.0, 0.0]
        # steady amplifier state: der(state) = 0
        xs = np.zeros(act.n_x)
        for _ in range(200):
            xs = xs + act.derivatives(0.0, xs, u=uu, p=pv) / pv[act.index("parameters",
                                                                          "amplifier_bandwidth")]
        assert np.max(np.abs(act.derivatives(0.0, xs, u=uu, p=pv))) < 1e-6
        y = act.outputs_dict(act.evaluate_outputs(0.0, xs, u=uu, p=pv))
        # smooth limits: within 1e-6 A of [0, i_max] (the rounding width is 2e-3 A)
        assert y["i_px"] <= ACT["max_coil_current"] and y["i_nx"] >= -1e-6
        assert 2495.0 < y["fx"] <= 2500.0
    # the circuit itself (no limits) would give more with a larger current
    assert force(0.0, 0.0, 1.5 * ACT["bias_current"], 0.0)[0] > 2500.0


def test_controller_radial_limit_caps_the_force_in_every_direction():
    """The controller limits the current vector to i0: 2500 N on the axes, 2568 N at 45 deg."""
    from rotorcosim.models.bearings.amb_controller import amb_controller

    ctrl = amb_controller()
    i_lim = ctrl.parameter("max_control_current").value
    mags = []
    for a in np.radians([0.0, 10.0, 22.5, 30.0, 45.0, 90.0, 135.0]):
        # a sensor reading of 0.2 m asks for thousands of amperes
        xs = ctrl.start_vector({"x_sensor": -0.2 * math.cos(a), "y_sensor": -0.2 * math.sin(a)})
        new = dict(zip([d.name for d in ctrl.discrete_states], ctrl.discrete_update(0.0, xs)))
        ix, iy = new["ix_hold"], new["iy_hold"]
        assert math.hypot(ix, iy) <= i_lim * (1 + 1e-12)
        assert math.atan2(iy, ix) == pytest.approx(math.atan2(math.sin(a), math.cos(a)), abs=1e-9)
        mags.append(np.hypot(*force(0.0, 0.0, ix, iy)))
    mags = np.array(mags)
    assert mags[0] == pytest.approx(2500.0, rel=2e-3) and mags[0] <= 2500.0
    assert mags.max() == pytest.approx(mags[4], rel=1e-9)
    assert 2550.0 < mags[4] < 2590.0  # less saturation when both pairs share the load


def test_saturation_is_smooth_and_monotonic():
    """Force grows monotonically with current, saturates, and has finite derivatives."""
    i = ca.SX.sym("i")
    fx, _ = amb_force(0.0, 0.0, (i, 0.0, 0.0, 0.0), magnetics())
    fun = ca.Function("f", [i], [fx, ca.jacobian(fx, i)])
    cur = np.linspace(0.0, 200.0, 2001)
    vals = np.array([[float(v) for v in fun(c)] for c in cur])
    assert np.all(np.diff(vals[:, 0]) > 0) and np.all(np.isfinite(vals[:, 1]))
    b_sat = ACT["saturation_flux_density"]
    f_sat = 2 * math.cos(ACT["pole_half_angle"]) * ACT["pole_area"] * b_sat**2 / (2 * 4e-7 * math.pi)
    assert vals[-1, 0] < f_sat and vals[-1, 0] > 0.95 * f_sat
    b = pole_flux_densities(0.0, 0.0, (1e4, 1e4, 1e4, 1e4), magnetics())
    assert max(abs(float(v)) for v in b) <= b_sat


def test_bad_inputs_name_the_parameter():
    with pytest.raises(ComponentError, match="pole_model"):
        amb_actuator(pole_model="bogus")
    with pytest.raises(ComponentError, match="current_gain"):
        size_amb(current_gain=-1.0, max_force=2500.0, gap=8e-4, bias_flux_density=0.6)
    with pytest.raises(ComponentError, match="pole_half_angle"):
        size_amb(current_gain=241.0, max_force=2500.0, gap=8e-4, bias_flux_density=0.6,
                 pole_half_angle=1.0)
    with pytest.raises(ComponentError, match="amplifier_bandwidth"):
        amb_actuator(parameters={"amplifier_bandwidth": -5.0})
