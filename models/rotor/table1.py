"""The paper's Table 1 rotor: FE model, single-plane variant and builtin components.

* :func:`table1_rotor` — FE model from ``models/data/rotor_table1.toml``:
  uniform solid steel shaft, ``R_r = 15 mm``, length ``0.5857 m`` so that its
  mass is ``m_r = 3.25 kg``; stations ``tdb``, ``amb`` (non-drive end),
  ``seal`` (mid-span), ``amb2``, ``tdb2`` (drive end, mirrored); uniform
  eccentricity ``e = 0.15 mm``. With ``drive_end="support"`` the drive-end
  bearing plane is a linear support equal to an AMB closed loop
  (``omega_n = 300 rad/s``, ``zeta = 0.2``) carrying half the rotor;
  ``drive_end="amb2"`` leaves it free for a second AMB component.
  ``model="single_plane"`` gives the rigid single-plane rotor of Fig. 5
  (3.25 kg, AMB and TDB in one plane), used in section 3.
* :func:`rotor` — builtin ``rotor``: the single-plane rigid rotor component.
* :func:`rotor_fe` — builtin ``rotor_fe``: modal-reduced Table 1 FE rotor with
  stations ``amb``, ``tdb``, ``seal`` and bend inputs ``psi_u``, ``psi_v`` at ``seal``.
* :func:`rotor_two_plane` — builtin ``rotor_two_plane``: the Table 1 FE rotor
  free at both bearing planes (``drive_end="amb2"``), modal-reduced, stations
  ``tdb``, ``amb``, ``amb2``, ``tdb2`` for two ``amb`` and two ``tdb``
  components, spin free by default (the drop machine, ``[two_plane]`` of
  ``table1.toml``).

Example
-------
>>> rotor_model = table1_rotor()
>>> round(rotor_model.total_mass, 6), sorted(rotor_model.stations)
(3.25, ['amb', 'amb2', 'seal', 'tdb', 'tdb2'])
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np

from ..component import Component, ComponentError
from ..table1 import table1_parameters, table1_path
from .component import rigid_rotor_component, rotor_fe_component
from .elements import PointMass, RigidSupport
from .geometry import Placement, RotorGeometry, load_rotor_geometry
from .model import RotorModel
from .reduction import modal_reduction
from .spin import SpinModel

__all__ = [
    "TABLE1_GEOMETRY_FILE",
    "TABLE1_PARAMETER_FILE",
    "table1_rotor",
    "table1_rotor_parameters",
    "rotor",
    "rotor_fe",
    "rotor_two_plane",
    "TWO_PLANE_STATIONS",
]

#: Stations of the two-plane machine, non-drive end first.
TWO_PLANE_STATIONS = ("tdb", "amb", "amb2", "tdb2")

_DATA = Path(__file__).resolve().parent.parent / "data"
#: FE geometry of the Table 1 rotor.
TABLE1_GEOMETRY_FILE = _DATA / "rotor_table1.toml"
#: Table 1 system parameters (the ``[rotor]`` table holds the rotor's).
TABLE1_PARAMETER_FILE = table1_path()


def table1_rotor_parameters() -> dict[str, float]:
    """``[rotor]`` of ``table1.toml``: mass, unbalance_eccentricity, unbalance_phase, speed, gravity."""
    return table1_parameters("rotor")


def _load_fe() -> dict[str, float]:
    return table1_parameters("rotor.fe")


def table1_rotor(*, model: Literal["fe", "single_plane"] = "fe",
                 drive_end: Literal["support", "amb2"] = "support",
                 amb: Literal["none", "linear"] = "none",
                 max_element_length: float | None = None, shear: bool = True,
                 rotary_inertia: bool = True, gyroscopic: bool = True) -> RotorModel:
    """The Table 1 rotor as a :class:`RotorModel`.

    Parameters
    ----------
    model:
        ``"fe"``: Timoshenko FE model of the geometry file; ``"single_plane"``:
        one node carrying the whole mass, stations ``amb`` and ``tdb`` on it,
        tilt held (2 DOFs, x and y) — the rigid rotor of Fig. 5.
    drive_end:
        ``"support"``: linear support at ``amb2`` (see module docstring);
        ``"amb2"``: no support there (connect an AMB at station ``amb2``).
    amb:
        ``"none"``: station ``amb`` is free (the AMB is a separate component);
        ``"linear"``: the AMB closed loop as the same linear bearing as the
        drive-end support — a self-contained levitated rotor for analyses.
    max_element_length, shear, rotary_inertia, gyroscopic:
        Mesh and element options (defaults: the file's mesh, Timoshenko).

    Example
    -------
    >>> table1_rotor(model="single_plane").free_dofs.size
    2
    """
    geo = load_rotor_geometry(TABLE1_GEOMETRY_FILE)
    if model == "single_plane":
        p = table1_rotor_parameters()
        return RotorModel(np.zeros(1), (), {"amb": 0, "tdb": 0},
                          point_masses=(PointMass(0, p["mass"]),),
                          supports=(RigidSupport(0, fix_rotation=True, fix_translation=False),),
                          distributed_eccentricity=p["unbalance_eccentricity"],
                          distributed_phase=p["unbalance_phase"], gyroscopic=gyroscopic,
                          name="table1_single_plane")
    if model != "fe":
        raise ComponentError(f"table1_rotor: model must be 'fe' or 'single_plane', found {model!r}")
    if drive_end == "amb2":
        geo = RotorGeometry(
            geo.sections, geo.material, geo.stations,
            tuple(a for a in geo.attachments if not (a.kind == "bearing" and a.at == "amb2")),
            geo.eccentricity, geo.eccentricity_phase, geo.name, geo.description,
            geo.max_element_length)
    elif drive_end != "support":
        raise ComponentError(f"table1_rotor: drive_end must be 'support' or 'amb2', "
                             f"found {drive_end!r}")
    if amb == "linear":
        support = [a for a in load_rotor_geometry(TABLE1_GEOMETRY_FILE).attachments
                   if a.kind == "bearing" and a.at == "amb2"]
        geo = RotorGeometry(
            geo.sections, geo.material, geo.stations,
            tuple(geo.attachments) + tuple(Placement("amb", "bearing", a.values) for a in support),
            geo.eccentricity, geo.eccentricity_phase, geo.name, geo.description,
            geo.max_element_length)
    elif amb != "none":
        raise ComponentError(f"table1_rotor: amb must be 'none' or 'linear', found {amb!r}")
    return geo.build(max_element_length=max_element_length, shear=shear,
                     rotary_inertia=rotary_inertia, gyroscopic=gyroscopic)


def rotor(*, spin: SpinModel = "constant") -> Component:
    """Builtin ``rotor``: single-plane rigid rotor with the Table 1 defaults.

    ``spin="free"`` makes speed and angle states (polar inertia from
    ``[rotor.spin]``), see :func:`~.component.rigid_rotor_component`.

    States ``x, y, vx, vy``; parameters ``mass, unbalance_eccentricity,
    unbalance_phase, speed, gravity``; inputs ``fx_amb, fy_amb, fx_tdb, fy_tdb``;
    outputs ``x_amb, y_amb, vx_amb, vy_amb, x_tdb, y_tdb, vx_tdb, vy_tdb, angle,
    speed_out``.

    Example
    -------
    >>> rotor().parameter("mass").value
    3.25
    """
    p = table1_rotor_parameters()
    return rigid_rotor_component(name="rotor", mass=p["mass"],
                                 unbalance_eccentricity=p["unbalance_eccentricity"],
                                 unbalance_phase=p["unbalance_phase"], speed=p["speed"],
                                 gravity=p["gravity"], stations=("amb", "tdb"), spin=spin,
                                 polar_inertia=table1_parameters("rotor.spin")["polar_inertia"])


def rotor_fe(*, spin: SpinModel = "constant") -> Component:
    """Builtin ``rotor_fe``: modal-reduced Table 1 FE rotor (drive-end support built in).

    ``spin="free"`` makes speed and angle states (polar inertia of the shaft).

    Stations ``amb``, ``tdb``, ``seal``; bend inputs ``psi_u``, ``psi_v`` at
    ``seal``; modes below ``[rotor.fe] reduction_cutoff`` plus static correction.

    Example
    -------
    >>> c = rotor_fe()
    >>> c.n_x < 60
    True
    """
    p = table1_rotor_parameters()
    cutoff = _load_fe()["reduction_cutoff"]
    red = modal_reduction(table1_rotor(), cutoff=cutoff, static_correction=True,
                          correction_stations=("amb", "tdb", "seal"), bend_station="seal")
    return rotor_fe_component(red, name="rotor_fe", stations=("amb", "tdb", "seal"),
                              bend_station="seal", speed=p["speed"], gravity=p["gravity"],
                              description="Table 1 FE rotor, modal-reduced (Keogh eq 30-40)",
                              spin=spin)


def rotor_two_plane(*, spin: SpinModel = "free", static_correction: bool = True) -> Component:
    """Builtin ``rotor_two_plane``: the Table 1 FE rotor on two bearing planes.

    The FE rotor of :func:`table1_rotor` with no built-in support
    (``drive_end="amb2"``), reduced to the modes below ``[rotor.fe]
    reduction_cutoff`` (the two rigid modes per plane and the bending modes)
    plus static correction at the four stations; gravity along ``-y``. Stations
    ``tdb``, ``amb`` (non-drive end) and ``amb2``, ``tdb2`` (drive end) take two
    ``amb`` and two ``tdb`` components. ``spin="free"`` (default): the speed is a
    state (start ``[two_plane] speed``), braked by the TDB friction torques
    (inputs ``torque_tdb``, ``torque_tdb2``) and driven by ``drive_torque``.
    ``static_correction=False`` keeps only the modes (the fastest basis vector
    drops from 156 to 13 krad/s; the local flexibility at the stations is lost).

    Example
    -------
    >>> c = rotor_two_plane()
    >>> [i.name for i in c.inputs][-3:]
    ['torque_amb2', 'torque_tdb2', 'drive_torque']
    """
    p = table1_rotor_parameters()
    machine = table1_parameters("two_plane")
    cutoff = _load_fe()["reduction_cutoff"]
    red = modal_reduction(table1_rotor(drive_end="amb2"), cutoff=cutoff,
                          static_correction=static_correction,
                          correction_stations=TWO_PLANE_STATIONS)
    return rotor_fe_component(red, name="rotor_two_plane", stations=TWO_PLANE_STATIONS,
                              speed=machine["speed"], gravity=p["gravity"], spin=spin,
                              description="Table 1 FE rotor on two bearing planes, modal-reduced")
