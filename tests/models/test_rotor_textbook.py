"""Published textbook example: Friswell, Penny, Garvey & Lees, *Dynamics of Rotating
Machines* (Cambridge University Press, 2010), Example 5.9.1.

A 1.5 m steel shaft of 50 mm diameter (E = 211 GPa, G = 81.2 GPa, rho = 7810 kg/m^3)
on short isotropic bearings of 1 MN/m at both ends, with disks 70 mm thick of
280 mm diameter at 0.5 m and 350 mm diameter at 1.0 m, modelled with six
Timoshenko elements. The published first six natural frequencies (rad/s) are
86.66, 86.66, 274.31, 274.31, 716.78, 716.78 at rest and 85.39, 87.80, 251.78,
294.71, 600.18, 827.08 at 4000 rev/min (the same figures are used by the ROSS
test suite for this example).
"""

import numpy as np
import pytest

from rotorcosim.models.rotor.geometry import RotorGeometry, ShaftSection, bearing_at, disk_at
from rotorcosim.models.rotor.materials import Material
from rotorcosim.models.rotor.modal import modal_analysis

STEEL = Material("steel (Friswell et al.)", youngs_modulus=211e9, shear_modulus=81.2e9,
                 density=7810.0)


def disk(at, outer_d, bore_d=0.05, width=0.07):
    ro, ri = outer_d / 2, bore_d / 2
    m = STEEL.density * np.pi * (ro**2 - ri**2) * width
    ip = m * (ro**2 + ri**2) / 2
    idia = ip / 2 + m * width**2 / 12
    return disk_at(at, mass=m, polar_inertia=ip, diametral_inertia=idia)


@pytest.fixture(scope="module")
def rotor():
    geo = RotorGeometry([ShaftSection(1.5, 0.025)], material=STEEL,
                        stations={"b1": 0.0, "d1": 0.5, "d2": 1.0, "b2": 1.5},
                        attachments=[bearing_at("b1", kxx=1e6, kyy=1e6),
                                     bearing_at("b2", kxx=1e6, kyy=1e6),
                                     disk("d1", 0.28), disk("d2", 0.35)])
    return geo.build(max_element_length=0.25)  # six elements, shear and rotary inertia on


@pytest.mark.parametrize("rpm, published", [
    (0.0, [86.66, 86.66, 274.31, 274.31, 716.78, 716.78]),
    (4000.0, [85.39, 87.80, 251.78, 294.71, 600.18, 827.08]),
])
def test_friswell_example_5_9_1(rotor, rpm, published):
    res = modal_analysis(rotor, rpm * np.pi / 30, n_modes=6)
    np.testing.assert_allclose(res.frequencies[:6], published, rtol=1e-3)
