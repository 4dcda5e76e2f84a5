"""Rotor FMUs: builtin rotors validate; the steady state of a small reduced FE rotor FMU
equals G_R(i Omega) F (eq 39) evaluated directly."""

import numpy as np
import pytest
from fmpy import simulate_fmu

from rotorcosim.fmus import build_fmu
from rotorcosim.fmus.validate import validate
from rotorcosim.models.rotor.component import rotor_fe_component
from rotorcosim.models.rotor.reduction import modal_reduction
from rotorcosim.models.rotor.response import receptance
from rotorcosim.models.rotor.table1 import rotor, rotor_fe, table1_rotor


@pytest.mark.parametrize("factory", [rotor, rotor_fe])
def test_builtin_rotor_fmus_validate(factory):
    path = build_fmu(factory(), n_substeps=10)
    assert validate(path) == []


def test_reduced_rotor_fmu_steady_state_equals_receptance():
    # small model: the levitated Table 1 rotor, 5 modes + static correction per plane
    r = table1_rotor(amb="linear")
    red = modal_reduction(r, cutoff=2e4, correction_stations=["tdb"])
    assert red.n <= 14
    comp = rotor_fe_component(red, name="rotor_fe_small", stations=["amb", "tdb"])
    W, dt = 1000.0, 1e-4
    h_max = 2.5 / np.max(red.basis_frequencies)  # RK4 stability (|w h| < 2.78)
    n_sub = int(np.ceil(dt / h_max))
    path = build_fmu(comp, n_substeps=n_sub)
    res = simulate_fmu(str(path), stop_time=0.26, output_interval=dt,
                       start_values={"gravity": 0.0, "speed": W},
                       output=["x_amb", "y_amb", "x_tdb", "y_tdb"])
    t = res["time"]
    last = t >= 0.25 - 1e-12
    R = receptance(red, 1j * W, speed=W) @ r.unbalance_load(W)
    for st in ("amb", "tdb"):
        for axis in ("x", "y"):
            A = R[r.dof(st, axis)]
            want = np.real(A * np.exp(1j * W * t[last]))
            err = np.max(np.abs(res[f"{axis}_{st}"][last] - want)) / abs(A)
            assert err < 1e-5, (st, axis, err)
