"""Strong (iterative) coupling with rollback, and the quasi-Newton helpers it uses.

Per communication step ``t_k -> t_k + H`` the :class:`Iterative` master saves
every FMU state (``fmi2GetFMUstate``), steps all components Jacobi-style with
a guess ``U`` of the coupling signals at ``t_k + H``, reads what the
components produce there (``U~ = G(U)``: every connected input resolved from
the new outputs, direct feedthrough included), and repeats from the saved
states (``fmi2SetFMUstate``) with an improved guess until the interface
residual ``r = G(U) - U`` is below the tolerance. Within the step a
component that declares ``canInterpolateInputs`` sees the inputs interpolated
linearly from their converged values at ``t_k`` to the guess at ``t_k + H``
(``fmi2SetRealInputDerivatives``); one that does not holds the guess at
``t_k + H`` over the step. At convergence the coupling is implicit, which
keeps stiff couplings stable at steps where the explicit schedule diverges.

The guess is improved by a :class:`CouplingMethod`:

* :class:`FixedPoint` -- ``U <- U + w r`` with a constant relaxation ``w``;
* :class:`Aitken` -- the same with Aitken's dynamic relaxation
  ``w_i = -w_{i-1} r_{i-1}.(r_i - r_{i-1}) / |r_i - r_{i-1}|^2``;
* :class:`IQNILS` -- interface quasi-Newton with an inverse Jacobian from a
  least-squares fit of the residual history (IQN-ILS): with the differences
  ``V = [r_i - r_{i-1}, ...]`` and ``W = [U~_i - U~_{i-1}, ...]``, the next
  guess is ``U~_i + W c`` where ``c`` minimises ``|V c + r_i|``. Optionally
  the columns of ``reuse`` previous steps are kept.

All of them work on scaled signals ``U / S`` (:class:`InterfaceScale`), so that
forces in N and displacements in m weigh alike. The first guess is a linear
extrapolation of the converged values of the two previous steps
(``extrapolation="linear"``) or the values at ``t_k`` (``"none"``).

Convergence: ``max_j |r_j| / s_j <= tolerance`` with
``s_j = max(nominal_j, max over the run of |U_j|, |U_j|, |U~_j|)``.

Example
-------
>>> import numpy as np
>>> from rotorcosim.cosim.master.coupling import IQNILS
>>> A = np.array([[0.0, -3.0], [2.0, 0.0]])          # G(x) = A x + b diverges as a fixed point
>>> b = np.array([1.0, 1.0])
>>> qn = IQNILS(initial_relaxation=0.5); qn.start(2); qn.new_step()
>>> x = np.zeros(2)
>>> for _ in range(4):
...     xt = A @ x + b
...     x = qn.next(x, xt, xt - x)
>>> bool(np.allclose(A @ x + b, x))
True
"""

from __future__ import annotations

import ctypes
import math
from abc import ABC, abstractmethod
from typing import Literal, Mapping, Sequence

import numpy as np

from ..scenario import ScenarioError
from ..slaves import DISCARD, ERROR, FmuSlave, Slave, SlaveError, real_array
from .base import (
    EXTRAPOLATIONS,
    Extrapolation,
    MasterAlgorithm,
    StepPool,
    _default_threads,
)
from .probe import probe_rollback
from .ticks import TICKS_PER_SECOND
from .wiring import input_derivative_setter

__all__ = ["CouplingMethod", "FixedPoint", "Aitken", "IQNILS", "InterfaceScale",
           "StateStore", "CoupledJacobi", "Iterative", "coupling_method", "CouplingName",
           "COUPLINGS"]

CouplingName = Literal["explicit", "fixed-point", "aitken", "iqn-ils"]
COUPLINGS: tuple[str, ...] = ("explicit", "fixed-point", "aitken", "iqn-ils")


# ---------------------------------------------------------------------------
# coupling methods (on scaled interface vectors)


class CouplingMethod(ABC):
    """Turns a guess ``x`` and what it produced ``xt = G(x)`` into the next guess.

    :meth:`start` is called once per run with the number of interface
    signals, :meth:`new_step` at the start of each communication step,
    :meth:`next` after each non-converged iteration and :meth:`end_step`
    when the step is done (``accepted`` false for a rejected step).
    """

    name: str = "method"

    def start(self, n: int) -> None:
        self.n = n

    def new_step(self) -> None:
        """Forget the iterations of the previous step (history kept where reused)."""

    @abstractmethod
    def next(self, x: np.ndarray, xt: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Next guess from guess ``x``, produced ``xt`` and residual ``r = xt - x``."""

    def end_step(self, *, accepted: bool) -> None:
        """The step ended (converged or not; ``accepted`` false if it is repeated)."""


def _check_relaxation(owner: str, w) -> float:
    if isinstance(w, bool) or not isinstance(w, (int, float)) or not 0.0 < w <= 2.0:
        raise ValueError(f"{owner}: relaxation: expected a number in (0, 2], found {w!r}")
    return float(w)


class FixedPoint(CouplingMethod):
    """Fixed-point iteration with constant relaxation: ``x <- x + w r``.

    Example
    -------
    >>> import numpy as np
    >>> fp = FixedPoint(relaxation=0.5); fp.start(1); fp.new_step()
    >>> fp.next(np.array([0.0]), np.array([2.0]), np.array([2.0]))
    array([1.])
    """

    name = "fixed-point"

    def __init__(self, relaxation: float = 1.0):
        self.relaxation = _check_relaxation("FixedPoint", relaxation)

    def __repr__(self) -> str:
        return f"FixedPoint(relaxation={self.relaxation!r})"

    def next(self, x, xt, r):
        return x + self.relaxation * r


class Aitken(CouplingMethod):
    """Fixed-point iteration with Aitken's dynamic relaxation.

    Parameters
    ----------
    initial_relaxation:
        Relaxation of the first iteration of each step.
    max_relaxation:
        Bound on ``|w|``.

    Example
    -------
    >>> import numpy as np
    >>> a = Aitken(initial_relaxation=0.5); a.start(1); a.new_step()
    >>> g = lambda x: -4.0 * x + 5.0          # fixed point 1, |G'| = 4: plain iteration diverges
    >>> x = np.array([0.0])
    >>> for _ in range(3):
    ...     x = a.next(x, g(x), g(x) - x)
    >>> float(x[0])
    1.0
    """

    name = "aitken"

    def __init__(self, initial_relaxation: float = 0.5, *, max_relaxation: float = 2.0):
        self.initial_relaxation = _check_relaxation("Aitken", initial_relaxation)
        if not isinstance(max_relaxation, (int, float)) or not max_relaxation > 0:
            raise ValueError(f"Aitken: max_relaxation: expected a positive number, found "
                             f"{max_relaxation!r}")
        self.max_relaxation = float(max_relaxation)

    def __repr__(self) -> str:
        return f"Aitken(initial_relaxation={self.initial_relaxation!r})"

    def new_step(self) -> None:
        self._r_prev = None
        self.omega = self.initial_relaxation

    def next(self, x, xt, r):
        if self._r_prev is not None:
            dr = r - self._r_prev
            den = float(dr @ dr)
            if den > 0.0:
                w = -self.omega * float(self._r_prev @ dr) / den
                if math.isfinite(w):
                    self.omega = max(-self.max_relaxation, min(self.max_relaxation, w))
        self._r_prev = r.copy()
        return x + self.omega * r


class IQNILS(CouplingMethod):
    """Interface quasi-Newton with inverse least squares (IQN-ILS).

    Parameters
    ----------
    initial_relaxation:
        Relaxation of the first iteration of a step without reusable history.
    reuse:
        Number of previous communication steps whose difference columns are
        kept (IQN-ILS(q)); 0 keeps only the current step's.
    rcond:
        Relative singular-value cut of the least-squares solve: directions
        of (nearly) linearly dependent residual differences are dropped.

    Example
    -------
    >>> IQNILS(reuse=2)
    IQNILS(initial_relaxation=0.5, reuse=2)
    """

    name = "iqn-ils"

    def __init__(self, initial_relaxation: float = 0.5, *, reuse: int = 0,
                 rcond: float = 1e-10):
        self.initial_relaxation = _check_relaxation("IQNILS", initial_relaxation)
        if isinstance(reuse, bool) or not isinstance(reuse, int) or reuse < 0:
            raise ValueError(f"IQNILS: reuse: expected an integer >= 0, found {reuse!r}")
        self.reuse = reuse
        self.rcond = float(rcond)

    def __repr__(self) -> str:
        return f"IQNILS(initial_relaxation={self.initial_relaxation!r}, reuse={self.reuse!r})"

    def start(self, n: int) -> None:
        super().start(n)
        self._old: list[tuple[np.ndarray, np.ndarray]] = []  # (V, W) of previous steps

    def new_step(self) -> None:
        self._V: list[np.ndarray] = []
        self._W: list[np.ndarray] = []
        self._r_prev = None
        self._xt_prev = None

    def next(self, x, xt, r):
        if self._r_prev is not None:
            self._V.insert(0, r - self._r_prev)
            self._W.insert(0, xt - self._xt_prev)
        self._r_prev, self._xt_prev = r, xt
        cols_v = list(self._V)
        cols_w = list(self._W)
        for V, W in self._old:
            cols_v.extend(V.T)
            cols_w.extend(W.T)
        if not cols_v:
            return x + self.initial_relaxation * r
        m = max(1, self.n)
        V = np.array(cols_v[:m]).T
        W = np.array(cols_w[:m]).T
        # least squares min |V c + r|; (nearly) dependent columns are cut by rcond
        c = np.linalg.lstsq(V, -r, rcond=self.rcond)[0]
        return xt + W @ c

    def end_step(self, *, accepted: bool) -> None:
        if not accepted or self.reuse == 0:
            return
        if self._V:
            self._old.insert(0, (np.column_stack(self._V), np.column_stack(self._W)))
            del self._old[self.reuse:]


def coupling_method(name: str, *, relaxation: float | None = None,
                    reuse: int = 0) -> CouplingMethod | None:
    """The :class:`CouplingMethod` named ``name`` (``None`` for ``"explicit"``).

    Example
    -------
    >>> coupling_method("aitken", relaxation=0.3)
    Aitken(initial_relaxation=0.3)
    >>> coupling_method("explicit") is None
    True
    """
    if name == "explicit":
        return None
    if name == "fixed-point":
        return FixedPoint(1.0 if relaxation is None else relaxation)
    if name == "aitken":
        return Aitken(0.5 if relaxation is None else relaxation)
    if name == "iqn-ils":
        return IQNILS(0.5 if relaxation is None else relaxation, reuse=reuse)
    raise ValueError(f"coupling: expected one of {list(COUPLINGS)}, found {name!r}")


# ---------------------------------------------------------------------------
# scaling of interface signals


class InterfaceScale:
    """Per-signal scale ``max(nominal, running max |U|)`` for norms and scaled iterations.

    Example
    -------
    >>> import numpy as np
    >>> sc = InterfaceScale(np.array([0.0, 10.0]))
    >>> sc.observe(np.array([2.0, -1.0]))
    >>> float(sc.ratio(np.array([0.2, 1.0]), np.array([1.0, 1.0]), np.array([1.0, 1.0])))
    0.1
    """

    def __init__(self, nominal: np.ndarray):
        self.nominal = np.asarray(nominal, dtype=float)
        self.running = np.zeros_like(self.nominal)
        self.base = self.nominal.copy()

    def observe(self, values: np.ndarray) -> None:
        """Fold accepted values into the running maximum."""
        np.maximum(self.running, np.abs(values), out=self.running)
        np.maximum(self.nominal, self.running, out=self.base)

    def vector(self, *values: np.ndarray) -> np.ndarray:
        """Scale for scaled iterations: the base and ``|values|``; 1 where all are zero."""
        s = self.base.copy()
        for v in values:
            np.maximum(s, np.abs(v), out=s)
        s[s == 0.0] = 1.0
        return s

    def _scale(self, values) -> np.ndarray:
        s = self.base
        for v in values:
            s = np.maximum(s, np.abs(v))
        return s

    def ratio(self, delta: np.ndarray, *values: np.ndarray) -> float:
        """``max_j |delta_j| / max(base_j, |values_j|)`` (0/0 counts as 0, x/0 as inf)."""
        if delta.size == 0:
            return 0.0
        s = self._scale(values)
        a = np.abs(delta)
        pos = s > 0.0
        if pos.all():
            m = float((a / s).max())
        elif (a[~pos] > 0.0).any():
            return math.inf
        else:
            m = float((a[pos] / s[pos]).max()) if pos.any() else 0.0
        return m if math.isfinite(m) else math.inf

    def within(self, delta: np.ndarray, tolerance: float, *values: np.ndarray) -> bool:
        """``|delta_j| <= tolerance * max(base_j, |values_j|)`` for every j (fast check)."""
        return bool((np.abs(delta) <= tolerance * self._scale(values)).all())


# ---------------------------------------------------------------------------
# FMU states


class StateStore:
    """Save and restore the states of a set of slaves (rollback).

    FMUs: ``fmi2GetFMUstate`` into one state per instance that is overwritten
    at every save (FMI 2.0 lets a previously returned FMUstate be passed in
    again), ``fmi2SetFMUstate`` to restore. Other slaves: their
    ``get_state``/``set_state``.

    Example
    -------
    >>> from mock_slave import MockSlave  # tests/mock_slave.py
    >>> m = MockSlave("m", states={"x": 1.0})
    >>> st = StateStore([m]); st.save(); m._x["x"] = 5.0; st.restore(); m._x["x"]
    1.0
    """

    def __init__(self, slaves: Sequence[Slave]):
        self.slaves = list(slaves)
        self._ops = [self._bind(s) for s in self.slaves]

    @staticmethod
    def _bind(slave: Slave):
        if isinstance(slave, FmuSlave) and slave.info.can_get_and_set_state:
            get = slave.function("fmi2GetFMUstate")
            put = slave.function("fmi2SetFMUstate")
            release = slave.function("fmi2FreeFMUstate")
            c = slave.component
            state = ctypes.c_void_p()
            ref = ctypes.byref(state)

            def save():
                return int(get(c, ref))

            def restore():
                return int(put(c, state))

            def free():
                if state.value:
                    release(c, ref)
            return save, restore, free
        holder = [None]

        def save_generic():
            old = holder[0]
            holder[0] = slave.get_state()
            if old is not None:
                slave.free_state(old)
            return 0

        def restore_generic():
            slave.set_state(holder[0])
            return 0

        def free_generic():
            if holder[0] is not None:
                slave.free_state(holder[0])
                holder[0] = None
        return save_generic, restore_generic, free_generic

    def _each(self, which: int, function: str, time: float | None) -> None:
        for slave, ops in zip(self.slaves, self._ops):
            s = ops[which]()
            if s >= DISCARD:
                slave.mark_failed(s)
                raise SlaveError(slave.name, function, s, time, slave.last_message())

    def save(self, time: float | None = None) -> None:
        """Save every slave's state."""
        self._each(0, "fmi2GetFMUstate", time)

    def restore(self, time: float | None = None) -> None:
        """Restore every slave to its last saved state."""
        self._each(1, "fmi2SetFMUstate", time)

    def free(self) -> None:
        """Free the saved states (best effort)."""
        for slave, ops in zip(self.slaves, self._ops):
            try:
                if slave.failed_status < ERROR:
                    ops[2]()
            except Exception:  # pragma: no cover - cleanup
                pass


# ---------------------------------------------------------------------------
# the Jacobi step with rollback shared by the iterative and adaptive masters


def _check_positive(owner: str, key: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise ValueError(f"{owner}: {key}: expected a positive number, found {v!r}")
    return float(v)


class CoupledJacobi(MasterAlgorithm):
    """Base of masters that take Jacobi steps of any length with rollback.

    Parameters
    ----------
    step:
        Communication step (s) (for the adaptive master: the grid of events
        and outputs, and the initial step).
    coupling:
        A :class:`CouplingMethod`, or ``None`` for one explicit step.
    tolerance:
        Relative tolerance of the interface residual.
    max_iterations:
        Iterations per step at most; a step that does not converge is kept
        (counted in ``statistics.unconverged_steps``) unless the adaptive
        master rejects it.
    extrapolation:
        First guess: ``"linear"`` extrapolation of the last two converged
        values, or ``"none"`` (the values at ``t_k``). Without iteration
        this is also the input slope over the step.
    nominal:
        ``{"component.variable": scale}`` absolute scales of interface signals
        (connection targets, or sources: applied to every connection from
        them); default 0 (relative to the running maximum).
    parallel, threads:
        Step the FMUs on worker threads (:class:`~rotorcosim.cosim.master.algorithms.StepPool`).
    """

    name = "coupled-jacobi"

    def __init__(self, *, step: float, coupling: CouplingMethod | None = None,
                 tolerance: float = 1e-6, max_iterations: int = 30,
                 extrapolation: Extrapolation = "linear",
                 nominal: Mapping[str, float] | None = None,
                 parallel: bool = False, threads: int | None = None):
        super().__init__(step=step)
        owner = type(self).__name__
        if coupling is not None and not isinstance(coupling, CouplingMethod):
            raise ValueError(f"{owner}: coupling: expected a CouplingMethod (FixedPoint, Aitken, "
                             f"IQNILS) or None, found {coupling!r}")
        self.coupling = coupling
        self.tolerance = _check_positive(owner, "tolerance", tolerance)
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, int) \
                or max_iterations < 1:
            raise ValueError(f"{owner}: max_iterations: expected an integer >= 1, found "
                             f"{max_iterations!r}")
        self.max_iterations = max_iterations
        if extrapolation not in EXTRAPOLATIONS:
            raise ValueError(f"{owner}: extrapolation: expected one of {list(EXTRAPOLATIONS)}, "
                             f"found {extrapolation!r}")
        self.extrapolation = extrapolation
        self.nominal = dict(nominal or {})
        for k, v in self.nominal.items():
            _check_positive(owner, f"nominal.{k}", v)
        if not isinstance(parallel, bool):
            raise ValueError(f"{owner}: parallel: expected True or False, found {parallel!r}")
        if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                    or threads < 1):
            raise ValueError(f"{owner}: threads: expected an integer >= 1, found {threads!r}")
        self.parallel = parallel
        self.threads = threads
        self.pool: StepPool | None = None
        self.states: StateStore | None = None

    def options(self) -> dict:
        return {"step": self.step, "coupling": repr(self.coupling),
                "tolerance": self.tolerance, "max_iterations": self.max_iterations,
                "extrapolation": self.extrapolation, "nominal": dict(self.nominal),
                "parallel": self.parallel, "threads": self.threads}

    # -- setup ---------------------------------------------------------------
    def check(self, system) -> None:
        what = type(self).__name__
        for name, comp in system.components.items():
            if comp.step_ratio != 1:
                raise ScenarioError(system.origin, f"components.{name}.step_ratio",
                                    f"{what} steps every component together; expected "
                                    f"step_ratio 1, found {comp.step_ratio}")
            if not comp.info.can_get_and_set_state:
                raise ScenarioError(system.origin, f"components.{name}",
                                    f"{what} rolls steps back, which needs an FMU with "
                                    f"canGetAndSetFMUstate; {name} ({comp.source}) does not "
                                    "declare it")
        targets = set(system.driven)
        sources = set(system.driven.values())
        for name in self.nominal:
            if name not in targets and name not in sources:
                raise ScenarioError(system.origin, f'nominal."{name}"',
                                    f"expected a connected input or the source of a "
                                    f"connection, found {name!r}; connected inputs: "
                                    f"{sorted(targets)}")

    def _compile(self) -> None:
        w = self.wiring
        n_comp = len(w.names)
        self.update = [self._plan(0, refresh=False)]
        # interface layout: connected inputs, component by component
        self.slices, offset = [], 0
        for i in range(n_comp):
            self.slices.append(slice(offset, offset + len(w.inputs[i])))
            offset += len(w.inputs[i])
        self.n_interface = offset
        self.labels = [f"{w.names[i]}.{v}" for i in range(n_comp) for v in w.inputs[i]]
        nominal = np.zeros(offset)
        for name, value in self.nominal.items():
            hits = [q for q, lab in enumerate(self.labels)
                    if lab == name or w.system.driven.get(lab) == name]
            nominal[hits] = value
        self.scale = InterfaceScale(nominal)
        self._in_views = [np.ctypeslib.as_array(w.in_vals[i]) if w.inputs[i] else None
                          for i in range(n_comp)]
        self._der_vals = [real_array(len(w.inputs[i])) for i in range(n_comp)]
        self._der_views = [np.ctypeslib.as_array(a) if len(a) else None for a in self._der_vals]
        self._set_items = []
        held = []
        for i in range(n_comp):
            if not w.inputs[i]:
                continue
            slave = w.slaves[i]
            setter = slave.real_setter(w.in_vrs[i], w.in_vals[i])
            dsetter = input_derivative_setter(slave, w.in_vrs[i], self._der_vals[i])
            if dsetter is None:
                held.append(w.names[i])
            self._set_items.append((i, setter, dsetter, self.slices[i], w.in_vals[i],
                                    self._der_vals[i]))
        for n in held:
            self.notes.append(f"component {n} does not declare canInterpolateInputs: it holds "
                              "each step's end value of its inputs (iterative) or the start "
                              "value (explicit)")
        self._views = [(self.slices[i], self._in_views[i]) for i in range(n_comp) if w.inputs[i]]
        self._step_items = tuple((self.steppers[i], i) for i in range(n_comp))
        self.close()
        if self.parallel:
            nt = self.threads or _default_threads(n_comp)
            if nt >= 2 and n_comp >= 2:
                self.pool = StepPool([[(self.steppers[i], i, 1) for i in range(n_comp)]],
                                     threads=min(nt, n_comp))
            else:
                self.notes.append(f"parallel: {nt} thread(s) for {n_comp} component(s); "
                                  "stepping serially")
        self.states = StateStore(w.slaves)
        if self.uses_rollback:
            probe_rollback(w.system, w.names, w.slaves, self.h, self.t0 / TICKS_PER_SECOND,
                           what=self.rollback_user)
        self._U_prev: np.ndarray | None = None
        self._H_prev = 0
        if self.coupling is not None:
            self.coupling.start(self.n_interface)

    @property
    def uses_rollback(self) -> bool:
        """Whether steps are rolled back (iterative coupling): the rollback probe runs."""
        return self.coupling is not None

    #: what needs the rollback, for the probe's message
    rollback_user = "iterative coupling"

    def _plan(self, r: int, *, refresh: bool) -> list[tuple]:
        act = self._active[0]
        ops = [(self.get_all[i], i, "fmi2GetReal") for i in sorted(act) if self.get_all[i]]
        return ops + self.wiring.port_ops(act, inputs_for_all=True)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.close()
            self.pool = None
        if self.states is not None:
            self.states.free()
            self.states = None

    # -- pieces of a step ----------------------------------------------------
    def current_inputs(self) -> np.ndarray:
        """Connected input values now set (resolved at the current point)."""
        U = np.empty(self.n_interface)
        for sl, view in self._views:
            U[sl] = view
        return U

    def predict(self, U0: np.ndarray, H: int) -> np.ndarray:
        """First guess of the interface at ``t + H`` from the history."""
        if self.extrapolation == "linear" and self._U_prev is not None and self._H_prev:
            return U0 + (U0 - self._U_prev) * (H / self._H_prev)
        return U0.copy()

    def _set_inputs(self, U0, U1, T: int, H: int, *, hold_end: bool) -> None:
        rate = TICKS_PER_SECOND / H
        u0, u1 = U0.tolist(), U1.tolist()
        for i, setter, dsetter, sl, vals, ders in self._set_items:
            if dsetter is not None:
                for d, q in enumerate(range(sl.start, sl.stop)):
                    vals[d] = u0[q]
                    ders[d] = (u1[q] - u0[q]) * rate
                s = setter()
                if s:
                    self._status_at(s, i, "fmi2SetReal", T)
                s = dsetter()
                if s:
                    self._status_at(s, i, "fmi2SetRealInputDerivatives", T)
            else:
                src = u1 if hold_end else u0
                for d, q in enumerate(range(sl.start, sl.stop)):
                    vals[d] = src[q]
                s = setter()
                if s:
                    self._status_at(s, i, "fmi2SetReal", T)

    def _step_all(self, T: int, H: int) -> None:
        t = T / TICKS_PER_SECOND
        self.statistics.fmu_steps += len(self._step_items)
        if self.pool is not None:
            for s, i in self.pool.run(0, t, H):
                self._status_at(s, i, "fmi2DoStep", T)
            return
        h = H / TICKS_PER_SECOND
        for step, i in self._step_items:
            s = step(t, h, 1)
            if s:
                self._status_at(s, i, "fmi2DoStep", T)

    def _produce(self, T1: int) -> np.ndarray:
        self.wiring.clock[0] = T1
        for op, i, fname in self.update[0]:
            s = op()
            if s:
                self._status_at(s, i, fname, T1)
        return self.current_inputs()

    def coupled_step(self, T: int, H: int, U0: np.ndarray,
                     U_guess: np.ndarray) -> tuple[np.ndarray, int, bool]:
        """One communication step ``T -> T + H`` (ticks) from the saved states.

        Returns ``(produced interface at T + H, iterations, converged)``. The
        slaves are left at ``T + H``; :meth:`rollback` returns them to ``T``.
        """
        st = self.statistics
        method = self.coupling
        if method is None:
            self._set_inputs(U0, U_guess, T, H, hold_end=False)
            self._step_all(T, H)
            return self._produce(T + H), 1, True
        S = self.scale.vector(U0, U_guess)
        method.new_step()
        U = U_guess
        Ut = U
        for it in range(1, self.max_iterations + 1):
            if it > 1:
                self.states.restore(T / TICKS_PER_SECOND)
                st.rollbacks += 1
            self._set_inputs(U0, U, T, H, hold_end=True)
            self._step_all(T, H)
            Ut = self._produce(T + H)
            r = Ut - U
            if self.scale.within(r, self.tolerance, U, Ut):
                return Ut, it, True
            if it < self.max_iterations:
                U = S * method.next(U / S, Ut / S, r / S)
                if not np.all(np.isfinite(U)):
                    return Ut, it, False
        return Ut, self.max_iterations, False

    def save(self, T: int) -> None:
        """Save every slave's state at ``T`` (ticks)."""
        self.states.save(T / TICKS_PER_SECOND)

    def rollback(self, T: int) -> None:
        """Return every slave to the state saved at ``T``."""
        self.states.restore(T / TICKS_PER_SECOND)
        self.statistics.rollbacks += 1

    def accept(self, U0: np.ndarray, H: int, iterations: int, converged: bool) -> None:
        """Book an accepted step of ``H`` ticks that started from interface ``U0``."""
        st = self.statistics
        st.communication_steps += 1
        st.iterations += iterations
        st.max_iterations = max(st.max_iterations, iterations)
        if not converged:
            st.unconverged_steps += 1
        h = H / TICKS_PER_SECOND
        st.smallest_step = h if st.smallest_step is None else min(st.smallest_step, h)
        st.largest_step = h if st.largest_step is None else max(st.largest_step, h)
        self._U_prev = U0
        self._H_prev = H
        if self.coupling is not None:
            self.coupling.end_step(accepted=True)


class Iterative(CoupledJacobi):
    """Fixed-step Jacobi with iterative (strong) coupling and rollback.

    Parameters
    ----------
    step:
        Communication step (s).
    coupling:
        :class:`FixedPoint`, :class:`Aitken` or :class:`IQNILS` (default).
    tolerance, max_iterations, extrapolation, nominal, parallel, threads:
        See :class:`CoupledJacobi`.

    Example
    -------
    >>> Iterative(step=1e-4, coupling=Aitken())
    Iterative(step=0.0001, coupling=Aitken(initial_relaxation=0.5), tolerance=1e-06)
    """

    name = "iterative"

    def __init__(self, *, step: float, coupling: CouplingMethod | None = None,
                 tolerance: float = 1e-6, max_iterations: int = 30,
                 extrapolation: Extrapolation = "linear",
                 nominal: Mapping[str, float] | None = None,
                 parallel: bool = False, threads: int | None = None):
        super().__init__(step=step, coupling=coupling if coupling is not None else IQNILS(),
                         tolerance=tolerance, max_iterations=max_iterations,
                         extrapolation=extrapolation, nominal=nominal, parallel=parallel,
                         threads=threads)

    def __repr__(self) -> str:
        return (f"Iterative(step={self.step!r}, coupling={self.coupling!r}, "
                f"tolerance={self.tolerance!r})")

    def advance(self, k0: int, k1: int) -> None:
        H = self.dt
        warned = False
        for k in range(k0, k1):
            T = self.t0 + k * H
            U0 = self.current_inputs()
            self.scale.observe(U0)
            U_guess = self.predict(U0, H)
            self.save(T)
            Ut, its, ok = self.coupled_step(T, H, U0, U_guess)
            self.accept(U0, H, its, ok)
            if not ok and not warned and self.statistics.unconverged_steps == 1:
                self.notes.append(f"coupling did not converge to {self.tolerance:g} in "
                                  f"{self.max_iterations} iterations at t = "
                                  f"{T / TICKS_PER_SECOND:.9g} s (and possibly later; see "
                                  "statistics.unconverged_steps)")
                warned = True
