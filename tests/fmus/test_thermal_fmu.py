"""The thermal-bend and rub components as FMI 2.0 Co-Simulation FMUs (fmpy)."""

from __future__ import annotations

import numpy as np
import pytest

from rotorcosim.models.thermal.component import thermal_bend
from rotorcosim.models.thermal.realization import build_realization
from rotorcosim.models.thermal.rub import rub_heat
from rotorcosim.models.thermal.section import ThermalSection


@pytest.fixture(scope="module")
def fmus(fmu_cache):
    from rotorcosim.fmus import build_fmu

    return {"thermal": build_fmu(thermal_bend(n_modes=24)), "rub": build_fmu(rub_heat())}


def test_fmus_validate(fmus):
    from rotorcosim.fmus.validate import validate

    for path in fmus.values():
        assert validate(path) == []


def test_thermal_fmu_step_response_matches_the_realization(fmus):
    """Constant heat at a fixed rotor-frame angle (speed 0): psi(t) = W sum r (e^{pt} - 1)/p."""
    from fmpy import simulate_fmu

    P, theta = 10.0, 0.5
    res = simulate_fmu(str(fmus["thermal"]), stop_time=40.0, output_interval=0.01,
                       start_values={"Q_dot": P, "theta_q": theta, "speed": 0.0},
                       output=["psi_u", "psi_v", "psi_x", "psi_y"])
    real = build_realization(ThermalSection.from_table1(), n_modes=24, n_elements=60)
    t = res["time"]
    step = np.sum(real.residues * np.expm1(np.outer(t, real.poles)) / real.poles, axis=1)
    expect = P * np.exp(1j * theta) * step
    psi = res["psi_u"] + 1j * res["psi_v"]
    assert np.max(np.abs(psi - expect)) < 1e-6 * np.max(np.abs(expect))
    assert np.allclose(res["psi_x"] + 1j * res["psi_y"], psi, rtol=0, atol=1e-15)
    # after 40 s (8 slow time constants) it is at the steady bend Hw(0) P
    assert abs(psi[-1] / (real.dc_gain() * P * np.exp(1j * theta)) - 1) < 1e-3
