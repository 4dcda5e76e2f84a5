"""The drop scenarios with short settings: summary, energy balance, whirl, reference.

The builtin ``drop`` and ``drop_backward`` are run with the AMB power loss at
0.02 s instead of 0.1 s and a short stop time; the whirl detector is checked on
synthetic orbits first.
"""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from rotorcosim.cosim.reference import run_reference
from rotorcosim.cosim.run import execute_scenario
from rotorcosim.cosim.scenario import parse_scenario
from rotorcosim.studies.drop import (classify_whirl, energy_balance, rolling_ratio, summarize,
                                     whirl_series)
from rotorcosim.models.table1 import table1_parameters

DROP = 0.02
CLEARANCE = 5e-4


def _short(name: str, *, stop: float, step: str | None = None):
    text = (resources.files("rotorcosim.studies") / "scenarios" / f"{name}.toml").read_text()
    assert "time = 0.1\n" in text and "stop_time = 0.6\n" in text
    text = text.replace("time = 0.1\n", f"time = {DROP}\n").replace(
        "stop_time = 0.6\n", f"stop_time = {stop}\n")
    if step is not None:
        text = text.replace("step = 2e-6\n", f"step = {step}\n")
    return parse_scenario(text, origin=f"{name}.toml")


@pytest.fixture(scope="module")
def drop_run():
    return execute_scenario(_short("drop", stop=DROP + 0.05), quiet=True)


@pytest.fixture(scope="module")
def backward_run():
    return execute_scenario(_short("drop_backward", stop=DROP + 0.07), quiet=True)


def test_whirl_detection_on_synthetic_orbits():
    t = np.linspace(0.0, 0.1, 2001)
    speed = np.full(t.size, 10.0)
    back = whirl_series(t, np.cos(-620 * t), np.sin(-620 * t), 2 * speed)
    assert classify_whirl(back) == ("backward", pytest.approx(-31.0, rel=1e-9))
    fwd = whirl_series(t, 4e-4 * np.cos(1000 * t), 4e-4 * np.sin(1000 * t), 100 * speed,
                       contact=np.ones(t.size))
    assert classify_whirl(fwd) == ("forward", pytest.approx(1.0, rel=1e-9))
    # a rotor resting at the bottom of the clearance, bouncing a little: no whirl
    rng = np.random.default_rng(1)
    rest = whirl_series(t, 1e-6 * rng.standard_normal(t.size), -5e-4 + 1e-6 * np.sin(3e3 * t),
                        100 * speed)
    assert classify_whirl(rest) == ("none", None)
    # whirling out of contact does not count
    assert classify_whirl(whirl_series(t, np.cos(-620 * t), np.sin(-620 * t), speed,
                                       contact=np.zeros(t.size)))[0] == "none"
    assert rolling_ratio(0.0155, 5e-4) == pytest.approx(31.0)


def _summary(res):
    return summarize(res)


@pytest.mark.slow
def test_drop_summary_contact_spin_down_and_energy(drop_run):
    s = _summary(drop_run)
    assert s["drop_time_s"] == DROP
    assert [t["name"] for t in s["tdbs"]] == ["tdb1", "tdb2"]
    for t in s["tdbs"]:
        assert set(t) >= {"name", "peak_contact_force_N", "contact_fraction", "whirl_direction",
                          "whirl_frequency_ratio"}
        assert t["contact_fraction"] > 0.5 and t["peak_contact_force_N"] > 1e3
        assert t["whirl_direction"] in ("forward", "backward", "none")
    assert s["speed_initial_rad_s"] == 1000.0
    assert s["speed_final_rad_s"] < 0.95 * s["speed_initial_rad_s"]
    # the races spin up towards the rotor surface speed
    assert drop_run["tdb1.race_speed"][-1] > 500.0
    bal = s["energy_balance"]
    assert s["energy_dissipated_J"] > 10.0
    assert bal["max_relative_residual"] < 0.01


@pytest.mark.slow
def test_drop_backward_whirls_at_the_rolling_ratio(backward_run):
    s = _summary(backward_run)
    rolling = table1_parameters("tdb")["bore_radius"] / table1_parameters("tdb")["clearance"]
    backward = [t for t in s["tdbs"] if t["whirl_direction"] == "backward"]
    assert backward, s["tdbs"]
    for t in backward:
        assert abs(abs(t["whirl_frequency_ratio"]) / rolling - 1.0) < 0.2
        assert t["rolling_ratio_eq46"] == pytest.approx(-rolling)
    assert s["speed_final_rad_s"] < 0.2 * s["speed_initial_rad_s"]
    assert s["energy_balance"]["max_relative_residual"] < 0.01
    # the friction value is the documented one
    scn = parse_scenario(backward_run.metadata["scenario_text"], origin="drop_backward.toml")
    assert scn.components["tdb1"].parameters["friction_coefficient"] == \
        table1_parameters("two_plane")["backward_friction_coefficient"]


def test_energy_balance_arithmetic():
    class R(dict):
        time = np.array([0.0, 1.0])

    r = R({"r.kinetic_energy": np.array([10.0, 6.0]), "r.potential_energy": np.array([0.0, 1.0]),
           "r.energy_damping": np.array([0.0, 0.5]), "r.work_amb": np.array([0.0, 0.25]),
           "r.work_drive": np.array([0.0, 0.0]), "b.stored_energy": np.array([0.0, 1.0]),
           "b.energy_dissipated": np.array([0.0, 1.75]), "b.work_base": np.array([0.0, 0.0])})
    bal = energy_balance(r, rotor="r", tdbs=["b"], amb_stations=["amb"])
    # -4 + 1 + 1 stored, 2.25 dissipated, 0.25 work in: closes exactly
    assert bal["residual_J"] == pytest.approx(0.0, abs=1e-12)
    assert bal["dissipated_J"] == 2.25


@pytest.mark.slow
def test_drop_cosimulation_follows_the_monolithic_model():
    """Co-simulation against the monolithic model (one RK4 FMU, no coupling error).

    The rub after the drop is sensitive: a deviation grows about e-fold every 5 ms
    (README "Drop test"), so at a 2 us step the orbits agree within 1 % of the
    clearance for the first 20 ms after the drop (0.3-0.4 % measured; 1.3-1.9 % at
    30 ms, 24-42 % at 50 ms; at the scenario's 1 us: 0.3-0.5 % at 30 ms, 18-25 % at 50 ms).
    """
    window = 0.02
    scn = _short("drop", stop=DROP + window, step="2e-6")  # both at 2 us: a shorter test
    co = execute_scenario(scn, quiet=True)
    ref = run_reference(scn, method="fmu")
    np.testing.assert_allclose(co.time, ref.time, rtol=0, atol=1e-12)
    after = ref.time >= DROP
    for st in ("tdb", "tdb2"):
        d = np.hypot(co[f"rotor.x_{st}"] - ref[f"rotor.x_{st}"],
                     co[f"rotor.y_{st}"] - ref[f"rotor.y_{st}"])
        assert d[after].max() < 0.01 * CLEARANCE
    # both TDBs are hit in the window, and the speed follows
    assert ref["tdb1.f_normal"].max() > 1e3 and ref["tdb2.f_normal"].max() > 1e3
    assert co["rotor.speed_out"][-1] == pytest.approx(ref["rotor.speed_out"][-1], rel=1e-3)
