"""Builtin components by name: ``builtin:NAME`` in scenarios and ``rotorcosim build``.

Each entry maps a name to ``"module:factory"`` (imported lazily); the factory
takes no required arguments and returns a :class:`~rotorcosim.models.Component`.
"""

from __future__ import annotations

import inspect
from importlib import import_module

from .component import Component, ComponentError

__all__ = ["BUILTIN", "BUILD_KEYWORDS", "builtin_component", "builtin_names", "split_build_options"]

BUILTIN: dict[str, str] = {
    "jeffcott": "rotorcosim.models.jeffcott:jeffcott",
    "rotor": "rotorcosim.models.rotor.table1:rotor",
    "rotor_fe": "rotorcosim.models.rotor.table1:rotor_fe",
    "rotor_two_plane": "rotorcosim.models.rotor.table1:rotor_two_plane",
    "amb": "rotorcosim.models.bearings.amb:amb",
    "amb_controller": "rotorcosim.models.bearings.amb_controller:amb_controller",
    "amb_actuator": "rotorcosim.models.bearings.amb_actuator:amb_actuator",
    "tdb": "rotorcosim.models.bearings.tdb:tdb",
    "thermal_bend": "rotorcosim.models.thermal.component:thermal_bend",
    "rub": "rotorcosim.models.thermal.rub:rub_heat",
    "rotor_harmonic": "rotorcosim.models.thermal.harmonic:rotor_harmonic",
    "rub_mean": "rotorcosim.models.thermal.harmonic:rub_mean",
    "rotor_fe_seal": "rotorcosim.models.thermal.harmonic:rotor_fe_seal",
}


def builtin_names() -> list[str]:
    return sorted(BUILTIN)


def builtin_component(name: str, **options) -> Component:
    """Build the builtin component ``name``; ``options`` go to its factory.

    Example
    -------
    >>> builtin_component("amb", pole_model="independent").name
    'amb'
    """
    if name not in BUILTIN:
        raise ComponentError(
            f"unknown builtin component {name!r}; expected one of {builtin_names()}"
        )
    module, factory = BUILTIN[name].split(":")
    fn = getattr(import_module(module), factory)
    if options:
        accepted = [p.name for p in inspect.signature(fn).parameters.values()
                    if p.kind is p.KEYWORD_ONLY]
        unknown = sorted(set(options) - set(accepted))
        if unknown:
            raise ComponentError(f"builtin {name}: unknown model option(s) {unknown}; "
                                 f"expected some of {accepted}")
    comp = fn(**options)
    if not isinstance(comp, Component):
        raise ComponentError(f"builtin {name}: factory {BUILTIN[name]} did not return a Component")
    return comp


#: keywords of :func:`rotorcosim.fmus.build_fmu`; other ``build`` options of a
#: scenario component are options of the builtin model's factory
BUILD_KEYWORDS = ("method", "n_substeps", "max_step", "quiet_substeps", "default_step",
                  "use_cache", "fmi_version")


def split_build_options(options) -> tuple[dict, dict]:
    """``(builder_keywords, model_options)`` from a scenario ``build`` table."""
    opts = dict(options)
    builder = {k: opts.pop(k) for k in BUILD_KEYWORDS if k in opts}
    return builder, opts
