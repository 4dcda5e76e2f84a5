"""Sweep grids: ``--param`` parsing, swept-name checks, the points and their keys.

A grid is one value list per swept name (``rotor.k``, ``events[0].time``,
``initial.rotor.x_pos``, ``experiment.stop_time``...; the names are listed in
:mod:`rotorcosim.cosim.sweep`); its points are the Cartesian product.
:meth:`SweepGrid.check` checks every name against the scenario and the FMUs'
model descriptions, :func:`point_text` writes a point into the scenario TOML
and :func:`point_key` names a point in the journal. The public names are
re-exported by :mod:`rotorcosim.cosim.sweep`.

Example
-------
>>> from rotorcosim.cosim.sweep.grid import SweepGrid, point_key
>>> g = SweepGrid.from_specs(["rotor.speed=500:1500:3", "rotor.e=1e-4,2e-4"])
>>> g.size, [p.kind for p in g.parameters]
(6, ['parameter', 'parameter'])
>>> len(point_key("x", g.points()[0]))
16
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import itertools
import json
import math
import re
import tomllib
from dataclasses import dataclass
from typing import Iterable, Literal, Mapping, Sequence

import numpy as np

from ..scenario import Scenario, ScenarioError

__all__ = [
    "SweepError", "SweepParameter", "SweepGrid", "ParameterKind", "parse_param", "point_text",
    "point_key",
]

ParameterKind = Literal["parameter", "event", "event-time", "initial", "experiment"]
_EXPERIMENT_KEYS = ("start_time", "stop_time", "step")
_IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
_RE_EVENT_TIME = re.compile(rf"^events\[(\d+)\]\.time$")
_RE_EVENT = re.compile(rf"^events\[(\d+)\]\.({_IDENT}\.\S+)$")
_RE_INITIAL = re.compile(rf"^initial\.({_IDENT}\.\S+)$")
_RE_EXPERIMENT = re.compile(rf"^experiment\.({_IDENT})$")
_RE_LONG = re.compile(rf"^components\.({_IDENT})\.(\S+)$")
_RE_SHORT = re.compile(rf"^({_IDENT})\.(\S+)$")
_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RE_LINSPACE = re.compile(rf"^\s*({_NUM})\s*:\s*({_NUM})\s*:\s*(\d+)\s*$")


class SweepError(ValueError):
    """A sweep is invalid (bad ``--param``, unknown name, no values...); nothing ran."""


# public home: tracebacks and pickles name the module users import it from
SweepError.__module__ = "rotorcosim.cosim.sweep"


# ---------------------------------------------------------------------------
# the grid


@dataclass(frozen=True)
class SweepParameter:
    """One swept name and its values.

    Attributes
    ----------
    name:
        The name as given (``"rotor.k"``, ``"events[0].rotor.beta"``...).
    values:
        The values, in order.
    kind:
        What the name addresses.
    target:
        ``(component, parameter)`` for ``"parameter"``, ``(K, "comp.var")`` for
        ``"event"``, ``(K,)`` for ``"event-time"``, ``("comp.var",)`` for
        ``"initial"``, ``(key,)`` for ``"experiment"``.
    unit:
        The variable's unit from the model description (filled in by
        :meth:`SweepGrid.check`; ``"s"`` for times).
    """

    name: str
    values: tuple[float, ...]
    kind: ParameterKind
    target: tuple
    unit: str = ""

    @property
    def label(self) -> str:
        """Axis label: name and unit."""
        return f"{self.name} [{self.unit}]" if self.unit else self.name


def _classify(name: str) -> tuple[ParameterKind, tuple]:
    m = _RE_EVENT_TIME.match(name)
    if m:
        return "event-time", (int(m.group(1)),)
    m = _RE_EVENT.match(name)
    if m:
        return "event", (int(m.group(1)), m.group(2))
    if name.startswith("events"):
        raise SweepError(f"--param {name}: expected 'events[K].component.variable' or "
                         f"'events[K].time', found {name!r}")
    m = _RE_INITIAL.match(name)
    if m:
        return "initial", (m.group(1),)
    m = _RE_EXPERIMENT.match(name)
    if m:
        if m.group(1) not in _EXPERIMENT_KEYS:
            raise SweepError(f"--param {name}: expected one of "
                             f"{['experiment.' + k for k in _EXPERIMENT_KEYS]}, found {name!r}")
        return "experiment", (m.group(1),)
    m = _RE_LONG.match(name) or _RE_SHORT.match(name)
    if m and "." not in m.group(2):
        return "parameter", (m.group(1), m.group(2))
    raise SweepError(f"--param {name}: expected 'component.parameter', "
                     f"'events[K].component.variable', 'events[K].time', "
                     f"'initial.component.variable' or 'experiment.KEY', found {name!r}")


def _parse_values(name: str, spec: str | Sequence[float] | np.ndarray) -> tuple[float, ...]:
    where = f"--param {name}={spec}" if isinstance(spec, str) else f"parameter {name}"
    if isinstance(spec, str):
        m = _RE_LINSPACE.match(spec)
        if m:
            a, b, n = float(m.group(1)), float(m.group(2)), int(m.group(3))
            if n < 1:
                raise SweepError(f"{where}: expected N >= 1 points, found {n}")
            if n == 1 and a != b:
                raise SweepError(f"{where}: one point (N = 1) needs START == STOP, found "
                                 f"{a!r} and {b!r}")
            # rounded to 15 significant digits: 0.3, not 0.30000000000000004
            vals = [float(f"{v:.15g}") for v in np.linspace(a, b, n)]
        elif ":" in spec:
            raise SweepError(f"{where}: expected START:STOP:N or v1,v2,..., found {spec!r}")
        else:
            vals = []
            for part in spec.split(","):
                try:
                    vals.append(float(part))
                except ValueError:
                    raise SweepError(f"{where}: expected START:STOP:N or v1,v2,..., found "
                                     f"{spec!r} ({part.strip()!r} is not a number)") from None
    else:
        try:
            vals = [float(v) for v in np.asarray(spec, dtype=float).ravel()]
        except (TypeError, ValueError):
            raise SweepError(f"{where}: expected a sequence of numbers, found {spec!r}") from None
    if not vals:
        raise SweepError(f"{where}: expected at least one value, found none")
    bad = [v for v in vals if not math.isfinite(v)]
    if bad:
        raise SweepError(f"{where}: expected finite values, found {bad[0]!r}")
    if len(set(vals)) != len(vals):
        dup = sorted({v for v in vals if vals.count(v) > 1})
        raise SweepError(f"{where}: expected distinct values, found {dup} more than once")
    return tuple(vals)


def parse_param(spec: str) -> tuple[str, tuple[float, ...]]:
    """Parse one ``--param NAME=START:STOP:N`` or ``NAME=v1,v2,...``.

    Example
    -------
    >>> parse_param("rotor.speed=0:1:5")
    ('rotor.speed', (0.0, 0.25, 0.5, 0.75, 1.0))
    >>> parse_param("events[0].rotor.beta=0,1.5")
    ('events[0].rotor.beta', (0.0, 1.5))
    """
    name, eq, values = spec.partition("=")
    name = name.strip()
    if not eq or not name or not values.strip():
        raise SweepError(f"--param {spec}: expected NAME=START:STOP:N or NAME=v1,v2,..., "
                         f"found {spec!r}")
    _classify(name)
    return name, _parse_values(name, values.strip())


@dataclass(frozen=True)
class SweepGrid:
    """The swept parameters; the points are their Cartesian product.

    The first parameter varies slowest (``itertools.product`` order); point
    ``i`` of the grid has index ``i`` in ``sweep.csv``.
    """

    parameters: tuple[SweepParameter, ...]

    @classmethod
    def from_mapping(cls, params: Mapping[str, str | Sequence[float]]) -> "SweepGrid":
        """From ``{name: values}`` (a sequence, or a ``"START:STOP:N"``/``"v1,v2"`` string)."""
        if not params:
            raise SweepError("expected at least one swept parameter, found none")
        out = []
        for name, spec in params.items():
            if not isinstance(name, str):
                raise SweepError(f"parameter names must be strings, found {name!r}")
            kind, target = _classify(name)
            out.append(SweepParameter(name, _parse_values(name, spec), kind, target))
        return cls(tuple(out))

    @classmethod
    def from_specs(cls, specs: Sequence[str]) -> "SweepGrid":
        """From ``--param`` strings; a name given twice is an error."""
        if not specs:
            raise SweepError("expected at least one --param NAME=START:STOP:N, found none")
        params: dict[str, tuple[float, ...]] = {}
        for s in specs:
            name, vals = parse_param(s)
            if name in params:
                raise SweepError(f"--param {s}: {name} is already swept")
            params[name] = vals
        return cls.from_mapping(params)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(p.values) for p in self.parameters)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def points(self) -> list[dict[str, float]]:
        """Every point as ``{name: value}``, in grid order."""
        return [dict(zip(self.names, vals))
                for vals in itertools.product(*(p.values for p in self.parameters))]

    def check(self, scenario: Scenario, system) -> "SweepGrid":
        """Check every name against the scenario and its system; return the grid with units.

        Raises
        ------
        SweepError
            Naming the swept name, what was expected and what was found.
        """
        out = []
        targets: dict[tuple, str] = {}
        for p in self.parameters:
            unit = _check_target(p, scenario, system)
            key = (p.kind, p.target)
            if key in targets:
                raise SweepError(f"parameter {p.name}: addresses the same value as "
                                 f"{targets[key]}")
            targets[key] = p.name
            out.append(dataclasses.replace(p, unit=unit))
        return SweepGrid(tuple(out))


def _close(name: str, names: Iterable[str]) -> str:
    import difflib

    m = difflib.get_close_matches(name, list(names), n=3, cutoff=0.5)
    return f"; did you mean {' or '.join(repr(x) for x in m)}?" if m else ""


def _check_target(p: SweepParameter, scn: Scenario, system) -> str:
    where = f"parameter {p.name} (scenario {scn.origin})"
    if p.kind == "parameter":
        comp, pname = p.target
        if comp not in scn.components:
            raise SweepError(f"{where}: unknown component {comp!r}; expected one of "
                             f"{list(scn.components)}{_close(comp, scn.components)}")
        variables = system.components[comp].info.variables
        v = variables.get(pname)
        if v is None:
            params = [n for n, x in variables.items() if x.causality == "parameter"]
            hint = _close(pname, params) or f"; its parameters are {params}"
            raise SweepError(f"{where}: component {comp} has no parameter {pname!r}{hint}")
        if v.causality != "parameter":
            raise SweepError(f"{where}: {comp}.{pname} has causality '{v.causality}', "
                             "expected 'parameter'")
        if v.type not in ("Real", "Integer"):
            raise SweepError(f"{where}: {comp}.{pname} is {v.type}; expected a Real or "
                             "Integer parameter")
        return v.unit or ""
    if p.kind in ("event", "event-time"):
        k = p.target[0]
        if k >= len(scn.events):
            raise SweepError(f"{where}: expected an event index < {len(scn.events)} (the "
                             f"scenario has {len(scn.events)} [[events]]), found {k}")
        if p.kind == "event-time":
            return "s"
        var = p.target[1]
        try:
            system.check_writable(var, f"events[{k}].set")
        except ScenarioError as exc:
            raise SweepError(f"{where}: {exc.problem}") from None
        return system.variable(var, p.name).unit or ""
    if p.kind == "initial":
        var = p.target[0]
        try:
            v = system.variable(var, p.name)
        except ScenarioError as exc:
            raise SweepError(f"{where}: {exc.problem}") from None
        if v.causality == "output" or v.type != "Real":
            raise SweepError(f"{where}: {var} ({v.causality} {v.type}) has no settable "
                             "start value")
        return v.unit or ""
    return "s"  # experiment times


def _apply(data: dict, p: SweepParameter, value: float) -> None:
    if p.kind == "parameter":
        comp, pname = p.target
        data["components"][comp].setdefault("parameters", {})[pname] = value
    elif p.kind == "event":
        data["events"][p.target[0]]["set"][p.target[1]] = value
    elif p.kind == "event-time":
        data["events"][p.target[0]]["time"] = value
    elif p.kind == "initial":
        data.setdefault("initial", {})[p.target[0]] = value
    else:
        data["experiment"][p.target[0]] = value


def point_text(scenario: Scenario, grid: SweepGrid, point: Mapping[str, float]) -> str:
    """The TOML text of one point: the base scenario with the point's values written in."""
    import tomli_w

    data = copy.deepcopy(tomllib.loads(scenario.text))
    data.setdefault("name", scenario.name)
    for p in grid.parameters:
        _apply(data, p, float(point[p.name]))
    return tomli_w.dumps(data)


def point_key(scenario_text: str, point: Mapping[str, float]) -> str:
    """16 hex digits of SHA-256 over the scenario text and the point's values.

    Independent of the order of the names and of the rest of the grid, so a
    grid that is extended later reuses the points already run.

    Example
    -------
    >>> point_key("x", {"a.b": 1.0, "a.c": 2.0}) == point_key("x", {"a.c": 2.0, "a.b": 1.0})
    True
    """
    payload = json.dumps({"scenario": scenario_text,
                          "point": {k: repr(float(v)) for k, v in point.items()}},
                         sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()[:16]
