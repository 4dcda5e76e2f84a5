"""The optimizer's parts found in a scenario: roles, not component names.

A scenario plays four roles for the trapped-mode and schedule optimizations:

``rotor``
    the rigid rotor plane (``builtin:rotor``);
``tdb``
    the touchdown bearing (``builtin:tdb``, fixed race);
``amb``
    either one ``builtin:amb`` component, or a controller feeding a
    ``builtin:amb_actuator`` (``actuator`` role). The ``controller`` is a
    ``builtin:amb_controller`` (its equations are used) or any other FMU (it is
    identified from the FMU itself, :mod:`.identify`);
actuation handles
    the TDB whirl (``<tdb>.whirl_amplitude`` / ``whirl_phase``) and the AMB
    synchronous counter-force (``<controller>.counter_force_amplitude`` /
    ``_phase``; builtin controllers only).

Roles are inferred from the builtin component types where that is unambiguous
and may be named in an optional ``[optimization]`` table of the scenario
(docs/scenario.md)::

    [optimization]
    rotor = "rotor"
    tdb = "tdb"
    controller = "pid"          # or amb = "amb" for the one-component AMB
    actuator = "actuator"
    actuators = ["tdb"]         # handles that exist in this scenario
    max_control_current = 6.0   # A, an identified controller's current limit
    identification = "black-box"  # identify even a builtin controller from its FMU

Anything missing or ambiguous raises :class:`RoleError` (a
:class:`~rotorcosim.models.component.ComponentError`) naming the scenario and
the role.

Example
-------
>>> r = scenario_roles("fig9")
>>> r.rotor, r.tdb, r.amb, r.actuators
('rotor', 'tdb', 'amb', ('tdb', 'amb'))
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field
from typing import Any, Literal, Mapping

from ..models.component import ComponentError

from .actuation_balance import ActuationProblem, Variant, actuation_problem
from .actuation_plant import ActuationLimits, AMBModel

__all__ = ["RoleError", "ControllerPorts", "ScenarioRoles", "scenario_roles",
           "problem_from_scenario", "fig9_actuation_problem", "load"]

ScenarioLike = Any  # str | os.PathLike | Scenario
_KEYS = ("rotor", "tdb", "amb", "controller", "actuator", "actuators", "max_control_current",
         "identification", "uncertainty")


class RoleError(ComponentError):
    """A role of the optimization is missing or ambiguous in a scenario."""


def load(scenario: ScenarioLike):
    """The parsed scenario (a path, a builtin name or a parsed scenario)."""
    from ..cosim.loading import load_scenario
    from ..cosim.scenario import Scenario

    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


@dataclass(frozen=True)
class ControllerPorts:
    """How an FMU controller is wired: the rotor displacement in, the current demand out.

    Attributes
    ----------
    inputs, outputs:
        ``(x, y)`` port names of the controller (its inputs from the rotor, its
        outputs to the actuator's ``ix_ref`` / ``iy_ref``).
    input_factors, output_factors:
        Connection factors (``None`` in the scenario: 1).
    """

    inputs: tuple[str, str]
    outputs: tuple[str, str]
    input_factors: tuple[float, float] = (1.0, 1.0)
    output_factors: tuple[float, float] = (1.0, 1.0)


@dataclass(frozen=True)
class ScenarioRoles:
    """Which component of a scenario plays which role (see the module docstring).

    Attributes
    ----------
    scenario:
        The parsed scenario.
    rotor, tdb:
        Component names.
    amb:
        The one-component AMB (``builtin:amb``), else ``None``.
    controller, actuator:
        The split AMB, else ``None``.
    controller_source:
        ``"equations"`` (builtin) or ``"identified"`` (any other FMU).
    ports:
        :class:`ControllerPorts` of an identified controller, else ``None``.
    actuators:
        Actuation handles present: ``"tdb"`` (whirl) and/or ``"amb"`` (counter-force).
    options:
        The scenario's ``[optimization]`` table.
    """

    scenario: Any
    rotor: str
    tdb: str
    amb: str | None
    controller: str | None
    actuator: str | None
    controller_source: Literal["equations", "identified"]
    ports: ControllerPorts | None
    actuators: tuple[str, ...]
    options: Mapping[str, Any] = field(default_factory=dict)

    @property
    def counter_prefix(self) -> str | None:
        """Prefix of the counter-force variables (``"amb.controller"``), ``None`` without."""
        if "amb" not in self.actuators:
            return None
        return f"{self.amb}.controller" if self.amb else self.controller

    def as_dict(self) -> dict[str, Any]:
        return {"rotor": self.rotor, "tdb": self.tdb, "amb": self.amb,
                "controller": self.controller, "actuator": self.actuator,
                "controller_source": self.controller_source, "actuators": list(self.actuators)}


def _err(scn, role: str, msg: str) -> RoleError:
    return RoleError(f"{scn.origin}: role {role!r}: {msg}")


def _of_type(scn, builtin: str) -> list[str]:
    return sorted(n for n, c in scn.components.items() if c.builtin == builtin)


def _pick(scn, opts, role: str, builtin: str, *, required: bool = True) -> str | None:
    if role in opts:
        name = opts[role]
        if name not in scn.components:
            raise _err(scn, role, f"[optimization] {role} = {name!r} names no component; found "
                                  f"{sorted(scn.components)}")
        if scn.components[name].builtin != builtin:
            raise _err(scn, role, f"expected a builtin:{builtin} component, found "
                                  f"{name} = {scn.components[name].fmu!r}")
        return name
    found = _of_type(scn, builtin)
    if len(found) == 1:
        return found[0]
    if not found and not required:
        return None
    what = "no" if not found else f"{len(found)} ({found}); name one in [optimization]"
    raise _err(scn, role, f"expected one builtin:{builtin} component, found {what}")


def _sources(scn, target: str):
    return [c for c in scn.connections if c.target == target]


def _controller_of(scn, opts, actuator: str) -> str:
    if "controller" in opts:
        name = opts["controller"]
        if name not in scn.components:
            raise _err(scn, "controller", f"[optimization] controller = {name!r} names no "
                                          f"component; found {sorted(scn.components)}")
        return name
    feeds = {c.source.split(".", 1)[0] for c in _sources(scn, f"{actuator}.ix_ref")}
    if len(feeds) != 1:
        raise _err(scn, "controller", f"expected one component connected to "
                                      f"{actuator}.ix_ref, found {sorted(feeds) or 'none'}")
    return feeds.pop()


def _controller_ports(scn, ctrl: str, actuator: str, rotor: str) -> ControllerPorts:
    outs, out_f = [], []
    for axis in ("ix_ref", "iy_ref"):
        cs = [c for c in _sources(scn, f"{actuator}.{axis}") if c.source.startswith(ctrl + ".")]
        if len(cs) != 1:
            raise _err(scn, "controller", f"expected one connection {ctrl}.* -> "
                                          f"{actuator}.{axis}, found {len(cs)}")
        outs.append(cs[0].source.split(".", 1)[1])
        out_f.append(1.0 if cs[0].factor is None else float(cs[0].factor))
    ins, in_f = [], []
    for axis in ("x_amb", "y_amb"):
        cs = [c for c in scn.connections if c.source == f"{rotor}.{axis}"
              and c.target.startswith(ctrl + ".")]
        if len(cs) != 1:
            raise _err(scn, "controller", f"expected one connection {rotor}.{axis} -> "
                                          f"{ctrl}.*, found {len(cs)}")
        if cs[0].offset:
            raise _err(scn, "controller", f"connection {rotor}.{axis} -> {cs[0].target}: "
                                          f"expected no offset, found {cs[0].offset}")
        ins.append(cs[0].target.split(".", 1)[1])
        in_f.append(1.0 if cs[0].factor is None else float(cs[0].factor))
    return ControllerPorts(tuple(ins), tuple(outs), tuple(in_f), tuple(out_f))


def _options(scn) -> dict[str, Any]:
    opts = dict(tomllib.loads(scn.text).get("optimization", {}))
    unknown = sorted(set(opts) - set(_KEYS))
    if unknown:
        raise RoleError(f"{scn.origin}: [optimization]: unknown key(s) {unknown}; expected some "
                        f"of {list(_KEYS)}")
    return opts


def scenario_roles(scenario: ScenarioLike) -> ScenarioRoles:
    """Find the rotor, TDB, AMB and actuation handles of a scenario.

    Example
    -------
    >>> scenario_roles("fig9").controller_source
    'equations'
    """
    scn = load(scenario)
    opts = _options(scn)
    rotor = _pick(scn, opts, "rotor", "rotor")
    tdb = _pick(scn, opts, "tdb", "tdb")
    amb = _pick(scn, opts, "amb", "amb", required="amb" in opts or not (
        _of_type(scn, "amb_actuator") or "actuator" in opts))
    controller = actuator = ports = None
    source: Literal["equations", "identified"] = "equations"
    ident = opts.get("identification", "equations")
    if ident not in ("equations", "black-box"):
        raise _err(scn, "identification", f"expected 'equations' or 'black-box', found {ident!r}")
    if amb is None:
        actuator = _pick(scn, opts, "actuator", "amb_actuator")
        controller = _controller_of(scn, opts, actuator)
        if scn.components[controller].builtin is None or ident == "black-box":
            source = "identified"
            ports = _controller_ports(scn, controller, actuator, rotor)
        elif scn.components[controller].builtin != "amb_controller":
            raise _err(scn, "controller", f"expected builtin:amb_controller or an FMU, found "
                                          f"{scn.components[controller].fmu!r}")
    available = ["tdb"] + ([] if source == "identified" else ["amb"])
    declared = tuple(opts.get("actuators", available))
    for a in declared:
        if a not in available:
            why = ("an identified controller has no counter-force input" if a == "amb"
                   else "expected 'tdb' or 'amb'")
            raise _err(scn, "actuators", f"handle {a!r} is not available: {why}")
    if not declared:
        raise _err(scn, "actuators", "no actuation handle: [optimization] actuators is empty")
    return ScenarioRoles(scn, rotor, tdb, amb, controller, actuator, source, ports,
                         declared, opts)


# -----------------------------------------------------------------------------
# parameter values of the roles
# -----------------------------------------------------------------------------
def _values(scn, comp: str, **options) -> dict[str, float]:
    from ..models.registry import builtin_component, split_build_options

    spec = scn.components[comp]
    opts = {**split_build_options(spec.build)[1], **options}
    c = builtin_component(spec.builtin, **opts)
    vals = {q.name: q.value for q in c.parameters}
    vals.update({k: float(v) for k, v in spec.parameters.items()})
    return vals


def amb_values(roles: ScenarioRoles) -> tuple[dict[str, float], str]:
    """The AMB's parameter values as ``controller.*`` / ``actuator.*`` and its pole model.

    An identified controller contributes no ``controller.*`` values.
    """
    from ..models.registry import split_build_options

    scn = roles.scenario
    if roles.amb is not None:
        pole = split_build_options(scn.components[roles.amb].build)[1].get("pole_model",
                                                                          "coupled")
        return _values(scn, roles.amb), pole
    pole = split_build_options(scn.components[roles.actuator].build)[1].get("pole_model",
                                                                           "coupled")
    vals = {f"actuator.{k}": v for k, v in _values(scn, roles.actuator).items()}
    if roles.controller_source == "equations":
        vals.update({f"controller.{k}": v for k, v in _values(scn, roles.controller).items()})
    return vals, pole


def _equivalent_pd(Z: complex, m: float, speed: float) -> tuple[float, float]:
    """``(omega_n, xi)`` with ``m (omega_n^2 + 2 i xi omega_n Omega) = Z``: the linear AMB at Omega."""
    if not Z.real > 0 or not Z.imag > 0:
        raise RoleError(f"identified AMB: expected a positive stiffness and damping at "
                        f"{speed} rad/s, found Z = {Z:.4g} N/m")
    wn = math.sqrt(Z.real / m)
    return wn, Z.imag / (2.0 * m * wn * speed)


def problem_from_scenario(scenario: ScenarioLike = "fig9", *, variant: Variant = "refined",
                          amb_model: AMBModel = "describing-function",
                          limits: ActuationLimits | None = None,
                          progress=None) -> ActuationProblem:
    """The :class:`~.actuation.ActuationProblem` of a scenario's own components.

    Builtin components enter with the scenario's parameter values; an FMU
    controller enters by its identified frequency response (:mod:`.identify`).

    Parameters
    ----------
    scenario:
        Path, builtin name, parsed scenario or :class:`ScenarioRoles`.
    variant, amb_model:
        See :func:`~.actuation.actuation_problem`.
    limits:
        Default: :class:`~.actuation.ActuationLimits` with the TDB's stroke and
        actuator force and the rotor's gravity.
    progress:
        Optional callable taking one line of text per stage.

    Example
    -------
    >>> ap = problem_from_scenario("fig9")
    >>> ap.problem.speed, ap.amb.model
    (1000.0, 'describing-function')
    """
    from ..models.bearings.contact import hysteresis_factor
    from ..models.bearings.tdb import contact_stiffness
    from ..models.registry import split_build_options

    from .actuation_plant import synchronous_amb
    from .problem import TDBContact, table1_problem

    roles = scenario if isinstance(scenario, ScenarioRoles) else scenario_roles(scenario)
    scn = roles.scenario
    r, t = _values(scn, roles.rotor), _values(scn, roles.tdb)
    tdb_opts = split_build_options(scn.components[roles.tdb].build)[1]
    if tdb_opts.get("race", "fixed") != "fixed":
        raise _err(scn, "tdb", f"components.{roles.tdb}.build.race: the rub formulation is that "
                               f"of a fixed race (friction mu f_n); found {tdb_opts['race']!r}")
    a, pole = amb_values(roles)
    identified = None
    if roles.controller_source == "identified":
        from .identify import identify_scenario_controller

        identified = identify_scenario_controller(roles, speed=r["speed"], gap=a["actuator.gap"],
                                                  progress=progress)
        a["controller.max_control_current"] = float(
            roles.options.get("max_control_current", math.inf))
    base = dict(m_r=r["mass"], e=r["unbalance_eccentricity"], speed=r["speed"], g=r["gravity"],
                c_rb=t["clearance"], R_b=t["bore_radius"], R_r=t["bore_radius"] - t["clearance"],
                mu=t["friction_coefficient"], m_b=t["ring_mass"], k_b=t["mount_stiffness"],
                c_b=t["mount_damping"], restitution=t["restitution"], c_ra=a["actuator.gap"])
    if identified is None:
        p = table1_problem(**base, omega_n=a["controller.omega_n"], xi=a["controller.zeta"])
    else:
        p0 = table1_problem(**base)
        lin = synchronous_amb(p0, model="linear", pole_model=pole, values=a,
                              controller=identified)
        wn, xi = _equivalent_pd(lin.dynamic_stiffness, r["mass"], r["speed"])
        p = p0.with_(omega_n=wn, xi=xi)
    contact = TDBContact(stiffness=contact_stiffness(t),
                         hysteresis=float(hysteresis_factor(t["restitution"])),
                         impact_velocity=t.get("impact_velocity_floor",
                                               t.get("reference_impact_velocity", 0.05)),
                         friction_velocity_scale=t["friction_velocity_scale"])
    lim = limits if limits is not None else ActuationLimits(
        stroke=t["actuator_stroke"], actuator_force=t["actuator_force_limit"],
        gravity=r["gravity"])
    return actuation_problem(p, variant=variant, amb_model=amb_model, pole_model=pole,
                             amb_values=a, controller=identified, tdb_parameters=t,
                             contact=contact,
                             limits=lim, unbalance_phase=r["unbalance_phase"])


@functools.lru_cache(maxsize=4)
def fig9_actuation_problem(amb_model: AMBModel = "describing-function") -> ActuationProblem:
    """The actuation problem of the builtin Fig. 9 scenario (cached).

    Example
    -------
    >>> fig9_actuation_problem().amb.model
    'describing-function'
    """
    return problem_from_scenario("fig9", amb_model=amb_model)
