"""AMB actuator component: power amplifiers, coils and the 8-pole magnetic circuit.

Each of the four pole-pair coils is driven by a current-controlled amplifier
modelled as a first-order lag of bandwidth ``omega_a`` on its current demand
``i0 ± i_ref``, limited (smoothly) to ``[0, i_max]`` (unipolar amplifiers)::

    der(i_k) = omega_a (clamp(i0 ± i_ref, 0, i_max) - i_k)

Amplifier power loss (the drop test of ISO 14839 / API 617): the tunable
parameter ``amplifier_power`` (1 = powered, 0 = lost; set by a scenario event)
blends the amplifier law with the free decay of an unpowered coil,
``der(i_k) = -i_k / tau_coil``: with the DC link gone the bridge's
freewheeling diodes let the stored current decay with the coil's own ``L/R``
time constant ``coil_time_constant`` (the currents do not drop to zero at once,
so the bearing force fades over ~tau). Setting it back to 1 re-powers the
amplifiers (a re-levitation attempt)::

    der(i_k) = P omega_a (clamp(...) - i_k) - (1 - P) i_k / tau_coil

The coil currents and the rotor displacement give the force ON the rotor
through :mod:`.amb_magnetics` (per-pole gaps, smooth saturation). The states
are the deviations ``i_k - i0`` so that they start at zero for any bias.

Voltage (slew-rate) limits of the amplifiers and eddy currents are not
modelled; with the Table 1 coil (about 10 mH per pair) a 2 kHz current loop
needs roughly 120 V per ampere of control-current amplitude.

Example
-------
>>> from rotorcosim.models.bearings.amb_actuator import amb_actuator
>>> act = amb_actuator()
>>> [i.name for i in act.inputs]
['ix_ref', 'iy_ref', 'x_r', 'y_r']
>>> y = act.outputs_dict(act.evaluate_outputs(0.0, act.start_vector(), u=[0, 0, 0, 0]))
>>> abs(y["fx"]) < 1e-9
True
"""

from __future__ import annotations

from typing import Mapping

from ..component import Component, ComponentBuilder
from ..table1 import Table1Section
from .amb_magnetics import (AMBLinearization, AMBMagnetics, PoleModel, _check_model, amb_force,
                            amb_linearization, pair_currents)
from .linear import first_order_lag_rate
from .smooth import smooth_clamp

__all__ = ["amb_actuator", "actuator_linearization"]

_POS = (0.0, 1e12)


def amb_actuator(name: str = "amb_actuator", *, pole_model: PoleModel = "coupled",
                 parameters: Mapping[str, float] | None = None) -> Component:
    """Build the AMB actuator (amplifiers + magnetic circuit) component.

    Parameters
    ----------
    name:
        Component name.
    pole_model:
        Magnetic circuit: ``"coupled"`` (all poles share the rotor node, default),
        ``"independent"`` (each pole over its own gap) or ``"horseshoe"`` (pair
        gaps in series); see :mod:`.amb_magnetics`.
    parameters:
        Overrides of the defaults of ``[amb_actuator]`` in ``table1.toml``.

    Notes
    -----
    inputs ``ix_ref``, ``iy_ref`` (A, control-current demand per axis), ``x_r``,
    ``y_r`` (m, rotor at the AMB); outputs ``fx``, ``fy`` (N, force ON the rotor),
    ``ix``, ``iy`` (A, delivered control currents, half the pair difference) and
    the coil currents ``i_px``, ``i_py``, ``i_nx``, ``i_ny`` (A).

    Example
    -------
    >>> act = amb_actuator(parameters={"amplifier_bandwidth": 1e4})
    >>> act.parameter("amplifier_bandwidth").value
    10000.0
    """
    _check_model(pole_model)
    t1 = Table1Section("amb_actuator")
    b = ComponentBuilder(name, description=f"8-pole radial AMB actuator ({pole_model} pole circuit)")
    gap = t1.parameter(b, "gap", unit="m", description="nominal air gap at each pole (rotor/AMB clearance c_ra)",
                       bounds=(1e-6, 0.1))
    area = t1.parameter(b, "pole_area", unit="m2", description="pole face area of one pole",
                        bounds=(1e-8, 1.0))
    turns = t1.parameter(b, "turns", unit="1", description="turns of the coil on one pole",
                         bounds=(1e-3, 1e6))
    alpha = t1.parameter(b, "pole_half_angle", unit="rad",
                         description="angle between a pole and its pair axis", bounds=(1e-3, 0.785))
    i0 = t1.parameter(b, "bias_current", unit="A", description="bias current of every pole pair",
                      bounds=_POS, tunable=True)
    i_max = t1.parameter(b, "max_coil_current", unit="A",
                         description="amplifier current limit of one coil pair", bounds=(1e-6, 1e6))
    b_sat = t1.parameter(b, "saturation_flux_density", unit="T",
                         description="asymptotic pole flux density of the smooth saturation",
                         bounds=(1e-3, 10.0))
    n_sat = t1.parameter(b, "saturation_sharpness", unit="1",
                         description="exponent n of the saturation law B/(1+(B/Bsat)^2n)^(1/2n)",
                         bounds=(0.5, 50.0))
    g_min = t1.parameter(b, "minimum_gap", unit="m", description="smooth lower bound of a pole gap",
                         bounds=(1e-9, 0.1))
    w_a = t1.parameter(b, "amplifier_bandwidth", unit="rad/s",
                       description="current-loop bandwidth of the amplifiers (first-order lag)",
                       bounds=(1e-3, 1e9))
    power = t1.parameter(b, "amplifier_power", unit="1",
                         description="1: amplifiers powered, 0: power lost (coils decay freely)",
                         bounds=(0.0, 1.0), tunable=True)
    tau = t1.parameter(b, "coil_time_constant", unit="s",
                       description="L/R decay time of an unpowered coil pair", bounds=(1e-6, 1e3))

    ix_ref = b.input("ix_ref", unit="A", description="control-current demand, x axis")
    iy_ref = b.input("iy_ref", unit="A", description="control-current demand, y axis")
    x_r = b.input("x_r", unit="m", description="rotor displacement at the AMB, x")
    y_r = b.input("y_r", unit="m", description="rotor displacement at the AMB, y")

    labels = ("px", "py", "nx", "ny")
    states = [b.state(f"di_{k}", unit="A", description=f"coil current {k} minus bias", nominal=1.0)
              for k in labels]
    width = 1e-4 * i_max
    demand = pair_currents(i0, ix_ref, iy_ref)
    for s, d in zip(states, demand):
        b.der(s, power * first_order_lag_rate(w_a, smooth_clamp(d, 0.0, i_max, width=width) - i0, s)
              - (1.0 - power) * (i0 + s) / tau)
    coil = [i0 + s for s in states]
    mag = AMBMagnetics(gap=gap, pole_area=area, turns=turns, pole_half_angle=alpha,
                       saturation_flux_density=b_sat, saturation_sharpness=n_sat,
                       minimum_gap=g_min)
    fx, fy = amb_force(x_r, y_r, coil, mag, model=pole_model)
    b.output("fx", fx, unit="N", description="AMB force on the rotor, x")
    b.output("fy", fy, unit="N", description="AMB force on the rotor, y")
    b.output("ix", 0.5 * (coil[0] - coil[2]), unit="A", description="delivered control current, x")
    b.output("iy", 0.5 * (coil[1] - coil[3]), unit="A", description="delivered control current, y")
    for k, c in zip(labels, coil):
        b.output(f"i_{k}", c, unit="A", description=f"coil current of pole pair {k}")
    comp = b.build()
    return comp.with_defaults(dict(parameters)) if parameters else comp


def actuator_linearization(actuator: Component, *, pole_model: PoleModel = "coupled"
                           ) -> AMBLinearization:
    """``k_i`` and ``k_s`` at the centre for the default parameters of an ``amb_actuator``.

    Example
    -------
    >>> lin = actuator_linearization(amb_actuator())
    >>> round(lin.current_gain, 2)
    241.0
    """
    v = {q.name: q.value for q in actuator.parameters}
    mag = AMBMagnetics(gap=v["gap"], pole_area=v["pole_area"], turns=v["turns"],
                       pole_half_angle=v["pole_half_angle"],
                       saturation_flux_density=v["saturation_flux_density"],
                       saturation_sharpness=v["saturation_sharpness"],
                       minimum_gap=v["minimum_gap"])
    return amb_linearization(mag, v["bias_current"], model=pole_model)
