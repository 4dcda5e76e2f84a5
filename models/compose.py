"""Compose components into one component by connecting ports (Modelica ``connect``).

Each instance keeps its own equations; the composite's variables are named
``instance.variable`` for parameters and states, while unconnected inputs and
chosen outputs become the composite's ports. Connected inputs are replaced by
the source output expressions, evaluated in dependency order (outputs with
direct feedthrough chain through the system); an algebraic loop is an error.

Example
-------
>>> from rotorcosim.models.jeffcott import jeffcott
>>> from rotorcosim.models.compose import compose
>>> from rotorcosim.models.component import ComponentBuilder
>>> b = ComponentBuilder("spring")
>>> k = b.parameter("k", 1e5, unit="N/m")
>>> x = b.input("x", unit="m")
>>> _ = b.output("f", -k * x, unit="N")
>>> sys = compose("sys", {"rotor": jeffcott(), "spring": b.build()},
...               [("rotor.x", "spring.x"), ("spring.f", "rotor.fx")])
>>> [i.name for i in sys.inputs]
['rotor.fy']
"""

from __future__ import annotations

import re
from dataclasses import replace
from typing import Iterable, Mapping, Sequence

import casadi as ca

from .component import Component, ComponentError, Output, Parameter, State

__all__ = ["compose"]

_PORT_RE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\.(.+)$")


def _split(port: str, what: str) -> tuple[str, str]:
    m = _PORT_RE.match(port) if isinstance(port, str) else None
    if not m:
        raise ComponentError(f"{what} {port!r}: expected 'instance.variable'")
    return m.group(1), m.group(2)


def _composite_name(inst: str, name: str) -> str:
    return f"{inst}.{name}"


def compose(
    name: str,
    components: Mapping[str, Component],
    connections: Iterable[Sequence[str]],
    *,
    outputs: Sequence[str] | None = None,
    inputs: Sequence[str] | None = None,
    description: str = "",
    flatten_names: bool = False,
) -> Component:
    """Connect ``components`` into one :class:`Component`.

    Parameters
    ----------
    name:
        Name of the composite.
    components:
        ``{instance_name: component}``.
    connections:
        ``(from, to)`` pairs ``("a.output", "b.input")``.
    outputs:
        Composite outputs as ``"a.output"`` (default: every output of every instance).
    inputs:
        Order of the composite inputs (default: every unconnected input, in instance order).
    flatten_names:
        Name composite ports by the bare variable name (``fx``) instead of
        ``instance.fx``; names must then be unique.
    """
    if not components:
        raise ComponentError(f"{name}: compose needs at least one component")
    insts = dict(components)
    sym = "MX" if any(c.sym == "MX" for c in insts.values()) else "SX"
    S = ca.SX if sym == "SX" else ca.MX
    clocked = [k for k, c in insts.items() if c.clock is not None]
    _check_clocks(name, insts, clocked)
    driven = _driven_inputs(name, insts, connections)
    pname = (lambda inst, v: v) if flatten_names else _composite_name

    t = S.sym("time")
    syms, params, states, dstates = _instance_symbols(S, insts)
    free = _free_inputs(name, insts, driven, inputs)
    u_free = {key: S.sym(f"{key[0]}_u{key[1]}") for key in free}
    comp_inputs = [replace(insts[i].inputs[j], name=pname(i, insts[i].inputs[j].name))
                   for i, j in free]

    graph = _Dataflow(name, S, t, insts, syms, driven, u_free)
    for inst in insts:
        for k in range(insts[inst].n_y):
            graph.output_of(inst, k)
    # outputs that were evaluated with placeholder inputs are exact because they
    # do not depend on inputs; now evaluate the dynamics with real inputs
    ode, upd = [], []
    for inst, c in insts.items():
        x, xd, p = syms[inst]
        u = _vcat(S, graph.inputs_of(inst))
        ode.append(c.f(t, x, xd, u, p))
        upd.append(c.h(t, x, xd, u, p))

    out_keys = _output_keys(name, insts, outputs)
    comp_outputs = [Output(pname(i, insts[i].outputs[k].name), insts[i].outputs[k].unit,
                           insts[i].outputs[k].description) for i, k in out_keys]
    y = _vcat(S, [graph.y_val[i][k] for i, k in out_keys])

    names = [o.name for o in comp_outputs] + [i.name for i in comp_inputs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ComponentError(f"{name}: port names are not unique: {dup} (use flatten_names=False)")

    x = _vcat(S, [syms[inst][0] for inst in insts])
    xd = _vcat(S, [syms[inst][1] for inst in insts])
    p = _vcat(S, [syms[inst][2] for inst in insts])
    u = _vcat(S, [u_free[key] for key in free])
    args, argn = [t, x, xd, u, p], ["t", "x", "xd", "u", "p"]
    f = ca.Function(f"{name}_ode", args, [_vcat(S, ode)], argn, ["xdot"])
    g = ca.Function(f"{name}_out", args, [y], argn, ["y"])
    h = ca.Function(f"{name}_upd", args, [_vcat(S, upd)], argn, ["xd_next"])

    if u.numel():
        jac = ca.jacobian(y, u).sparsity()
        comp_outputs = [replace(o, depends_on=tuple(j for j in range(u.numel()) if jac.has_nz(k, j)))
                        for k, o in enumerate(comp_outputs)]
    clock = None
    if clocked:
        c0 = insts[clocked[0]]
        clock = replace(c0.clock, period_parameter=_composite_name(clocked[0], c0.clock.period_parameter))
    return Component(
        name=name, description=description or f"composition of {', '.join(insts)}",
        parameters=tuple(params), inputs=tuple(comp_inputs), outputs=tuple(comp_outputs),
        states=tuple(states), discrete_states=tuple(dstates), clock=clock,
        f=f, g=g, h=h, sym=sym,
    )


def _driven_inputs(name: str, insts: Mapping[str, Component],
                   connections: Iterable[Sequence[str]]) -> dict[tuple[str, int], tuple[str, int]]:
    """``{(instance, input index): (instance, output index)}`` of the connections, checked."""
    driven: dict[tuple[str, int], tuple[str, int]] = {}
    for conn in connections:
        if len(conn) != 2:
            raise ComponentError(f"{name}: connection {conn!r}: expected (from, to)")
        src, dst = conn
        si, sv = _split(src, "connection source")
        di, dv = _split(dst, "connection target")
        for inst in (si, di):
            if inst not in insts:
                raise ComponentError(
                    f"{name}: connection {src} -> {dst}: no instance {inst!r}; "
                    f"expected one of {sorted(insts)}"
                )
        so = insts[si].index("outputs", sv)
        dj = insts[di].index("inputs", dv)
        su, du = insts[si].outputs[so].unit, insts[di].inputs[dj].unit
        if su != du:
            raise ComponentError(
                f"{name}: connection {src} -> {dst}: unit {su!r} does not match {du!r}"
            )
        if (di, dj) in driven:
            raise ComponentError(f"{name}: input {dst} is driven twice")
        driven[(di, dj)] = (si, so)
    return driven


def _instance_symbols(S, insts: Mapping[str, Component]):
    """Fresh state, discrete-state and parameter symbols per instance, and the
    composite's parameters and states named ``instance.name``."""
    syms = {}
    params: list[Parameter] = []
    states: list[State] = []
    dstates: list[State] = []
    for inst, c in insts.items():
        syms[inst] = (S.sym(f"{inst}_x", c.n_x), S.sym(f"{inst}_xd", c.n_xd),
                      S.sym(f"{inst}_p", c.n_p))
        params += [replace(q, name=_composite_name(inst, q.name)) for q in c.parameters]
        states += [replace(s, name=_composite_name(inst, s.name)) for s in c.states]
        dstates += [replace(s, name=_composite_name(inst, s.name)) for s in c.discrete_states]
    return syms, params, states, dstates


def _free_inputs(name: str, insts: Mapping[str, Component], driven,
                 inputs: Sequence[str] | None) -> list[tuple[str, int]]:
    """The unconnected inputs, in instance order or in the order ``inputs`` gives."""
    free = [(inst, j) for inst, c in insts.items() for j in range(c.n_u)
            if (inst, j) not in driven]
    if inputs is None:
        return free
    order = []
    for port in inputs:
        i, v = _split(port, "composite input")
        key = (i, insts[i].index("inputs", v))
        if key not in free:
            raise ComponentError(f"{name}: {port} is connected and cannot be a composite input")
        order.append(key)
    if set(order) != set(free):
        missing = [f"{i}.{insts[i].inputs[j].name}" for i, j in free if (i, j) not in order]
        raise ComponentError(f"{name}: unconnected inputs not listed as composite inputs: {missing}")
    return order


def _output_keys(name: str, insts: Mapping[str, Component],
                 outputs: Sequence[str] | None) -> list[tuple[str, int]]:
    """``(instance, output index)`` of the composite outputs (default: all)."""
    if outputs is None:
        return [(i, k) for i, c in insts.items() for k in range(c.n_y)]
    keys = []
    for port in outputs:
        i, v = _split(port, "composite output")
        if i not in insts:
            raise ComponentError(f"{name}: output {port}: no instance {i!r}")
        keys.append((i, insts[i].index("outputs", v)))
    return keys


class _Dataflow:
    """Outputs and inputs of the instances, evaluated in dependency order.

    An instance's outputs are evaluated once; those with direct feedthrough pull
    their inputs (the outputs of the instances that drive them) first, and a
    cycle of such pulls is an algebraic loop.
    """

    def __init__(self, name, S, t, insts, syms, driven, u_free):
        self.name, self.S, self.t = name, S, t
        self.insts, self.syms, self.driven, self.u_free = insts, syms, driven, u_free
        self.y_val: dict[str, list] = {}
        self.u_val: dict[str, list] = {}
        self.visiting: list[str] = []

    def inputs_of(self, inst: str) -> list:
        if inst in self.u_val:
            return self.u_val[inst]
        c = self.insts[inst]
        vals = []
        for j in range(c.n_u):
            if (inst, j) in self.u_free:
                vals.append(self.u_free[(inst, j)])
            else:
                vals.append(self.output_of(*self.driven[(inst, j)]))
        self.u_val[inst] = vals
        return vals

    def output_of(self, inst: str, k: int):
        if inst in self.y_val:
            return self.y_val[inst][k]
        c = self.insts[inst]
        if any(c.outputs[o].depends_on for o in range(c.n_y)):
            if inst in self.visiting:
                loop = " -> ".join(self.visiting + [inst])
                raise ComponentError(f"{self.name}: algebraic loop through direct feedthrough: {loop}")
            self.visiting.append(inst)
            u = self.inputs_of(inst)
            self.visiting.pop()
        else:
            u = [self.S.zeros(1) for _ in range(c.n_u)]  # outputs do not depend on inputs
        x, xd, p = self.syms[inst]
        self.y_val[inst] = ca.vertsplit(c.g(self.t, x, xd, _vcat(self.S, u), p)) if c.n_y else []
        return self.y_val[inst][k]


def _check_clocks(name: str, insts: Mapping[str, Component], clocked: Sequence[str]) -> None:
    """Several clocked components compose only if they tick together.

    Their period parameters must be fixed (not tunable) and equal; the
    composite ticks with the first one's period parameter, so a scenario must
    not override one of them alone (e.g. two AMB controllers at 10 kHz).
    """
    periods = []
    for k in clocked:
        q = insts[k].parameter(insts[k].clock.period_parameter)
        if q.tunable and len(clocked) > 1:
            raise ComponentError(f"{name}: {k}.{q.name}: several clocked components need fixed "
                                 f"(non-tunable) sample periods, found a tunable one")
        periods.append((f"{k}.{q.name}", q.value))
    if len({v for _, v in periods}) > 1:
        raise ComponentError(f"{name}: clocked components must share one sample period, "
                             f"found {dict(periods)}")


def _vcat(S, items):
    return ca.vertcat(*items) if len(items) else S(0, 1)
