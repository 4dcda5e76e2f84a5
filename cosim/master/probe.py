"""Rollback probe: does a component's state save let a step be repeated exactly?

Iterative coupling and adaptive steps roll components back with
``fmi2GetFMUstate`` / ``fmi2SetFMUstate`` (FMI 3.0: ``fmi3GetFMUState`` / ...),
through the slave's ``get_state`` / ``set_state``. A state save that misses part of the
component's state (hidden variables a tool does not save) makes them give wrong
answers without a sign. Before such a master runs, each component is checked
once at the start point: inputs moved off their values by 1e-6 (relative, so
that state moves), get state, one step, set state, the same step again; the
outputs must repeat bit for bit. Afterwards the component is put back as it was
(state restored, inputs reset).

Example
-------
>>> from mock_slave import MockSlave  # tests/mock_slave.py
>>> m = MockSlave("m", inputs=["u"], outputs=["y"], states={"y": 0.0},
...               step=lambda t, h, x, u, p: x.update(y=x["y"] + h * u["u"]))
>>> m.instantiate(); m.setup_experiment(0.0, 1.0)
>>> m.enter_initialization_mode(); m.exit_initialization_mode()
>>> rollback_problem(m, 0.0, 1e-3) is None
True
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..scenario import ScenarioError
from ..slaves import Slave

__all__ = ["rollback_problem", "probe_rollback"]


def rollback_problem(slave: Slave, t: float, h: float) -> str | None:
    """Why ``slave`` fails the probe at time ``t`` with a step ``h``, or ``None``."""
    info = slave.info
    ins = [v for v in info.variables.values() if v.causality == "input" and v.type == "Real"
           and not v.name.startswith("der(")]
    outs = [v for v in info.variables.values() if v.causality == "output" and v.type == "Real"]
    in_vrs = [v.value_reference for v in ins]
    out_vrs = [v.value_reference for v in outs]
    u0 = slave.get_real(in_vrs)
    moved = [u + 1e-6 * (1.0 + abs(u)) for u in u0]
    state = slave.get_state()
    try:
        runs = []
        for _ in range(2):
            slave.set_real(in_vrs, moved)
            slave.do_step(t, h)
            runs.append(np.array(slave.get_real(out_vrs), dtype=float))
            slave.set_state(state)
        slave.set_real(in_vrs, u0)
    finally:
        slave.free_state(state)
    y1, y2 = runs
    differ = [k for k in range(len(outs)) if y1[k].tobytes() != y2[k].tobytes()]
    if not differ:
        return None
    k = differ[0]
    more = f" (and {len(differ) - 1} more output(s))" if len(differ) > 1 else ""
    return (f"after get state, a step of {h:g} s, set state and the same step again, output "
            f"{outs[k].name} is {y2[k]!r} instead of {y1[k]!r}{more}: its state save misses "
            "part of its state")


def probe_rollback(system, names: Sequence[str], slaves: Sequence[Slave],
                   steps: Sequence[float], t: float, *, what: str) -> None:
    """Probe every slave once; the first that fails stops the run (one-line error)."""
    for name, slave, h in zip(names, slaves, steps):
        problem = rollback_problem(slave, t, h)
        if problem is not None:
            source = system.components[name].source or "slave"
            raise ScenarioError(system.origin, f"components.{name}",
                                f"rollback probe: component {name} ({source}) cannot be rolled "
                                f"back exactly, which {what} needs: {problem}")
