"""Checks of the bearing-test helpers (tests/hybrid_support.py): exact free fall,
fourth-order RK4 that matches CVODES, sampled-data poles of a known loop."""

from __future__ import annotations

import numpy as np

from rotorcosim.models.component import ComponentBuilder
from rotorcosim.models.simulate import simulate

from hybrid_support import HybridRun, rigid_rotor, sampled_poles


def test_rigid_rotor_free_fall_is_exact_with_rk4():
    """RK4 integrates a constant acceleration exactly: y = -g t^2 / 2."""
    rot = rigid_rotor(gravity=9.81)
    run = HybridRun(rot, 1e-4, block=10)
    t, x, _ = run.run(0.05)
    assert np.allclose(x[:, 1], -0.5 * 9.81 * t**2, rtol=1e-12, atol=1e-15)


def test_rk4_runner_has_fourth_order_and_matches_cvodes():
    """Unbalance-driven rotor on a spring: RK4 error slope ~4; agreement with CVODES."""
    from rotorcosim.models.compose import compose

    b = ComponentBuilder("spring")
    k = b.parameter("k", 2.925e5, unit="N/m")
    xr = b.input("x", unit="m")
    yr = b.input("y", unit="m")
    b.output("fx", -k * xr, unit="N")
    b.output("fy", -k * yr, unit="N")
    sys = compose("sys", {"rotor": rigid_rotor(speed=400.0, eccentricity=1e-4),
                          "spring": b.build()},
                  [("rotor.x_amb", "spring.x"), ("rotor.y_amb", "spring.y"),
                   ("spring.fx", "rotor.fx_amb"), ("spring.fy", "rotor.fy_amb")])
    t_end = 0.02
    ref = simulate(sys, np.array([0.0, t_end]), rtol=1e-12, atol=1e-16)
    x_ref = ref.x[-1, 0]
    steps = np.array([1e-3, 5e-4, 2.5e-4])
    errs = []
    for h in steps:
        _, x, _ = HybridRun(sys, h, block=int(round(2e-3 / h))).run(t_end)
        errs.append(abs(x[-1, 0] - x_ref))
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert 3.7 < slope < 4.3, f"RK4 order {slope:.2f}"
    assert errs[-1] < 1e-4 * np.max(np.abs(ref.x[:, 0])) + 1e-12


def test_sampled_poles_of_a_pure_delay_integrator():
    """x' = u, u = -k x_k held: z = 1 - k Ts exactly."""
    b = ComponentBuilder("loop")
    kp = b.parameter("k", 100.0)
    ts = b.parameter("ts", 1e-3, unit="s")
    x = b.state("x")
    u = b.discrete_state("u")
    b.clock("ts")
    b.der(x, u + 0 * ts)
    b.update(u, -kp * x)
    b.output("y", x)
    s = sampled_poles(b.build())
    z = np.exp(s * 1e-3)
    assert z.shape == (1,) and abs(z[0] - 0.9) < 1e-12
