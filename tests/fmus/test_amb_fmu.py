"""AMB FMUs (controller, actuator, composed amb): validation and standalone fmpy runs."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from rotorcosim.fmus import build_fmu
from rotorcosim.fmus.validate import validate
from rotorcosim.models.bearings.amb import amb
from rotorcosim.models.bearings.amb_actuator import amb_actuator
from rotorcosim.models.bearings.amb_controller import amb_controller

from hybrid_support import HybridRun

FACTORIES = {"amb_controller": amb_controller, "amb_actuator": amb_actuator, "amb": amb}


@pytest.fixture(scope="module")
def built():
    out = {}
    for name, factory in FACTORIES.items():
        comp = factory()
        out[name] = (comp, build_fmu(comp, n_substeps=10))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", list(FACTORIES))
def test_amb_fmus_validate(built, name):
    comp, path = built[name]
    assert validate(path) == []
    md = read_model_description(str(path))
    v = {x.name: x for x in md.modelVariables}
    if name != "amb_actuator":
        tunable = "counter_force_phase" if name == "amb_controller" else "controller.counter_force_phase"
        assert v[tunable].variability == "tunable"


@pytest.mark.parametrize("name,inputs,outputs", [
    ("amb_controller", {"x_meas": 1e-4, "y_meas": -5e-5, "angle": 0.3}, ["ix_ref", "iy_ref"]),
    ("amb_actuator", {"ix_ref": 2.0, "iy_ref": -1.0, "x_r": 2e-4, "y_r": 1e-4},
     ["fx", "fy", "ix"]),
    ("amb", {"x_r": 1e-4, "y_r": 2e-5, "angle": 1.0}, ["fx", "fy", "ix_ref", "i_px"]),
])
def test_amb_fmu_standalone_matches_the_component(built, name, inputs, outputs):
    """fmpy run with constant inputs vs the component under the same RK4 and tick order."""
    comp, path = built[name]
    par = {"counter_force_amplitude": 50.0} if name == "amb_controller" else {}
    res = simulate_fmu(str(path), stop_time=3e-3, output_interval=1e-5,
                       start_values={**inputs, **par}, output=outputs)
    h = 1e-6
    run = HybridRun(comp, h, block=10, parameters=par)
    t, _, y = run.run(3e-3, u=comp.input_vector(inputs))
    if comp.clock is not None:  # the runner records once per tick: compare there
        grid = np.rint(t / 1e-5).astype(int)
        fm = {k: res[k][grid] for k in outputs}
    else:
        assert np.allclose(res["time"], t, atol=1e-12)
        fm = {k: res[k] for k in outputs}
    for k in outputs:
        ref = y[:, comp.index("outputs", k)]
        scale = np.max(np.abs(ref))
        assert scale > 0, k
        assert np.max(np.abs(fm[k] - ref)) < 1e-8 * scale, k
