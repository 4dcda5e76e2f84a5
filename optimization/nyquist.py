r"""Nyquist encirclement count of a complex-valued loop on an adaptive frequency grid.

Convention (paper section 2.7): the closed loop ``psi = L psi`` has the
characteristic equation ``1 - L(s) = 0``. With ``P`` open-loop poles in the
right half plane, the number of unstable closed-loop poles is
``Z = N + P``, where ``N`` is the number of *clockwise* encirclements of the
critical point ``+1`` by ``L(i omega)`` as ``omega`` runs from ``-inf`` to
``+inf`` (argument principle on the clockwise D-contour; ``L -> 0`` on the large
semicircle). The loops of thermal bending are complex (``L(-i omega) !=
conj L(i omega)``), so both signs of ``omega`` are traced.

The count is made robust by refining the grid until every segment of the locus
is short compared with its distance from the critical point (it cannot pass
around the point unseen) and turns by less than ``max_angle``; the grid is
seeded densely around the given feature frequencies (poles, resonances).

Example
-------
>>> import numpy as np
>>> from rotorcosim.optimization.nyquist import nyquist
>>> tau = 2.0
>>> res = nyquist(lambda w: 3.0 / (1 + 1j * w * tau), features=[0.0], widths=[1 / tau])
>>> res.encirclements, res.stable
(1, False)
>>> nyquist(lambda w: 0.5 / (1 + 1j * w * tau), features=[0.0], widths=[1 / tau]).stable
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..models.component import ComponentError

__all__ = ["NyquistResult", "nyquist"]

_SEED = np.array([0.0, 0.1, 0.3, 0.6, 1.0, 2.0, 4.0, 10.0, 30.0])
_SEED = np.concatenate([-_SEED[:0:-1], _SEED])


@dataclass(frozen=True)
class NyquistResult:
    """Locus, encirclement count and distance to the critical point.

    Attributes
    ----------
    omega, L:
        Sorted frequency grid (rad/s) and the loop on it.
    encirclements:
        Clockwise encirclements ``N`` of ``critical_point``.
    winding:
        Counter-clockwise winding number of ``L - critical_point`` before
        rounding (``-N`` up to round-off).
    open_loop_rhp_poles:
        ``P``.
    min_distance, omega_closest:
        Smallest ``|L - critical_point|`` on the grid and where it occurs.
    converged:
        Refinement met its criteria within ``max_points``.
    """

    omega: np.ndarray
    L: np.ndarray
    encirclements: int
    winding: float
    critical_point: complex
    open_loop_rhp_poles: int
    min_distance: float
    omega_closest: float
    converged: bool

    @property
    def unstable_poles(self) -> int:
        """``Z = N + P``: closed-loop poles in the right half plane."""
        return self.encirclements + self.open_loop_rhp_poles

    @property
    def stable(self) -> bool:
        return self.unstable_poles == 0


def _call(loop, w):
    L = np.asarray(loop(w), dtype=complex)
    if L.shape != w.shape:
        raise ComponentError(f"nyquist: loop: expected an array of shape {w.shape} from the "
                             f"loop function, found {L.shape}")
    if not np.all(np.isfinite(L)):
        bad = w[~np.isfinite(L)]
        raise ComponentError(f"nyquist: loop: non-finite values at omega = {bad[:5]} "
                             "(a pole on the imaginary axis?)")
    return L


def nyquist(loop: Callable[[np.ndarray], np.ndarray], *, features: Sequence[float] = (),
            widths: Sequence[float] | None = None, critical_point: complex = 1.0,
            open_loop_rhp_poles: int = 0, omega_max: float | None = None,
            max_angle: float = 0.15, rel_chord: float = 0.2, tail: float = 0.02,
            max_points: int = 40000) -> NyquistResult:
    """Count encirclements of ``critical_point`` by ``loop(omega)``, ``-inf < omega < inf``.

    Parameters
    ----------
    loop:
        Vectorised ``omega -> L(i omega)`` (complex array of the same shape); must
        tend to 0 for ``|omega| -> inf`` (strictly proper).
    features, widths:
        Frequencies where the loop changes fast (poles' imaginary parts) and
        their scales (``|Re|`` of the poles); seeds of the grid.
    critical_point:
        ``+1`` for the thermal loop (paper), ``-1`` for the classical ``1 + L``.
    open_loop_rhp_poles:
        ``P``, open-loop poles in the right half plane.
    omega_max:
        Grid half-width; by default grown until ``|L| < tail * |critical_point|``
        at both ends.
    max_angle:
        Largest turn of ``L`` and of ``L - critical_point`` per segment (rad).
    rel_chord:
        Largest segment length relative to its distance from the critical point.
    tail:
        See ``omega_max``.
    max_points:
        Cap on the number of loop evaluations.

    Returns
    -------
    NyquistResult

    Example
    -------
    >>> import numpy as np
    >>> # 1 - K/(1+s)^6 = 0 with K = 4^6 has three roots with Re > 0
    >>> res = nyquist(lambda w: 4.0**6 / (1 + 1j * w) ** 6, features=[0.0], widths=[1.0])
    >>> res.encirclements
    3
    """
    cp = complex(critical_point)
    if cp == 0:
        raise ComponentError("nyquist: critical_point: expected a nonzero point, found 0")
    if int(open_loop_rhp_poles) != open_loop_rhp_poles or open_loop_rhp_poles < 0:
        raise ComponentError(f"nyquist: open_loop_rhp_poles: expected an integer >= 0, "
                             f"found {open_loop_rhp_poles!r}")
    feats = np.asarray(features, float).reshape(-1)
    if widths is None:
        wid = np.maximum(np.abs(feats), 1.0) * 1e-2
    else:
        wid = np.asarray(widths, float).reshape(-1)
        if wid.shape != feats.shape:
            raise ComponentError(f"nyquist: widths: expected {feats.size} values (one per "
                                 f"feature), found {wid.size}")
    if np.any(~np.isfinite(feats)) or np.any(~np.isfinite(wid)) or np.any(wid <= 0):
        raise ComponentError("nyquist: features/widths: expected finite values, widths > 0")
    scale_lo = float(np.min(wid)) if wid.size else 1e-3
    scale_hi = float(np.max(np.abs(feats) + wid)) if feats.size else 1.0

    # -- grid half-width ------------------------------------------------------
    if omega_max is None:
        W = 10.0 * scale_hi
        for _ in range(40):
            ends = _call(loop, np.array([-W, W]))
            if np.all(np.abs(ends) < tail * abs(cp)):
                break
            W *= 4.0
        else:
            raise ComponentError(f"nyquist: loop does not decay: |L(+-{W:g})| = "
                                 f"{np.abs(ends)}; expected a strictly proper loop")
    else:
        W = float(omega_max)
        if not (math.isfinite(W) and W > 0):
            raise ComponentError(f"nyquist: omega_max: expected a value > 0, found {omega_max!r}")

    # -- seed grid ----------------------------------------------------------------
    if feats.size:  # drop duplicate features (isotropic rotors repeat every pole)
        key = np.round(np.stack([feats / wid, np.log(wid)]), 6)
        _, first = np.unique(key, axis=1, return_index=True)
        feats, wid = feats[first], wid[first]
    n_log = 30
    lo = min(scale_lo * 1e-2, W * 1e-8)
    side = np.geomspace(lo, W, n_log * max(1, int(math.log10(W / lo))))
    parts = [-side[::-1], [0.0], side]
    for c, w in zip(feats, wid):
        parts.append(c + w * _SEED)
    grid = np.unique(np.clip(np.concatenate(parts), -W, W))
    L = _call(loop, grid)

    # -- adaptive refinement ----------------------------------------------------
    converged = False
    min_step = 1e-13 * W
    while True:
        F = L - cp
        dF = np.abs(np.diff(L))
        near = np.minimum(np.abs(F[:-1]), np.abs(F[1:]))
        turn_F = np.abs(np.angle(F[1:] / F[:-1]))
        with np.errstate(divide="ignore", invalid="ignore"):
            turn_L = np.abs(np.angle(L[1:] / L[:-1]))
        big = np.minimum(np.abs(L[:-1]), np.abs(L[1:])) > 1e-3 * abs(cp)
        bad = (dF > rel_chord * near) | (turn_F > max_angle) | (big & (turn_L > max_angle))
        bad &= np.diff(grid) > min_step
        if not np.any(bad):
            converged = True
            break
        if grid.size + np.count_nonzero(bad) > max_points:
            break
        mids = 0.5 * (grid[:-1][bad] + grid[1:][bad])
        Lm = _call(loop, mids)
        order = np.argsort(np.concatenate([grid, mids]), kind="stable")
        grid = np.concatenate([grid, mids])[order]
        L = np.concatenate([L, Lm])[order]

    F = L - cp
    dtheta = np.angle(F[1:] / F[:-1])
    closing = np.angle(F[0] / F[-1])     # large semicircle, L ~ 0 there
    winding = float((np.sum(dtheta) + closing) / (2 * np.pi))
    k = int(np.argmin(np.abs(F)))
    n_cw = -int(round(winding))
    if abs(winding + n_cw) > 0.05:
        converged = False
    return NyquistResult(omega=grid, L=L, encirclements=n_cw, winding=winding,
                         critical_point=cp, open_loop_rhp_poles=int(open_loop_rhp_poles),
                         min_distance=float(np.abs(F[k])), omega_closest=float(grid[k]),
                         converged=converged)
