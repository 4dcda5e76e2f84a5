"""Reduced rotating-frame model and the multiple-shooting actuation schedule."""

import math

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.optimization.verify import fig9_actuation_problem
from rotorcosim.optimization.actuation import (Actuation, assess_actuation, contact_free_orbit,
                                               )
from rotorcosim.optimization.schedule import (Schedule, ScheduleOptions, optimize_schedule,
                                              reduced_model, simulate_schedule, trapped_state)
from rotorcosim.optimization.verify import (scenario_with_events, verify_actuation,
                                            verify_events)

SMALL = ScheduleOptions(horizon=0.01, intervals=10, segments=2, substeps=40)


@pytest.fixture(scope="module")
def ap():
    return fig9_actuation_problem()


@pytest.fixture(scope="module")
def model(ap):
    return reduced_model(ap)


def test_rk4_of_the_reduced_model_converges_with_order_four(ap, model):
    """Contact-free flight from a perturbed orbit A: the error slope of the RK4 steps is 4."""
    w = contact_free_orbit(ap)
    x0 = np.zeros(13)
    x0[0], x0[1], x0[6], x0[8] = w.real, w.imag, 0.05, 0.02
    steps = (4e-5, 2e-5, 1e-5, 5e-6, 2.5e-6)
    g = [simulate_schedule(model, Actuation(), horizon=2e-3, x0=x0, step=h, samples=10)[2][-1]
         for h in steps]
    err = np.abs(np.array(g[:-1]) - g[-1])
    slope = np.polyfit(np.log(steps[:-1]), np.log(err), 1)[0]
    assert slope == pytest.approx(4.0, abs=0.15)


def test_trapped_state_is_the_steady_rub_and_is_stable(ap, model):
    """The rotating-frame dynamics and the static balance give the same C1; its linearization
    is stable (trapped), an independent check of the d tau / d theta criterion."""
    import casadi as ca

    x0 = trapped_state(model)
    c1 = max(assess_actuation(ap, Actuation(), bounce=False).trapped_rubs,
             key=lambda e: e.contact_force_N)
    f = float(model.outputs(x0)[0])
    assert f == pytest.approx(c1.contact_force_N, rel=5e-3)  # the Z(r) fit: < 0.4 %
    X = ca.SX.sym("X", 13)
    J = np.asarray(ca.Function("J", [X], [ca.jacobian(model.ode(X, ca.DM.zeros(4)), X)])(x0))
    lam = np.linalg.eigvals(J[:12, :12])
    assert np.max(lam.real) < 0.0
    assert model.amb_fit_error < 5e-3


def test_reduced_model_transient_matches_the_cosimulation(model):
    """The paper's Fig. 9 actuation (0.1 mm at 7 pi / 6): contact impulse of the recovery."""
    act = Actuation(1e-4, 7 * math.pi / 6)
    t, f, _ = simulate_schedule(model, act, horizon=0.05)
    impulse = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))
    v = verify_actuation(act)
    assert v.recovered and f[-1] == 0.0
    assert impulse == pytest.approx(v.contact_impulse_Ns, rel=0.2)


def test_schedule_events_and_export():
    s = Schedule(0.15, 1e-3, 5e-4, 5e-3, (1e-4, 6e-5), (3.7, 3.6))
    ev = s.events()
    assert [e["time"] for e in ev] == [0.15, 0.155]
    assert ev[0]["set"]["tdb.whirl_start_time"] == pytest.approx(0.151)
    assert ev[0]["set"]["tdb.whirl_ramp_time"] == 5e-4
    assert ev[1]["set"]["tdb.whirl_amplitude"] == 6e-5
    text = scenario_with_events("fig9", ev)
    assert text.count("[[events]]") == 2
    with pytest.raises(ComponentError, match="phases"):
        Schedule(0.15, 0.0, 1e-3, 5e-3, (1e-4,), (1.0, 2.0))
    with pytest.raises(ComponentError, match="RK4 step"):
        ScheduleOptions(horizon=0.012, intervals=12, substeps=20)
    with pytest.raises(ComponentError, match="multiple"):
        ScheduleOptions(intervals=30, segments=4)


@pytest.mark.slow
def test_optimized_schedule_cuts_the_impulse_and_recovers_in_cosimulation(ap):
    r = optimize_schedule(ap, options=SMALL)
    assert all(s.success for s in r.starts) and len(r.starts) == 2
    assert all(s.iterations > 0 and s.wall_time_s > 0 for s in r.starts)
    # both starts reach the same optimum
    assert r.starts[0].objective == pytest.approx(r.starts[1].objective, rel=1e-4)
    assert r.contact_impulse_Ns < 0.6 * r.passive_impulse_Ns
    assert r.final_assessment.recovers
    s = r.schedule
    assert all(a <= ap.max_whirl_amplitude * (1 + 1e-6) for a in s.whirl_amplitudes)
    assert SMALL.min_ramp <= s.ramp_time and 0.0 <= s.start_delay <= SMALL.max_delay
    text = scenario_with_events("fig9", s.events())
    v = verify_events(text, actuation_time=s.decision_time, horizon=SMALL.horizon)
    assert v.recovered
    # the reduced model's impulse over the horizon against the FMUs'
    assert r.contact_impulse_Ns == pytest.approx(v.contact_impulse_horizon_Ns, rel=0.2)


def test_base_servo_in_the_rotating_frame_has_the_coupling_gain(ap, model):
    """w_c = H_c(Omega) a is the servo's synchronous steady state (no contact)."""
    a = 1e-4 * np.exp(2.0j)
    wc = ap.drive.coupling_gain * a
    x = np.zeros(13)
    x[4], x[5] = wc.real, wc.imag
    xdot = np.asarray(model.ode(x, [a.real, a.imag, 0.0, 0.0])).ravel()
    assert np.max(np.abs(xdot[10:12])) < 1e-9 * ap.problem.speed**2 * 1e-4
    assert abs(ap.drive.coupling_gain) == pytest.approx(0.98887, abs=1e-5)
