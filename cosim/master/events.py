"""Scheduled events: values written into slaves at exact communication points.

Events are the only part of a run that *writes* (besides the master's own
connection transfers). An event names a time and ``{"component.variable":
value}`` pairs; the variables must be tunable parameters or unconnected
inputs. Times are converted to integer ticks, so an event at 0.15 s with a
1e-5 s step is applied at communication point 15000 exactly, before the step
that starts there; the master then re-reads outputs and re-resolves
feedthrough at that point.

Slowly varying rotor speed is done this way too: a sequence of events that
set the tunable ``speed`` parameter between steps.

Example
-------
>>> from rotorcosim.cosim.master.events import Event, EventSchedule
>>> sched = EventSchedule([Event(0.15, {"tdb.whirl_amplitude": 1e-4})])
>>> sched.ticks(step_ticks=10_000)
[15000]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

from ..scenario import Scenario, ScenarioError, split_name
from ..slaves import Slave
from .ticks import TickError, to_ticks

__all__ = ["Event", "EventSchedule"]


@dataclass(frozen=True)
class Event:
    """Set ``values`` (``"component.variable" -> value``) at ``time`` (s)."""

    time: float
    values: Mapping[str, float] = field(default_factory=dict)
    key: str = ""


class EventSchedule:
    """Events sorted by tick; :meth:`bind` resolves them against the slaves.

    Parameters
    ----------
    events:
        The events; several may share a time (applied in the given order).
    """

    def __init__(self, events: Sequence[Event] = ()):
        self.events = sorted(events, key=lambda e: e.time)
        self._bound: dict[int, list[tuple[Slave, int, float]]] = {}

    @classmethod
    def from_scenario(cls, scenario: Scenario) -> "EventSchedule":
        return cls([Event(e.time, dict(e.values), key=f"events[{e.index}]")
                    for e in scenario.events])

    def ticks(self, *, step_ticks: int, start_ticks: int = 0) -> list[int]:
        """Communication point index of every event (sorted, unique)."""
        out = set()
        for e in self.events:
            t = to_ticks(e.time, what=e.key or "event time") - start_ticks
            if t % step_ticks:
                raise TickError(f"{e.key or 'event'}: time {e.time!r} s is not a communication "
                                f"point of the {step_ticks / 1e9!r} s step")
            out.add(t // step_ticks)
        return sorted(out)

    def check(self, system, *, start_ticks: int, stop_ticks: int, step_ticks: int) -> None:
        """Check every event against the system (variables writable, times on the grid)."""
        for e in self.events:
            key = e.key or f"event at {e.time!r} s"
            try:
                t = to_ticks(e.time, what="time")
            except TickError as exc:
                raise ScenarioError(system.origin, f"{key}.time", str(exc)) from None
            if t > stop_ticks or t < start_ticks:
                raise ScenarioError(system.origin, f"{key}.time",
                                    f"expected a time within the run [{start_ticks / 1e9!r}, "
                                    f"{stop_ticks / 1e9!r}] s, found {e.time!r}")
            if (t - start_ticks) % step_ticks:
                raise ScenarioError(system.origin, f"{key}.time",
                                    f"expected a communication point, found {e.time!r}")
            for name, value in e.values.items():
                vkey = f'{key}.set."{name}"'
                system.check_writable(name, vkey, value)
                comp = split_name(name)[0]
                ratio = system.components[comp].step_ratio
                if ((t - start_ticks) // step_ticks) % ratio:
                    raise ScenarioError(system.origin, vkey,
                                        f"expected a communication point of {comp} "
                                        f"(step_ratio {ratio}), found {e.time!r}")

    def bind(self, system, slaves: Mapping[str, Slave], *, step_ticks: int,
             start_ticks: int = 0) -> list[int]:
        """Resolve value references; return the sorted event communication points."""
        self._bound = {}
        for e in self.events:
            k = (to_ticks(e.time) - start_ticks) // step_ticks
            for name, value in e.values.items():
                comp, var = split_name(name)
                slave = slaves[comp]
                self._bound.setdefault(k, []).append((slave, slave.vr(var), float(value)))
        return sorted(self._bound)

    def apply(self, k: int) -> list[str]:
        """Write the values of communication point ``k``; return the components touched."""
        touched = []
        for slave, vr, value in self._bound.get(k, ()):
            slave.set_real([vr], [value])
            touched.append(slave.name)
        return touched
