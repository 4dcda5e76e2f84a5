"""The Table 1 rotor: data consistency, how rigid it is, and the single-plane variant."""

import numpy as np
import pytest
import scipy.linalg as sla

from rotorcosim.models.rotor.geometry import load_rotor_geometry
from rotorcosim.models.rotor.modal import modal_analysis
from rotorcosim.models.rotor.table1 import TABLE1_GEOMETRY_FILE, table1_rotor
from rotorcosim.models.table1 import table1_entries, table1_parameters


def test_geometry_file_agrees_with_table1():
    p = table1_parameters("rotor")
    fe = table1_parameters("rotor.fe")
    geo = load_rotor_geometry(TABLE1_GEOMETRY_FILE)
    r = table1_rotor()
    assert r.total_mass == pytest.approx(p["mass"], rel=1e-12)
    assert {s.outer_radius for s in geo.sections} == {fe["radius"]}
    assert r.distributed_eccentricity == p["unbalance_eccentricity"]
    assert set(r.stations) == {"amb", "tdb", "seal", "amb2", "tdb2"}
    np.testing.assert_allclose(r.nodes[[r.stations[s] for s in ("tdb", "amb", "seal")]],
                               [geo.stations["tdb"], geo.stations["amb"], geo.stations["seal"]])
    # every [rotor] entry documents unit and source
    assert all(e.source for e in table1_entries("rotor").values())
    # 490 N unbalance force of the paper (m e Omega^2 at 1000 rad/s)
    assert p["mass"] * p["unbalance_eccentricity"] * p["speed"] ** 2 == pytest.approx(487.5)


def test_first_bending_frequency_is_well_above_the_speed_range():
    r = table1_rotor()
    res = modal_analysis(r, 1000.0, n_modes=8)
    bending = [f for f, w in zip(res.frequencies, res.whirl) if f > 1000.0]
    # measured: backward 2509, forward 2525 rad/s at 1000 rad/s (2517 at standstill):
    # the rotor is rigid up to 1000 rad/s with a 2.5x margin to its first bending mode
    assert 2400.0 < bending[0] < 2600.0
    assert bending[0] / 1000.0 > 2.4


def _bending_frequencies(rotor, k=3):
    """Undamped non-rotating plane frequencies (eigh); skip the support rigid/bounce modes."""
    n2 = 2 * rotor.n_nodes
    w2 = sla.eigh(rotor.plane_stiffness + rotor.K_B[:n2, :n2], rotor.plane_mass,
                  eigvals_only=True, subset_by_index=[0, k + 1])
    return np.sqrt(np.abs(w2[2:]))


def test_mesh_of_the_geometry_file_is_converged():
    ref = _bending_frequencies(table1_rotor(max_element_length=0.0025))
    f = _bending_frequencies(table1_rotor())
    err = np.abs(f - ref) / ref
    # measured against 236 elements: 8.6e-6, 6.9e-5, 2.7e-4 (quoted in rotor_table1.toml)
    assert np.all(err < [1e-5, 1e-4, 3e-4]), err
    assert np.all(f > ref)  # converging from above


def test_levitated_rotor_bounce_mode_is_the_single_plane_mode():
    """Two equal AMB closed loops (each for half the mass) = the Fig. 5 rotor on one AMB."""
    fe = modal_analysis(table1_rotor(amb="linear"), 0.0, n_modes=4)
    wn, zeta = 300.0, 0.2
    single = wn * np.sqrt(1 - zeta**2)  # damped bounce frequency of m_r on k = m wn^2
    bounce = fe.frequencies[0]
    # measured: 292.88 vs 293.94 rad/s (-0.36 %, shaft bending flexibility)
    assert bounce == pytest.approx(single, rel=1e-2)
    assert fe.damping_ratios[0] == pytest.approx(zeta, rel=2e-2)
    sp = table1_rotor(model="single_plane")
    assert sp.free_dofs.size == 2 and sp.total_mass == 3.25


def test_table1_rotor_options():
    assert len(table1_rotor(drive_end="amb2").bearings) == 0
    assert len(table1_rotor().bearings) == 1
    assert len(table1_rotor(amb="linear").bearings) == 2
    with pytest.raises(Exception, match="drive_end"):
        table1_rotor(drive_end="bogus")
