"""Piezoelectric actuators and closed hydraulic coupling that move the TDB mount base.

Section 3.7 / Fig. 8: push-pull pairs of piezo stacks on two orthogonal axes,
stroke ±0.1 mm, force up to 10 kN, transmitting through a closed hydraulic
coupling effective up to 800 Hz. Per axis the base displacement ``x_c``
follows the (stroke-limited) command through a second-order servo::

    x_ref = clamp(x_cmd, -S, S)                         (smooth; stroke S)
    a_servo = omega_h^2 (x_ref - x_c) - 2 zeta_h omega_h x_c'
    F_act = clamp(m_h a_servo - f_mount, -F_max, F_max)   (smooth; force limit)
    x_c'' = (F_act + f_mount) / m_h

``f_mount = k_b (x_b - x_c) + c_b (x_b' - x_c')`` is the pull of the TDB mount
on the base and ``m_h`` the moving base mass. While the force limit is not
reached the base motion does not depend on the load (the paper's imposed
displacement ``(x_c, y_c)``, zero for a passive TDB), with the transfer
function ``1 / (1 + 2 zeta_h s/omega_h + s^2/omega_h^2)``. With the default
critical damping ``zeta_h = 1`` the impulse response is positive, so the base
never overshoots a limited command: the stroke limit holds for any command.
A load above ``F_max`` (e.g. a backward whirl) pushes the base back. Each
axis is the net of its push-pull pair; the pair's preload and the bearing
distortion it avoids are not modelled.

Default (Table 1 file): corner ``omega_h = 2 pi 1500 rad/s``, ``zeta_h = 1``:
magnitude 0.9956 (-0.04 dB), phase -7.6° at 100 Hz; 0.7785 (-2.17 dB),
phase -56.1° at 800 Hz (within -3 dB up to 963 Hz).

Example
-------
>>> import math
>>> from rotorcosim.models.bearings.hydraulic import coupling_frequency_response
>>> h = coupling_frequency_response(2 * math.pi * 800, corner=2 * math.pi * 1500, damping=1.0)
>>> round(abs(h), 4), round(math.degrees(math.atan2(h.imag, h.real)), 1)
(0.7785, -56.1)
"""

from __future__ import annotations

from dataclasses import dataclass

from ..component import ComponentError
from .smooth import smooth_clamp

__all__ = ["servo_acceleration", "coupling_frequency_response", "CouplingAxis", "coupling_axis"]


def servo_acceleration(reference, position, velocity, *, corner, damping):
    """Base acceleration the servo demands, ``omega_h^2 (x_ref - x_c) - 2 zeta_h omega_h v_c``.

    Linear in its arguments (floats, complex phasors, CasADi expressions,
    rotating-frame 2-vectors alike).

    Example
    -------
    >>> servo_acceleration(1.0, 0.0, 0.0, corner=10.0, damping=1.0)
    100.0
    """
    return corner * corner * (reference - position) - 2.0 * damping * corner * velocity


def coupling_frequency_response(omega: float, *, corner: float, damping: float) -> complex:
    """Complex gain ``x_c / x_cmd`` of the coupling at ``omega`` (rad/s), limits inactive.

    Example
    -------
    >>> abs(coupling_frequency_response(0.0, corner=1e4, damping=1.0))
    1.0
    """
    if not corner > 0:
        raise ComponentError(f"coupling corner: expected > 0 rad/s, found {corner}")
    if not damping > 0:
        raise ComponentError(f"coupling damping: expected > 0, found {damping}")
    s = 1j * omega
    # s^2 x_c = servo(1, x_c, s x_c): x_c = servo(1, 0, 0) / (s^2 - servo(0, 1, s))
    num = servo_acceleration(1.0, 0.0, 0.0, corner=corner, damping=damping)
    return num / (s * s - servo_acceleration(0.0, 1.0, s, corner=corner, damping=damping))


@dataclass(frozen=True)
class CouplingAxis:
    """One actuator axis: base acceleration (m/s^2), actuator force (N), limited command (m)."""

    acceleration: object
    actuator_force: object
    reference: object


def coupling_axis(command, position, velocity, mount_force, *, stroke, force_limit, corner,
                  damping, base_mass) -> CouplingAxis:
    """Dynamics of one axis of the piezo/hydraulic base drive (expressions or floats).

    Parameters
    ----------
    command:
        Commanded base displacement (whirl generator plus external command), m.
    position, velocity:
        Base displacement ``x_c`` (m) and velocity (m/s).
    mount_force:
        Force of the TDB mount on the base, ``k_b (x_b - x_c) + c_b (v_b - v_c)``, N.
    stroke, force_limit:
        Actuator stroke ``S`` (m) and force limit ``F_max`` (N).
    corner, damping:
        ``omega_h`` (rad/s) and ``zeta_h`` of the servo.
    base_mass:
        Moving mass of the base, kg.

    Example
    -------
    >>> a = coupling_axis(1.0, 0.0, 0.0, 0.0, stroke=1e-4, force_limit=1e4, corner=1e4,
    ...                   damping=1.0, base_mass=0.5)
    >>> round(float(a.reference), 7), round(float(a.actuator_force), 1)
    (0.0001, 5000.0)
    """
    ref = smooth_clamp(command, -stroke, stroke, width=1e-3 * stroke)
    a_servo = servo_acceleration(ref, position, velocity, corner=corner, damping=damping)
    f_act = smooth_clamp(base_mass * a_servo - mount_force, -force_limit, force_limit,
                         width=1e-3 * force_limit)
    return CouplingAxis(acceleration=(f_act + mount_force) / base_mass, actuator_force=f_act,
                        reference=ref)

