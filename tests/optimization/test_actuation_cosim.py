"""Optimized actuation exported as scenario events and verified by co-simulating the FMUs."""

import math
import tomllib

import numpy as np
import pytest

from rotorcosim.cosim.run import execute_scenario
from rotorcosim.cosim.scenario import parse_scenario
from rotorcosim.optimization.verify import fig9_actuation_problem
from rotorcosim.optimization.actuation import (Actuation, ActuationOptions, contact_free_orbit,
                                               optimize_actuation)
from rotorcosim.optimization.verify import (actuation_scenario, compare_sweep,
                                            problem_from_scenario, verify_actuation)

FAST = ActuationOptions(phase_starts=4)


@pytest.fixture(scope="module")
def ap():
    return fig9_actuation_problem()


@pytest.fixture(scope="module")
def tdb_opt(ap):
    return optimize_actuation(ap, actuators="tdb", options=FAST)


def test_problem_is_read_from_the_scenario(ap):
    p = ap.problem
    assert (p.m_r, p.e, p.speed, p.c_rb, p.mu, p.c_ra) == (3.25, 1.5e-4, 1000.0, 5e-4, 0.05, 8e-4)
    assert ap.amb.model == "describing-function" and ap.variant == "refined"
    text = actuation_scenario(Actuation(), "fig9").replace("speed = 1000.0", "speed = 900.0")
    assert "speed = 900.0" in text
    other = problem_from_scenario(parse_scenario(text), amb_model="linear")
    assert other.problem.speed == 900.0 and other.amb.speed == 900.0
    assert other.amb.model == "linear"


@pytest.mark.slow
def test_exported_scenario_holds_the_optimized_events(tdb_opt):
    text = actuation_scenario(tdb_opt.actuation)
    data = tomllib.loads(text)
    sets = [ev["set"] for ev in data["events"]]
    assert len(sets) == 1 and data["events"][0]["time"] == 0.15
    assert sets[0]["tdb.whirl_amplitude"] == tdb_opt.actuation.whirl_amplitude
    assert sets[0]["tdb.whirl_phase"] == tdb_opt.actuation.whirl_phase
    assert sets[0]["amb.controller.counter_force_amplitude"] == 0.0
    parse_scenario(text)  # valid


def test_optimized_tdb_whirl_recovers_in_cosimulation(ap, tdb_opt):
    a = tdb_opt.actuation
    assert tdb_opt.predicted_recovery
    assert 0 < a.whirl_amplitude <= ap.max_whirl_amplitude
    text = actuation_scenario(a)
    res = execute_scenario(parse_scenario(text, origin="optimized.toml"), quiet=True)
    t, f = res.time, res["tdb.f_normal"]
    assert np.all(f[t > 0.25] == 0.0)          # recovered: no contact in the last 0.05 s
    assert np.mean(f[(t > 0.1) & (t < 0.15)] > 0) == 1.0  # it was a trapped rub before
    # the co-simulated contact-free orbit is the formulation's orbit A under the whirl
    w = (res["rotor.x_tdb"] + 1j * res["rotor.y_tdb"]) * np.exp(-1j * res["rotor.angle"])
    w_cosim = np.mean(w[t > 0.25])
    w_pred = contact_free_orbit(ap, a)
    assert abs(w_cosim - w_pred) < 0.05 * abs(w_pred)


@pytest.mark.slow
def test_optimized_counter_force_recovers_in_cosimulation(ap):
    r = optimize_actuation(ap, actuators="amb", options=FAST)
    a = r.actuation
    assert a.whirl_amplitude == 0.0 and 0 < a.counter_force < ap.max_counter_force
    assert r.assessment.amb_current_budget_N <= ap.limits.amb_force
    v = verify_actuation(a)
    assert v.status == "complete" and v.recovered and v.contact_fraction_final == 0.0


@pytest.mark.slow
def test_combined_actuation_recovers_in_cosimulation(ap):
    r = optimize_actuation(ap, actuators="both", options=ActuationOptions(phase_starts=3,
                                                                          weights=(1.0, 100.0)))
    a = r.actuation
    assert a.whirl_amplitude > 0.2 * ap.max_whirl_amplitude and a.counter_force > 30.0
    # each alone at these amplitudes would not suffice: the prediction needs both
    from rotorcosim.optimization.actuation import assess_actuation

    assert not assess_actuation(ap, Actuation(a.whirl_amplitude, a.whirl_phase)).recovers
    assert not assess_actuation(ap, Actuation(counter_force=a.counter_force,
                                              counter_phase=a.counter_phase)).recovers
    v = verify_actuation(a)
    assert v.recovered


@pytest.mark.slow
def test_prediction_agrees_with_cosimulation_over_whirl_phase(ap):
    """8 phases at 0.075 mm: the steady-state prediction against the FMU co-simulation."""
    phases = np.arange(8) * math.pi / 4
    c = compare_sweep([7.5e-5], phases, kind="tdb", problem=ap)
    assert c.predicted.shape == (1, 8)
    assert c.agreement >= 7 / 8, (c.predicted, c.cosimulated)
    assert c.cosimulated.any() and not c.cosimulated.all()  # phase matters
