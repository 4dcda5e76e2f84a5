"""TDB FMU: validation and a standalone fmpy run against the component."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu

from rotorcosim.fmus import build_fmu
from rotorcosim.fmus.validate import validate
from rotorcosim.models.bearings.tdb import tdb
from rotorcosim.models.table1 import table1_parameters

from hybrid_support import HybridRun

TDB = table1_parameters("tdb")


@pytest.fixture(scope="module")
def tdb_component():
    return tdb()


@pytest.fixture(scope="module")
def tdb_fmu(tdb_component):
    return build_fmu(tdb_component, n_substeps=10)


def test_tdb_fmu_validates(tdb_fmu):
    assert validate(tdb_fmu) == []


def test_tdb_fmu_standalone_matches_the_component(tdb_fmu, tdb_component):
    """Rotor held in contact at 1000 rad/s plus a whirl command: fmpy vs the same RK4 in Python."""
    inputs = {"x_r": TDB["clearance"] + 1e-5, "vy_r": 0.2, "speed": 1000.0, "xc_cmd": 2e-5}
    par = {"whirl_amplitude": 3e-5, "whirl_frequency_offset": -2000.0, "whirl_ramp_time": 0.0}
    res = simulate_fmu(str(tdb_fmu), stop_time=5e-3, output_interval=1e-5,
                       start_values={**inputs, **par},
                       output=["f_normal", "fx", "x_b", "xc", "heat_rate", "gap"])
    c = tdb_component
    t, _, y = HybridRun(c, 1e-6, block=10, parameters=par).run(5e-3, u=c.input_vector(inputs))
    assert np.allclose(res["time"], t, atol=1e-12)
    for name in ("f_normal", "fx", "x_b", "xc", "heat_rate", "gap"):
        ref = y[:, c.index("outputs", name)]
        scale = np.max(np.abs(ref))
        assert scale > 0
        assert np.max(np.abs(res[name] - ref)) < 1e-8 * scale, name
    assert res["f_normal"][-1] > 100.0  # a real contact was simulated
