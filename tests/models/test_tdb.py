"""TDB component: ports, whirl generator (eq 48/53) through the coupling, rotating race."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from rotorcosim.models.bearings.hydraulic import coupling_frequency_response
from rotorcosim.models.bearings.tdb import tdb
from rotorcosim.models.bearings.whirl import synchronous_whirl, whirl_command
from rotorcosim.models.table1 import table1_entries, table1_parameters

from hybrid_support import HybridRun
from hybrid_support import rotor_on_tdb

TDB = table1_parameters("tdb")


def test_ports_follow_the_system_conventions():
    c = tdb()
    assert [i.name for i in c.inputs] == ["x_r", "y_r", "vx_r", "vy_r", "speed", "angle",
                                          "xc_cmd", "yc_cmd"]
    names = [o.name for o in c.outputs]
    for k in ("fx", "fy", "f_normal", "slip_velocity", "heat_rate", "contact", "x_b", "y_b",
              "xc", "yc", "gap"):
        assert k in names
    units = {o.name: o.unit for o in c.outputs}
    assert units["fx"] == "N" and units["heat_rate"] == "W" and units["gap"] == "m"
    tunable = {q.name for q in c.parameters if q.tunable}
    assert {"whirl_amplitude", "whirl_backward_amplitude", "whirl_phase",
            "whirl_frequency_offset", "whirl_start_time", "whirl_ramp_time"} <= tunable
    # the base moves only through the coupling: no feedthrough from the commands
    feed = {o.name: [c.inputs[j].name for j in o.depends_on] for o in c.outputs}
    assert feed["xc"] == [] and "xc_cmd" not in feed["fx"]
    # every parameter is documented in table1.toml with unit and source
    entries = table1_entries("tdb")
    for variant in (tdb(), tdb(race="rotating", impact_velocity="reference")):
        for q in variant.parameters:
            assert entries[q.name].unit == q.unit and entries[q.name].source


def test_whirl_generator_is_eq_48():
    rng = np.random.default_rng(3)
    for _ in range(50):
        eb, ef, phi, w = rng.uniform(0, 1e-4), rng.uniform(0, 1e-4), rng.uniform(-4, 4), rng.normal(0, 50)
        t, ang = rng.uniform(0.1, 1.0), rng.uniform(-100, 100)
        x, y = whirl_command(t, ang, forward_amplitude=ef, backward_amplitude=eb, phase=phi,
                             frequency_offset=w, start_time=0.0, ramp_time=0.01)
        om_t = ang  # angle = Omega t
        z = (eb * np.exp(-1j * (om_t - w * t)) + ef * np.exp(1j * (om_t - w * t))) * np.exp(1j * phi)
        assert complex(float(x), float(y)) == pytest.approx(z, abs=1e-18)
    # envelope: zero before the start, C1 ramp, full after
    kw = dict(forward_amplitude=1e-4, backward_amplitude=0.0, phase=0.0, frequency_offset=0.0,
              start_time=0.1, ramp_time=0.02)
    assert whirl_command(0.099, 0.0, **kw)[0] == 0.0
    assert float(whirl_command(0.11, 0.0, **kw)[0]) == pytest.approx(0.5e-4)
    assert float(whirl_command(0.2, 0.0, **kw)[0]) == pytest.approx(1e-4)
    # eq 53 mapping: forward synchronous, radius eps_rb - c_rb, phase -phi
    p = synchronous_whirl(6e-4, 5e-4, 0.7)
    x, y = whirl_command(0.5, 123.0, forward_amplitude=p["whirl_amplitude"],
                         backward_amplitude=p["whirl_backward_amplitude"], phase=p["whirl_phase"],
                         frequency_offset=p["whirl_frequency_offset"], start_time=0.0,
                         ramp_time=0.0)
    assert complex(float(x), float(y)) == pytest.approx(1e-4 * np.exp(1j * (123.0 - 0.7)), abs=1e-18)


@pytest.mark.parametrize("forward,backward", [(5e-5, 0.0), (0.0, 3e-5)])
def test_commanded_synchronous_whirl_moves_the_base(forward, backward):
    """Rotor spinning at 1000 rad/s (clear of the TDB): the base whirls at Omega with the coupling gain."""
    omega, phi = 1000.0, 0.4
    sys = rotor_on_tdb(speed=omega, tdb_parameters={
        "whirl_amplitude": forward, "whirl_backward_amplitude": backward, "whirl_phase": phi,
        "whirl_start_time": 2e-3, "whirl_ramp_time": 1e-3})
    t, x, y = HybridRun(sys, 1e-6, block=10).run(0.02)
    zc = y[:, sys.index("outputs", "tdb.xc")] + 1j * y[:, sys.index("outputs", "tdb.yc")]
    assert np.max(np.abs(zc[t < 2e-3])) < 1e-12  # before the start: only the ring weight (2e-14 m)
    late = t > 0.01
    h = coupling_frequency_response(omega, corner=TDB["coupling_corner_frequency"],
                                    damping=TDB["coupling_damping"])
    if forward:
        expect = h * forward * np.exp(1j * (omega * t[late] + phi))
    else:  # backward: the coupling acts on each axis, the whirl is at -Omega
        expect = np.conj(h) * backward * np.exp(-1j * (omega * t[late] - phi))
    assert np.max(np.abs(zc[late] - expect)) < 2e-3 * (forward + backward)
    assert np.max(y[:, sys.index("outputs", "tdb.f_normal")]) == 0.0


def test_rotating_race_spins_up_to_rolling():
    """Ball-bearing TDB: a steady rub spins the inner race up until friction balances the drag."""
    omega, d0 = 1000.0, 1e-5
    c = tdb(race="rotating", parameters={"gravity": 0.0})
    u = c.input_vector({"x_r": TDB["clearance"] + d0, "speed": omega})
    t, x, y = HybridRun(c, 5e-6, block=100).run(0.25, u=u)
    w_race = y[:, c.index("outputs", "race_speed")]
    fn = y[-1, c.index("outputs", "f_normal")]
    r_b = TDB["bore_radius"]
    r_r = r_b - TDB["clearance"]
    mu, v_eps = TDB["friction_coefficient"], TDB["friction_velocity_scale"]

    def balance(w):
        v_s = omega * r_r - w * r_b
        drag = TDB["race_drag_torque"] * math.tanh(w / TDB["race_speed_scale"]) + TDB["race_viscous_drag"] * w
        return r_b * mu * fn * math.tanh(v_s / v_eps) - drag

    w_eq = brentq(balance, 0.0, omega * r_r / r_b)
    assert w_race[-1] == pytest.approx(w_eq, rel=1e-4)
    assert w_eq == pytest.approx(omega * r_r / r_b, rel=0.01)  # nearly rolling
    # spin-up time ~ J w / (R_b mu f_n)
    t_half = t[np.argmax(w_race > 0.5 * w_eq)]
    t_est = TDB["race_inertia"] * 0.5 * w_eq / (r_b * mu * fn - TDB["race_drag_torque"])
    assert t_half == pytest.approx(t_est, rel=0.1)
    # the slip, friction and heat all collapse once the race rolls
    assert abs(y[-1, c.index("outputs", "heat_rate")]) < 0.02 * mu * fn * omega * r_r
