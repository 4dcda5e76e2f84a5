"""Co-simulation of Fig. 9 against its monolithic reference on the passive phase (0-0.15 s).

The reference composes the same models/ equations into one model and integrates it
with CVODES; the co-simulation runs the FMUs with the scenario's master (Jacobi with
first-order input extrapolation), so the orbit error is the coupling error: below
1 % of c_rb at the default step, and second order in the step.
"""

import numpy as np
import pytest

from rotorcosim.cosim.reference import run_reference
from rotorcosim.cosim.run import execute_scenario
from rotorcosim.cosim.scenario import parse_scenario
from rotorcosim.cosim.loading import load_scenario

C_RB = 5e-4
STEPS = (1e-5, 5e-6, 2.5e-6)


def passive_text():
    text = load_scenario("fig9").text.replace("stop_time = 0.3", "stop_time = 0.15")
    i, j = text.index("[[events]]"), text.index("[initial]")
    return text[:i] + text[j:]  # no actuation in the passive phase


@pytest.fixture(scope="module")
def errors():
    text = passive_text()
    ref = run_reference(parse_scenario(text, origin="fig9-passive"), rtol=1e-9, atol=1e-13)
    out = []
    for h in STEPS:
        res = execute_scenario(parse_scenario(text.replace("step = 1e-5", f"step = {h!r}"),
                                              origin="fig9-passive"), quiet=True)
        np.testing.assert_allclose(res.time, ref.time, rtol=0, atol=1e-12)  # 1e-5 s grid
        ex = res["rotor.x_tdb"] - ref["rotor.x_tdb"]
        ey = res["rotor.y_tdb"] - ref["rotor.y_tdb"]
        out.append(float(np.sqrt(np.mean(ex**2 + ey**2))) / C_RB)
    return out


@pytest.mark.slow
def test_orbit_error_below_one_percent_of_the_clearance_at_the_default_step(errors):
    assert load_scenario("fig9").experiment.step == STEPS[0]
    assert errors[0] < 0.01


@pytest.mark.slow
def test_orbit_error_is_second_order_in_the_step(errors):
    slope = np.polyfit(np.log(STEPS), np.log(errors), 1)[0]
    assert 1.8 < slope < 2.2, (slope, errors)
