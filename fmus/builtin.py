"""A builtin component's FMU, looked up in the cache before anything is built.

See :mod:`rotorcosim.fmus.cache` for what the lookup key holds; a hit imports
neither the models nor CasADi.
"""

from __future__ import annotations

from pathlib import Path

from .cache import builtin_key, lookup, record

__all__ = ["builtin_fmu"]


def builtin_fmu(name: str, **options) -> Path:
    """The cached FMU of builtin component ``name``: found by recipe, else built.

    ``options`` is a scenario's ``build`` table: build keywords and the
    builtin factory's options. ``use_cache=False`` always builds.

    Example
    -------
    >>> from rotorcosim.fmus.builtin import builtin_fmu
    >>> builtin_fmu("jeffcott", n_substeps=10).name  # doctest: +SKIP
    'jeffcott.fmu'
    """
    key = builtin_key(name, options) if options.get("use_cache", True) else None
    cached = lookup(key) if key is not None else None
    if cached is not None:
        return cached
    from ..models.registry import builtin_component, split_build_options
    from .builder import build_fmu

    builder, model = split_build_options(options)

    path = Path(build_fmu(builtin_component(name, **model), **builder))
    if key is not None:
        record(key, path)
    return path
