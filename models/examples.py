"""Small example components for demonstrations, tests and benchmarks.

A mass on a ground spring that hits a rigid wall through a Hertz contact: the
simplest stiff contact split across two components (and so two FMUs), the
test bed of the adaptive and iterative master algorithms. A massless spring
between two rotors: outputs that depend directly on the inputs, the test bed of
the masters' feedthrough ordering. Components that fail on purpose (an output
that turns NaN, a state that blows up in finite time) and a first-order lag: the
test bed of the masters' failure handling.

Example
-------
>>> from rotorcosim.models.compose import compose
>>> sys = compose("body_wall", {"b": spring_mass_body(), "w": hertz_wall()},
...               [("b.x", "w.x"), ("b.v", "w.v"), ("w.f", "b.f")])
>>> sys.n_x
2
"""

from __future__ import annotations

import casadi as ca

from .component import Component, ComponentBuilder

__all__ = ["spring_mass_body", "hertz_wall", "rotor_spring", "nan_after", "first_order_lag",
           "blowup"]


def spring_mass_body(name: str = "wall_body") -> Component:
    """Mass (0.1 kg) on a ground spring (100 N/m), starting at 1 m/s; input ``f``, outputs ``x, v``."""
    b = ComponentBuilder(name, description="mass on a ground spring")
    m = b.parameter("m", 0.1, unit="kg", bounds=(1e-9, 1e9))
    k = b.parameter("k", 100.0, unit="N/m")
    f = b.input("f", unit="N", description="contact force")
    x = b.state("x_pos", unit="m")
    v = b.state("x_vel", start=1.0, unit="m/s")
    b.der(x, v)
    b.der(v, (f - k * x) / m)
    b.output("x", x, unit="m")
    b.output("v", v, unit="m/s")
    return b.build()


def hertz_wall(name: str = "hertz_wall") -> Component:
    """Rigid wall at ``c0``: Hertz force ``k_c d^1.5 (1 + chi d')``, no adhesion; ``gap = c0 - x``."""
    b = ComponentBuilder(name, description="rigid wall with Hertz contact")
    c0 = b.parameter("c0", 1e-2, unit="m", description="distance to the wall")
    kc = b.parameter("k_c", 1e9, unit="", description="Hertz constant, N/m^1.5")
    chi = b.parameter("chi", 0.2, unit="s/m", description="Hunt-Crossley damping factor")
    x = b.input("x", unit="m")
    v = b.input("v", unit="m/s")
    d = ca.fmax(0.0, x - c0)
    fn = ca.fmax(0.0, kc * d ** 1.5 * (1 + chi * v))
    b.output("f", -fn, unit="N", description="contact force on the body")
    b.output("gap", c0 - x, unit="m", description="gap to the wall (negative in contact)")
    return b.build()


def rotor_spring(name: str = "spring") -> Component:
    """Massless linear spring (``k`` = 1e5 N/m) between two rotors, direct feedthrough.

    Inputs ``x1, y1, x2, y2`` (m), outputs the forces on rotor 1 ``f1x, f1y`` and on
    rotor 2 ``f2x, f2y`` (N).

    Example
    -------
    >>> s = rotor_spring()
    >>> [o.name for o in s.outputs], s.outputs[0].direct_feedthrough
    (['f1x', 'f1y', 'f2x', 'f2y'], True)
    """
    b = ComponentBuilder(name, description="massless linear spring between two rotors")
    k = b.parameter("k", 1e5, unit="N/m", description="coupling stiffness")
    x1, y1, x2, y2 = (b.input(n, unit="m") for n in ("x1", "y1", "x2", "y2"))
    b.output("f1x", k * (x2 - x1), unit="N")
    b.output("f1y", k * (y2 - y1), unit="N")
    b.output("f2x", -k * (x2 - x1), unit="N")
    b.output("f2y", -k * (y2 - y1), unit="N")
    return b.build()


def nan_after() -> Component:
    """``y = sqrt(T - t)`` (``T`` = 3.05 ms): an output that turns NaN after ``T``."""
    b = ComponentBuilder("root", description="output that turns NaN")
    T = b.parameter("T", 3.05e-3, unit="s")
    x = b.state("x")
    b.der(x, 0.0 * x)
    b.output("y", ca.sqrt(T - b.time))
    return b.build()


def first_order_lag() -> Component:
    """``z' = (u - z) / tau`` (``tau`` = 1 ms); input ``u``, output ``z``."""
    b = ComponentBuilder("lag", description="first-order lag")
    tau = b.parameter("tau", 1e-3, unit="s")
    u = b.input("u")
    z = b.state("z_state")
    b.der(z, (u - z) / tau)
    b.output("z", z)
    return b.build()


def blowup(*, with_input: bool = False) -> Component:
    """``x' = a x^2`` from ``x0 = 2`` (``a`` = 50 1/s): finite-time blow-up at
    ``t* = 1 / (a x0)`` = 10 ms; ``with_input`` adds an input ``u`` that does not act."""
    b = ComponentBuilder("blowup", description="finite-time blow-up")
    a = b.parameter("a", 50.0, unit="1/s")
    u = b.input("u") if with_input else None
    x = b.state("x", start=2.0)
    b.der(x, a * x * x if u is None else a * x * x + 0.0 * u)
    b.output("y", x)
    return b.build()
