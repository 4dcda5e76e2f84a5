"""The synchronous actuation command: eq 53 TDB whirl and AMB counter-force.

:class:`Actuation` is the decision variable of
:func:`~rotorcosim.optimization.actuation.optimize_actuation` and the input of the
assessment (:mod:`~rotorcosim.optimization.actuation_balance`).

Example
-------
>>> Actuation(1e-4, -math.pi / 2).whirl_phase == 1.5 * math.pi
True
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np

from ..models.component import ComponentError

from .actuation_plant import _wrap

__all__ = ["Actuation"]


@dataclass(frozen=True)
class Actuation:
    """A synchronous actuation: eq 53 TDB whirl and AMB counter-force.

    Attributes
    ----------
    whirl_amplitude, whirl_phase:
        ``tdb.whirl_amplitude`` (m) and ``tdb.whirl_phase`` (rad): the commanded base
        motion ``eps exp(i (Omega t + phi_w))``.
    counter_force, counter_phase:
        ``amb.controller.counter_force_amplitude`` (N) and ``_phase`` (rad):
        ``F exp(i (Omega t + psi))``.

    Example
    -------
    >>> a = Actuation(1e-4, 3.0)
    >>> sorted(a.parameters())[:2]
    ['amb.controller.counter_force_amplitude', 'amb.controller.counter_force_phase']
    """

    whirl_amplitude: float = 0.0
    whirl_phase: float = 0.0
    counter_force: float = 0.0
    counter_phase: float = 0.0

    def __post_init__(self):
        for f in ("whirl_amplitude", "whirl_phase", "counter_force", "counter_phase"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or \
                    not math.isfinite(v):
                raise ComponentError(f"Actuation.{f}: expected a finite number, found {v!r}")
        if self.whirl_amplitude < 0 or self.counter_force < 0:
            raise ComponentError(f"Actuation: amplitudes must be >= 0, found whirl_amplitude="
                                 f"{self.whirl_amplitude}, counter_force={self.counter_force}")
        object.__setattr__(self, "whirl_amplitude", float(self.whirl_amplitude))
        object.__setattr__(self, "counter_force", float(self.counter_force))
        object.__setattr__(self, "whirl_phase", _wrap(self.whirl_phase))
        object.__setattr__(self, "counter_phase", _wrap(self.counter_phase))

    @property
    def command(self) -> complex:
        """Commanded base position in the rotating frame (m)."""
        return self.whirl_amplitude * cmath.exp(1j * self.whirl_phase)

    @property
    def counter(self) -> complex:
        """Commanded counter-force in the rotating frame (N)."""
        return self.counter_force * cmath.exp(1j * self.counter_phase)

    def vector(self) -> np.ndarray:
        """``(x_c, y_c, F_x, F_y)`` in the rotating frame (m, N)."""
        return np.array([self.command.real, self.command.imag, self.counter.real,
                         self.counter.imag])

    def clipped(self, whirl: float, counter: float) -> "Actuation":
        """The same actuation with the amplitudes limited to ``whirl`` (m) and ``counter`` (N)."""
        return Actuation(min(self.whirl_amplitude, whirl), self.whirl_phase,
                         min(self.counter_force, counter), self.counter_phase)

    @classmethod
    def from_vector(cls, v) -> "Actuation":
        v = np.asarray(v, dtype=float).reshape(-1)
        c, f = complex(v[0], v[1]), complex(v[2], v[3])
        return cls(abs(c), cmath.phase(c) if abs(c) > 0 else 0.0,
                   abs(f), cmath.phase(f) if abs(f) > 0 else 0.0)

    def parameters(self, *, tdb: str = "tdb", amb: str = "amb",
                   counter: str | None = None) -> dict[str, float]:
        """The scenario variables this actuation sets (``"tdb.whirl_amplitude"``...).

        ``counter``: prefix of the counter-force variables (default
        ``"<amb>.controller"``); ``""`` for a scenario without that handle, where
        a non-zero counter-force is an error.
        """
        out = {f"{tdb}.whirl_amplitude": self.whirl_amplitude,
               f"{tdb}.whirl_phase": self.whirl_phase}
        pre = f"{amb}.controller" if counter is None else counter
        if pre:
            out[f"{pre}.counter_force_amplitude"] = self.counter_force
            out[f"{pre}.counter_force_phase"] = self.counter_phase
        elif self.counter_force != 0.0:
            raise ComponentError(f"Actuation: counter-force {self.counter_force} N, but the "
                                 f"scenario has no counter-force handle")
        return out
