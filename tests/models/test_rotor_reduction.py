"""Modal reduction: reduced vs full Table 1 rotor (frequencies, step and unbalance response)."""

import numpy as np
import pytest
import scipy.linalg as sla

from rotorcosim.models.component import ComponentError
from rotorcosim.models.rotor.component import rotor_fe_component
from rotorcosim.models.rotor.modal import campbell, modal_analysis
from rotorcosim.models.rotor.reduction import modal_reduction
from rotorcosim.models.rotor.response import unbalance_response
from rotorcosim.models.rotor.table1 import table1_rotor
from rotorcosim.models.simulate import simulate

CUTOFF = 2e4


@pytest.fixture(scope="module")
def rotor():
    return table1_rotor(amb="linear")


@pytest.fixture(scope="module")
def reduced(rotor):
    return modal_reduction(rotor, cutoff=CUTOFF, bend_station="seal")


def test_reduced_model_is_small_and_keeps_modes_below_cutoff(rotor, reduced):
    assert reduced.kind == "reduced"
    assert reduced.n < rotor.system().n / 5
    np.testing.assert_allclose(reduced.M, np.eye(reduced.n), atol=1e-10)
    np.testing.assert_allclose(reduced.G, -reduced.G.T, atol=0)
    for speed in (0.0, 500.0, 1000.0):
        full = modal_analysis(rotor, speed)
        red = modal_analysis(reduced, speed)
        below = full.frequencies < 0.9 * CUTOFF
        k = int(below.sum())
        assert k >= 8  # rigid bounce + conical and three bending modes, each forward/backward
        # measured: <= 3.3e-7 (damped frequencies; C_B couples kept and truncated modes)
        np.testing.assert_allclose(red.frequencies[:k], full.frequencies[:k], rtol=1e-5)
        np.testing.assert_allclose(red.damping_ratios[:k], full.damping_ratios[:k], rtol=2e-3,
                                   atol=1e-6)
        assert red.whirl[:k] == full.whirl[:k] or speed == 0.0


def test_campbell_diagram_of_reduced_model(rotor, reduced):
    speeds = np.linspace(0.0, 1000.0, 6)
    a = campbell(rotor, speeds, n_modes=6)
    b = campbell(reduced, speeds, n_modes=6)
    np.testing.assert_allclose(b.frequencies, a.frequencies, rtol=1e-5)  # measured 3.9e-6


def _step_response(sys_, F, t, speed, out):
    """Exact response from rest to a constant force (state-space eigen-decomposition)."""
    M, C, K = sys_.matrices(speed)
    n = sys_.n
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    b = np.r_[np.zeros(n), np.linalg.solve(M, sys_.T.T @ F)]
    lam, V = sla.eig(A)
    c = np.linalg.solve(V, b)
    X = np.array([(V @ (c * np.expm1(lam * tt) / lam)).real for tt in t])
    return X[:, :n] @ (out @ sys_.T).T


@pytest.mark.slow
def test_step_load_reduced_component_vs_full_model(rotor, reduced):
    """100 N step at the TDB: reduced component (CVODES) against the exact full-model response."""
    stations = ["amb", "tdb", "seal"]
    t = np.linspace(0.0, 0.03, 61)
    F = np.zeros(rotor.n_dof)
    F[rotor.dof("tdb", "x")] = 100.0
    full = _step_response(rotor.system(), F, t, 1000.0, rotor.station_matrix(stations))
    comp = rotor_fe_component(reduced, stations=stations)
    sim = simulate(comp, t, parameters={"gravity": 0.0, "unbalance_eccentricity": 0.0},
                   inputs={"fx_tdb": 100.0}, rtol=1e-8, atol=1e-14)
    got = np.column_stack([sim.output(f"{a}_{s}") for s in stations for a in ("x", "y")])
    err = np.max(np.abs(got - full)) / np.max(np.abs(full))
    assert err < 1e-2, err  # measured 8.5e-5


def test_unbalance_response_reduced_vs_full(rotor, reduced):
    speeds = np.linspace(50.0, 1500.0, 60)
    a = unbalance_response(rotor, speeds)
    b = unbalance_response(reduced, speeds)
    assert np.max(np.abs(b.X - a.X) / np.abs(a.X)) < 1e-2  # measured 1.5e-8
    plain = unbalance_response(modal_reduction(rotor, cutoff=CUTOFF, static_correction=False),
                               speeds)
    assert np.max(np.abs(plain.X - a.X) / np.abs(a.X)) < 1e-2  # measured 4.2e-4


def test_reduction_errors():
    r = table1_rotor()
    with pytest.raises(ComponentError, match="cutoff"):
        modal_reduction(r, cutoff=-1.0)
    with pytest.raises(ComponentError, match="no mode below the cutoff"):
        modal_reduction(table1_rotor(amb="linear"), cutoff=1.0)
    with pytest.raises(ComponentError, match="no station"):
        modal_reduction(r, cutoff=CUTOFF, bend_station="nowhere")
