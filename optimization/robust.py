"""Robust actuation: the least actuation that leaves no trapped mode in any of several models.

Scenario-based formulation. The models are the variants of an uncertainty set
(:mod:`.uncertainty`), each an :class:`~.actuation_balance.ActuationProblem`
built from the variant scenario's own components. The decision variables, the
actuation ``(x_c, y_c, F_x, F_y)``, are shared; every model ``v`` contributes
one :func:`~.actuation.recovery_block` (the single-model NLP's constraints:
no synchronous rub, orbit A contact-free, AMB current budget, no trapped bounce
orbit) per *probe* ``(s, d)``: the actuation scaled by ``s`` and turned by
``d`` in phase. The probes are ``(1, 0)``, ``(1 / margin, 0)`` and
``(1, -w/2)``, ``(1, +w/2)`` (``w`` the phase window), so in each model the
answer itself, the answer at ``1 / margin`` of its amplitude and the answer
turned by half the window either way recover: the margins the co-simulated
verification measures (:mod:`.robust_verify`) are imposed in the model. The
objective is the single-model effort; IPOPT from the same starts, the same
exchange method (the violating minima of every block's tangential deficit are
tracked by that block from the next pass on, :class:`~.actuation.AngleSet`).

If no start converges the set is diagnosed: each model is solved alone (with
its probes); a model that cannot be covered alone is named, else the first
model that cannot be covered together with the ones before it.

Example
-------
>>> from rotorcosim.optimization.roles import problem_from_scenario   # doctest: +SKIP
>>> r = optimize_robust([("nominal", problem_from_scenario("fig9"))])  # doctest: +SKIP
>>> r.predicted_recovery                                             # doctest: +SKIP
True
"""

from __future__ import annotations

import math
import time
import uuid
from dataclasses import dataclass, replace
from typing import Any, Sequence

import casadi as ca
import numpy as np

from ..models.component import ComponentError

from .actuation import (Actuation, ActuationOptions, AngleSet, ActuationProblem, Actuators,
                        StartStatistics, StartsMap, _start_points,
                        assess_actuation, block_start, bounce_threshold, ipopt_options,
                        next_angles, recovery_block, solve_cached, stack_constraints)

__all__ = ["RobustInfeasible", "probes", "probe_actuation", "ModelCheck", "RobustResult",
           "RobustTask", "solve_robust_start", "optimize_robust"]


class RobustInfeasible(ComponentError):
    """No actuation within the actuator limits recovers from every model of the set."""


def probes(margin: float, phase_window_deg: float) -> tuple[tuple[float, float], ...]:
    """``(scale, phase offset rad)`` at which every model must recover.

    Example
    -------
    >>> [(round(s, 3), round(math.degrees(d))) for s, d in probes(1.25, 30.0)]
    [(1.0, 0), (0.8, 0), (1.0, -15), (1.0, 15)]
    """
    if not (math.isfinite(margin) and margin >= 1.0):
        raise ComponentError(f"robust margin: expected a finite amplitude factor >= 1, found "
                             f"{margin}")
    if not (math.isfinite(phase_window_deg) and 0.0 <= phase_window_deg < 360.0):
        raise ComponentError(f"robust phase window: expected 0 <= window < 360 deg, found "
                             f"{phase_window_deg}")
    h = math.radians(phase_window_deg) / 2.0
    out = [(1.0, 0.0)]
    if margin > 1.0:
        out.append((1.0 / margin, 0.0))
    if h > 0.0:
        out += [(1.0, -h), (1.0, h)]
    return tuple(out)


def probe_actuation(act, scale: float, dphi: float):
    """``act`` (a 4-vector, numbers or CasADi) scaled by ``scale`` and turned by ``dphi``."""
    c, s = scale * math.cos(dphi), scale * math.sin(dphi)
    rot = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, c, -s], [0, 0, s, c]])
    if isinstance(act, (ca.MX, ca.SX, ca.DM)):
        return ca.mtimes(ca.DM(rot), act)
    return rot @ np.asarray(act, dtype=float)


@dataclass(frozen=True)
class ModelCheck:
    """The answer in one model: predicted recovery at each probe."""

    name: str
    predicted: tuple[bool, ...]
    min_tangential_deficit: tuple[float, ...]

    @property
    def recovers(self) -> bool:
        return all(self.predicted)


@dataclass(frozen=True)
class RobustResult:
    """The robust actuation and how it was found.

    Attributes
    ----------
    actuation, effort:
        The optimum and its effort (as :class:`~.actuation.ActuationResult`).
    probes:
        ``(scale, phase offset)`` imposed on every model.
    models:
        :class:`ModelCheck` per model (fine-grid assessment of each probe).
    starts:
        Every solve.
    wall_time_s, blocks, constraints:
        Total wall time; recovery blocks and constraints of the final NLP.
    """

    actuators: str
    actuation: Actuation
    effort: float
    margin: float
    phase_window_deg: float
    probes: tuple[tuple[float, float], ...]
    models: tuple[ModelCheck, ...]
    starts: tuple[StartStatistics, ...]
    wall_time_s: float
    blocks: int
    constraints: int

    @property
    def predicted_recovery(self) -> bool:
        return all(m.recovers for m in self.models)


@dataclass(frozen=True)
class RobustTask:
    """One IPOPT solve of the robust NLP (values only, picklable)."""

    token: str
    problems: tuple[ActuationProblem, ...]
    actuators: str
    probes: tuple[tuple[float, float], ...]
    angles: tuple[tuple[AngleSet, ...], ...]   # [model][probe]
    u_bounce: tuple[float, ...]
    weights: tuple[float, float]
    ipopt: tuple[tuple[str, Any], ...]
    z0: np.ndarray


def _limits(problems) -> tuple[float, float]:
    return (min(ap.max_whirl_amplitude for ap in problems),
            min(ap.max_counter_force for ap in problems))


def _robust_nlp(task: RobustTask):
    eps_max, f_max = _limits(task.problems)
    use_t = task.actuators in ("tdb", "both")
    use_f = task.actuators in ("amb", "both")
    x = ca.MX.sym("x", 4)
    act = ca.vertcat(x[0] * eps_max * use_t, x[1] * eps_max * use_t,
                     x[2] * f_max * use_f, x[3] * f_max * use_f)
    cons = [(x[0]**2 + x[1]**2, -math.inf, 1.0)] if use_t else []
    z, lbz, ubz = [x], [], []
    for v, ap in enumerate(task.problems):
        for k, (s, d) in enumerate(task.probes):
            b = recovery_block(ap, probe_actuation(act, s, d), task.angles[v][k],
                               task.u_bounce[v], tag=f"_{v}_{k}", counter=use_f)
            cons += b["cons"]
            z.append(b["z"])
            lbz += b["lbz"]
            ubz += b["ubz"]
    g, lbg, ubg = stack_constraints(cons)
    effort = (use_t * task.weights[0] * (x[0]**2 + x[1]**2)
              + use_f * task.weights[1] * (x[2]**2 + x[3]**2))
    lbx = [-1.0 if use_t else 0.0] * 2 + [-1.0 if use_f else 0.0] * 2 + lbz
    ubx = [1.0 if use_t else 0.0] * 2 + [1.0 if use_f else 0.0] * 2 + ubz
    nlp = {"x": ca.vertcat(*z), "f": effort, "g": g}
    return ca.nlpsol("robust", "ipopt", nlp, dict(task.ipopt)), np.array(lbx), np.array(ubx), \
        lbg, ubg


def solve_robust_start(task: RobustTask) -> tuple[np.ndarray, float, str, bool, int, float]:
    """Solve one start: ``(z, effort, return_status, success, iterations, wall_time_s)``."""
    key = (task.token, task.actuators, task.probes, task.angles)
    return solve_cached(key, lambda: _robust_nlp(task), task.z0)


def _z0(problems, prb, angles, x0, eps_max, f_max) -> np.ndarray:
    act0 = np.concatenate([x0[:2] * eps_max, x0[2:] * f_max])
    parts = [x0]
    for v, ap in enumerate(problems):
        for k, (s, d) in enumerate(prb):
            parts.append(block_start(ap, Actuation.from_vector(probe_actuation(act0, s, d)),
                                     angles[v][k]))
    return np.concatenate(parts)


def _check(names, problems, prb, act: Actuation, angles: int) -> tuple[ModelCheck, ...]:
    out = []
    for name, ap in zip(names, problems):
        ok, tau = [], []
        for s, d in prb:
            a = assess_actuation(ap, Actuation.from_vector(probe_actuation(act.vector(), s, d)),
                                 angles=angles)
            ok.append(bool(a.recovers))
            tau.append(float(a.min_tangential_deficit))
        out.append(ModelCheck(name, tuple(ok), tuple(tau)))
    return tuple(out)


def _solve(names, problems, actuators, prb, options, starts_map, stats):
    """The robust optimum ``(actuation, effort, angles)``; ``None`` if no start converged."""
    eps_max, f_max = _limits(problems)
    cache: dict = {}
    for ap in problems:   # the bounce threshold depends on the system data only
        if ap.problem not in cache:
            cache[ap.problem] = bounce_threshold(ap.problem) if ap.problem.mu > 0 else math.inf
    u_b = tuple(cache[ap.problem] for ap in problems)
    base = AngleSet.grid(options.angles)
    angles = [[base for _ in prb] for _ in problems]
    ipopt = ipopt_options(options)
    token = uuid.uuid4().hex
    best = act = None
    for _pass in range(int(options.refinements) + 1):
        seeds = _start_points(problems[0], actuators, options) if best is None else [best[0][:4]]
        ang = tuple(tuple(a) for a in angles)   # [model][probe] AngleSets, hashable
        tasks = [RobustTask(token, tuple(problems), actuators, prb, ang, u_b,
                            tuple(options.weights), tuple(ipopt.items()),
                            _z0(problems, prb, angles, x0, eps_max, f_max)) for x0 in seeds]
        mapper = starts_map if (starts_map is not None and len(tasks) > 1) else map
        ok = []
        for task, (z, f, status, good, iters, wall) in zip(tasks, mapper(solve_robust_start,
                                                                          tasks)):
            a0 = Actuation.from_vector(np.concatenate([task.z0[:2] * eps_max,
                                                       task.z0[2:4] * f_max]))
            a = Actuation.from_vector(np.concatenate([z[:2] * eps_max, z[2:4] * f_max])
                                      ).clipped(eps_max, f_max) if good else None
            stats.append(StartStatistics(a0, status, good, iters, wall, f, a))
            if good:
                ok.append((z, f))
        if not ok:
            if best is None:
                return None
            break
        best = min(ok, key=lambda r: r[1])
        act = Actuation.from_vector(np.concatenate([best[0][:2] * eps_max,
                                                    best[0][2:4] * f_max])).clipped(eps_max,
                                                                                    f_max)
        added = False
        at = 4                                        # the blocks' variables follow x
        for v, ap in enumerate(problems):
            for k, (s, d) in enumerate(prb):
                a = angles[v][k]
                size = a.variables()
                pa = Actuation.from_vector(probe_actuation(act.vector(), s, d))
                nxt = next_angles(ap, pa, a, best[0][at:at + size], options)
                at += size
                if nxt is not None:
                    angles[v][k] = nxt
                    added = True
        if not added:
            break
    n_cons = sum(angles[v][k].constraints() + 4 + math.isfinite(u_b[v])
                 for v in range(len(problems)) for k in range(len(prb)))
    return act, best[1], angles, n_cons + (actuators != "amb")


def _diagnose(names, problems, actuators, prb, options, margin, window) -> RobustInfeasible:
    """Name the model that cannot be covered (alone, or with the ones before it)."""
    eps_max, f_max = _limits(problems)
    quick = replace(options, refinements=0)
    limits = (f"whirl amplitude <= {eps_max:.4g} m" if actuators == "tdb" else
              f"counter-force <= {f_max:.4g} N" if actuators == "amb" else
              f"whirl amplitude <= {eps_max:.4g} m and counter-force <= {f_max:.4g} N")
    asked = f"at 1/{margin:g} of the amplitude and +-{window / 2:g} deg"
    for i, (name, ap) in enumerate(zip(names, problems)):
        stats: list = []
        if _solve([name], [ap], actuators, prb, quick, None, stats) is None:
            st = sorted({s.return_status for s in stats})
            return RobustInfeasible(
                f"robust actuation ({actuators}): variant {name!r} cannot be covered: no "
                f"actuation within the limits ({limits}) leaves it without a trapped mode "
                f"{asked} (statuses {st})")
    for i in range(2, len(problems) + 1):
        stats = []
        if _solve(names[:i], problems[:i], actuators, prb, quick, None, stats) is None:
            return RobustInfeasible(
                f"robust actuation ({actuators}): variant {names[i - 1]!r} cannot be covered "
                f"together with {list(names[:i - 1])}: each alone has an actuation within the "
                f"limits ({limits}) that recovers {asked}, but no common one does")
    return RobustInfeasible(f"robust actuation ({actuators}): no start converged for the "
                            f"{len(problems)} variants together, though every subset tried did")


def optimize_robust(models: Sequence[tuple[str, ActuationProblem]], *,
                    actuators: Actuators = "tdb", margin: float = 1.2,
                    phase_window_deg: float = 30.0,
                    options: ActuationOptions = ActuationOptions(),
                    starts_map: StartsMap | None = None) -> RobustResult:
    """Least-effort actuation that recovers in every model at every probe (see the module).

    Parameters
    ----------
    models:
        ``(name, problem)`` per model (:meth:`~.uncertainty.UncertaintySet.models`).
    actuators, options, starts_map:
        As for :func:`~.actuation.optimize_actuation`.
    margin:
        Amplitude factor: every model must also recover at ``1 / margin`` of the answer.
    phase_window_deg:
        Every model must also recover with the phase turned by half of it either way.

    Raises
    ------
    RobustInfeasible
        No start converges; the message names the variant that cannot be covered.
    """
    if actuators not in ("tdb", "amb", "both"):
        raise ComponentError(f"optimize_robust: actuators: expected 'tdb', 'amb' or 'both', "
                             f"found {actuators!r}")
    if not models:
        raise ComponentError("optimize_robust: expected at least one model, found none")
    t0 = time.perf_counter()
    names = [m[0] for m in models]
    problems = [m[1] for m in models]
    prb = probes(margin, phase_window_deg)
    stats: list[StartStatistics] = []
    out = _solve(names, problems, actuators, prb, options, starts_map, stats)
    if out is None:
        raise _diagnose(names, problems, actuators, prb, options, margin, phase_window_deg)
    act, effort, _angles, n_cons = out
    checks = _check(names, problems, prb, act, int(options.check_angles))
    blocks = len(problems) * len(prb)
    return RobustResult(actuators, act, effort, margin, phase_window_deg, prb, checks,
                        tuple(stats), time.perf_counter() - t0, blocks, n_cons)
