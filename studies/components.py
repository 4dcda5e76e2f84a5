"""The builtin components of a scenario as :mod:`rotorcosim.models` components.

Studies that analyse a scenario (the thermal-bend loop, the spiral summary) need the
component objects behind its ``builtin:`` FMUs, built with the scenario's model
options; :func:`scenario_component` gives them.
"""

from __future__ import annotations

from ..cosim.scenario import Scenario
from ..models.component import Component, ComponentError
from ..models.registry import builtin_component, split_build_options

__all__ = ["scenario_component"]

#: slow-time builtins built from :mod:`rotorcosim.models.thermal.harmonic`
_HARMONIC_FACTORIES = ("rotor_harmonic", "rub_mean", "rotor_fe_seal")


def scenario_component(scenario: Scenario, name: str) -> Component:
    """The :class:`~rotorcosim.models.component.Component` of builtin component ``name``.

    Built from :mod:`rotorcosim.models.registry` with the scenario's model
    options (``build`` table); the slow-time builtins of
    :mod:`rotorcosim.models.thermal.harmonic` are built from there if the
    registry does not list them.

    Example
    -------
    >>> from rotorcosim.cosim.loading import load_scenario
    >>> scenario_component(load_scenario("thermal_spiral"), "rub").name
    'rub_mean'
    """
    if name not in scenario.components:
        raise ComponentError(f"{scenario.origin}: no component {name!r}; expected one of "
                             f"{list(scenario.components)}")
    spec = scenario.components[name]
    if spec.builtin is None:
        raise ComponentError(f"{scenario.origin}: components.{name}.fmu: expected a builtin "
                             f"component, found {spec.fmu!r}")
    _, options = split_build_options(spec.build)
    try:
        return builtin_component(spec.builtin, **options)
    except ComponentError as exc:
        if spec.builtin not in _HARMONIC_FACTORIES or "unknown builtin" not in str(exc):
            raise
    from ..models.thermal import harmonic

    return getattr(harmonic, spec.builtin)(**options)


def _parameters(scenario: Scenario, name: str, comp: Component) -> dict[str, float]:
    spec = scenario.components[name]
    return {q.name: float(spec.parameters.get(q.name, q.value)) for q in comp.parameters}
