"""Uncertainty sets of a scenario: the variants an actuation has to recover from.

An optional ``[optimization.uncertainty]`` table of the scenario names what a
user does not know well (docs/optimization.md, "Robust actuation")::

    [optimization.uncertainty]
    "amb.pole_model" = ["independent", "coupled", "horseshoe"]   # a builtin model option
    "tdb.contact_stiffness" = { factors = [0.5, 1.0, 2.0] }      # x the scenario's value
    "tdb.friction_coefficient" = { values = "0.04:0.06:3" }      # values (START:STOP:N)
    start_phases = 4                                             # actuation start states

Each key ``"<component>.<name>"`` names a component of the scenario (a
``builtin:`` one: its equations make the optimizer's model) and either

* a **model option** of its ``build`` table (an array of strings or booleans,
  e.g. the AMB ``pole_model``), or
* a **parameter** (a table with ``factors``, multiplying the value the scenario
  gives it or the component's default, or ``values``; each an array or a
  ``"START:STOP:N"`` string). ``contact_stiffness`` of a ``builtin:tdb`` is the
  Hertz constant of its contact, :func:`~rotorcosim.models.bearings.tdb.contact_stiffness`;
  being homogeneous of degree one in ``contact_modulus`` and
  ``bearing_reference_load``, a factor on it multiplies both.

``start_phases = n`` (default 1) starts the actuation at ``n`` states of the
trapped rub: the actuation events shifted by ``k / n`` of a revolution,
``k = 0 .. n - 1`` (rounded to the communication step). The steady-state
recovery conditions of the optimizer do not depend on the start, so these
variants enter the co-simulated verification only.

The variants are the Cartesian product of all lists, the first key varying
slowest and the start phase fastest; or, instead of lists, an explicit list::

    [optimization.uncertainty]
    variants = [{ "amb.pole_model" = "horseshoe", "tdb.contact_stiffness" = { factor = 2.0 } },
                { "tdb.friction_coefficient" = { value = 0.08 } }]

(each entry a table of single values: an option value, ``{ factor = x }`` or
``{ value = x }``; ``start_phases`` applies to each). Each variant is the scenario's own text
with its values written in: the optimizer builds its model from it
(:func:`~.roles.problem_from_scenario`) and the verification co-simulates it.

Example
-------
>>> u = uncertainty_set("fig9")
>>> [v.name for v in u.variants]
['nominal']
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from typing import Any

from ..models.component import ComponentError

__all__ = ["UncertaintyError", "Variant", "UncertaintySet", "uncertainty_set"]

_KEYS_RE = re.compile(r"^[A-Za-z_][\w]*\.[A-Za-z_]\w*$")
#: derived quantities: (builtin type, name) -> the parameters a factor multiplies
DERIVED = {("tdb", "contact_stiffness"): ("contact_modulus", "bearing_reference_load")}


class UncertaintyError(ComponentError):
    """An ``[optimization.uncertainty]`` table that cannot be read."""


@dataclass(frozen=True)
class Variant:
    """One plausible model of the machine: the scenario with some values changed.

    Attributes
    ----------
    name:
        ``"amb.pole_model=horseshoe tdb.contact_stiffness=x2"`` (``"nominal"``
        for no change).
    settings:
        ``{key: value}`` in the table's order (a factor as ``"x2"`` in the name).
    scenario:
        The parsed variant scenario.
    start_phase:
        Index ``k`` of the start state (fraction ``k / start_phases`` of a revolution).
    model_key:
        Variants with the same key have the same optimizer model (they differ
        only in the start state).
    """

    name: str
    settings: dict[str, Any]
    scenario: Any = field(repr=False)
    start_phase: int = 0
    model_key: str = ""

    @property
    def slug(self) -> str:
        """A file-name form of :attr:`name`."""
        return re.sub(r"[^\w.+=-]+", "_", self.name)


@dataclass(frozen=True)
class UncertaintySet:
    """The variants of a scenario (see the module docstring).

    Attributes
    ----------
    variants:
        Every variant, the product of the lists.
    keys:
        The table's keys (without ``start_phases``).
    start_phases:
        Start states per model.
    """

    variants: tuple[Variant, ...]
    keys: tuple[str, ...]
    start_phases: int

    @property
    def models(self) -> tuple[Variant, ...]:
        """One variant per distinct optimizer model (start phase 0)."""
        return tuple(v for v in self.variants if v.start_phase == 0)

    def as_dict(self) -> dict[str, Any]:
        return {"keys": list(self.keys), "start_phases": self.start_phases,
                "variants": [v.name for v in self.variants]}


def _err(scn, key: str, msg: str) -> UncertaintyError:
    return UncertaintyError(f"{scn.origin}: [optimization.uncertainty] {key}: {msg}")


def _numbers(scn, key: str, what: str, spec) -> tuple[float, ...]:
    from ..cosim.sweep.grid import SweepError, _parse_values

    if not isinstance(spec, (str, list)):
        raise _err(scn, key, f"{what}: expected an array of numbers or 'START:STOP:N', found "
                             f"{spec!r}")
    if isinstance(spec, list) and any(isinstance(v, bool) or not isinstance(v, (int, float))
                                      for v in spec):
        raise _err(scn, key, f"{what}: expected numbers, found {spec!r}")
    try:
        vals = _parse_values(key, spec)
    except SweepError as exc:
        raise _err(scn, key, f"{what}: {str(exc).split(': ', 1)[-1]}") from None
    if what == "factors" and any(not v > 0 for v in vals):
        raise _err(scn, key, f"factors: expected values > 0, found {list(vals)}")
    return vals


def _component(scn, key: str):
    from ..models.registry import builtin_component, split_build_options

    comp, _, name = key.partition(".")
    if comp not in scn.components:
        raise _err(scn, key, f"expected a component of the scenario, found {comp!r} (the "
                             f"scenario has {sorted(scn.components)})")
    spec = scn.components[comp]
    if spec.builtin is None:
        raise _err(scn, key, f"expected a builtin: component (its equations make the "
                             f"optimizer's model), found {comp} = {spec.fmu!r}")
    return comp, name, spec, builtin_component(spec.builtin,
                                               **split_build_options(spec.build)[1])


def _option_values(scn, key: str, spec, vals) -> tuple[Any, ...]:
    """Values of a build option, each checked by building the component with it."""
    from ..models.registry import builtin_component, split_build_options

    if not vals or len(set(vals)) != len(vals) or any(
            not isinstance(v, (str, bool)) for v in vals):
        raise _err(scn, key, f"model option: expected an array of distinct strings or booleans, "
                             f"found {vals!r}")
    name = key.partition(".")[2]
    base = split_build_options(spec.build)[1]
    for v in vals:
        try:
            builtin_component(spec.builtin, **{**base, name: v})
        except (ComponentError, TypeError, ValueError) as exc:
            raise _err(scn, key, f"model option {name} = {v!r} of builtin:{spec.builtin}: "
                                 f"{' '.join(str(exc).split())}") from None
    return tuple(vals)


def _parameter_values(scn, key: str, spec, comp_obj, table) -> tuple[tuple, tuple]:
    """``(labels, {parameter: value} per entry)`` of a parameter key."""
    comp, _, name = key.partition(".")
    if not isinstance(table, dict) or len(table) != 1 or next(iter(table)) not in (
            "factors", "values"):
        raise _err(scn, key, f"expected {{ factors = [...] }} or {{ values = [...] }}, found "
                             f"{table!r}")
    what, raw = next(iter(table.items()))
    vals = _numbers(scn, key, what, raw)
    defaults = {q.name: float(q.value) for q in comp_obj.parameters}
    current = {**defaults, **{k: float(v) for k, v in spec.parameters.items()}}
    derived = DERIVED.get((spec.builtin, name))
    if derived is None and name not in defaults:
        raise _err(scn, key, f"expected a parameter of builtin:{spec.builtin} (or one of "
                             f"{[d[1] for d in DERIVED if d[0] == spec.builtin]}), found "
                             f"{name!r}; its parameters are {sorted(defaults)}")
    if derived is not None and what == "values":
        raise _err(scn, key, f"{name} is derived from {list(derived)}: expected factors, "
                             f"found values")
    targets = derived or (name,)
    labels, changes = [], []
    for v in vals:
        labels.append(f"x{v:g}" if what == "factors" else f"{v:g}")
        changes.append({t: (v * current[t] if what == "factors" else v) for t in targets})
    return tuple(labels), tuple(changes)


def _axes(scn, table) -> tuple[list, int]:
    """Per key ``(key, labels, changes)``; ``changes`` are ``("build"|"parameters", comp, {..})``."""
    axes = []
    for key, raw in table.items():
        if key in ("start_phases", "variants"):
            continue
        if not _KEYS_RE.match(key):
            raise _err(scn, key, "expected a key '<component>.<option or parameter>' or "
                                 "'start_phases'")
        comp, name, spec, comp_obj = _component(scn, key)
        if isinstance(raw, list):
            vals = _option_values(scn, key, spec, raw)
            axes.append((key, tuple(str(v) for v in vals),
                         tuple(("build", comp, {name: v}) for v in vals)))
        else:
            labels, changes = _parameter_values(scn, key, spec, comp_obj, raw)
            axes.append((key, labels, tuple(("parameters", comp, c) for c in changes)))
    n = table.get("start_phases", 1)
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise _err(scn, "start_phases", f"expected an integer >= 1, found {n!r}")
    return axes, n


def _combinations(scn, table, axes) -> list[tuple[dict, list]]:
    """``(settings, changes)`` per variant: the product of the axes, or the explicit list."""
    import itertools

    if "variants" not in table:
        return [({a[0]: a[1][i] for a, i in zip(axes, combo)},
                 [a[2][i] for a, i in zip(axes, combo)])
                for combo in itertools.product(*[range(len(a[1])) for a in axes])]
    entries = table["variants"]
    if axes:
        raise _err(scn, "variants", f"expected either lists to combine or an explicit list of "
                                    f"variants, found both (and {[a[0] for a in axes]})")
    if not isinstance(entries, list) or not entries or not all(
            isinstance(e, dict) and e for e in entries):
        raise _err(scn, "variants", f"expected a non-empty array of tables, found {entries!r}")
    out = []
    for j, entry in enumerate(entries):
        one = {}
        for key, v in entry.items():
            if isinstance(v, dict) and len(v) == 1 and next(iter(v)) in ("factor", "value"):
                one[key] = {next(iter(v)) + "s": [next(iter(v.values()))]}
            elif isinstance(v, (str, bool)):
                one[key] = [v]
            else:
                raise _err(scn, f"variants[{j}].{key}", f"expected a model option value or "
                                                        f"{{ factor = x }} / {{ value = x }}, "
                                                        f"found {v!r}")
        single, _n = _axes(scn, one)
        out.append(({a[0]: a[1][0] for a in single}, [a[2][0] for a in single]))
    return out


def _start_shift(scn, k: int, n: int, rotor: str) -> float:
    """``k / n`` of a revolution (s) on the communication grid."""
    from ..models.registry import builtin_component, split_build_options

    spec = scn.components[rotor]
    comp = builtin_component(spec.builtin, **split_build_options(spec.build)[1])
    speed = float(spec.parameters.get("speed", next(q.value for q in comp.parameters
                                                    if q.name == "speed")))
    step = scn.experiment.step
    return round(k / n * 2.0 * math.pi / speed / step) * step


def _variant_text(scn, data: dict, changes, shift: float, actuation_keys) -> str:
    import copy

    import tomli_w

    d = copy.deepcopy(data)
    d.get("optimization", {}).pop("uncertainty", None)
    for where, comp, vals in changes:
        d["components"][comp].setdefault(where, {}).update(vals)
    if shift:
        for ev in d.get("events", []):
            if any(k in actuation_keys for k in ev.get("set", {})):
                ev["time"] = round(float(ev["time"]) + shift, 12)
    return tomli_w.dumps(d)


def uncertainty_set(scenario) -> UncertaintySet:
    """The variants of a scenario's ``[optimization.uncertainty]`` (``nominal`` without one).

    Raises
    ------
    UncertaintyError
        A key that names no component, option or parameter, a value the
        component rejects, or a malformed list (one line naming the key).
    """
    from ..cosim.scenario import ScenarioError, parse_scenario

    from .roles import load, scenario_roles

    scn = load(scenario)
    data = tomllib.loads(scn.text)
    table = data.get("optimization", {}).get("uncertainty", {})
    if not isinstance(table, dict):
        raise _err(scn, "table", f"expected a table, found {table!r}")
    axes, n = _axes(scn, table)
    roles = scenario_roles(scn)
    own = roles.amb or roles.controller
    act_keys = {f"{roles.tdb}.whirl_amplitude", f"{roles.tdb}.whirl_phase",
                f"{own}.controller.counter_force_amplitude",
                f"{roles.controller}.counter_force_amplitude"}
    variants = []
    for settings, changes in _combinations(scn, table, axes):
        base = " ".join(f"{k}={v}" for k, v in settings.items()) or "nominal"
        for k in range(n):
            name = base + (f" start={360.0 * k / n:g}deg" if n > 1 else "")
            text = _variant_text(scn, data, changes, _start_shift(scn, k, n, roles.rotor),
                                 act_keys)
            try:
                vs = parse_scenario(text, origin=f"{scn.origin}[{name}]", base_dir=scn.base_dir,
                                    name=scn.name)
            except ScenarioError as exc:
                raise _err(scn, base, f"the variant is not a valid scenario: "
                                      f"{' '.join(str(exc).split())}") from None
            variants.append(Variant(name, dict(settings), vs, k, base))
    keys = tuple(dict.fromkeys(k for v in variants for k in v.settings))
    return UncertaintySet(tuple(variants), keys, n)
