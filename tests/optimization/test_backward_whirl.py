"""Dry-friction backward whirl of a rigid rotor in the TDB (paper eq 46-47).

Rolling kinematics: the journal (radius ``R_r = R_b - c_rb``) rolls inside the
bore when the contact point has no slip. With the rotor spinning at ``Omega``
and its centre moving on a circle of radius ``rho_rel = c_rb + delta`` about
the ring centre (``delta`` the contact deflection), no slip needs::

    rho_rel * omega_w + Omega * R_r = 0   ->   omega_w = -(R_r / (c_rb + delta)) Omega

(backward), i.e. eq 46 with ``R_r`` for ``R_b`` and the deflected clearance:
29.3 Omega here against eq 46's 31 Omega. The contact force carries the
whirl, ``f_c = m_r rho omega_w^2`` with ``rho`` the rotor orbit radius
(clearance + contact deflection + mount deflection), close to eq 47.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.models.bearings.tdb import contact_stiffness
from rotorcosim.models.table1 import table1_parameters

from hybrid_support import HybridRun
from hybrid_support import M_R, rotor_on_tdb

TDB = table1_parameters("tdb")


def test_high_friction_rub_becomes_rolling_backward_whirl():
    omega = 50.0  # low speed keeps the whirl (1.5 krad/s) and the force (4 kN) moderate
    sys = rotor_on_tdb(speed=omega, tdb_parameters={"friction_coefficient": 0.3, "gravity": 0.0})
    # rotor touching the TDB at +x, moving backward (clockwise) at 0.3 m/s
    x0 = sys.start_vector({"rotor.pos_x": TDB["clearance"], "rotor.vel_y": -0.3})
    t, x, y = HybridRun(sys, 1e-6, block=20).run(0.03, x0=x0)
    idx = {k: sys.index("states", k) for k in ("rotor.pos_x", "rotor.pos_y", "tdb.ring_x",
                                                "tdb.ring_y")}
    rx, ry = x[:, idx["rotor.pos_x"]], x[:, idx["rotor.pos_y"]]
    dx, dy = rx - x[:, idx["tdb.ring_x"]], ry - x[:, idx["tdb.ring_y"]]
    late = t > 0.02
    phase = np.unwrap(np.arctan2(dy, dx))
    w_whirl = np.polyfit(t[late], phase[late], 1)[0]
    fn = y[late, sys.index("outputs", "tdb.f_normal")]
    slip = y[late, sys.index("outputs", "tdb.slip_velocity")]
    assert np.min(y[late, sys.index("outputs", "tdb.contact")]) == 1.0  # continuous contact

    r_b, c_rb = TDB["bore_radius"], TDB["clearance"]
    r_r = r_b - c_rb
    assert w_whirl < 0, "backward whirl"
    # eq 46 (R_b / c_rb) Omega within 15 %
    assert abs(w_whirl) == pytest.approx(r_b / c_rb * omega, rel=0.15)
    # the rolling value with the deflected clearance, to the friction regularization
    k = contact_stiffness(TDB)
    delta = (fn.mean() / k) ** (2 / 3)
    assert abs(w_whirl) == pytest.approx(r_r / (c_rb + delta) * omega, rel=2e-3)
    assert np.max(np.abs(slip)) < 0.1 * omega * r_r  # (nearly) pure rolling
    # force: centripetal force of the orbit, and of the order of eq 47
    rho = np.hypot(rx[late], ry[late]).mean()
    assert fn.mean() == pytest.approx(M_R * rho * w_whirl**2, rel=1e-3)
    eq47 = M_R * c_rb * (r_b / c_rb) ** 2 * omega**2
    assert fn.mean() == pytest.approx(eq47, rel=0.3)
    # the whirl at the paper's 1000 rad/s would need eq 47's force: far beyond the TDB
    assert M_R * c_rb * (r_b / c_rb * 1000.0) ** 2 > 1e6
