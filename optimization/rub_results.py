"""Options and results of the synchronous rub-mode solvers (:mod:`.rub_modes`).

Example
-------
>>> RubSolverOptions().phase_starts
24
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..models.component import ComponentError

from .problem import ContactProblem

__all__ = ["Variant", "RubSolverOptions", "RubMode", "RubModesResult", "wrap_phase"]


def wrap_phase(phi: float) -> float:
    """``phi`` wrapped into ``[0, 2 pi)``."""
    return float(phi) % (2.0 * math.pi)


# =============================================================================
# Results and options
# =============================================================================
Variant = Literal["paper-eq52", "paper-eq52-rigid", "refined"]


@dataclass(frozen=True)
class RubSolverOptions:
    """Numerics of :func:`solve_rub_modes` (the formulation is the problem and the variant).

    Attributes
    ----------
    phase_starts, force_starts:
        Multiple starts: ``phase_starts`` phases evenly over a revolution times
        ``force_starts`` contact forces from 0.25 to 8 unbalance forces.
    tol:
        Newton tolerance on the scaled residual (accelerations divided by
        ``e Omega^2``, eq 52 divided by ``e Omega^2``).
    accept:
        Largest scaled residual of an accepted root. The stiff Hertzian contact
        makes the Newton matrix ill-conditioned (a floor near 1e-10 for
        ``K = 1e11``, 1e-8 for ``K = 1e12`` N/m^1.5); 1e-7 is a force imbalance
        of 1e-7 unbalance forces (5e-5 N for Table 1).
    max_iter:
        Newton iteration cap per start.
    harmonics:
        Harmonic-balance degree for the periodic (anisotropic AMB / gravity) case.
    continuation_steps:
        Initial number of homotopy steps from the linear isotropic AMB (and no
        gravity) to the given law; a failed step is halved (down to 1/256).
    orbit_samples:
        Points per revolution of the orbit samples returned for plotting.
    """

    phase_starts: int = 24
    force_starts: int = 4
    tol: float = 1e-12
    accept: float = 1e-7
    max_iter: int = 60
    harmonics: int = 12
    continuation_steps: int = 4
    orbit_samples: int = 181


@dataclass(frozen=True)
class RubMode:
    """One synchronous rub solution.

    Attributes
    ----------
    name:
        ``"C1"``, ``"C2"``... in order of increasing phase lag.
    variant:
        ``"paper-eq52"``, ``"paper-eq52-rigid"`` or ``"refined"``.
    contact_force_N:
        Normal contact force (its mean over a revolution for a periodic rub).
    phase_lag_deg:
        Lag ``phi`` of the rotor position behind the unbalance, degrees in [0, 360).
    whirl_radius_m:
        Rotor orbit radius ``eps_rb`` (m).
    trapped:
        Sustainable: linearly stable and in contact (positive force / penetration).
    eigenvalues:
        Rotating-frame eigenvalues (1/s); empty for the periodic (HB) case.
    multipliers:
        Floquet multipliers over one revolution (``exp(lambda T)`` for an equilibrium).
    orbit_uv:
        Rotor centre in the rotating frame, shape ``(n, 2)`` (m); one point for a circular rub.
    ring_uv:
        TDB ring centre in the rotating frame, shape ``(n, 2)`` (m), or ``None``.
    penetration_m:
        Mean contact penetration (m); 0 for a rigid contact.
    force_4x_amplitude_N:
        Amplitude of the 4 Omega harmonic of the contact force (periodic case), else 0.
    residual:
        Scaled residual of the solution.
    amb_bias:
        Steady AMB bias (integral action) of the periodic case, else zeros.
    """

    name: str
    variant: Variant
    contact_force_N: float
    phase_lag_deg: float
    whirl_radius_m: float
    trapped: bool
    eigenvalues: np.ndarray
    multipliers: np.ndarray
    orbit_uv: np.ndarray
    ring_uv: np.ndarray | None = None
    penetration_m: float = 0.0
    force_4x_amplitude_N: float = 0.0
    residual: float = 0.0
    amb_bias: np.ndarray = field(default_factory=lambda: np.zeros(2))

    @property
    def phase_lag_rad(self) -> float:
        return math.radians(self.phase_lag_deg)

    @property
    def contact_point_uv(self) -> np.ndarray:
        """Mean rotor position in the rotating frame (m)."""
        return np.mean(self.orbit_uv, axis=0)


@dataclass(frozen=True)
class RubModesResult:
    """All synchronous rub solutions of one problem and formulation."""

    problem: ContactProblem
    variant: Variant
    modes: tuple[RubMode, ...]
    description: str = ""

    def mode(self, name: str) -> RubMode:
        """The mode called ``name`` (``"C1"``...), with a clear error if absent."""
        for m in self.modes:
            if m.name == name:
                return m
        raise ComponentError(f"rub modes ({self.variant}): no mode {name!r}; found "
                             f"{[m.name for m in self.modes]}")

    @property
    def trapped(self) -> tuple[RubMode, ...]:
        return tuple(m for m in self.modes if m.trapped)
