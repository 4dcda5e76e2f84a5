"""Modelica-style component API.

A component declares parameters, inputs, outputs, continuous states and
(optionally) discrete states sampled with a fixed period, and its equations as
CasADi expressions::

    der(x) = f(t, x, xd, u, p)          continuous dynamics
    y      = g(t, x, xd, u, p)          outputs
    xd(t_k+) = h(t_k, x, xd, u, p)      discrete update at t_k = k * Ts

The same object is evaluated numerically in Python (tests, monolithic
reference), turned into an FMU by :mod:`rotorcosim.fmus`, and used
symbolically by :mod:`rotorcosim.optimization`.

Example
-------
>>> from rotorcosim.models.component import ComponentBuilder
>>> b = ComponentBuilder("mass", description="point mass on a spring")
>>> k = b.parameter("k", 1e4, unit="N/m", description="stiffness")
>>> m = b.parameter("m", 1.0, unit="kg", description="mass")
>>> f = b.input("f", unit="N", description="applied force")
>>> x = b.state("x", unit="m", description="position")
>>> v = b.state("v", unit="m/s", description="velocity")
>>> b.der(x, v)
>>> b.der(v, (f - k * x) / m)
>>> _ = b.output("x_out", x, unit="m", description="position")
>>> c = b.build()
>>> float(c.derivatives(0.0, [1e-3, 0.0], u=[0.0])[1])
-10.0
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from typing import Literal, Mapping, Sequence

import casadi as ca
import numpy as np

__all__ = [
    "Parameter",
    "Input",
    "Output",
    "State",
    "Component",
    "ComponentBuilder",
    "ComponentError",
]

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])?$")

SymType = Literal["SX", "MX"]


class ComponentError(ValueError):
    """A component definition or a call on it is invalid."""


@dataclass(frozen=True)
class Parameter:
    """A named, unit-carrying parameter.

    ``tunable`` parameters may be changed between communication steps of an
    FMU (FMI variability ``tunable``); the others are fixed after
    initialization.
    """

    name: str
    value: float
    unit: str = ""
    description: str = ""
    bounds: tuple[float, float] = (-math.inf, math.inf)
    tunable: bool = False

    def check(self, value: float, *, where: str = "") -> float:
        """Return ``value`` as float if it is finite and within bounds, else raise."""
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ComponentError(
                f"{where}{self.name}: expected a real number, found {value!r}"
            ) from None
        if not math.isfinite(v):
            raise ComponentError(f"{where}{self.name}: expected a finite value, found {v}")
        lo, hi = self.bounds
        if not lo <= v <= hi:
            raise ComponentError(
                f"{where}{self.name}: expected a value in [{lo}, {hi}] {self.unit}, found {v}"
            )
        return v


@dataclass(frozen=True)
class Input:
    name: str
    unit: str = ""
    description: str = ""
    start: float = 0.0


@dataclass(frozen=True)
class Output:
    name: str
    unit: str = ""
    description: str = ""
    #: indices (into the component's inputs) this output depends on directly
    #: (FMI direct feedthrough); filled in by the builder from the expression.
    depends_on: tuple[int, ...] = ()

    @property
    def direct_feedthrough(self) -> bool:
        return bool(self.depends_on)


@dataclass(frozen=True)
class State:
    name: str
    start: float = 0.0
    unit: str = ""
    description: str = ""
    nominal: float = 1.0


@dataclass(frozen=True)
class Clock:
    """A fixed-period clock for discrete states: ``t_k = k * period``."""

    period_parameter: str


def _check_name(name: str, kind: str, taken: set[str]) -> None:
    if not isinstance(name, str) or not _NAME_RE.match(name):
        raise ComponentError(
            f"{kind} name {name!r}: expected an identifier (optionally with [index])"
        )
    if name in taken:
        raise ComponentError(f"{kind} name {name!r}: already declared in this component")
    taken.add(name)


class ComponentBuilder:
    """Collects declarations and equations, then :meth:`build` s a :class:`Component`.

    Parameters
    ----------
    name:
        Component (and FMU model) name, an identifier.
    description:
        One line shown in the FMU's ``modelDescription.xml``.
    sym:
        ``"SX"`` for scalar-heavy nonlinear equations (default) or ``"MX"`` for
        components with dense matrix algebra (keeps generated C small).
    """

    def __init__(self, name: str, *, description: str = "", sym: SymType = "SX"):
        if not _NAME_RE.match(name) or "[" in name:
            raise ComponentError(f"component name {name!r}: expected an identifier")
        if sym not in ("SX", "MX"):
            raise ComponentError(f"component {name}: sym must be 'SX' or 'MX', found {sym!r}")
        self.name = name
        self.description = description
        self._S = ca.SX if sym == "SX" else ca.MX
        self._symtype: SymType = sym
        self._names: set[str] = set()
        self.time = self._S.sym("time")
        self._params: list[tuple[Parameter, object]] = []
        self._inputs: list[tuple[Input, object]] = []
        self._states: list[tuple[State, object]] = []
        self._dstates: list[tuple[State, object]] = []
        self._outputs: list[tuple[Output, object]] = []
        self._der: dict[int, object] = {}
        self._update: dict[int, object] = {}
        self._clock: Clock | None = None
        self._dormant: list[tuple[object, object, object]] = []

    # -- declarations -------------------------------------------------------
    def parameter(self, name, value, *, unit="", description="", bounds=None,
                  tunable=False):
        """Declare a real parameter and return its symbol."""
        _check_name(name, "parameter", self._names)
        p = Parameter(name, float(value), unit, description,
                      tuple(bounds) if bounds is not None else (-math.inf, math.inf),
                      bool(tunable))
        p.check(p.value, where=f"{self.name}.")
        s = self._S.sym(name)
        self._params.append((p, s))
        return s

    def input(self, name, *, unit="", description="", start=0.0):
        """Declare a real input and return its symbol."""
        _check_name(name, "input", self._names)
        s = self._S.sym(name)
        self._inputs.append((Input(name, unit, description, float(start)), s))
        return s

    def state(self, name, *, start=0.0, unit="", description="", nominal=1.0):
        """Declare a continuous state and return its symbol; give its ``der``."""
        _check_name(name, "state", self._names)
        s = self._S.sym(name)
        self._states.append((State(name, float(start), unit, description, float(nominal)), s))
        return s

    def discrete_state(self, name, *, start=0.0, unit="", description=""):
        """Declare a state updated only at clock ticks (see :meth:`clock`)."""
        _check_name(name, "discrete state", self._names)
        s = self._S.sym(name)
        self._dstates.append((State(name, float(start), unit, description), s))
        return s

    def clock(self, period_parameter: str):
        """Sample discrete states every ``period_parameter`` seconds."""
        if period_parameter not in [p.name for p, _ in self._params]:
            raise ComponentError(
                f"{self.name}: clock period {period_parameter!r} is not a declared parameter"
            )
        self._clock = Clock(period_parameter)

    # -- equations ---------------------------------------------------------
    def _index(self, table, sym, kind):
        for i, (_, s) in enumerate(table):
            if s is sym:
                return i
        raise ComponentError(f"{self.name}: {kind} symbol {sym} was not declared here")

    def der(self, state, expr):
        """Set ``der(state) = expr``."""
        i = self._index(self._states, state, "state")
        if i in self._der:
            raise ComponentError(f"{self.name}: der({self._states[i][0].name}) given twice")
        self._der[i] = expr

    def update(self, dstate, expr):
        """Set the discrete update ``dstate(t_k+) = expr`` evaluated at a tick."""
        i = self._index(self._dstates, dstate, "discrete state")
        if i in self._update:
            raise ComponentError(f"{self.name}: update({self._dstates[i][0].name}) given twice")
        self._update[i] = expr

    def dormant(self, value, guard):
        """``value``, a law that is exactly zero wherever ``guard < 0``, for use in :meth:`der`.

        Returns a symbol that stands for ``value`` in the expressions given to
        :meth:`der` (and :meth:`update`, :meth:`output`): :attr:`Component.f`
        is built with ``value`` in its place, and :attr:`Component.f_quiet`
        with zero, so that code evaluating the right-hand side (the FMU's
        integrator) can take the cheaper ``f_quiet`` wherever every guard of
        the component is negative (:attr:`Component.guard`) and get the same
        numbers. A contact force is the example: zero (not merely small) out
        of contact, with the gap as the guard.
        """
        z = self._S.sym(f"dormant_{len(self._dormant)}")
        self._dormant.append((z, value, guard))
        return z

    def _dormant_functions(self, ode, upd, y, args, names):
        """``(ode, upd, y)`` with the dormant laws in place, and ``(f_quiet, guard)``."""
        if not self._dormant:
            return ode, upd, y, None, None
        S = self._S
        zs = ca.vertcat(*[z for z, _, _ in self._dormant])
        values = ca.vertcat(*[v for _, v, _ in self._dormant])
        guards: list = []
        for _, _, g in self._dormant:
            if not any(g is h for h in guards):
                guards.append(g)
        quiet = ca.substitute(ode, zs, S.zeros(zs.shape))
        ode, upd, y = (ca.substitute(e, zs, values) for e in (ode, upd, y))
        f_quiet = ca.Function(f"{self.name}_ode_quiet", args, [quiet], names, ["xdot"])
        guard = ca.Function(f"{self.name}_guard", args, [ca.vertcat(*guards)], names,
                            ["guard"])
        return ode, upd, y, f_quiet, guard

    def output(self, name, expr, *, unit="", description=""):
        """Declare an output ``name = expr``; direct feedthrough is found from ``expr``."""
        _check_name(name, "output", self._names)
        self._outputs.append((Output(name, unit, description), expr))
        return expr

    # -- finish ------------------------------------------------------------
    def build(self) -> "Component":
        S = self._S
        missing = [s.name for i, (s, _) in enumerate(self._states) if i not in self._der]
        if missing:
            raise ComponentError(f"{self.name}: no der() given for state(s) {missing}")
        missing = [s.name for i, (s, _) in enumerate(self._dstates) if i not in self._update]
        if missing:
            raise ComponentError(f"{self.name}: no update() given for discrete state(s) {missing}")
        if self._dstates and self._clock is None:
            raise ComponentError(f"{self.name}: discrete states need a clock()")
        if not self._outputs:
            raise ComponentError(f"{self.name}: a component needs at least one output")

        def vcat(items):
            return ca.vertcat(*items) if items else S(0, 1)

        t = self.time
        x = vcat([s for _, s in self._states])
        xd = vcat([s for _, s in self._dstates])
        u = vcat([s for _, s in self._inputs])
        p = vcat([s for _, s in self._params])
        ode = vcat([self._der[i] for i in range(len(self._states))])
        upd = vcat([self._update[i] for i in range(len(self._dstates))])
        y = vcat([e for _, e in self._outputs])
        args = [t, x, xd, u, p]
        names = ["t", "x", "xd", "u", "p"]
        try:
            ode, upd, y, f_quiet, guard = self._dormant_functions(ode, upd, y, args, names)
            f = ca.Function(f"{self.name}_ode", args, [ode], names, ["xdot"])
            g = ca.Function(f"{self.name}_out", args, [y], names, ["y"])
            h = ca.Function(f"{self.name}_upd", args, [upd], names, ["xd_next"])
        except RuntimeError as exc:
            free = re.search(r"variables (\[.*?\]) are free", str(exc))
            if free:
                raise ComponentError(
                    f"{self.name}: equations use symbols that were not declared: {free.group(1)}"
                ) from None
            raise
        # direct feedthrough from the expression structure
        outputs = []
        if u.numel():
            jac = ca.jacobian(y, u).sparsity()
            for k, (o, _) in enumerate(self._outputs):
                deps = tuple(int(j) for j in range(u.numel()) if jac.has_nz(k, j))
                outputs.append(replace(o, depends_on=deps))
        else:
            outputs = [o for o, _ in self._outputs]
        return Component(
            name=self.name,
            description=self.description,
            parameters=tuple(p_ for p_, _ in self._params),
            inputs=tuple(i_ for i_, _ in self._inputs),
            outputs=tuple(outputs),
            states=tuple(s_ for s_, _ in self._states),
            discrete_states=tuple(s_ for s_, _ in self._dstates),
            clock=self._clock,
            f=f, g=g, h=h, sym=self._symtype, f_quiet=f_quiet, guard=guard,
        )


@dataclass(frozen=True, eq=False)
class Component:
    """A built component: declarations plus CasADi functions ``f``, ``g``, ``h``.

    All functions take ``(t, x, xd, u, p)``; ``f`` returns ``der(x)``, ``g`` the
    outputs, ``h`` the discrete update at a clock tick. A component with
    dormant laws (:meth:`ComponentBuilder.dormant`) also has ``f_quiet``, the
    right-hand side with those laws zero, equal to ``f`` wherever every entry
    of ``guard`` is negative (up to the sign of a zero); else both are ``None``.
    """

    name: str
    description: str
    parameters: tuple[Parameter, ...]
    inputs: tuple[Input, ...]
    outputs: tuple[Output, ...]
    states: tuple[State, ...]
    discrete_states: tuple[State, ...]
    clock: Clock | None
    f: ca.Function
    g: ca.Function
    h: ca.Function
    sym: SymType = "SX"
    f_quiet: ca.Function | None = None
    guard: ca.Function | None = None
    _index: dict = field(default_factory=dict, repr=False)

    # -- lookup -----------------------------------------------------------
    def _table(self, kind):
        key = ("table", kind)
        if key not in self._index:
            self._index[key] = {v.name: i for i, v in enumerate(getattr(self, kind))}
        return self._index[key]

    def index(self, kind: Literal["parameters", "inputs", "outputs", "states",
                                  "discrete_states"], name: str) -> int:
        """Position of variable ``name`` in the ``kind`` vector, with a clear error."""
        table = self._table(kind)
        if name not in table:
            raise ComponentError(
                f"{self.name}: no {kind[:-1].replace('_', ' ')} named {name!r}; "
                f"expected one of {sorted(table)}"
            )
        return table[name]

    @property
    def n_x(self) -> int:
        return len(self.states)

    @property
    def n_xd(self) -> int:
        return len(self.discrete_states)

    @property
    def n_u(self) -> int:
        return len(self.inputs)

    @property
    def n_y(self) -> int:
        return len(self.outputs)

    @property
    def n_p(self) -> int:
        return len(self.parameters)

    def parameter(self, name: str) -> Parameter:
        return self.parameters[self.index("parameters", name)]

    # -- numeric vectors --------------------------------------------------
    def parameter_vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Default parameter values, overridden by ``values`` (checked against bounds)."""
        p = np.array([q.value for q in self.parameters], dtype=float)
        for k, v in (values or {}).items():
            i = self.index("parameters", k)
            p[i] = self.parameters[i].check(v, where=f"{self.name}.")
        return p

    def start_vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """Continuous state start values, overridden by ``values``."""
        x = np.array([s.start for s in self.states], dtype=float)
        for k, v in (values or {}).items():
            x[self.index("states", k)] = float(v)
        return x

    def discrete_start_vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        xd = np.array([s.start for s in self.discrete_states], dtype=float)
        for k, v in (values or {}).items():
            xd[self.index("discrete_states", k)] = float(v)
        return xd

    def input_vector(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        u = np.array([i.start for i in self.inputs], dtype=float)
        for k, v in (values or {}).items():
            u[self.index("inputs", k)] = float(v)
        return u

    def _args(self, t, x, xd, u, p):
        x = np.asarray(x, float).reshape(-1) if x is not None else self.start_vector()
        xd = (np.asarray(xd, float).reshape(-1) if xd is not None
              else self.discrete_start_vector())
        u = np.asarray(u, float).reshape(-1) if u is not None else self.input_vector()
        p = np.asarray(p, float).reshape(-1) if p is not None else self.parameter_vector()
        for arr, n, what in ((x, self.n_x, "states"), (xd, self.n_xd, "discrete states"),
                             (u, self.n_u, "inputs"), (p, self.n_p, "parameters")):
            if arr.size != n:
                raise ComponentError(
                    f"{self.name}: expected {n} {what}, found a vector of length {arr.size}"
                )
        return float(t), x, xd, u, p

    def derivatives(self, t, x, xd=None, u=None, p=None) -> np.ndarray:
        """Numeric ``der(x)``."""
        return np.asarray(self.f(*self._args(t, x, xd, u, p))).reshape(-1)

    def evaluate_outputs(self, t, x, xd=None, u=None, p=None) -> np.ndarray:
        """Numeric outputs ``y``."""
        return np.asarray(self.g(*self._args(t, x, xd, u, p))).reshape(-1)

    def discrete_update(self, t, x, xd=None, u=None, p=None) -> np.ndarray:
        return np.asarray(self.h(*self._args(t, x, xd, u, p))).reshape(-1)

    def outputs_dict(self, y: Sequence[float]) -> dict[str, float]:
        return {o.name: float(v) for o, v in zip(self.outputs, y)}

    # -- symbolic ---------------------------------------------------------
    def symbols(self):
        """Fresh symbols ``(t, x, xd, u, p)`` of this component's symbol type."""
        S = ca.SX if self.sym == "SX" else ca.MX
        return (S.sym("t"), S.sym("x", self.n_x), S.sym("xd", self.n_xd),
                S.sym("u", self.n_u), S.sym("p", self.n_p))

    def with_defaults(self, values: Mapping[str, float]) -> "Component":
        """Copy with new default parameter values (checked against bounds)."""
        params = tuple(
            replace(q, value=q.check(values[q.name], where=f"{self.name}."))
            if q.name in values else q for q in self.parameters
        )
        unknown = set(values) - {q.name for q in self.parameters}
        if unknown:
            raise ComponentError(
                f"{self.name}: unknown parameter(s) {sorted(unknown)}; expected one of "
                f"{[q.name for q in self.parameters]}"
            )
        return replace(self, parameters=params, _index={})

    def __repr__(self) -> str:
        return (f"Component({self.name!r}: {self.n_x} states, {self.n_xd} discrete, "
                f"{self.n_u} inputs, {self.n_y} outputs, {self.n_p} parameters)")
