"""Linear bearing laws: the spring-damper force and the paper's linearized AMB.

One law, ``f = -k d - c v``, serves every linear element: the Jeffcott rotor's
bearings, the TDB ring's mount (:func:`~.tdb.mount_force`, ``d`` the ring
displacement relative to its base) and the closed-loop AMB of the paper
(section 3.7), ``k = m omega_n^2``, ``c = 2 zeta omega_n m``
(:func:`linear_amb_coefficients`, :func:`linear_amb_force`). Arguments may be
floats, complex numbers (``v = i omega d`` gives the frequency response) or
CasADi expressions.

Example
-------
>>> k, c = linear_amb_coefficients(3.25, 300.0, 0.2)
>>> round(k), round(c)
(292500, 390)
>>> spring_damper_force(10.0, 2.0, 1.0, 1j)
(-10-2j)
"""

from __future__ import annotations

__all__ = ["spring_damper_force", "linear_amb_coefficients", "linear_amb_force",
           "first_order_lag_rate", "first_order_lag_response"]


def spring_damper_force(stiffness, damping, displacement, velocity):
    """Force ``-k d - c v`` of a linear spring-damper on the moving side (N).

    Example
    -------
    >>> spring_damper_force(100.0, 1.0, 0.01, -2.0)
    1.0
    """
    return -stiffness * displacement - damping * velocity


def linear_amb_coefficients(mass, omega_n, zeta):
    """``(k, c) = (m omega_n^2, 2 zeta omega_n m)`` of the linearized closed-loop AMB.

    The paper's AMB (section 3.6-3.7) written as the natural frequency
    ``omega_n`` and damping ratio ``zeta`` of the levitated rigid rotor of mass ``m``.

    Example
    -------
    >>> linear_amb_coefficients(1.0, 10.0, 0.5)
    (100.0, 10.0)
    """
    return mass * omega_n * omega_n, 2.0 * zeta * omega_n * mass


def linear_amb_force(mass, omega_n, zeta, displacement, velocity):
    """Force of the linearized AMB on the rotor, ``-m omega_n^2 x - 2 zeta omega_n m v`` (N).

    Example
    -------
    >>> linear_amb_force(1.0, 10.0, 0.5, 0.01, 0.0)
    -1.0
    """
    k, c = linear_amb_coefficients(mass, omega_n, zeta)
    return spring_damper_force(k, c, displacement, velocity)


def first_order_lag_rate(bandwidth, target, output):
    """``d output / dt = omega (target - output)``: the sensor's and the amplifiers' lag.

    Example
    -------
    >>> first_order_lag_rate(100.0, 1.0, 0.5)
    50.0
    """
    return bandwidth * (target - output)


def first_order_lag_response(bandwidth: float, omega: float) -> complex:
    """Frequency response ``output / target`` of :func:`first_order_lag_rate` at ``omega``.

    ``i omega y = rate(1, y)``, so ``y = rate(1, 0) / (i omega - rate(0, 1))``;
    an infinite bandwidth is no lag (1).

    Example
    -------
    >>> round(abs(first_order_lag_response(100.0, 100.0)) ** 2, 12)
    0.5
    """
    if bandwidth == float("inf"):
        return 1.0 + 0j
    s = 1j * omega
    return first_order_lag_rate(bandwidth, 1.0, 0.0) / (s - first_order_lag_rate(bandwidth, 0.0, 1.0))
