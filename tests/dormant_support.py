"""A small component with a dormant law, for the tests of ``ComponentBuilder.dormant``."""

import casadi as ca

from rotorcosim.models.component import ComponentBuilder


def bouncer(dormant: bool = True):
    """A mass on a spring, pushed by the input ``f`` into a Hertzian wall at ``x = gap``.

    ``dormant``: the wall force declared dormant (guard: the penetration), else inline.
    """
    b = ComponentBuilder("bouncer")
    k = b.parameter("k", 1e4)
    kc = b.parameter("kc", 1e9)
    gap = b.parameter("gap", 1e-3)
    f = b.input("f")
    x = b.state("x")
    v = b.state("v")
    pen = x - gap
    wall = -kc * ca.fmax(pen, 0.0) ** 1.5 * (1.0 + 0.3 * ca.tanh(v / 0.01))
    b.der(x, v)
    b.der(v, f - k * x + (b.dormant(wall, pen) if dormant else wall))
    b.output("x_out", x)
    b.output("v_out", v)
    b.output("wall", wall)
    return b.build()
