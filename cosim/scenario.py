"""Scenario files (TOML): what to co-simulate, how, and what to record.

A scenario names the component FMUs, their parameters, the connections, the
master algorithm and its step, scheduled events, initial values, the
recorded outputs and an optional post-processing hook. Every key is
documented in ``docs/scenario.md``. Parsing checks the *structure* (known
keys, types, signs, times on the communication grid, names of components);
:class:`~rotorcosim.cosim.system.System` then checks everything against the
FMUs' model descriptions. Every problem raises :class:`ScenarioError`, whose
``str`` is one line naming the file and the key.

Example
-------
>>> from rotorcosim.cosim.scenario import parse_scenario
>>> scn = parse_scenario('''
... [experiment]
... stop_time = 0.01
... step = 1e-5
... [components.rotor]
... fmu = "builtin:jeffcott"
... [outputs]
... variables = ["rotor.x"]
... ''', origin="demo.toml")
>>> scn.experiment.algorithm, scn.experiment.n_steps
('gauss-seidel', 1000)
>>> parse_scenario('[experiment]\\nstop_time = 1\\nstep = -1\\n'
...                '[components.a]\\nfmu = "a.fmu"', origin="bad.toml")
Traceback (most recent call last):
...
rotorcosim.cosim.scenario.ScenarioError: bad.toml: experiment.step: expected a positive time, found -1
"""

from __future__ import annotations

import math
import os
import re
import tempfile
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Mapping

from .master.ticks import TickError, to_ticks

__all__ = [
    "ScenarioError", "Scenario", "ExperimentSpec", "ComponentSpec", "ConnectionSpec",
    "EventSpec", "OutputSpec", "SummarySpec", "PlotSpec", "parse_scenario",
    "split_name", "save_scenario",
]

Algorithm = Literal["gauss-seidel", "jacobi"]
ALGORITHMS: tuple[str, ...] = ("gauss-seidel", "jacobi")
Extrapolation = Literal["none", "linear"]
EXTRAPOLATIONS: tuple[str, ...] = ("none", "linear")
Coupling = Literal["explicit", "fixed-point", "aitken", "iqn-ils"]
COUPLINGS: tuple[str, ...] = ("explicit", "fixed-point", "aitken", "iqn-ils")
Engine = Literal["compiled", "python"]
ENGINES: tuple[str, ...] = ("compiled", "python")

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_BUILTIN_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")
_VAR = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*\.[^\s]+$")


class ScenarioError(ValueError):
    """A scenario (or the system it describes) is invalid.

    ``str(err)`` is one line: ``"<file>: <key>: <what was expected and found>"``.
    """

    def __init__(self, origin: str, key: str, message: str):
        self.origin = origin
        self.key = key
        self.problem = message
        super().__init__(f"{origin}: {key}: {message}" if key else f"{origin}: {message}")


# ---------------------------------------------------------------------------
# the parsed scenario


@dataclass(frozen=True)
class ExperimentSpec:
    """``[experiment]``: time span, communication step, master algorithm and its options.

    ``coupling`` other than ``"explicit"`` iterates every step (with
    rollback) to ``tolerance`` in at most ``iterations`` iterations;
    ``adaptive`` varies the step between ``min_step`` and ``max_step`` to
    keep the local coupling error below ``error_tolerance`` (``step`` is then
    the grid of events and outputs). ``engine`` picks the loop of the
    fixed-step explicit masters (``None``: compiled where possible). See
    ``docs/scenario.md``.
    """

    stop_time: float
    step: float
    start_time: float = 0.0
    algorithm: Algorithm = "gauss-seidel"
    order: tuple[str, ...] | None = None
    #: ``None``: the algorithm's default ("none" for fixed-step explicit coupling,
    #: "linear" for iterative coupling and adaptive steps)
    extrapolation: Extrapolation | None = None
    coupling: Coupling = "explicit"
    iterations: int = 30
    tolerance: float = 1e-6
    relaxation: float | None = None
    reuse: int = 0
    adaptive: bool = False
    min_step: float | None = None
    max_step: float | None = None
    error_tolerance: float = 1e-3
    indicators: tuple[str, ...] = ()
    nominal: Mapping[str, float] = field(default_factory=dict)
    parallel: bool = False
    threads: int | None = None
    #: ``None``: compiled for fixed-step explicit coupling when every component is an
    #: FMU instance (and not ``parallel``), else Python
    engine: Engine | None = None

    @property
    def n_steps(self) -> int:
        """Number of communication steps from start to stop."""
        return (to_ticks(self.stop_time) - to_ticks(self.start_time)) // to_ticks(self.step)


@dataclass(frozen=True)
class ComponentSpec:
    """``[components.NAME]``: one FMU instance."""

    name: str
    fmu: str
    parameters: Mapping[str, float] = field(default_factory=dict)
    step_ratio: int = 1
    build: Mapping[str, Any] = field(default_factory=dict)

    @property
    def builtin(self) -> str | None:
        """The builtin component name for ``fmu = "builtin:NAME"``, else ``None``."""
        return self.fmu[len("builtin:"):] if self.fmu.startswith("builtin:") else None


@dataclass(frozen=True)
class ConnectionSpec:
    """``[[connections]]``: ``to = factor * from + offset``."""

    source: str
    target: str
    factor: float | None = None
    offset: float = 0.0
    index: int = 0

    @property
    def label(self) -> str:
        return f"connection {self.source} -> {self.target}"


@dataclass(frozen=True)
class EventSpec:
    """``[[events]]``: values written at one communication point."""

    time: float
    values: Mapping[str, float]
    index: int = 0


@dataclass(frozen=True)
class OutputSpec:
    """``[outputs]``: recorded variables (``None`` = every output) and interval."""

    variables: tuple[str, ...] | None = None
    interval: float | None = None
    #: append rows to the result files in chunks during the run (flat memory)
    stream: bool = False
    #: rows per chunk when streaming
    chunk: int = 4096


@dataclass(frozen=True)
class SummarySpec:
    """``[summary]``: a post-processing function ``"module:function"`` and its options."""

    function: str
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PlotSpec:
    """``[plots]``: which recorded signals the standard figures use."""

    orbit: tuple[str, str] | None = None
    tdb: tuple[str, str] | None = None
    clearance: float | None = None
    angle: str | None = None
    force: str | None = None

    @property
    def signals(self) -> tuple[str, ...]:
        """The recorded signals the figures read (each once, in this order)."""
        names = [*(self.orbit or ()), *(self.tdb or ()), self.angle, self.force]
        return tuple(dict.fromkeys(n for n in names if n is not None))


@dataclass(frozen=True)
class Scenario:
    """A parsed, structurally valid scenario."""

    name: str
    origin: str
    text: str
    experiment: ExperimentSpec
    components: Mapping[str, ComponentSpec]
    connections: tuple[ConnectionSpec, ...] = ()
    events: tuple[EventSpec, ...] = ()
    initial: Mapping[str, float] = field(default_factory=dict)
    outputs: OutputSpec = field(default_factory=OutputSpec)
    summary: SummarySpec | None = None
    plots: PlotSpec | None = None
    description: str = ""
    base_dir: Path | None = None
    #: for a scenario imported from an SSP package with the package's FMUs: the
    #: equivalent scenario TOML naming the ``builtin:`` components those FMUs were
    #: exported from (summary hooks that analyse the component models read it);
    #: ``None`` otherwise
    model_text: str | None = None

    def error(self, key: str, message: str) -> ScenarioError:
        """A :class:`ScenarioError` for ``key`` of this scenario's file."""
        return ScenarioError(self.origin, key, message)

    def resolve_path(self, path: str) -> Path:
        """A file path relative to the scenario's folder."""
        p = Path(path).expanduser()
        if not p.is_absolute() and self.base_dir is not None:
            p = self.base_dir / p
        return p


def split_name(name: str) -> tuple[str, str]:
    """``"rotor.x_tdb" -> ("rotor", "x_tdb")`` (split at the first dot)."""
    comp, _, var = name.partition(".")
    return comp, var


# ---------------------------------------------------------------------------
# parsing helpers


class _Parser:
    def __init__(self, origin: str):
        self.origin = origin

    def err(self, key: str, message: str) -> ScenarioError:
        return ScenarioError(self.origin, key, message)

    def table(self, data: Any, key: str) -> dict:
        if not isinstance(data, Mapping):
            raise self.err(key, f"expected a table, found {_kind(data)}")
        return dict(data)

    def keys(self, data: Mapping, key: str, allowed: tuple[str, ...],
             required: tuple[str, ...] = ()) -> None:
        for k in data:
            if k not in allowed:
                where = f"{key}.{k}" if key else k
                raise self.err(where, f"unknown key; expected one of {list(allowed)}")
        for k in required:
            if k not in data:
                raise self.err(f"{key}.{k}" if key else k, "missing required key")

    def number(self, v: Any, key: str) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise self.err(key, f"expected a number, found {_kind(v)} {v!r}")
        if not math.isfinite(v):
            raise self.err(key, f"expected a finite number, found {v}")
        return float(v)

    def boolean(self, v: Any, key: str) -> bool:
        if not isinstance(v, bool):
            raise self.err(key, f"expected true or false, found {_kind(v)} {v!r}")
        return v

    def integer(self, v: Any, key: str, *, minimum: int) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.err(key, f"expected an integer, found {_kind(v)} {v!r}")
        if v < minimum:
            raise self.err(key, f"expected an integer >= {minimum}, found {v!r}")
        return v

    def choice(self, v: Any, key: str, allowed: tuple[str, ...]) -> str:
        v = self.string(v, key)
        if v not in allowed:
            raise self.err(key, f"expected one of {list(allowed)}, found {v!r}")
        return v

    def string(self, v: Any, key: str) -> str:
        if not isinstance(v, str):
            raise self.err(key, f"expected a string, found {_kind(v)} {v!r}")
        return v

    def ticks(self, v: float, key: str) -> int:
        try:
            return to_ticks(v, what=key)
        except TickError as exc:
            raise self.err(key, str(exc).split(": ", 1)[1]) from None

    def variable(self, v: Any, key: str, components: Mapping[str, Any]) -> str:
        v = self.string(v, key)
        if not _VAR.match(v):
            raise self.err(key, f"expected 'component.variable', found {v!r}")
        comp, _ = split_name(v)
        if comp not in components:
            raise self.err(key, f"unknown component {comp!r} in {v!r}; expected one of "
                                f"{list(components)}")
        return v

    def values(self, v: Any, key: str, components: Mapping[str, Any]) -> dict[str, float]:
        tab = self.table(v, key)
        out = {}
        for name, val in tab.items():
            k = f'{key}."{name}"'
            self.variable(name, k, components)
            out[name] = self.number(val, k)
        return out


def _kind(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(v), type(v).__name__)


_TOP = ("name", "description", "experiment", "components", "connections", "events",
        "initial", "outputs", "summary", "plots", "optimization")
_EXPERIMENT = ("start_time", "stop_time", "step", "algorithm", "order", "extrapolation",
               "coupling", "iterations", "tolerance", "relaxation", "reuse", "adaptive",
               "min_step", "max_step", "error_tolerance", "indicators", "nominal", "parallel",
               "threads", "engine")
_COMPONENT = ("fmu", "parameters", "step_ratio", "build")
_CONNECTION = ("from", "to", "factor", "offset")
_EVENT = ("time", "set")
_OUTPUTS = ("variables", "interval", "stream", "chunk")
_SUMMARY = ("function", "options")
_PLOTS = ("orbit", "tdb", "clearance", "angle", "force")


def _experiment_options(P: _Parser, ex: Mapping, algorithm: str, step: float, dt: int,
                        components: Mapping[str, ComponentSpec]) -> dict[str, Any]:
    """The master-algorithm options of ``[experiment]`` (checked for consistency)."""
    opts: dict[str, Any] = {}
    if "extrapolation" in ex:
        opts["extrapolation"] = P.choice(ex["extrapolation"], "experiment.extrapolation",
                                         EXTRAPOLATIONS)
    coupling = P.choice(ex.get("coupling", "explicit"), "experiment.coupling", COUPLINGS)
    opts["coupling"] = coupling
    adaptive = P.boolean(ex.get("adaptive", False), "experiment.adaptive")
    opts["adaptive"] = adaptive
    parallel = P.boolean(ex.get("parallel", False), "experiment.parallel")
    opts["parallel"] = parallel
    iterative = coupling != "explicit"
    # options that only make sense together with another one
    for key, needs, ok in (("iterations", "coupling other than 'explicit'", iterative),
                           ("tolerance", "coupling other than 'explicit'", iterative),
                           ("relaxation", "coupling other than 'explicit'", iterative),
                           ("reuse", "coupling = 'iqn-ils'", coupling == "iqn-ils"),
                           ("min_step", "adaptive = true", adaptive),
                           ("max_step", "adaptive = true", adaptive),
                           ("error_tolerance", "adaptive = true", adaptive),
                           ("indicators", "adaptive = true", adaptive),
                           ("nominal", "adaptive = true or iterative coupling",
                            adaptive or iterative),
                           ("threads", "parallel = true", parallel)):
        if key in ex and not ok:
            raise P.err(f"experiment.{key}", f"applies only with {needs}")
    if "engine" in ex:
        engine = P.choice(ex["engine"], "experiment.engine", ENGINES)
        opts["engine"] = engine
        if engine == "compiled" and (iterative or adaptive or parallel):
            what = ("iterative coupling" if iterative else "adaptive steps" if adaptive
                    else "parallel = true")
            raise P.err("experiment.engine", f"the compiled engine runs fixed-step explicit "
                                             f"coupling on one thread; {what} needs "
                                             f"'python', found 'compiled'")
    if (iterative or adaptive or parallel) and algorithm != "jacobi":
        what = ("iterative coupling" if iterative else "adaptive steps" if adaptive
                else "parallel stepping")
        raise P.err("experiment.algorithm", f"{what} runs the components Jacobi-style; "
                                            f"expected 'jacobi', found {algorithm!r}")
    if iterative or adaptive:
        for name, comp in components.items():
            if comp.step_ratio != 1:
                raise P.err(f"components.{name}.step_ratio",
                            f"{'iterative coupling' if iterative else 'adaptive steps'} step "
                            f"every component together; expected 1, found {comp.step_ratio}")
    if "iterations" in ex:
        opts["iterations"] = P.integer(ex["iterations"], "experiment.iterations", minimum=1)
    for key in ("tolerance", "error_tolerance"):
        if key in ex:
            v = P.number(ex[key], f"experiment.{key}")
            if v <= 0:
                raise P.err(f"experiment.{key}", f"expected a positive number, found {v!r}")
            opts[key] = v
    if "relaxation" in ex:
        v = P.number(ex["relaxation"], "experiment.relaxation")
        if not 0 < v <= 2:
            raise P.err("experiment.relaxation", f"expected a number in (0, 2], found {v!r}")
        opts["relaxation"] = v
    if "reuse" in ex:
        opts["reuse"] = P.integer(ex["reuse"], "experiment.reuse", minimum=0)
    if "threads" in ex:
        opts["threads"] = P.integer(ex["threads"], "experiment.threads", minimum=1)
    for key in ("min_step", "max_step"):
        if key in ex:
            v = P.number(ex[key], f"experiment.{key}")
            if v <= 0:
                raise P.err(f"experiment.{key}", f"expected a positive time, found {v!r}")
            P.ticks(v, f"experiment.{key}")
            opts[key] = v
    lo, hi = opts.get("min_step"), opts.get("max_step")
    if lo is not None and P.ticks(lo, "experiment.min_step") > dt:
        raise P.err("experiment.min_step", f"expected at most step = {step!r} s, found {lo!r}")
    if hi is not None and P.ticks(hi, "experiment.max_step") < (
            P.ticks(lo, "experiment.min_step") if lo is not None else 1):
        raise P.err("experiment.max_step", f"expected at least min_step = {lo!r} s, found "
                                           f"{hi!r}")
    if "indicators" in ex:
        vs = ex["indicators"]
        if not isinstance(vs, list):
            raise P.err("experiment.indicators", f"expected an array of names, found "
                                                 f"{_kind(vs)}")
        opts["indicators"] = tuple(P.variable(v, f"experiment.indicators[{j}]", components)
                                   for j, v in enumerate(vs))
    if "nominal" in ex:
        nominal = P.values(ex["nominal"], "experiment.nominal", components)
        for name, v in nominal.items():
            if v <= 0:
                raise P.err(f'experiment.nominal."{name}"', f"expected a positive scale, found "
                                                            f"{v!r}")
        opts["nominal"] = nominal
    return opts


def parse_scenario(text: str, *, origin: str = "<scenario>",
                   base_dir: str | os.PathLike | None = None, name: str | None = None) -> Scenario:
    """Parse and structurally validate scenario TOML ``text``.

    Parameters
    ----------
    text:
        The TOML source.
    origin:
        File name used in error messages.
    base_dir:
        Folder that relative FMU paths are resolved against.
    name:
        Scenario name when the file has no ``name`` key (default: the file stem).

    Raises
    ------
    ScenarioError
        On the first problem found, naming ``origin`` and the key.
    """
    P = _Parser(origin)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(origin, "", f"not valid TOML ({exc})") from None
    P.keys(data, "", _TOP, required=("experiment", "components"))
    ex = P.table(data["experiment"], "experiment")
    frame, algorithm = _parse_frame(P, ex)
    components = _parse_components(P, data, frame)
    order = _parse_order(P, ex, components)
    options = _experiment_options(P, ex, algorithm, frame.step, frame.dt, components)
    connections = _parse_connections(P, data, components)
    events = _parse_events(P, data, components, frame)
    initial = P.values(data.get("initial", {}), "initial", components)
    outputs = _parse_outputs(P, data, components, frame)
    summary = _parse_summary(P, data)
    plots = _parse_plots(P, data, components)
    sname = data.get("name", name or Path(origin).stem)
    P.string(sname, "name")
    desc = P.string(data.get("description", ""), "description")
    return Scenario(
        name=sname, origin=origin, text=text,
        experiment=ExperimentSpec(frame.stop, frame.step, frame.start, algorithm,  # type: ignore[arg-type]
                                  order, **options),
        components=components, connections=tuple(connections), events=tuple(events),
        initial=initial, outputs=outputs, summary=summary, plots=plots,
        description=desc, base_dir=Path(base_dir) if base_dir is not None else None,
    )


@dataclass(frozen=True)
class _Frame:
    """The run's time frame, in seconds and in ticks."""

    start: float
    stop: float
    step: float
    t0: int
    t1: int
    dt: int


def _parse_frame(P: "_Parser", ex: Mapping[str, Any]) -> tuple[_Frame, str]:
    """``[experiment]``: start, stop, step (whole steps) and the algorithm name."""
    P.keys(ex, "experiment", _EXPERIMENT, required=("stop_time", "step"))
    start = P.number(ex.get("start_time", 0.0), "experiment.start_time")
    stop = P.number(ex["stop_time"], "experiment.stop_time")
    step = P.number(ex["step"], "experiment.step")
    if step <= 0:
        raise P.err("experiment.step", f"expected a positive time, found {ex['step']!r}")
    if start < 0:
        raise P.err("experiment.start_time", f"expected a time >= 0, found {start!r}")
    if stop <= start:
        raise P.err("experiment.stop_time",
                    f"expected a time after start_time = {start!r}, found {stop!r}")
    t0, t1, dt = (P.ticks(start, "experiment.start_time"), P.ticks(stop, "experiment.stop_time"),
                  P.ticks(step, "experiment.step"))
    if (t1 - t0) % dt:
        raise P.err("experiment.stop_time", f"expected a whole number of steps of {step!r} s "
                                            f"after start_time, found {stop!r}")
    algorithm = P.string(ex.get("algorithm", "gauss-seidel"), "experiment.algorithm")
    if algorithm not in ALGORITHMS:
        raise P.err("experiment.algorithm",
                    f"expected one of {list(ALGORITHMS)}, found {algorithm!r}")
    return _Frame(start, stop, step, t0, t1, dt), algorithm


def _parse_components(P: "_Parser", data: Mapping[str, Any],
                      frame: _Frame) -> dict[str, "ComponentSpec"]:
    """``[components.*]``: FMU, parameters, step ratio and build options of each."""
    start, stop, step, t0, t1, dt = (frame.start, frame.stop, frame.step, frame.t0, frame.t1,
                                     frame.dt)
    comps_raw = P.table(data["components"], "components")
    if not comps_raw:
        raise P.err("components", "expected at least one component")
    components: dict[str, ComponentSpec] = {}
    for cname, craw in comps_raw.items():
        key = f"components.{cname}"
        if not _IDENT.match(cname):
            raise P.err(key, f"expected an identifier as component name, found {cname!r}")
        c = P.table(craw, key)
        P.keys(c, key, _COMPONENT, required=("fmu",))
        fmu = P.string(c["fmu"], f"{key}.fmu")
        if fmu.startswith("builtin:") and not _IDENT.match(fmu[8:]):
            raise P.err(f"{key}.fmu", f"expected 'builtin:NAME', found {fmu!r}")
        params = {}
        for pname, pval in P.table(c.get("parameters", {}), f"{key}.parameters").items():
            params[pname] = P.number(pval, f"{key}.parameters.{pname}")
        ratio = c.get("step_ratio", 1)
        if isinstance(ratio, bool) or not isinstance(ratio, int) or ratio < 1:
            raise P.err(f"{key}.step_ratio", f"expected an integer >= 1, found {ratio!r}")
        if (t1 - t0) % (ratio * dt):
            raise P.err(f"{key}.step_ratio",
                        f"expected the run ({stop - start!r} s) to be a whole number of this "
                        f"component's steps ({ratio} x {step!r} s), found {ratio}")
        build = P.table(c.get("build", {}), f"{key}.build")
        components[cname] = ComponentSpec(cname, fmu, params, ratio, build)
    return components


def _parse_order(P: "_Parser", ex: Mapping[str, Any], components) -> tuple[str, ...] | None:
    """``experiment.order``: every component once, or none."""
    order = ex.get("order")
    if order is not None:
        if not isinstance(order, list) or not all(isinstance(o, str) for o in order):
            raise P.err("experiment.order", f"expected an array of component names, found {order!r}")
        if sorted(order) != sorted(components) or len(set(order)) != len(order):
            raise P.err("experiment.order",
                        f"expected each of {list(components)} exactly once, found {order!r}")
        order = tuple(order)
    return order


def _parse_connections(P: "_Parser", data: Mapping[str, Any], components) -> list:
    """``[[connections]]``: from, to, factor and offset of each."""
    conns_raw = data.get("connections", [])
    if not isinstance(conns_raw, list):
        raise P.err("connections", f"expected an array of tables [[connections]], found "
                                   f"{_kind(conns_raw)}")
    connections = []
    for i, craw in enumerate(conns_raw):
        key = f"connections[{i}]"
        c = P.table(craw, key)
        P.keys(c, key, _CONNECTION, required=("from", "to"))
        src = P.variable(c["from"], f"{key}.from", components)
        dst = P.variable(c["to"], f"{key}.to", components)
        factor = P.number(c["factor"], f"{key}.factor") if "factor" in c else None
        offset = P.number(c.get("offset", 0.0), f"{key}.offset")
        connections.append(ConnectionSpec(src, dst, factor, offset, i))
    return connections


def _parse_events(P: "_Parser", data: Mapping[str, Any], components, frame: _Frame) -> list:
    """``[[events]]``: values set at communication points of the components they touch."""
    start, stop, step, t0, dt = frame.start, frame.stop, frame.step, frame.t0, frame.dt
    ev_raw = data.get("events", [])
    if not isinstance(ev_raw, list):
        raise P.err("events", f"expected an array of tables [[events]], found {_kind(ev_raw)}")
    events = []
    for i, eraw in enumerate(ev_raw):
        key = f"events[{i}]"
        e = P.table(eraw, key)
        P.keys(e, key, _EVENT, required=("time", "set"))
        t = P.number(e["time"], f"{key}.time")
        if t > stop:
            raise P.err(f"{key}.time", f"expected a time <= stop_time = {stop!r}, found {t!r}")
        if t < start:
            raise P.err(f"{key}.time", f"expected a time >= start_time = {start!r}, found {t!r}")
        tt = P.ticks(t, f"{key}.time")
        if (tt - t0) % dt:
            raise P.err(f"{key}.time", f"expected a communication point (a whole number of "
                                       f"steps of {step!r} s), found {t!r}")
        values = P.values(e["set"], f"{key}.set", components)
        if not values:
            raise P.err(f"{key}.set", "expected at least one value to set")
        for var in values:
            comp = components[split_name(var)[0]]
            if (tt - t0) % (comp.step_ratio * dt):
                raise P.err(f'{key}.set."{var}"',
                            f"expected the event time to be a communication point of "
                            f"{comp.name} (step_ratio {comp.step_ratio}), found {t!r}")
        events.append(EventSpec(t, values, i))
    return events


def _parse_outputs(P: "_Parser", data: Mapping[str, Any], components,
                   frame: _Frame) -> "OutputSpec":
    """``[outputs]``: recorded variables, interval, streaming."""
    step, dt = frame.step, frame.dt
    out = P.table(data.get("outputs", {}), "outputs")
    P.keys(out, "outputs", _OUTPUTS)
    variables = None
    if "variables" in out:
        vs = out["variables"]
        if not isinstance(vs, list):
            raise P.err("outputs.variables", f"expected an array of names, found {_kind(vs)}")
        variables = tuple(P.variable(v, f"outputs.variables[{j}]", components)
                          for j, v in enumerate(vs))
        dup = {v for v in variables if variables.count(v) > 1}
        if dup:
            raise P.err("outputs.variables", f"expected each variable once, found {sorted(dup)} "
                                             "more than once")
    interval = None
    if "interval" in out:
        interval = P.number(out["interval"], "outputs.interval")
        if interval <= 0:
            raise P.err("outputs.interval", f"expected a positive time, found {interval!r}")
        if P.ticks(interval, "outputs.interval") % dt:
            raise P.err("outputs.interval", f"expected a whole number of steps of {step!r} s, "
                                            f"found {interval!r}")
    stream = P.boolean(out.get("stream", False), "outputs.stream")
    chunk = P.integer(out.get("chunk", 4096), "outputs.chunk", minimum=1)
    if "chunk" in out and not stream:
        raise P.err("outputs.chunk", "applies only with stream = true")
    return OutputSpec(variables, interval, stream, chunk)


def _parse_summary(P: "_Parser", data: Mapping[str, Any]) -> "SummarySpec | None":
    """``[summary]``: the hook ``package.module:function`` and its options."""
    summary = None
    if "summary" in data:
        s = P.table(data["summary"], "summary")
        P.keys(s, "summary", _SUMMARY, required=("function",))
        fn = P.string(s["function"], "summary.function")
        if not re.match(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$", fn):
            raise P.err("summary.function", f"expected 'package.module:function', found {fn!r}")
        summary = SummarySpec(fn, P.table(s.get("options", {}), "summary.options"))
    return summary


def _parse_plots(P: "_Parser", data: Mapping[str, Any], components) -> "PlotSpec | None":
    """``[plots]``: orbit, TDB, clearance, angle and force of the standard figures."""
    plots = None
    if "plots" in data:
        p = P.table(data["plots"], "plots")
        P.keys(p, "plots", _PLOTS)

        def pair(k):
            if k not in p:
                return None
            v = p[k]
            if not isinstance(v, list) or len(v) != 2:
                raise P.err(f"plots.{k}", f"expected [x, y] variable names, found {v!r}")
            return tuple(P.variable(x, f"plots.{k}[{j}]", components) for j, x in enumerate(v))

        clearance = None
        if "clearance" in p:
            clearance = P.number(p["clearance"], "plots.clearance")
            if clearance <= 0:
                raise P.err("plots.clearance", f"expected a positive length, found {clearance!r}")
        plots = PlotSpec(
            orbit=pair("orbit"), tdb=pair("tdb"), clearance=clearance,
            angle=P.variable(p["angle"], "plots.angle", components) if "angle" in p else None,
            force=P.variable(p["force"], "plots.force", components) if "force" in p else None,
        )
    return plots


def save_scenario(path: str | os.PathLike, data: Mapping[str, Any]) -> None:
    """Write a scenario table (as it would be parsed from TOML) atomically.

    Used to export event schedules (e.g. an optimized actuation) as scenario
    files. The result is re-parsed first, so an invalid table writes nothing.
    """
    import tomli_w

    path = Path(path)
    text = tomli_w.dumps(dict(data))
    parse_scenario(text, origin=str(path), base_dir=path.parent)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
