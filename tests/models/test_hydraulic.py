"""Piezo/hydraulic base drive of the TDB: frequency response, stroke and force limits, load."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorcosim.models.bearings.hydraulic import coupling_frequency_response
from rotorcosim.models.bearings.tdb import tdb
from rotorcosim.models.table1 import table1_parameters

from hybrid_support import HybridRun

TDB = table1_parameters("tdb")


def drive(freq_hz, amplitude, *, t_end, parameters=None, h=1e-6):
    """TDB alone (rotor at the centre), base commanded by the whirl generator at ``freq_hz``.

    With ``angle = 0`` and ``whirl_frequency_offset = -2 pi f`` the forward
    whirl command is ``amplitude [cos(2 pi f t), sin(2 pi f t)]``.
    """
    par = {"whirl_amplitude": amplitude, "whirl_frequency_offset": -2 * math.pi * freq_hz,
           "whirl_ramp_time": 0.0, **(parameters or {})}
    c = tdb(parameters=par)
    t, x, y = HybridRun(c, h, block=5).run(t_end)
    return c, t, y


def fit_harmonic(t, v, omega):
    a = np.column_stack([np.cos(omega * t), np.sin(omega * t), np.ones_like(t)])
    (c, s, _), *_ = np.linalg.lstsq(a, v, rcond=None)
    return complex(c, -s)  # v ~ Re(H e^{i omega t})


@pytest.mark.parametrize("freq,gain,phase_deg", [(100.0, 0.99558, -7.628), (800.0, 0.77855, -56.145)])
def test_base_response_at_100_and_800_Hz(freq, gain, phase_deg):
    """Simulated base motion vs the documented second-order coupling (1.5 kHz, zeta 1)."""
    w = 2 * math.pi * freq
    amp = 2e-5
    c, t, y = drive(freq, amp, t_end=4 / freq + 3e-3)
    sel = t > 3e-3  # after the start transient (time constant 0.1 ms)
    for name, shift in (("xc", 0.0), ("yc", -math.pi / 2)):
        hh = fit_harmonic(t[sel], y[sel, c.index("outputs", name)], w) / amp * np.exp(-1j * shift)
        assert abs(hh) == pytest.approx(gain, rel=2e-3)
        assert math.degrees(np.angle(hh)) == pytest.approx(phase_deg, abs=0.2)
    ref = coupling_frequency_response(w, corner=TDB["coupling_corner_frequency"],
                                      damping=TDB["coupling_damping"])
    assert abs(ref) == pytest.approx(gain, rel=1e-4)
    assert math.degrees(np.angle(ref)) == pytest.approx(phase_deg, abs=1e-2)
    # "effective up to 800 Hz": within 3 dB
    assert 20 * math.log10(abs(ref)) > -3.0


@pytest.mark.slow
@pytest.mark.parametrize("freq", [50.0, 800.0, 3000.0])
def test_stroke_and_force_limits_hold_under_a_large_command(freq):
    """A 1 mm command (10x the stroke): |x_c| <= 0.1 mm and |F_act| <= 10 kN at all times."""
    c, t, y = drive(freq, 1e-3, t_end=3e-3 + 2 / freq)
    xc, fx = y[:, c.index("outputs", "xc")], y[:, c.index("outputs", "fx_act")]
    stroke, f_lim = TDB["actuator_stroke"], TDB["actuator_force_limit"]
    assert np.max(np.abs(xc)) <= stroke * (1 + 1e-6)  # to the RK4 rounding of a monotone approach
    assert np.max(np.abs(fx)) <= f_lim
    if freq == 50.0:
        assert np.max(np.abs(xc)) > 0.99 * stroke  # the full stroke is used


def test_force_limit_binds_and_the_stroke_still_holds():
    """With a 200 N force limit the 800 Hz, 1 mm command saturates the force, not the stroke."""
    c, t, y = drive(800.0, 1e-3, t_end=5e-3, parameters={"actuator_force_limit": 200.0})
    xc, fx = y[:, c.index("outputs", "xc")], y[:, c.index("outputs", "fx_act")]
    assert np.max(np.abs(fx)) <= 200.0
    assert np.max(np.abs(fx)) > 0.99 * 200.0
    assert np.max(np.abs(xc)) <= TDB["actuator_stroke"] * (1 + 1e-6)
    # the limited force gives a smaller motion than the free coupling would
    free = abs(coupling_frequency_response(2 * math.pi * 800, corner=TDB["coupling_corner_frequency"],
                                           damping=1.0)) * TDB["actuator_stroke"]
    assert np.max(np.abs(xc[t > 3e-3])) < 0.8 * free


def test_passive_base_holds_under_a_static_contact_load():
    """A rotor held 10 um beyond the clearance: static balance of contact and mount, base at rest;
    with a force limit below the load the base yields."""
    from scipy.optimize import brentq

    from rotorcosim.models.bearings.tdb import contact_stiffness

    k = contact_stiffness(TDB)
    d0 = 1e-5
    f_static = brentq(lambda f: f - k * max(d0 - f / TDB["mount_stiffness"], 0.0) ** 1.5, 0.0, 1e5)
    for f_lim, moves in ((1e4, False), (200.0, True)):
        c = tdb(parameters={"actuator_force_limit": f_lim, "gravity": 0.0})
        u = c.input_vector({"x_r": TDB["clearance"] + d0})
        t, x, y = HybridRun(c, 1e-6, block=10).run(5e-3, u=u)
        fn = y[-1, c.index("outputs", "f_normal")]
        xc = y[:, c.index("outputs", "xc")]
        if moves:
            assert np.max(np.abs(xc)) > 1e-6
            assert abs(y[-1, c.index("outputs", "fx_act")]) <= 200.0
        else:
            assert fn == pytest.approx(f_static, rel=1e-4)
            assert np.max(np.abs(xc)) < 1e-10  # 9e13 N/m: the clamp slope is 1 - 1e-7
            xb = y[-1, c.index("outputs", "x_b")]
            assert TDB["mount_stiffness"] * xb == pytest.approx(fn, rel=1e-4)
