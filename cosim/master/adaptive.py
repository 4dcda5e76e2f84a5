"""Adaptive communication steps with error control, rejection by rollback and event shortening.

:class:`Adaptive` takes Jacobi steps of variable length (whole nanoseconds)
between ``min_step`` and ``max_step``. Before each step every FMU state is
saved (``fmi2GetFMUstate``). After it, the local coupling error is estimated
by comparing the coupling signals the components *produced* at the end of
the step with the *predicted* ones the step was taken with (the extrapolated
inputs, or the first guess of an iterative step)::

    err = max_j |U~_j(t + H) - U_pred_j(t + H)| / (tolerance * s_j)
    s_j = max(nominal_j, max over the run of |U_j|, |U~_j|, |U_pred_j|)

This is the error of the input polynomial itself, ``O(H^(p))`` with ``p = 2``
for linear extrapolation and ``p = 1`` for a zero-order hold. A step with
``err > 1`` is rejected: the FMUs are rolled back (``fmi2SetFMUstate``) and
the step is repeated with ``H * max(shrink, safety * err^(-1/p))``. An
accepted step proposes the next one as ``H * min(growth, safety * err^(-1/p))``.

Event-aware shortening: each output named in ``indicators`` (e.g. a contact
gap, positive when free) is watched. When it *approaches* zero, the step is
limited to the predicted time of the zero crossing (linear prediction from
its last two values) plus half the resolution; when it *changes sign* within
a step whose crossing (secant estimate) lies more than ``event_resolution``
before the step's end, the step is rejected and repeated up to just past the
estimated crossing. So the onset of contact is located to within
``event_resolution``, and the error control then shrinks the steps in contact.

Master time stays on the integer tick grid. The algorithm's ``step`` is the
grid of scheduled events and recorded outputs (and the first step tried):
steps are *shortened to end exactly on every communication point where an
event or an output is due* (exact output values, no interpolation), and an
event is never stepped over. A step at ``min_step`` is accepted even if its
error is too large (counted in ``statistics.forced_steps``).

Example
-------
>>> from rotorcosim.cosim.master.adaptive import Adaptive
>>> alg = Adaptive(step=1e-4, min_step=1e-7, max_step=1e-3, tolerance=1e-3,
...                indicators=["wall.gap"])
>>> alg.min_ticks, alg.max_ticks
(100, 1000000)
"""

from __future__ import annotations

import math
from collections import deque
from typing import Mapping, Sequence

import numpy as np

from ..scenario import ScenarioError, split_name
from ..slaves import real_array, vr_array
from .base import Extrapolation
from .coupling import CoupledJacobi, CouplingMethod
from .ticks import TICKS_PER_SECOND, TickError, to_ticks

__all__ = ["Adaptive"]


def _ticks(owner: str, key: str, v) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise ValueError(f"{owner}: {key}: expected a positive time, found {v!r}")
    try:
        t = to_ticks(v, what=key)
    except TickError as exc:
        raise ValueError(f"{owner}: {exc}") from None
    if t < 1:
        raise ValueError(f"{owner}: {key}: expected at least 1 ns, found {v!r}")
    return t


class Adaptive(CoupledJacobi):
    """Jacobi master with adaptive communication steps (see the module docstring).

    Parameters
    ----------
    step:
        Grid of events and recorded outputs (s), and the first step tried.
    min_step, max_step:
        Bounds of the communication step (s), whole nanoseconds;
        ``min_step <= step``. Default ``step / 100`` (at least 1 ns) and
        ``100 * step``.
    tolerance:
        Relative tolerance of the local coupling error estimate.
    extrapolation:
        ``"linear"`` (default; error order 2) or ``"none"`` (order 1).
    coupling:
        ``None`` (explicit steps) or a
        :class:`~rotorcosim.cosim.master.coupling.CouplingMethod` to iterate each
        step to ``coupling_tolerance`` (a step that does not converge in
        ``max_iterations`` is rejected and halved).
    indicators:
        ``"component.output"`` names watched for zero crossings.
    event_resolution:
        How closely a crossing is located (s); default ``min_step``.
    nominal:
        Absolute scales of interface signals, see
        :class:`~rotorcosim.cosim.master.coupling.CoupledJacobi`.
    growth, shrink, safety:
        Bounds of the step ratio from one step to the next (``growth > 1``,
        ``0 < shrink < 1``) and the controller's safety factor.
    record_steps:
        Keep every accepted ``(tick, length)`` in :attr:`step_log`.

    Attributes
    ----------
    rejections:
        The last (up to 10000) rejected steps as
        ``(start tick, length in ticks, reason, error estimate)`` with reason
        ``"error"``, ``"event"`` or ``"iteration"``.
    """

    name = "adaptive"

    def __init__(self, *, step: float, min_step: float | None = None,
                 max_step: float | None = None, tolerance: float = 1e-3,
                 extrapolation: Extrapolation = "linear",
                 coupling: CouplingMethod | None = None, coupling_tolerance: float = 1e-6,
                 max_iterations: int = 30, indicators: Sequence[str] = (),
                 event_resolution: float | None = None,
                 nominal: Mapping[str, float] | None = None,
                 growth: float = 2.0, shrink: float = 0.2, safety: float = 0.9,
                 parallel: bool = False, threads: int | None = None,
                 record_steps: bool = False):
        super().__init__(step=step, coupling=coupling, tolerance=coupling_tolerance,
                         max_iterations=max_iterations, extrapolation=extrapolation,
                         nominal=nominal, parallel=parallel, threads=threads)
        owner = "Adaptive"
        self.error_tolerance = float(tolerance)
        if isinstance(tolerance, bool) or not (self.error_tolerance > 0
                                               and math.isfinite(self.error_tolerance)):
            raise ValueError(f"{owner}: tolerance: expected a positive number, found "
                             f"{tolerance!r}")
        self.min_ticks = (_ticks(owner, "min_step", min_step) if min_step is not None
                          else max(1, self.step_ticks // 100))
        self.max_ticks = (_ticks(owner, "max_step", max_step) if max_step is not None
                          else 100 * self.step_ticks)
        if self.min_ticks > self.step_ticks:
            raise ValueError(f"{owner}: min_step: expected at most step = {step!r} s, found "
                             f"{min_step!r}")
        if self.max_ticks < self.min_ticks:
            raise ValueError(f"{owner}: max_step: expected at least min_step = "
                             f"{self.min_ticks / TICKS_PER_SECOND!r} s, found {max_step!r}")
        self.resolution = (_ticks(owner, "event_resolution", event_resolution)
                           if event_resolution is not None else self.min_ticks)
        if isinstance(indicators, str):
            raise ValueError(f"{owner}: indicators: expected a sequence of 'component.output' "
                             f"names, found the string {indicators!r}")
        self.indicators = tuple(indicators)
        if not (isinstance(growth, (int, float)) and growth > 1.0):
            raise ValueError(f"{owner}: growth: expected a number > 1, found {growth!r}")
        if not (isinstance(shrink, (int, float)) and 0.0 < shrink < 1.0):
            raise ValueError(f"{owner}: shrink: expected a number in (0, 1), found {shrink!r}")
        if not (isinstance(safety, (int, float)) and 0.0 < safety <= 1.0):
            raise ValueError(f"{owner}: safety: expected a number in (0, 1], found {safety!r}")
        self.growth, self.shrink, self.safety = float(growth), float(shrink), float(safety)
        self.record_steps = bool(record_steps)
        self.step_log: list[tuple[int, int]] | None = None
        self.rejections: deque = deque(maxlen=10000)

    def __repr__(self) -> str:
        return (f"Adaptive(step={self.step!r}, min_step={self.min_ticks / TICKS_PER_SECOND!r}, "
                f"max_step={self.max_ticks / TICKS_PER_SECOND!r}, "
                f"tolerance={self.error_tolerance!r}, coupling={self.coupling!r})")

    def options(self) -> dict:
        d = super().options()
        d.update({"min_step": self.min_ticks / TICKS_PER_SECOND,
                  "max_step": self.max_ticks / TICKS_PER_SECOND,
                  "error_tolerance": self.error_tolerance, "indicators": list(self.indicators),
                  "event_resolution": self.resolution / TICKS_PER_SECOND,
                  "growth": self.growth, "shrink": self.shrink, "safety": self.safety})
        return d

    #: rejected steps are rolled back whatever the coupling
    uses_rollback = True
    rollback_user = "adaptive stepping (rejected steps are rolled back)"

    # -- setup ---------------------------------------------------------------
    def check(self, system) -> None:
        super().check(system)
        for j, name in enumerate(self.indicators):
            key = f"indicators[{j}]"
            if not isinstance(name, str) or "." not in name:
                raise ScenarioError(system.origin, key, f"expected 'component.output', found "
                                                        f"{name!r}")
            v = system.variable(name, key)
            if v.causality != "output" or v.type != "Real":
                raise ScenarioError(system.origin, key, f"{name} is a {v.type} {v.causality}; "
                                                        "expected a Real output")

    def _compile(self) -> None:
        super()._compile()
        w = self.wiring
        groups: dict[int, list[int]] = {}
        for j, name in enumerate(self.indicators):
            groups.setdefault(w.index[split_name(name)[0]], []).append(j)
        self._ind_reads = []
        for i, cols in groups.items():
            slave = w.slaves[i]
            vrs = vr_array([slave.vr(split_name(self.indicators[j])[1]) for j in cols])
            vals = real_array(len(cols))
            self._ind_reads.append((slave.real_getter(vrs, vals), np.ctypeslib.as_array(vals),
                                    np.array(cols, dtype=int), i))
        n = len(self.indicators)
        self._g = np.zeros(n)
        self._g_prev: np.ndarray | None = None
        self._g_dt = 0
        self._h = min(max(self.step_ticks, self.min_ticks), self.max_ticks)
        self.step_log = [] if self.record_steps else None
        self.rejections.clear()

    def _read_indicators(self, T: int) -> np.ndarray:
        g = np.empty(len(self.indicators))
        for getter, view, cols, i in self._ind_reads:
            s = getter()
            if s:
                self._status_at(s, i, "fmi2GetReal", T)
            g[cols] = view
        return g

    def initialize(self) -> None:
        super().initialize()
        self._g = self._read_indicators(self.t0)
        self._g_prev = None

    def refresh(self, k: int) -> None:
        super().refresh(k)
        self._g = self._read_indicators(self.t0 + k * self.dt)
        self._g_prev = None

    # -- step-size rules -----------------------------------------------------
    def _approach_limit(self) -> float:
        """Longest step that ends just past the predicted zero of an approaching indicator."""
        if self._g_prev is None or not self._g_dt:
            return math.inf
        g0, gp = self._g, self._g_prev
        slope = (g0 - gp) / self._g_dt
        lim = math.inf
        for a, s in zip(g0, slope):
            if a != 0.0 and a * s < 0.0:
                tau = -a / s
                lim = min(lim, max(self.resolution, tau + 0.5 * self.resolution))
        return lim

    def _crossing(self, g0: np.ndarray, g1: np.ndarray, H: int) -> int | None:
        """Shorter step if an indicator crossed zero too early in the step, else ``None``."""
        best = None
        for a, b in zip(g0, g1):
            if (a > 0.0) != (b > 0.0) and a != b:
                theta = a / (a - b)
                if (1.0 - theta) * H > self.resolution:
                    h = int(theta * H + 0.5 * self.resolution)
                    h = max(self.min_ticks, min(H - 1, h))
                    best = h if best is None else min(best, h)
        return best

    def _order(self) -> int:
        return 2 if self.extrapolation == "linear" and self._U_prev is not None else 1

    def _factor(self, err: float) -> float:
        if err <= 0.0:
            return math.inf
        return self.safety * err ** (-1.0 / self._order())

    # -- stepping --------------------------------------------------------------
    def advance(self, k0: int, k1: int) -> None:
        st = self.statistics
        T = self.t0 + k0 * self.dt
        T_end = self.t0 + k1 * self.dt
        lo, hi = self.min_ticks, self.max_ticks
        while T < T_end:
            U0 = self.current_inputs()
            self.scale.observe(U0)
            H_prop = self._h
            H = int(min(H_prop, hi, self._approach_limit()))
            H = max(H, lo)
            rem = T_end - T
            grid_limited = False
            if H >= rem:
                grid_limited = rem < H
                H = rem
            elif rem - H < lo:
                H = rem if rem <= hi else rem // 2
                grid_limited = True
            self.save(T)
            while True:
                U_guess = self.predict(U0, H)
                Ut, its, ok = self.coupled_step(T, H, U0, U_guess)
                err = self.scale.ratio(Ut - U_guess, U_guess, Ut) / self.error_tolerance
                g1 = self._read_indicators(T + H) if self.indicators else self._g
                at_min = H <= lo
                h_event = self._crossing(self._g, g1, H) if self.indicators else None
                if at_min:
                    if h_event is not None or err > 1.0 or not ok:
                        st.forced_steps += 1
                    break
                if h_event is not None:
                    reason, H_new = "event", h_event
                    st.event_rejections += 1
                elif not ok:
                    reason, H_new = "iteration", H // 2
                elif err > 1.0:
                    reason = "error"
                    H_new = int(H * max(self.shrink, self._factor(err)))
                else:
                    break
                self.rejections.append((T, H, reason, err))
                st.rejected_steps += 1
                if self.coupling is not None:
                    self.coupling.end_step(accepted=False)
                self.rollback(T)
                H = max(lo, min(H - 1, H_new))
            self.accept(U0, H, its, ok)
            if self.step_log is not None:
                self.step_log.append((T, H))
            fac = self._factor(err)
            upper = (max(H, H_prop) if grid_limited else H) * self.growth
            h_new = min(H * fac, upper)
            h_new = max(h_new, H * self.shrink)
            self._h = int(min(max(h_new, lo), hi))
            if self.indicators:
                self._g_prev, self._g, self._g_dt = self._g, g1, H
            T += H
