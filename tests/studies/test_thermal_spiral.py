"""Cross-method: time-domain thermal spiral vs the dominant closed-loop pole.

The package's Table 1 FE rotor (models/rotor, 4 modes below 10 krad/s), the rub
heat source (intermittent contact, the nonlinear max(delta, 0)) and the
thermal-bend component are composed into one component and integrated with
RK4; the growth and drift rates of the rotor-frame bend psi(t) are fitted and
compared with the root of L(s) = 1 of the frequency-domain loop built on the
same reduced rotor (eq 41-43).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from rotorcosim.models.compose import compose
from rotorcosim.models.rotor.component import rotor_fe_component
from rotorcosim.models.rotor.reduction import modal_reduction
from rotorcosim.models.rotor.table1 import table1_rotor
from rotorcosim.models.simulate import rk4_step_function
from rotorcosim.models.thermal.component import thermal_bend
from rotorcosim.models.thermal.fe_rotor import FERotorBend
from rotorcosim.models.thermal.rub import rub_heat
from rotorcosim.optimization.thermal_stability import dominant_pole, example_loop

SPEED = 1000.0


@pytest.fixture(scope="module")
def setup():
    red = modal_reduction(table1_rotor(amb="linear"), cutoff=1e4, static_correction=False)
    rot = rotor_fe_component(red, stations=["seal"], bend_station="seal", speed=SPEED,
                             gravity=0.0)
    sysc = compose("spiral", {"rotor": rot, "rub": rub_heat(), "thermal": thermal_bend(n_modes=16)},
                   [("rotor.x_seal", "rub.x"), ("rotor.y_seal", "rub.y"),
                    ("rotor.vx_seal", "rub.vx"), ("rotor.vy_seal", "rub.vy"),
                    ("rub.Q_dot", "thermal.Q_dot"), ("rub.theta_q", "thermal.theta_q"),
                    ("thermal.psi_u", "rotor.psi_u"), ("thermal.psi_v", "rotor.psi_v")])
    return red, sysc


def _simulate(sysc, k, *, dt=5e-5, t_end=8.0, every=200):
    p = sysc.parameter_vector({"rotor.unbalance_eccentricity": 0.0, "rub.k_seal": k,
                               "rub.speed": SPEED, "thermal.speed": SPEED,
                               "thermal.heat_arc": 0.2618})
    step = rk4_step_function(sysc)
    x, t = ca.MX.sym("x", sysc.n_x), ca.MX.sym("t")
    u0 = np.zeros(sysc.n_u)
    xn = step(t, x, ca.DM.zeros(0, 1), u0, u0, p, dt)
    F = ca.Function("F", [ca.vertcat(t, x)], [ca.vertcat(t + dt, xn)])
    block = F.mapaccum("block", every)
    z = ca.MX.sym("z", sysc.n_x + 1)
    G = ca.Function("G", [z], [block(z)[:, -1]]).mapaccum("run", int(round(t_end / dt / every)))
    x0 = sysc.start_vector()
    x0[sysc.index("states", "thermal.bend_u[0]")] = 1e-5       # an initial bend
    traj = np.array(G(np.r_[0.0, x0]))
    ts, X = traj[0], traj[1:]
    iu = [sysc.index("states", f"thermal.bend_u[{m}]") for m in range(16)]
    iv = [sysc.index("states", f"thermal.bend_v[{m}]") for m in range(16)]
    psi = X[iu].sum(axis=0) + 1j * X[iv].sum(axis=0)
    w = ts >= 3.0
    A = np.vstack([np.ones(w.sum()), ts[w]]).T
    growth = np.linalg.lstsq(A, np.log(np.abs(psi[w])), rcond=None)[0][1]
    drift = np.linalg.lstsq(A, np.unwrap(np.angle(psi[w])), rcond=None)[0][1]
    return growth, drift


@pytest.mark.slow
@pytest.mark.parametrize("k", [2e6, 8e6])
def test_time_domain_spiral_matches_dominant_pole(setup, k):
    red, sysc = setup
    loop = example_loop(stiffness=k).replace(rotor=FERotorBend(red, "seal"))
    pole = dominant_pole(loop, SPEED)
    growth, drift = _simulate(sysc, k)
    assert np.sign(growth) == np.sign(pole.growth_rate)
    assert growth == pytest.approx(pole.growth_rate, rel=1e-2, abs=2e-3)
    assert drift == pytest.approx(pole.spiral_rate, rel=3e-2, abs=2e-3)
