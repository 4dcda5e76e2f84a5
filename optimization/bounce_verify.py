"""Bounce orbits checked by co-simulating the FMUs (paper section 3.2, Fig. 7).

A :class:`~.bounce_modes.BounceOrbit` says where the rotor strikes the TDB (angle
from the unbalance in the rotating frame), how fast, and whether the strikes
persist (trapped) or not. :func:`verify_bounce_orbit` starts a co-simulation on
the orbit, right after one impact, and reads the impacts the FMUs produce:

* the rotor is the ``jeffcott`` FMU with the flight model's linear isotropic AMB
  (``k = m omega_n^2``, ``c = 2 xi omega_n m``) and unbalance;
* the TDB is the ``tdb`` FMU in its impulsive limit (stiff Hertz contact with the
  Flores restitution law and Coulomb friction, on a ring that does not move), with
  the parameters of ``[bounce_check]`` in ``models/data/table1.toml``.

Each contact onset in the co-simulation is one impact: time, rotating-frame angle
and arrival normal velocity. The rotor *stays on* the orbit while its impacts keep
coming once per loop within ``angle_tolerance`` and ``speed_tolerance`` of the
predicted ones; it *leaves* at the first impact outside them or when the impacts
stop (free flight to orbit A, or chatter into a continuous rub).

Table 1 itself (``mu = 0.05``) has no bounce orbit (tests/test_bounce_table1.py);
:func:`bounce_check_problem` is Table 1 with the friction and restitution of the
``[bounce_check]`` case, where the Fig. 7 family exists.

Example
-------
>>> from rotorcosim.optimization.bounce_modes import find_bounce_orbits
>>> res = find_bounce_orbits(bounce_check_problem())
>>> [(o.name, o.trapped) for o in res.orbits]
[('B1', True), ('B2', False), ('B3', False), ('B4', False)]
>>> "builtin:jeffcott" in bounce_scenario(res.orbits[0])
True
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..models.component import ComponentError

from .bounce_modes import BounceOrbit
from .problem import ContactProblem, table1_problem

__all__ = ["BOUNCE_CHECK_SECTION", "bounce_check_tdb_parameters", "bounce_check_problem",
           "bounce_scenario", "Impacts", "impact_sequence", "BounceVerification",
           "verify_bounce_orbit"]

#: The table of models/data/table1.toml with the TDB of the check.
BOUNCE_CHECK_SECTION = "bounce_check"


def bounce_check_tdb_parameters() -> dict[str, float]:
    """``tdb`` parameters of the check (``[bounce_check]`` of table1.toml)."""
    from ..models.table1 import table1_parameters

    return table1_parameters(BOUNCE_CHECK_SECTION)


def bounce_check_problem(**changes) -> ContactProblem:
    """Table 1 with the friction and restitution of ``[bounce_check]`` (and ``changes``)."""
    tp = bounce_check_tdb_parameters()
    return table1_problem(**changes).with_(mu=tp["friction_coefficient"],
                                           restitution=tp["restitution"])


def _floats(values: dict[str, float]) -> dict[str, float]:
    return {k: float(v) for k, v in values.items()}


def bounce_scenario(orbit: BounceOrbit, *, stop_time: float = 0.15, step: float = 1e-6,
                    perturbation: float = 0.0, tdb_parameters: dict[str, float] | None = None,
                    effective_unbalance: complex | None = None, actuation_time: float = 0.0
                    ) -> str:
    """Scenario TOML: the rotor leaves the TDB on ``orbit`` at ``t = 0``, unbalance along +x.

    Parameters
    ----------
    orbit:
        The bounce orbit; its problem gives the rotor, AMB, clearance and speed.
    stop_time, step:
        Co-simulation span and communication step (s).
    perturbation:
        Relative change of the departure normal velocity (``0.01``: 1 % faster).
    tdb_parameters:
        ``tdb`` parameters; default :func:`bounce_check_tdb_parameters`. The friction
        coefficient, restitution and clearance are always the orbit's.
    effective_unbalance, actuation_time:
        From ``actuation_time`` (s) the synchronous force on the rotor becomes
        ``effective_unbalance`` (N, complex, phase from the unbalance): the
        unbalance plus an AMB synchronous counter-force, which is what the linear
        AMB of the flight model adds (:func:`~.actuation.effective_unbalance`). It is
        one event setting the ``jeffcott`` unbalance ``e`` and phase ``beta``.

    Raises
    ------
    ComponentError
        If ``stop_time`` or ``step`` is not positive, ``perturbation`` or
        ``effective_unbalance`` is not finite, or ``actuation_time`` is outside
        ``[0, stop_time)``.
    """
    p = orbit.problem
    tp = dict(bounce_check_tdb_parameters() if tdb_parameters is None else tdb_parameters)
    tp.update(friction_coefficient=p.mu, restitution=p.restitution, clearance=p.c_rb)
    if not (np.isfinite(perturbation) and stop_time > 0.0 and step > 0.0):
        raise ComponentError(f"bounce_scenario: expected stop_time > 0, step > 0 and a finite "
                             f"perturbation, found {stop_time}, {step}, {perturbation}")
    if effective_unbalance is not None and not (
            np.isfinite(complex(effective_unbalance)) and 0.0 <= actuation_time < stop_time):
        raise ComponentError(f"bounce_scenario: expected a finite effective_unbalance and "
                             f"0 <= actuation_time < stop_time, found {effective_unbalance}, "
                             f"{actuation_time}")
    alpha, vn, vt, _tau = orbit.impacts[0]
    n = np.exp(1j * alpha)
    z = p.c_rb * n
    v = (vn * (1.0 + perturbation) + 1j * vt) * n
    import tomli_w

    rotor = {"m": p.m_r, "k": p.k_amb, "c": p.c_amb, "e": p.e, "speed": p.speed}
    links = [("rotor.x", "tdb.x_r"), ("rotor.y", "tdb.y_r"), ("rotor.vx", "tdb.vx_r"),
             ("rotor.vy", "tdb.vy_r"), ("tdb.fx", "rotor.fx"), ("tdb.fy", "rotor.fy")]
    data = {
        "name": f"bounce_{orbit.name}",
        "description": f"co-simulation started on bounce orbit {orbit.name} "
                       f"(mu = {p.mu}, restitution = {p.restitution})",
        "experiment": {"stop_time": float(stop_time), "step": float(step),
                       "algorithm": "jacobi", "extrapolation": "linear"},
        "components": {
            "rotor": {"fmu": "builtin:jeffcott", "parameters": _floats(rotor)},
            "tdb": {"fmu": "builtin:tdb", "parameters": _floats(tp), "build": {"n_substeps": 10}},
        },
        "connections": [{"from": a, "to": b} for a, b in links],
        "initial": {"rotor.x_pos": float(z.real), "rotor.y_pos": float(z.imag),
                    "rotor.x_vel": float(v.real), "rotor.y_vel": float(v.imag),
                    "tdb.speed": float(p.speed)},
        "outputs": {"variables": ["rotor.x", "rotor.y", "rotor.vx", "rotor.vy", "tdb.f_normal"],
                    "interval": float(step)},
    }
    if effective_unbalance is not None:
        u = complex(effective_unbalance)
        data["events"] = [{"time": float(actuation_time),
                           "set": {"rotor.e": abs(u) / (p.m_r * p.speed**2),
                                   "rotor.beta": float(np.angle(u))}}]
    return tomli_w.dumps(data)


@dataclass(frozen=True)
class Impacts:
    """Contact onsets of a run: time (s), rotating-frame angle (rad), normal speed (m/s)."""

    time: np.ndarray
    angle: np.ndarray
    normal_speed: np.ndarray
    in_contact_at_end: bool


def impact_sequence(time_s, x, y, vx, vy, f_normal, speed: float, *,
                    clearance: float | None = None) -> Impacts:
    """Impacts of sampled signals: each sample where the normal force becomes positive.

    The angle is that of the rotor centre in the frame rotating with the unbalance
    (unbalance along +x at ``t = 0``); the speed is the centre's outward normal velocity.
    With ``clearance`` (a TDB that does not move) time, position and velocity are
    interpolated linearly to the crossing of ``|z| = clearance`` between the sample
    before the onset and the onset, instead of being read at the onset sample.
    """
    t, f = np.asarray(time_s, float), np.asarray(f_normal, float)
    z = np.asarray(x, float) + 1j * np.asarray(y, float)
    v = np.asarray(vx, float) + 1j * np.asarray(vy, float)
    c = f > 0.0
    i = np.nonzero(c[1:] & ~c[:-1])[0] + 1
    ti, zi, vi = t[i], z[i], v[i]
    if clearance is not None and i.size:
        r0, r1 = np.abs(z[i - 1]), np.abs(z[i])
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.clip(np.where(r1 > r0, (clearance - r0) / (r1 - r0), 1.0), 0.0, 1.0)
        ti = t[i - 1] + s * (t[i] - t[i - 1])
        zi = z[i - 1] + s * (z[i] - z[i - 1])
        vi = v[i - 1] + s * (v[i] - v[i - 1])
    n = zi / np.abs(zi)
    return Impacts(ti, np.angle(zi * np.exp(-1j * speed * ti)), (vi * np.conj(n)).real,
                   bool(c[-1]) if c.size else False)


@dataclass(frozen=True)
class BounceVerification:
    """How a co-simulation started on a bounce orbit went.

    Attributes
    ----------
    orbit:
        Name of the orbit (``"B1"``...).
    predicted_trapped:
        The impact-map multipliers' verdict.
    stays:
        Every co-simulated impact up to the end matched one of the orbit's impacts
        and they kept coming once per loop.
    left_at_s:
        Time of the first impact off the orbit, or of the last impact when they
        stopped; ``None`` when it stays.
    impacts:
        The co-simulated impacts.
    angle_error_deg, speed_error:
        Deviation of each impact from the nearest predicted impact: angle (deg)
        and relative normal speed.
    last_contact_s:
        Time of the last sample in contact (``None``: no contact at all).
    wall_time_s:
        Co-simulation wall time.
    results:
        The co-simulation's recorded signals (rotor position and velocity, TDB force).
    """

    orbit: str
    predicted_trapped: bool
    stays: bool
    left_at_s: float | None
    impacts: Impacts = field(repr=False)
    angle_error_deg: np.ndarray = field(repr=False)
    speed_error: np.ndarray = field(repr=False)
    last_contact_s: float | None = None
    wall_time_s: float = 0.0
    scenario_text: str = field(repr=False, default="")
    results: Any = field(repr=False, default=None)

    def free_after(self, t: float) -> bool:
        """No contact after ``t`` (s): the rotor left the TDB for the contact-free orbit."""
        return self.last_contact_s is None or self.last_contact_s < t

    @property
    def agrees(self) -> bool:
        """The co-simulation did what the multipliers predicted (trapped: stays; else: leaves)."""
        return self.stays == self.predicted_trapped

    def final_errors(self, n: int = 5) -> tuple[float, float]:
        """Largest angle (deg) and relative speed error of the last ``n`` impacts."""
        if self.angle_error_deg.size == 0:
            return float("nan"), float("nan")
        return (float(np.max(np.abs(self.angle_error_deg[-n:]))),
                float(np.max(np.abs(self.speed_error[-n:]))))


def _deviation(orbit: BounceOrbit, imp: Impacts):
    """Angle (deg) and relative speed deviation of each impact from the nearest predicted one."""
    alpha = orbit.impacts[:, 0]
    speed = orbit.impact_speed
    d = np.angle(np.exp(1j * (imp.angle[:, None] - alpha[None, :])))  # wrapped, rad
    j = np.argmin(np.abs(d), axis=1) if d.size else np.zeros(0, int)
    ang = np.degrees(d[np.arange(d.shape[0]), j]) if d.size else np.zeros(0)
    spd = imp.normal_speed / speed[j] - 1.0 if d.size else np.zeros(0)
    return ang, spd


def verify_bounce_orbit(orbit: BounceOrbit, *, stop_time: float = 0.15, step: float = 1e-6,
                        perturbation: float = 0.0, angle_tolerance_deg: float = 10.0,
                        speed_tolerance: float = 0.15,
                        tdb_parameters: dict[str, float] | None = None,
                        effective_unbalance: complex | None = None,
                        actuation_time: float = 0.0) -> BounceVerification:
    """Co-simulate the FMUs from ``orbit`` and say whether the rotor stays on it.

    With ``effective_unbalance`` the synchronous force changes at ``actuation_time``
    (see :func:`bounce_scenario`): an AMB counter-force applied to a rotor bouncing on
    the orbit, whose outcome :meth:`BounceVerification.free_after` tells.

    The tolerances separate "on the orbit" from "gone": the compliant contact moves
    the co-simulated impacts by a few degrees and percent from the impulsive
    prediction (its restitution is not exactly the parameter's), while an orbit
    that is left drifts by tens of degrees within a few loops.

    Raises
    ------
    ScenarioError
        If a ``tdb_parameters`` entry is not a parameter of the TDB FMU or out of its bounds.
    ComponentError
        If the co-simulation fails (the error names the component).
    """
    from ..cosim.run import execute_scenario
    from ..cosim.scenario import parse_scenario

    text = bounce_scenario(orbit, stop_time=stop_time, step=step, perturbation=perturbation,
                           tdb_parameters=tdb_parameters, effective_unbalance=effective_unbalance,
                           actuation_time=actuation_time)
    t0 = time.perf_counter()
    res = execute_scenario(parse_scenario(text, origin=f"bounce_{orbit.name}.toml"), quiet=True)
    wall = time.perf_counter() - t0
    if getattr(res, "error", None):
        raise ComponentError(f"verify_bounce_orbit {orbit.name}: co-simulation failed: {res.error}")
    imp = impact_sequence(res.time, res["rotor.x"], res["rotor.y"], res["rotor.vx"],
                          res["rotor.vy"], res["tdb.f_normal"], orbit.problem.speed,
                          clearance=orbit.problem.c_rb)
    ang, spd = _deviation(orbit, imp)
    off = np.nonzero((np.abs(ang) > angle_tolerance_deg) | (np.abs(spd) > speed_tolerance))[0]
    # the largest gap between impacts of one loop; more than two of them without an impact
    # (or a contact that never ends) means the impacts stopped
    gap = float(np.max(orbit.impacts[:, 3]))
    t_end = float(res.time[-1])
    last = float(imp.time[-1]) if imp.time.size else 0.0
    stopped = imp.in_contact_at_end or t_end - last > 2.0 * gap
    if off.size:
        left = float(imp.time[off[0]])
    elif stopped:
        left = last
    else:
        left = None
    touching = np.nonzero(np.asarray(res["tdb.f_normal"]) > 0.0)[0]
    last_contact = float(res.time[touching[-1]]) if touching.size else None
    return BounceVerification(orbit.name, bool(orbit.trapped), left is None, left, imp, ang, spd,
                              last_contact, wall, text, res)
