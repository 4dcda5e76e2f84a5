"""The builtin ``amb``: controller and actuator composed into one component.

``amb_controller`` (sensor, digital PID, counter-force) drives the amplifier
demands of ``amb_actuator``; the rotor displacement at the AMB feeds both the
sensor and the magnetic circuit through a pass-through junction. Outer ports:
inputs ``x_r``, ``y_r`` (m), ``angle`` (rad); outputs ``fx``, ``fy`` (N, on the
rotor), ``ix``, ``iy`` (A, delivered control currents), ``ix_ref``, ``iy_ref``
(A, demands) and the coil currents. Parameters keep their instance prefix:
``controller.omega_n``, ``actuator.bias_current``...

Example
-------
>>> from rotorcosim.models.bearings.amb import amb
>>> c = amb()
>>> [i.name for i in c.inputs], c.clock.period_parameter
(['x_r', 'y_r', 'angle'], 'controller.sample_period')
"""

from __future__ import annotations

from typing import Literal, Mapping

from ..component import Component, ComponentBuilder, ComponentError
from ..compose import compose
from ..table1 import table1_entries, table1_parameters
from .amb_actuator import actuator_linearization, amb_actuator
from .amb_controller import amb_controller
from .amb_magnetics import PoleModel

__all__ = ["amb"]


def _junction() -> Component:
    b = ComponentBuilder("rotor_port", description="rotor displacement at the AMB, fanned out")
    for axis in ("x", "y"):
        u = b.input(f"{axis}_r", unit="m", description=f"rotor displacement at the AMB, {axis}")
        b.output(f"{axis}_out", u, unit="m", description=f"rotor displacement at the AMB, {axis}")
    return b.build()


def amb(name: str = "amb", *, pole_model: PoleModel = "coupled",
        machine: Literal["single_plane", "two_plane"] = "single_plane",
        parameters: Mapping[str, float] | None = None) -> Component:
    """Controller + actuator as one component (same outer ports as the conventions' ``amb``).

    The controller's design model (``plant_current_gain``,
    ``plant_negative_stiffness``, ``plant_amplifier_bandwidth``) is set from the
    actuator actually used (its pole model and parameters), so the gains
    place the 300 rad/s / 0.2 mode for that actuator; explicit
    ``controller.plant_*`` values in ``parameters`` take precedence.

    Parameters
    ----------
    name:
        Component name.
    pole_model:
        Magnetic circuit of the actuator (see :mod:`.amb_magnetics`).
    machine:
        ``"single_plane"`` (Table 1, Fig. 5) or ``"two_plane"``: one of the two
        AMBs of the drop machine, controller defaults from
        ``[two_plane.amb_controller]`` of ``table1.toml`` (half the rotor mass).
    parameters:
        Overrides by composite name, e.g. ``{"controller.zeta": 0.3}``.

    Example
    -------
    >>> c = amb(parameters={"controller.counter_force_amplitude": 100.0})
    >>> c.parameter("controller.counter_force_amplitude").value
    100.0
    """
    if machine not in ("single_plane", "two_plane"):
        raise ComponentError(f"{name}: machine: expected 'single_plane' or 'two_plane', "
                             f"found {machine!r}")
    parameters = dict(parameters or {})
    if machine == "two_plane":
        parameters = {**{f"controller.{k}": v
                         for k, v in table1_parameters("two_plane.amb_controller").items()},
                      **parameters}
    for key in parameters:
        if not key.startswith(("controller.", "actuator.")):
            raise ComponentError(
                f"{name}: parameter {key!r}: expected 'controller.<name>' or 'actuator.<name>'"
            )
    act_par = {k.split(".", 1)[1]: v for k, v in parameters.items() if k.startswith("actuator.")}
    try:
        act = amb_actuator(pole_model=pole_model, parameters=act_par)
    except ComponentError as exc:
        raise ComponentError(f"{name}: {exc}") from None
    lin = actuator_linearization(act, pole_model=pole_model)
    design = {"plant_current_gain": lin.current_gain,
              "plant_negative_stiffness": lin.negative_stiffness,
              "plant_amplifier_bandwidth": act.parameter("amplifier_bandwidth").value}
    ctrl_par = {**design, **{k.split(".", 1)[1]: v for k, v in parameters.items()
                             if k.startswith("controller.")}}
    try:
        ctrl = amb_controller(parameters=ctrl_par)
    except ComponentError as exc:
        raise ComponentError(f"{name}: {exc}") from None
    if machine == "two_plane":
        for key, entry in table1_entries("two_plane.amb_controller").items():
            if entry.unit != ctrl.parameter(key).unit:
                raise ComponentError(f"[two_plane.amb_controller] {key}: unit {entry.unit!r} does "
                                     f"not match amb_controller.{key} {ctrl.parameter(key).unit!r}")
    return compose(
        name,
        {"port": _junction(), "controller": ctrl, "actuator": act},
        [("port.x_out", "controller.x_meas"), ("port.y_out", "controller.y_meas"),
         ("port.x_out", "actuator.x_r"), ("port.y_out", "actuator.y_r"),
         ("controller.ix_ref", "actuator.ix_ref"), ("controller.iy_ref", "actuator.iy_ref")],
        inputs=["port.x_r", "port.y_r", "controller.angle"],
        outputs=["actuator.fx", "actuator.fy", "actuator.ix", "actuator.iy",
                 "controller.ix_ref", "controller.iy_ref", "actuator.i_px", "actuator.i_py",
                 "actuator.i_nx", "actuator.i_ny"],
        description=f"8-pole AMB with digital PID control ({pole_model} pole circuit)",
        flatten_names=True,
    )
