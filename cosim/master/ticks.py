"""Exact master time: integer ticks of one nanosecond.

The master counts time in integer nanoseconds and converts to a float only at
the FMU call, so that an event at 0.15 s with a 1e-5 s step lands exactly on
step 15000 instead of wherever accumulated rounding puts it.

Example
-------
>>> from rotorcosim.cosim.master.ticks import to_ticks, to_seconds
>>> to_ticks(0.15), to_ticks(1e-5)
(150000000, 10000)
>>> to_ticks(0.15) // to_ticks(1e-5)
15000
>>> to_seconds(150000000)
0.15
"""

from __future__ import annotations

import math

__all__ = ["TICKS_PER_SECOND", "TickError", "to_ticks", "to_seconds"]

#: Resolution of master time: one tick is one nanosecond.
TICKS_PER_SECOND = 1_000_000_000


class TickError(ValueError):
    """A time cannot be represented exactly in master ticks."""


def to_ticks(seconds: float, *, what: str = "time") -> int:
    """Convert a time in seconds to an integer number of nanosecond ticks.

    Parameters
    ----------
    seconds:
        Time (s). Must be finite and a whole number of nanoseconds up to
        floating-point representation error (relative 1e-9).
    what:
        Name used in the error message.

    Raises
    ------
    TickError
        If ``seconds`` is not finite or not a whole number of nanoseconds.

    Example
    -------
    >>> to_ticks(2.5e-6)
    2500
    """
    if isinstance(seconds, bool):
        raise TickError(f"{what}: expected a number of seconds, found {seconds!r}")
    try:
        s = float(seconds)
    except (TypeError, ValueError):
        raise TickError(f"{what}: expected a number of seconds, found {seconds!r}") from None
    if not math.isfinite(s):
        raise TickError(f"{what}: expected a finite time, found {s}")
    ticks = round(s * TICKS_PER_SECOND)
    # a decimal literal that is a whole number of nanoseconds converts back to
    # the very same double; allow a few ulps for values computed in floats
    if abs(ticks / TICKS_PER_SECOND - s) > 4 * math.ulp(s):
        raise TickError(
            f"{what}: expected a whole number of nanoseconds, found {s!r} s"
        )
    return int(ticks)


def to_seconds(ticks: int) -> float:
    """The float nearest to ``ticks`` nanoseconds (correctly rounded).

    Example
    -------
    >>> to_seconds(10000)
    1e-05
    """
    return ticks / TICKS_PER_SECOND
