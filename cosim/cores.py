"""The number of cores this process may run on, for sizing thread and process pools.

``os.cpu_count()`` counts the machine's cores; a process confined to fewer
(``taskset``, a container's or batch scheduler's CPU set) would oversubscribe
them. :func:`usable_cores` counts the CPUs of the process's affinity mask where
the platform has one.

Example
-------
>>> usable_cores() >= 1
True
"""

from __future__ import annotations

import os

__all__ = ["usable_cores"]


def usable_cores() -> int:
    """Cores of this process's CPU affinity mask (else ``os.cpu_count()``; at least 1)."""
    if hasattr(os, "sched_getaffinity"):
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except OSError:
            pass
    return max(1, os.cpu_count() or 1)
