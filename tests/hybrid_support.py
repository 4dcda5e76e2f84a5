"""Helpers for the bearing tests: rigid rotor, fast hybrid RK4, sampled-data poles, rotor on a TDB.

The helpers are test code: a single-plane rigid rotor written to the system
conventions, a fixed-step RK4 runner that applies discrete updates at the
clock ticks exactly like the FMU wrapper (update, then integrate), and the
exact eigenvalues of a linearized sampled-data loop.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.linalg as sl

from rotorcosim.models.bearings.tdb import tdb
from rotorcosim.models.component import Component, ComponentBuilder
from rotorcosim.models.compose import compose
from rotorcosim.models.table1 import table1_parameters


def rigid_rotor(name: str = "rotor", *, mass: float = 3.25, speed: float = 0.0,
                eccentricity: float = 0.0, gravity: float = 0.0) -> Component:
    """Rigid single-plane rotor: stations ``amb`` and ``tdb`` at the same point (Fig. 5)."""
    b = ComponentBuilder(name, description="rigid rotor, one plane")
    m = b.parameter("mass", mass, unit="kg")
    e = b.parameter("unbalance_eccentricity", eccentricity, unit="m", tunable=True)
    beta = b.parameter("unbalance_phase", 0.0, unit="rad", tunable=True)
    om = b.parameter("speed", speed, unit="rad/s", tunable=True)
    g = b.parameter("gravity", gravity, unit="m/s2", tunable=True)
    f = {k: b.input(k, unit="N") for k in ("fx_amb", "fy_amb", "fx_tdb", "fy_tdb")}
    x = b.state("pos_x", unit="m", nominal=1e-4)
    y = b.state("pos_y", unit="m", nominal=1e-4)
    vx = b.state("vel_x", unit="m/s", nominal=1e-2)
    vy = b.state("vel_y", unit="m/s", nominal=1e-2)
    ang = om * b.time
    fu = m * e * om**2
    b.der(x, vx)
    b.der(y, vy)
    b.der(vx, (fu * ca.cos(ang + beta) + f["fx_amb"] + f["fx_tdb"]) / m)
    b.der(vy, (fu * ca.sin(ang + beta) + f["fy_amb"] + f["fy_tdb"]) / m - g)
    for st in ("amb", "tdb"):
        b.output(f"x_{st}", x, unit="m")
        b.output(f"y_{st}", y, unit="m")
        b.output(f"vx_{st}", vx, unit="m/s")
        b.output(f"vy_{st}", vy, unit="m/s")
    b.output("angle", ang, unit="rad")
    b.output("speed_out", om + 0 * x, unit="rad/s")
    return b.build()


class HybridRun:
    """Fixed-step RK4 with discrete updates at the clock ticks (FMU wrapper order).

    One CasADi call advances one block (one sample period for clocked
    components, ``block`` steps otherwise), so long runs stay fast.
    """

    def __init__(self, c: Component, h: float, *, parameters=None, block: int = 100):
        self.c = c
        self.p = c.parameter_vector(parameters)
        t, x, xd, u, p = c.symbols()
        hs = ca.SX.sym("h") if c.sym == "SX" else ca.MX.sym("h")
        f = c.f
        k1 = f(t, x, xd, u, p)
        k2 = f(t + hs / 2, x + hs / 2 * k1, xd, u, p)
        k3 = f(t + hs / 2, x + hs / 2 * k2, xd, u, p)
        k4 = f(t + hs, x + hs * k3, xd, u, p)
        step = ca.Function("rk4", [t, x, xd, u, p, hs],
                           [ca.vertcat(t + hs, x + hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4))])
        if c.clock is not None:
            ts = float(self.p[c.index("parameters", c.clock.period_parameter)])
            n = int(round(ts / h))
            if abs(n * h - ts) > 1e-9 * ts:
                raise ValueError(f"step {h} does not divide the sample period {ts}")
            self.period = ts
        else:
            n = block
            self.period = n * h
        self.n, self.h = n, h
        tx = ca.SX.sym("tx", 1 + c.n_x) if c.sym == "SX" else ca.MX.sym("tx", 1 + c.n_x)
        acc = ca.Function("acc", [tx, xd, u, p, hs], [step(tx[0], tx[1:], xd, u, p, hs)])
        self._block = acc.mapaccum("block", n)

    def run(self, t_end: float, *, x0=None, xd0=None, u=None):
        """States, discrete states and outputs at the end of every block up to ``t_end``."""
        c = self.c
        x = c.start_vector() if x0 is None else np.asarray(x0, float)
        xd = c.discrete_start_vector() if xd0 is None else np.asarray(xd0, float)
        uu = c.input_vector(u) if not isinstance(u, np.ndarray) else u
        nb = int(round(t_end / self.period))
        T, X, Y = [0.0], [x.copy()], [c.evaluate_outputs(0.0, x, xd, uu, self.p)]
        t = 0.0
        for k in range(nb):
            t0 = k * self.period
            if c.clock is not None:
                xd = c.discrete_update(t0, x, xd, uu, self.p)
            out = np.asarray(self._block(np.concatenate([[t0], x]), xd, uu, self.p, self.h))
            x = out[1:, -1]
            t = (k + 1) * self.period
            T.append(t)
            X.append(x.copy())
            Y.append(c.evaluate_outputs(t, x, xd, uu, self.p))
        return np.array(T), np.array(X), np.array(Y)


def sampled_linear_model(c: Component, *, x0=None, xd0=None, parameters=None,
                         forcing: str | None = None):
    """Exact one-period map ``z_{k+1} = M z_k + q`` of the linearized sampled-data system.

    ``z = [x; xd]`` sampled just before a tick. Linearizes ``f`` and the tick
    update ``h`` at ``(x0, xd0)``; the continuous flow over ``Ts`` with the
    held discrete states is a matrix exponential. ``forcing`` names a
    parameter (e.g. gravity): ``q`` is the response to its value held over
    the period, linearized about zero.
    """
    t, x, xd, u, p = c.symbols()
    pv = c.parameter_vector(parameters)
    x0 = np.zeros(c.n_x) if x0 is None else np.asarray(x0, float)
    xd0 = c.discrete_start_vector() if xd0 is None else np.asarray(xd0, float)
    u0 = c.input_vector()
    f = c.f(t, x, xd, u, p)
    jac = ca.Function("lin", [t, x, xd, u, p],
                      [ca.jacobian(f, x), ca.jacobian(f, xd), ca.jacobian(c.h(t, x, xd, u, p), x),
                       ca.jacobian(c.h(t, x, xd, u, p), xd), ca.jacobian(f, p)])
    p_lin = pv.copy()
    if forcing is not None:
        p_lin[c.index("parameters", forcing)] = 0.0
    a, bd, hx, hd, fp = (np.array(v) for v in jac(0.0, x0, xd0, u0, p_lin))
    ts = float(pv[c.index("parameters", c.clock.period_parameter)])
    n, m = a.shape[0], bd.shape[1]
    aug = np.zeros((n + m + 1, n + m + 1))
    aug[:n, :n], aug[:n, n:n + m] = a, bd
    if forcing is not None:
        k = c.index("parameters", forcing)
        aug[:n, -1] = fp[:, k] * pv[k]
    e = sl.expm(aug * ts)
    phi, gam, q = e[:n, :n], e[:n, n:n + m], e[:n, -1]
    mono = np.block([[phi + gam @ hx, gam @ hd], [hx, hd]])
    return mono, np.concatenate([q, np.zeros(m)])


def sampled_poles(c: Component, *, x0=None, xd0=None, parameters=None) -> np.ndarray:
    """Continuous-equivalent poles ``log(z)/Ts`` of the linearized sampled-data system."""
    mono, _ = sampled_linear_model(c, x0=x0, xd0=xd0, parameters=parameters)
    ts = float(c.parameter_vector(parameters)[c.index("parameters", c.clock.period_parameter)])
    z = np.linalg.eigvals(mono)
    z = z[np.abs(z) > 1e-12]
    s = np.log(z.astype(complex)) / ts
    return s[np.argsort(np.abs(s))]


# --- checks of the helpers themselves ---------------------------------------------


TDB = table1_parameters("tdb")
M_R, M_B = 3.25, TDB["ring_mass"]
M_RED = M_R * M_B / (M_R + M_B)


def rotor_on_tdb(*, speed=0.0, tdb_parameters=None, **tdb_options):
    return compose("rig", {"rotor": rigid_rotor(mass=M_R, speed=speed),
                           "tdb": tdb(parameters=tdb_parameters, **tdb_options)},
                   [("rotor.x_tdb", "tdb.x_r"), ("rotor.y_tdb", "tdb.y_r"),
                    ("rotor.vx_tdb", "tdb.vx_r"), ("rotor.vy_tdb", "tdb.vy_r"),
                    ("rotor.speed_out", "tdb.speed"), ("rotor.angle", "tdb.angle"),
                    ("tdb.fx", "rotor.fx_tdb"), ("tdb.fy", "rotor.fy_tdb")])
