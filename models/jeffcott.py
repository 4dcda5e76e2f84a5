"""Jeffcott rotor on linear isotropic bearings with unbalance and an input force.

Equations (stationary frame, rotor angle ``phi = Omega t``)::

    m x'' + c x' + k x = m e Omega^2 cos(Omega t + beta) + f_x
    m y'' + c y' + k y = m e Omega^2 sin(Omega t + beta) + f_y

The steady unbalance response is the classic
``|X| = e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2)``, ``r = Omega / sqrt(k/m)``.
"""

from __future__ import annotations

import casadi as ca

from .component import Component, ComponentBuilder

__all__ = ["jeffcott"]


def jeffcott(name: str = "jeffcott") -> Component:
    """Build the Jeffcott rotor component.

    Example
    -------
    >>> c = jeffcott()
    >>> [o.name for o in c.outputs]
    ['x', 'y', 'vx', 'vy']
    """
    b = ComponentBuilder(name, description="Jeffcott rotor on linear bearings")
    m = b.parameter("m", 3.25, unit="kg", description="rotor mass", bounds=(1e-9, 1e9))
    k = b.parameter("k", 2.925e5, unit="N/m", description="bearing stiffness",
                    bounds=(0.0, 1e12))
    c = b.parameter("c", 390.0, unit="N.s/m", description="bearing damping",
                    bounds=(0.0, 1e9), tunable=True)
    e = b.parameter("e", 1.5e-4, unit="m", description="unbalance eccentricity",
                    bounds=(0.0, 1.0), tunable=True)
    beta = b.parameter("beta", 0.0, unit="rad", description="unbalance phase", tunable=True)
    speed = b.parameter("speed", 1000.0, unit="rad/s", description="rotor speed Omega",
                        tunable=True)
    fx = b.input("fx", unit="N", description="external force, x")
    fy = b.input("fy", unit="N", description="external force, y")
    x = b.state("x_pos", unit="m", description="displacement, x", nominal=1e-4)
    y = b.state("y_pos", unit="m", description="displacement, y", nominal=1e-4)
    vx = b.state("x_vel", unit="m/s", description="velocity, x", nominal=1e-2)
    vy = b.state("y_vel", unit="m/s", description="velocity, y", nominal=1e-2)
    ang = speed * b.time + beta
    fu = m * e * speed**2
    b.der(x, vx)
    b.der(y, vy)
    b.der(vx, (fu * ca.cos(ang) + fx - c * vx - k * x) / m)
    b.der(vy, (fu * ca.sin(ang) + fy - c * vy - k * y) / m)
    b.output("x", x, unit="m", description="displacement, x")
    b.output("y", y, unit="m", description="displacement, y")
    b.output("vx", vx, unit="m/s", description="velocity, x")
    b.output("vy", vy, unit="m/s", description="velocity, y")
    return b.build()
