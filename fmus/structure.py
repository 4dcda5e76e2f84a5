"""Which knowns each output of a component depends on, from the CasADi sparsity of ``g``.

The FMI ``ModelStructure`` of both model-description versions is written from
this: ``Outputs`` list the inputs an output depends on directly (direct
feedthrough), ``InitialUnknowns`` list the inputs, parameters and states
(``initial="exact"``) that an output's initial value depends on. A known is
listed when the structural Jacobian ``d g_k / d v`` has an entry, so the lists
are exact for SX components and conservative (never missing a dependency)
for MX ones.

Example
-------
>>> from rotorcosim.models.jeffcott import jeffcott
>>> from rotorcosim.fmus.structure import output_dependencies
>>> deps = output_dependencies(jeffcott())
>>> deps[0].inputs, deps[0].states
((), (0,))
"""

from __future__ import annotations

from dataclasses import dataclass

from ..models.component import Component

__all__ = ["OutputDependencies", "output_dependencies"]

#: argument position of each known in ``g(t, x, xd, u, p)``
_ARG = {"states": 1, "discrete_states": 2, "inputs": 3, "parameters": 4}


@dataclass(frozen=True)
class OutputDependencies:
    """Indices (into the component's vectors) one output depends on."""

    inputs: tuple[int, ...]
    parameters: tuple[int, ...]
    states: tuple[int, ...]
    discrete_states: tuple[int, ...]


def output_dependencies(component: Component) -> list[OutputDependencies]:
    """One :class:`OutputDependencies` per output, in output order."""
    g = component.g
    rows: dict[str, list[list[int]]] = {}
    for kind, arg in _ARG.items():
        sp = g.jac_sparsity(0, arg)
        cols = [[] for _ in range(component.n_y)]
        for r, c in zip(*sp.get_triplet()):
            cols[r].append(c)
        rows[kind] = [sorted(set(c)) for c in cols]
    return [OutputDependencies(*(tuple(rows[kind][k]) for kind in
                                 ("inputs", "parameters", "states", "discrete_states")))
            for k in range(component.n_y)]
