"""A co-simulation system: named component instances, their values and connections.

:class:`System` resolves each component to a slave factory (a builtin FMU
built on demand, an FMU file from any tool, or a ready slave object such as a
a mock slave), reads the model descriptions and
checks everything *before* anything runs: both ends of every connection
exist, causality output -> input, types and units match (or a conversion
factor is declared), no input is driven twice, parameters/initial values/
event targets exist and may be written, and there is no algebraic loop
through direct-feedthrough outputs. Every error is a
:class:`~rotorcosim.cosim.scenario.ScenarioError` naming the file, the
connection or key, the component and the variable.

Example
-------
>>> from mock_slave import MockSlave  # tests/mock_slave.py
>>> from rotorcosim.cosim.system import System
>>> a = MockSlave("a", outputs={"y": "m"})
>>> b = MockSlave("b", inputs={"u": "mm"})
>>> System({"a": a, "b": b}, [("a.y", "b.u")])
Traceback (most recent call last):
...
rotorcosim.cosim.scenario.ScenarioError: system: connection a.y -> b.u: unit 'm' does not match 'mm' (declare a factor to convert)
>>> s = System({"a": a, "b": b}, [("a.y", "b.u", 1000.0)])
>>> s.gauss_seidel_order()
['a', 'b']
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

from .scenario import Scenario, ScenarioError, split_name
from .slaves import FmuSlave, ModelInfo, Slave, SlaveError, read_model_info

__all__ = ["AlgebraicLoopError", "Connection", "ComponentDef", "System", "resolve_builtin_fmu"]


class AlgebraicLoopError(ScenarioError):
    """The connections close a loop through direct-feedthrough outputs only."""


@dataclass(frozen=True)
class Connection:
    """``target = factor * source + offset`` (names ``"component.variable"``)."""

    source: str
    target: str
    factor: float = 1.0
    offset: float = 0.0
    declared_factor: bool = False
    key: str = ""

    @property
    def label(self) -> str:
        return f"connection {self.source} -> {self.target}"


@dataclass
class ComponentDef:
    """One resolved component: its model description and how to make its slave."""

    name: str
    info: ModelInfo
    factory: Callable[[], Slave]
    parameters: dict[str, float] = field(default_factory=dict)
    step_ratio: int = 1
    source: str = ""


def resolve_builtin_fmu(name: str, **build_options) -> Path:
    """Path of the FMU of builtin component ``name`` (built and cached on demand).

    ``build_options`` holds :func:`~rotorcosim.fmus.build_fmu` keywords and the
    builtin model's own factory options (e.g. ``pole_model`` of ``amb``). A
    cache hit is found before the component is constructed
    (:func:`rotorcosim.fmus.builtin.builtin_fmu`).
    """
    from ..fmus.builtin import builtin_fmu

    return builtin_fmu(name, **build_options)


#: parameter types a scenario may set (FMI 2.0, and the numeric types of FMI 3.0)
_PARAMETER_TYPES = ("Real", "Integer", "Enumeration", "Boolean", "Float32", "Int8", "UInt8",
                    "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")


def _close(name: str, names: Iterable[str]) -> str:
    m = difflib.get_close_matches(name, list(names), n=3, cutoff=0.5)
    return f"; did you mean {' or '.join(repr(x) for x in m)}?" if m else ""


def _unit_note(c: Connection, src, dst) -> str:
    """The note for a connection one side of which declares no unit (nothing to check)."""
    missing = [n for n, v in ((c.source, src), (c.target, dst)) if not v.unit]
    declared = src.unit or dst.unit
    text = (f"{c.label}: {' and '.join(missing)} "
            f"{'declare' if len(missing) > 1 else 'declares'} no unit; connected without a "
            "unit check")
    if declared and not c.declared_factor:
        text += f" (the value is passed as '{declared}')"
    return text


class System:
    """Component instances plus connections, checked on construction.

    Parameters
    ----------
    components:
        ``name -> Slave`` (used once), ``name -> ComponentDef``, or
        ``name -> path`` of an FMU file.
    connections:
        ``(source, target)`` or ``(source, target, factor)`` tuples, or
        :class:`Connection` objects; ``target = factor * source + offset``.
    parameters:
        ``name -> {parameter: value}`` set before initialization.
    step_ratios:
        ``name -> N``: the component steps every N communication steps.
    initial:
        ``{"component.variable": value}`` start values set before initialization.
    origin:
        Label (file name) used in error messages.

    Raises
    ------
    ScenarioError
        On the first invalid connection, value or loop.
    """

    def __init__(self, components: Mapping[str, Slave | ComponentDef | str | Path],
                 connections: Sequence[Connection | tuple] = (), *,
                 parameters: Mapping[str, Mapping[str, float]] | None = None,
                 step_ratios: Mapping[str, int] | None = None,
                 initial: Mapping[str, float] | None = None,
                 order: Sequence[str] | None = None,
                 origin: str = "system",
                 keys: Mapping[str, str] | None = None):
        self.origin = origin
        self._keys = dict(keys or {})
        self.components: dict[str, ComponentDef] = {}
        for name, c in components.items():
            self.components[name] = self._definition(name, c)
        for name, values in (parameters or {}).items():
            if name not in self.components:
                raise self._err(f"parameters.{name}", f"unknown component {name!r}")
            self.components[name].parameters.update(values)
        for name, n in (step_ratios or {}).items():
            if name not in self.components:
                raise self._err(f"step_ratios.{name}", f"unknown component {name!r}")
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise self._err(f"step_ratios.{name}", f"expected an integer >= 1, found {n!r}")
            self.components[name].step_ratio = n
        self.connections: list[Connection] = [self._connection(c) for c in connections]
        self.initial: dict[str, float] = dict(initial or {})
        self._order = list(order) if order is not None else None
        self._check()

    # -- construction ------------------------------------------------------
    def _err(self, key: str, message: str, cls=ScenarioError) -> ScenarioError:
        return cls(self.origin, self._keys.get(key, key), message)

    def _definition(self, name: str, c) -> ComponentDef:
        if isinstance(c, ComponentDef):
            return c
        if isinstance(c, Slave):
            used = []

            def once(slave=c):
                if used:
                    raise RuntimeError(f"{name}: a slave object can be instantiated only once")
                used.append(True)
                return slave
            return ComponentDef(name, c.info, once, source=c.info.source or "slave")
        path = Path(c)
        try:
            info = read_model_info(path)
        except FileNotFoundError:
            raise self._err(f"components.{name}.fmu", f"FMU file '{path}' not found") from None
        except ValueError as exc:
            raise self._err(f"components.{name}.fmu", str(exc)) from None
        if info.fmi_version.startswith("3."):
            from .fmi3_slave import Fmu3Slave

            return ComponentDef(name, info, lambda p=path, n=name, i=info: Fmu3Slave(p, n, info=i),
                                source=str(path))
        if not info.fmi_version.startswith("2."):
            raise self._err(f"components.{name}.fmu",
                            f"expected an FMI 2.0 or 3.0 Co-Simulation FMU, found FMI "
                            f"{info.fmi_version} in '{path}'")
        return ComponentDef(name, info, lambda p=path, n=name, i=info: FmuSlave(p, n, info=i),
                            source=str(path))

    def _connection(self, c) -> Connection:
        if isinstance(c, Connection):
            return c
        if len(c) == 2:
            return Connection(c[0], c[1])
        if len(c) == 3:
            return Connection(c[0], c[1], float(c[2]), declared_factor=True)
        raise ValueError(f"connection {c!r}: expected (source, target[, factor])")

    @classmethod
    def from_scenario(cls, scenario: Scenario, *,
                      fmu_resolver: Callable[..., Path] | None = None) -> "System":
        """Resolve the scenario's components (building builtin FMUs) and check the system.

        Parameters
        ----------
        scenario:
            A parsed scenario.
        fmu_resolver:
            ``resolver(name, **build_options) -> Path | Slave`` for
            ``builtin:NAME`` (default :func:`resolve_builtin_fmu`); a returned
            slave object is used as it is (tests use mock slaves this way).
        """
        resolver = fmu_resolver or resolve_builtin_fmu
        comps: dict[str, ComponentDef | Slave | Path] = {}
        for name, spec in scenario.components.items():
            key = f"components.{name}.fmu"
            if spec.builtin is not None:
                try:
                    path = resolver(spec.builtin, **dict(spec.build))
                except ImportError as exc:
                    raise scenario.error(key, f"cannot build builtin FMUs here ({exc})") from None
                except TypeError as exc:
                    raise scenario.error(f"components.{name}.build",
                                         f"invalid build option ({exc})") from None
                except (ValueError, RuntimeError) as exc:  # unknown builtin, build errors
                    raise scenario.error(key, str(exc).splitlines()[0]) from None
                if isinstance(path, Slave):
                    comps[name] = path
                    continue
            else:
                if spec.build:
                    raise scenario.error(f"components.{name}.build",
                                         "build options apply only to builtin: components")
                path = scenario.resolve_path(spec.fmu)
                if not path.is_file():
                    raise scenario.error(key, f"FMU file '{spec.fmu}' not found (looked at "
                                              f"'{path}')")
            comps[name] = path
        conns = [Connection(c.source, c.target,
                            1.0 if c.factor is None else c.factor, c.offset,
                            declared_factor=c.factor is not None)
                 for c in scenario.connections]
        return cls(
            comps, conns, origin=scenario.origin,
            parameters={n: dict(s.parameters) for n, s in scenario.components.items()},
            step_ratios={n: s.step_ratio for n, s in scenario.components.items()},
            initial=dict(scenario.initial), order=scenario.experiment.order,
            keys={f"parameters.{n}": f"components.{n}.parameters"
                  for n in scenario.components},
        )

    # -- lookup ----------------------------------------------------------
    def variable(self, name: str, key: str):
        """The :class:`VariableInfo` of ``"component.variable"``, with a clear error."""
        comp, var = split_name(name)
        if comp not in self.components:
            raise self._err(key, f"unknown component {comp!r} in {name!r}; expected one of "
                                 f"{list(self.components)}")
        info = self.components[comp].info
        if var not in info.variables:
            raise self._err(key, f"component {comp} ({self._where(comp)}) has no variable "
                                 f"{var!r}{_close(var, info.variables)}")
        return info.variables[var]

    def _where(self, comp: str) -> str:
        return self.components[comp].source or "slave"

    # -- checks ------------------------------------------------------------
    def _check(self) -> None:
        #: one note per connection that could not be unit-checked (a side declares no unit)
        self.notes: list[str] = []
        driven: dict[str, str] = {}
        for c in self.connections:
            key = c.key or c.label
            src = self.variable(c.source, key)
            dst = self.variable(c.target, key)
            if src.causality != "output":
                raise self._err(key, f"{c.source} has causality '{src.causality}', expected "
                                     "'output'")
            if dst.causality != "input":
                raise self._err(key, f"{c.target} has causality '{dst.causality}', expected "
                                     "'input'")
            if src.type != dst.type:
                raise self._err(key, f"type {src.type} of {c.source} does not match type "
                                     f"{dst.type} of {c.target}")
            if src.type != "Real":
                raise self._err(key, f"only Real (FMI 3.0: Float64) connections are supported, "
                                     f"found {src.type}")
            if not (src.unit and dst.unit):
                self.notes.append(_unit_note(c, src, dst))
            elif src.unit != dst.unit and not c.declared_factor:
                raise self._err(key, f"unit '{src.unit}' does not match '{dst.unit}' (declare a "
                                     "factor to convert)")
            if c.target in driven:
                raise self._err(key, f"input {c.target} is already driven by {driven[c.target]}")
            driven[c.target] = c.source
        self.driven = driven
        for name, comp in self.components.items():
            for pname, value in comp.parameters.items():
                key = f"parameters.{name}"
                v = comp.info.variables.get(pname)
                pkey = f"{self._keys.get(key, key)}.{pname}"
                if v is None:
                    raise ScenarioError(self.origin, pkey, f"component {name} ({self._where(name)}) "
                                        f"has no parameter {pname!r}"
                                        f"{_close(pname, comp.info.variables)}")
                if v.causality != "parameter":
                    raise ScenarioError(self.origin, pkey, f"{name}.{pname} has causality "
                                        f"'{v.causality}', expected 'parameter'")
                if (v.type in ("Integer", "Enumeration") or "Int" in v.type) and \
                        not float(value).is_integer():
                    raise ScenarioError(self.origin, pkey, f"{name}.{pname} is {v.type}; "
                                        f"expected a whole number, found {value!r}")
                if v.type not in _PARAMETER_TYPES:
                    raise ScenarioError(self.origin, pkey, f"{name}.{pname} is {v.type}; "
                                        "only numeric parameters can be set")
                self._check_range(v, value, pkey, f"{name}.{pname}")
        for name, value in self.initial.items():
            key = f'initial."{name}"'
            v = self.variable(name, key)
            if v.variability == "constant" or v.type != "Real":
                raise self._err(key, f"{name} is a {v.variability} {v.type}; expected a "
                                     "non-constant Real")
            if name in driven:
                raise self._err(key, f"{name} is driven by connection {driven[name]} -> {name}; "
                                     "it cannot have an initial value")
            if v.causality == "output" or (v.start is None and v.causality != "input"):
                raise self._err(key, f"{name} (causality '{v.causality}') has no settable start "
                                     "value")
            self._check_range(v, value, key, name)
        loop = self.algebraic_loop()
        if loop:
            raise self._err("connections", "algebraic loop through direct-feedthrough outputs: "
                                           + " -> ".join(loop), AlgebraicLoopError)
        if self._order is not None:
            if sorted(self._order) != sorted(self.components):
                raise self._err("experiment.order", f"expected each of {list(self.components)} "
                                                    f"once, found {self._order}")

    def _check_range(self, v, value, key, name):
        if v.min is not None and value < v.min or v.max is not None and value > v.max:
            raise ScenarioError(self.origin, key, f"{name}: expected a value in "
                                f"[{v.min}, {v.max}] {v.unit}, found {value!r}")

    def check_writable(self, name: str, key: str, value: float | None = None) -> None:
        """Check that ``name`` may be written during the run (events) with ``value``."""
        v = self.variable(name, key)
        if v.type != "Real":
            raise self._err(key, f"{name} is {v.type}; only Real values can be set by events")
        if v.causality == "parameter":
            if v.variability != "tunable":
                raise self._err(key, f"{name} is a parameter with variability "
                                     f"'{v.variability}'; events can set only tunable parameters "
                                     "and unconnected inputs")
        elif v.causality == "input":
            if name in self.driven:
                raise self._err(key, f"{name} is driven by {self.driven[name]}; an event cannot "
                                     "set a connected input")
        else:
            raise self._err(key, f"{name} has causality '{v.causality}'; events can set only "
                                 "tunable parameters and unconnected inputs")
        if value is not None:
            self._check_range(v, value, key, name)

    # -- graph ---------------------------------------------------------------
    def feedthrough_edges(self) -> dict[tuple, list[tuple]]:
        """Port graph: nodes ``("in"|"out", comp, var)``; edges along data flow.

        ``out -> in`` for a connection, ``in -> out`` for a direct dependency
        of a connected output on an input of the same component. Outputs
        without direct feedthrough are sources and are left out.
        """
        edges: dict[tuple, list[tuple]] = {}
        used_out = {c.source for c in self.connections}
        for c in self.connections:
            sc, sv = split_name(c.source)
            tc, tv = split_name(c.target)
            edges.setdefault(("in", tc, tv), [])
            if self.components[sc].info.feedthrough(sv):
                edges.setdefault(("out", sc, sv), []).append(("in", tc, tv))
        for src in used_out:
            sc, sv = split_name(src)
            for inp in self.components[sc].info.feedthrough(sv):
                node = ("in", sc, inp)
                if f"{sc}.{inp}" in self.driven:
                    edges.setdefault(node, []).append(("out", sc, sv))
        return edges

    def algebraic_loop(self) -> list[str] | None:
        """One cycle through direct-feedthrough ports (as names), or ``None``."""
        edges = self.feedthrough_edges()
        color: dict[tuple, int] = {}
        stack: list[tuple] = []

        def visit(n):
            color[n] = 1
            stack.append(n)
            for m in edges.get(n, ()):
                if color.get(m, 0) == 1:
                    cyc = stack[stack.index(m):]
                    rank = {c: i for i, c in enumerate(self.components)}
                    outs = [i for i, x in enumerate(cyc) if x[0] == "out"]
                    k = min(outs, key=lambda i: (rank[cyc[i][1]], cyc[i][2])) if outs else 0
                    cyc = cyc[k:] + cyc[:k]
                    return [f"{c}.{v}" for _, c, v in cyc + [cyc[0]]]
                if color.get(m, 0) == 0:
                    r = visit(m)
                    if r:
                        return r
            stack.pop()
            color[n] = 2
            return None

        for n in list(edges):
            if color.get(n, 0) == 0:
                r = visit(n)
                if r:
                    return r
        return None

    def port_schedule(self, nodes: Iterable[tuple] | None = None) -> list[tuple]:
        """A topological order of port nodes (inputs and feedthrough outputs).

        Consecutive nodes of the same component and kind are kept together
        where the order allows, so that the master needs few FMI calls.
        ``nodes`` restricts the schedule to a subset (default: all connected
        inputs and connected feedthrough outputs).
        """
        edges = self.feedthrough_edges()
        all_nodes = set(edges) | {m for ms in edges.values() for m in ms}
        keep = set(all_nodes if nodes is None else nodes)
        # restrict edges transitively through dropped nodes is unnecessary: a
        # subset of a topological order is still ordered; sort the full graph.
        indeg = {n: 0 for n in all_nodes}
        for n, ms in edges.items():
            for m in ms:
                indeg[m] += 1
        comp_rank = {c: i for i, c in enumerate(self.components)}
        ready = [n for n in all_nodes if indeg[n] == 0]
        order: list[tuple] = []
        last = None
        while ready:
            def score(n):
                same = last is not None and n[1] == last[1]
                return (0 if same and n[0] == last[0] else 1 if same else 2,
                        0 if n[0] == "in" else 1, comp_rank[n[1]], n[2])
            ready.sort(key=score)
            n = ready.pop(0)
            order.append(n)
            last = n
            for m in edges.get(n, ()):
                indeg[m] -= 1
                if indeg[m] == 0:
                    ready.append(m)
        if len(order) != len(all_nodes):  # pragma: no cover - loops are rejected earlier
            raise self._err("connections", "algebraic loop", AlgebraicLoopError)
        return [n for n in order if n in keep]

    def gauss_seidel_order(self) -> list[str]:
        """Component order for Gauss-Seidel.

        The explicit ``order`` if given; else a topological order of the
        component connection graph (sources first), with each strongly
        connected group (mutual coupling) kept in declaration order.
        """
        if self._order is not None:
            return list(self._order)
        names = list(self.components)
        succ = {n: set() for n in names}
        for c in self.connections:
            a, b = split_name(c.source)[0], split_name(c.target)[0]
            if a != b:
                succ[a].add(b)
        sccs = _tarjan(names, succ)
        comp_of = {n: i for i, scc in enumerate(sccs) for n in scc}
        # condensation DAG, Kahn with declaration-order tie break
        rank = {n: i for i, n in enumerate(names)}
        csucc = {i: set() for i in range(len(sccs))}
        indeg = {i: 0 for i in range(len(sccs))}
        for a in names:
            for b in succ[a]:
                ia, ib = comp_of[a], comp_of[b]
                if ia != ib and ib not in csucc[ia]:
                    csucc[ia].add(ib)
                    indeg[ib] += 1
        first = {i: min(rank[n] for n in scc) for i, scc in enumerate(sccs)}
        ready = sorted((i for i in indeg if indeg[i] == 0), key=first.get)
        out: list[str] = []
        while ready:
            i = ready.pop(0)
            out.extend(sorted(sccs[i], key=rank.get))
            for j in csucc[i]:
                indeg[j] -= 1
                if indeg[j] == 0:
                    ready.append(j)
            ready.sort(key=first.get)
        return out

    # -- instances -------------------------------------------------------
    def instantiate(self, start_time: float, stop_time: float | None) -> dict[str, Slave]:
        """Create, parameterize and initialize every slave (all or nothing).

        Raises
        ------
        ScenarioError
            If a slave cannot be created or initialized; slaves already made
            are freed.
        """
        slaves: dict[str, Slave] = {}
        try:
            for name, comp in self.components.items():
                key = f"components.{name}"
                try:
                    slave = comp.factory()
                    slaves[name] = slave
                    slave.instantiate()
                    values = dict(comp.parameters)
                    values.update({split_name(k)[1]: v for k, v in self.initial.items()
                                   if split_name(k)[0] == name})
                    if values:
                        slave.set_values(values)
                    slave.setup_experiment(start_time, stop_time)
                    slave.enter_initialization_mode()
                    slave.exit_initialization_mode()
                except SlaveError as exc:
                    raise self._err(key, f"cannot instantiate and initialize: {exc}") from None
        except BaseException:
            for s in slaves.values():
                try:
                    s.free()
                except Exception:  # pragma: no cover - best effort cleanup
                    pass
            raise
        return slaves


def _tarjan(nodes: list[str], succ: Mapping[str, set]) -> list[list[str]]:
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = [0]

    def strong(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(succ[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while True:
                w = stack.pop()
                on.discard(w)
                scc.append(w)
                if w == v:
                    break
            out.append(scc)

    for v in nodes:
        if v not in index:
            strong(v)
    return out
