"""The master algorithm a scenario's ``[experiment]`` table describes.

Kept apart from the algorithms so that none of them imports another to be made.
"""

from __future__ import annotations

from typing import Sequence

from .adaptive import Adaptive
from .algorithms import GaussSeidel, Jacobi
from .base import MasterAlgorithm
from .coupling import Iterative, coupling_method

__all__ = ["algorithm_from_name", "algorithm_from_spec"]


def algorithm_from_name(name: str, *, step: float,
                        order: Sequence[str] | None = None) -> MasterAlgorithm:
    """``"gauss-seidel"`` or ``"jacobi"`` as an algorithm object."""
    if name == "gauss-seidel":
        return GaussSeidel(step=step, order=order)
    if name == "jacobi":
        if order is not None:
            raise ValueError("jacobi: an order applies only to gauss-seidel")
        return Jacobi(step=step)
    raise ValueError(f"algorithm: expected 'gauss-seidel' or 'jacobi', found {name!r}")


def algorithm_from_spec(spec) -> MasterAlgorithm:
    """The algorithm object an ``[experiment]`` table describes.

    ``coupling`` other than ``"explicit"`` gives
    :class:`~rotorcosim.cosim.master.coupling.Iterative`, ``adaptive = true``
    :class:`~rotorcosim.cosim.master.adaptive.Adaptive` (iterating if ``coupling``
    says so); otherwise :class:`Jacobi` or :class:`GaussSeidel` with the
    ``extrapolation``, ``parallel`` and ``engine`` options. The iterative and
    adaptive masters run in Python; ``engine = "compiled"`` with them is an
    error.

    Example
    -------
    >>> from rotorcosim.cosim.scenario import ExperimentSpec
    >>> algorithm_from_spec(ExperimentSpec(stop_time=1.0, step=1e-3, algorithm="jacobi",
    ...                                    extrapolation="linear"))
    Jacobi(step=0.001, extrapolation='linear')
    """
    method = coupling_method(spec.coupling, relaxation=spec.relaxation, reuse=spec.reuse)
    engine = getattr(spec, "engine", None)
    if engine == "compiled" and (spec.adaptive or method is not None):
        what = "adaptive = true" if spec.adaptive else f"coupling = {spec.coupling!r}"
        raise ValueError(f"engine: 'compiled' runs the fixed-step explicit masters only; "
                         f"expected 'python' with {what}")
    if spec.adaptive or method is not None:
        extrapolation = spec.extrapolation or "linear"
    else:
        extrapolation = spec.extrapolation or "none"
    if spec.adaptive:
        return Adaptive(step=spec.step, min_step=spec.min_step, max_step=spec.max_step,
                        tolerance=spec.error_tolerance, extrapolation=extrapolation,
                        coupling=method, coupling_tolerance=spec.tolerance,
                        max_iterations=spec.iterations, indicators=spec.indicators,
                        nominal=dict(spec.nominal), parallel=spec.parallel,
                        threads=spec.threads)
    if method is not None:
        return Iterative(step=spec.step, coupling=method, tolerance=spec.tolerance,
                         max_iterations=spec.iterations, extrapolation=extrapolation,
                         nominal=dict(spec.nominal), parallel=spec.parallel,
                         threads=spec.threads)
    if spec.algorithm == "gauss-seidel":
        return GaussSeidel(step=spec.step, order=spec.order, extrapolation=extrapolation,
                           engine=engine)
    if spec.order is not None:
        raise ValueError("jacobi: an order applies only to gauss-seidel")
    return Jacobi(step=spec.step, extrapolation=extrapolation, parallel=spec.parallel,
                  threads=spec.threads, engine=engine)
