"""FMI glue only: component -> generated C -> FMI 2.0 Co-Simulation FMU.

The builder (and with it CasADi) is imported on first use of its names, so
that :func:`cache_dir` and the cache lookup of :mod:`rotorcosim.fmus.cache`
cost no CasADi import.

>>> from rotorcosim.fmus import build_fmu  # doctest: +SKIP
"""

from .cache import cache_dir

__all__ = ["build_fmu", "BuildError", "cache_dir", "last_build_info"]

_BUILDER_NAMES = ("build_fmu", "BuildError", "last_build_info")


def __getattr__(name: str):
    if name in _BUILDER_NAMES:
        from . import builder

        return getattr(builder, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
