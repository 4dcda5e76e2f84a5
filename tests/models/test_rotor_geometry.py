"""Rotor geometry: meshing, TOML files and their error messages."""

import textwrap

import numpy as np
import pytest

from rotorcosim.models.component import ComponentError
from rotorcosim.models.rotor.geometry import (RotorGeometry, ShaftSection, bearing_at, disk_at,
                                              load_rotor, load_rotor_geometry)
from rotorcosim.models.rotor.materials import Material

STEPPED = """
name = "stepped"
[material]
name = "steel"
youngs_modulus = { value = 2.0e11, unit = "Pa", source = "test" }
poisson_ratio = 0.29
density = { value = 7800.0, unit = "kg/m^3" }
[materials.alu]
youngs_modulus = 7.0e10
shear_modulus = 2.6e10
density = 2700.0
[mesh]
max_element_length = { value = 0.05, unit = "m" }
[[sections]]
length = 0.12
outer_radius = 0.02
[[sections]]
length = 0.2
outer_radius = 0.03
inner_radius = 0.01
material = "alu"
[stations]
left = 0.0
disk = { value = 0.07, unit = "m" }
right = 0.32
[unbalance]
eccentricity = 1e-5
phase = 0.2
[[disks]]
at = "disk"
mass = 2.0
polar_inertia = 0.004
diametral_inertia = 0.002
[[bearings]]
at = "left"
kxx = 1e6
kyy = 2e6
kxy = 1e4
cxx = 50.0
[[bearings]]
at = 0.32
kxx = 1e6
kyy = 1e6
[[unbalances]]
at = "disk"
mass_eccentricity = 3e-5
phase = 1.0
"""


def write(tmp_path, text, name="r.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_stepped_toml_rotor_matches_python_definition(tmp_path):
    r = load_rotor(write(tmp_path, STEPPED))
    steel = Material("steel", youngs_modulus=2e11, density=7800.0, poisson_ratio=0.29)
    alu = Material("alu", youngs_modulus=7e10, density=2700.0, shear_modulus=2.6e10)
    geo = RotorGeometry(
        [ShaftSection(0.12, 0.02), ShaftSection(0.2, 0.03, 0.01, alu)], material=steel,
        stations={"left": 0.0, "disk": 0.07, "right": 0.32},
        attachments=[disk_at("disk", mass=2.0, polar_inertia=0.004, diametral_inertia=0.002),
                     bearing_at("left", kxx=1e6, kyy=2e6, kxy=1e4, cxx=50.0),
                     bearing_at(0.32, kxx=1e6, kyy=1e6)],
        eccentricity=1e-5, eccentricity_phase=0.2)
    q = geo.build(max_element_length=0.05)
    for name in ("M_R", "K_R", "I_R", "K_B", "C_B"):
        np.testing.assert_allclose(getattr(r, name), getattr(q, name), rtol=1e-12, atol=0)
    # nodes at section ends and stations, elements no longer than 0.05 m
    assert np.any(np.isclose(r.nodes, 0.12)) and r.nodes[r.stations["disk"]] == pytest.approx(0.07)
    assert np.max(np.diff(r.nodes)) <= 0.05 + 1e-12
    assert r.unbalances[0].node == r.stations["disk"]
    mass = (7800 * np.pi * 0.02**2 * 0.12 + 2700 * np.pi * (0.03**2 - 0.01**2) * 0.2 + 2.0)
    assert r.total_mass == pytest.approx(mass, rel=1e-12)
    assert r.elements[-1].material.name == "alu"


@pytest.mark.parametrize("edit, message", [
    (('length = 0.12', 'length = { value = 120.0, unit = "mm" }'), "unit 'mm' does not match"),
    (('at = "left"', 'at = "nowhere"'), "no station 'nowhere'"),
    (('right = 0.32', 'right = 0.5'), "station 'right' at 0.5 m is outside the shaft"),
    (('material = "alu"', 'material = "brass"'), r"no \[materials.brass\] table"),
    (('cxx = 50.0', 'cxz = 50.0'), "unknown key 'cxz'"),
    (('[mesh]', '[meshing]\n[mesh]'), "unknown top-level key"),
    (('poisson_ratio = 0.29', 'poisson_ratio = 0.7'), "poisson_ratio"),
    (('mass = 2.0', 'mass = "heavy"'), "expected a number"),
])
def test_toml_errors_name_file_and_key(tmp_path, edit, message):
    path = write(tmp_path, STEPPED.replace(*edit, 1))
    with pytest.raises(ComponentError, match=message) as exc:
        load_rotor(path)
    assert "r.toml" in str(exc.value) or "rotor" in str(exc.value)


def test_missing_file_and_sections(tmp_path):
    with pytest.raises(ComponentError, match="not found"):
        load_rotor_geometry(tmp_path / "none.toml")
    with pytest.raises(ComponentError, match="at least one"):
        load_rotor_geometry(write(tmp_path, 'name = "x"\n'))
