"""Rotor/TDB contact law: restitution and energy of an impact, no force in clearance, friction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorcosim.models.bearings.contact import (effective_modulus, hertz_stiffness,
                                                 hysteresis_factor, palmgren_line_contact_force)
from rotorcosim.models.bearings.tdb import contact_stiffness, tdb
from rotorcosim.models.component import ComponentError

from hybrid_support import M_B, M_R, M_RED, TDB, HybridRun, rotor_on_tdb

FREE_RING = {"mount_stiffness": 0.0, "mount_damping": 0.0, "gravity": 0.0,
             "friction_coefficient": 0.0}


def impact(v0, *, h=2.5e-7, restitution=None, options=None, extra=None):
    """Rotor at the centre moving at v0 into a free ring; returns measured e and energies."""
    par = dict(FREE_RING, **(extra or {}))
    if restitution is not None:
        par["restitution"] = restitution
    sys = rotor_on_tdb(tdb_parameters=par, **(options or {}))
    gap0 = TDB["clearance"] - 2e-5  # start 20 um before contact
    x0 = sys.start_vector({"rotor.pos_x": gap0, "rotor.vel_x": v0})
    if "approach_velocity" in " ".join(s.name for s in sys.states):
        x0[sys.index("states", "tdb.approach_velocity")] = v0  # steady approach before
    t_end = 2e-5 / v0 + 6 * 2.94 * (5 * M_RED * v0**2 / (4 * 1.05e11)) ** 0.4 / v0
    run = HybridRun(sys, h, block=1)
    t, x, y = run.run(t_end, x0=x0)
    ix, ivx = sys.index("states", "rotor.pos_x"), sys.index("states", "rotor.vel_x")
    jx, jvx = sys.index("states", "tdb.ring_x"), sys.index("states", "tdb.ring_vx")
    con = y[:, sys.index("outputs", "tdb.contact")]
    assert con.max() == 1.0 and con[-1] == 0.0, "one complete impact"
    v_rel = x[:, ivx] - x[:, jvx]
    e_meas = -v_rel[-1] / v_rel[0]
    ke = 0.5 * M_R * x[:, ivx] ** 2 + 0.5 * M_B * x[:, jvx] ** 2
    # dissipated work of the hysteresis force (contact force minus its elastic part)
    fn = y[:, sys.index("outputs", "tdb.f_normal")]
    pen = np.maximum(-y[:, sys.index("outputs", "tdb.gap")], 0.0)
    k_h = contact_stiffness(TDB)
    p_diss = (fn - k_h * pen**1.5) * v_rel
    w_diss = np.sum(0.5 * (p_diss[1:] + p_diss[:-1]) * np.diff(t))
    return e_meas, ke[0] - ke[-1], w_diss, x[:, ix] - x[:, jx]


@pytest.mark.parametrize("e", [0.7, 0.8, 0.9])
def test_measured_restitution_and_energy_of_one_impact(e):
    e_meas, d_ke, w_diss, _ = impact(0.3, restitution=e)
    assert e_meas == pytest.approx(e, rel=0.05)
    # the lost kinetic energy is the work of the hysteresis damping, and e^2 of the relative KE
    assert d_ke == pytest.approx(w_diss, rel=2e-3)
    assert d_ke == pytest.approx((1 - e_meas**2) * 0.5 * M_RED * 0.3**2, rel=1e-6)


@pytest.mark.slow
def test_default_restitution_is_velocity_independent():
    """Latched impact velocity: the same e from 0.15 to 1 m/s (Hertz + chi/v scaling).

    Below ``impact_velocity_floor`` (0.05 m/s) the damping uses the floor, so
    slower impacts are more elastic.
    """
    es = [impact(v, h=2.5e-7 * min(1.0, 0.3 / v))[0] for v in (0.15, 0.3, 1.0)]
    assert max(es) - min(es) < 1e-3
    assert es[1] == pytest.approx(0.789, abs=2e-3)  # Flores factor at e = 0.8 (documented)
    assert impact(0.02, h=5e-7)[0] > es[1] + 0.05


def test_reference_velocity_mode_is_exact_at_the_reference_only():
    e_ref = impact(0.3, options={"impact_velocity": "reference"})[0]
    e_fast = impact(0.9, h=1e-7, options={"impact_velocity": "reference"})[0]
    assert e_ref == pytest.approx(0.789, abs=2e-3)
    assert e_fast < e_ref - 0.05  # Hunt-Crossley: faster impacts lose more


def test_impact_converges_with_the_step():
    """RK4 through a Hertz impact: errors shrink at least like h^2 (delta^1.5 limits the order)."""
    steps = np.array([2e-6, 1e-6, 5e-7])
    ref = impact(0.3, h=6.25e-8)[0]
    errs = [abs(impact(0.3, h=h)[0] - ref) for h in steps]
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert slope > 1.9, f"order {slope:.2f}"
    assert errs[1] < 1e-4  # 1 us: converged to 1e-4 in e (DESIGN: RK4 at 1 us for K ~ 1e11)
    assert abs(impact(0.3, h=1e-5)[0] - ref) < 2e-3  # still usable at 10 us


def test_no_force_without_penetration():
    c = tdb()
    rng = np.random.default_rng(1)
    for _ in range(200):
        r = rng.uniform(0.0, 0.999) * TDB["clearance"]
        a = rng.uniform(0, 2 * math.pi)
        u = c.input_vector({"x_r": r * math.cos(a), "y_r": r * math.sin(a),
                            "vx_r": rng.normal(0, 1.0), "vy_r": rng.normal(0, 1.0),
                            "speed": rng.uniform(-1e3, 1e3)})
        y = c.outputs_dict(c.evaluate_outputs(0.0, c.start_vector(), u=u))
        assert y["f_normal"] == 0.0 and y["fx"] == 0.0 and y["fy"] == 0.0
        assert y["heat_rate"] == 0.0 and y["contact"] == 0.0 and y["gap"] > 0.0


def test_friction_opposes_slip_and_heats():
    c = tdb(parameters={"friction_coefficient": 0.3})
    rng = np.random.default_rng(2)
    for _ in range(200):
        a = rng.uniform(0, 2 * math.pi)
        r = TDB["clearance"] + rng.uniform(1e-7, 2e-5)
        n = np.array([math.cos(a), math.sin(a)])
        t_ = np.array([-n[1], n[0]])
        v = rng.normal(0, 0.5, 2)
        u = c.input_vector({"x_r": r * n[0], "y_r": r * n[1], "vx_r": v[0], "vy_r": v[1],
                            "speed": rng.uniform(-1e3, 1e3)})
        y = c.outputs_dict(c.evaluate_outputs(0.0, c.start_vector(), u=u))
        f = np.array([y["fx"], y["fy"]])
        f_t = f @ t_
        if y["f_normal"] == 0.0:
            continue  # separating fast: the hysteresis term cancels the force
        assert f @ n == pytest.approx(-y["f_normal"], rel=1e-9)  # pushes the rotor inwards
        assert f_t * y["slip_velocity"] <= 0.0
        assert abs(f_t) <= 0.3 * y["f_normal"] * (1 + 1e-12)
        assert y["heat_rate"] == pytest.approx(-f_t * y["slip_velocity"], rel=1e-9, abs=1e-12)
        if abs(y["slip_velocity"]) > 20 * TDB["friction_velocity_scale"]:
            assert abs(f_t) == pytest.approx(0.3 * y["f_normal"], rel=1e-9)
        # slip = tangential relative velocity + rotor surface speed (R_r = R_b - c_rb)
        r_r = TDB["bore_radius"] - TDB["clearance"]
        assert y["slip_velocity"] == pytest.approx(v @ t_ + u[4] * r_r, rel=1e-9, abs=1e-12)


def test_hertz_constant_and_line_contact_check():
    """K = 4/3 E* sqrt(R*) for the conformal journal; compare with Palmgren over L_b."""
    e_star = effective_modulus(210e9, 0.3)
    assert TDB["contact_modulus"] == pytest.approx(e_star, rel=1e-12)
    r_r = TDB["bore_radius"] - TDB["clearance"]
    assert r_r == pytest.approx(0.015, rel=1e-12)  # Table 1 R_r
    k = hertz_stiffness(e_star, rotor_radius=r_r, bore_radius=TDB["bore_radius"])
    assert k == pytest.approx(1.049e11, rel=1e-3)
    for f in (3e3, 5e3, 1e4):
        d = (f / k) ** (2 / 3)
        f_line = palmgren_line_contact_force(d, length=TDB["bearing_length"])
        assert f_line == pytest.approx(f, rel=0.16)
    d1 = (1e3 / k) ** (2 / 3)  # at 1 kN the point law is softer (documented 1.47 in deflection)
    assert 1.4 < d1 / (3.84e-5 * 1e3**0.9 / 10**0.8 * 1e-3) < 1.55


def test_hysteresis_factor_and_errors():
    assert hysteresis_factor(1.0) == 0.0
    assert hysteresis_factor(0.5, model="gonthier") == pytest.approx(1.5)
    with pytest.raises(ComponentError, match="restitution"):
        hysteresis_factor(1.2)
    with pytest.raises(ComponentError, match="hysteresis"):
        tdb(hysteresis="bogus")
    with pytest.raises(ComponentError, match="race"):
        tdb(race="spinning")
    with pytest.raises(ComponentError, match="restitution"):
        tdb(parameters={"restitution": 0.0})
