"""A pure-Python slave with declared ports, for tests of the master algorithms.

In the spirit of libcosim's ``mock_slave``: the tests drive the masters with
slaves whose equations are a few Python lambdas, next to real FMUs.
"""

from __future__ import annotations

import math
import itertools
from typing import Callable, Literal, Mapping, Sequence

from rotorcosim.cosim.slaves import (DISCARD, ERROR, FATAL, OK, WARNING, ModelInfo, Slave,
                                     SlaveError, VariableInfo)



_STATUS_BY_NAME = {"warning": WARNING, "discard": DISCARD, "error": ERROR, "fatal": FATAL}

StepFunction = Callable[[float, float, dict, dict, dict], None]
OutputFunction = Callable[[float, dict, dict, dict], Mapping[str, float]]


class MockSlave(Slave):
    """A pure-Python slave with declared ports, for testing master algorithms.

    Parameters
    ----------
    name:
        Instance name.
    inputs, outputs:
        Real input / output names, or mappings ``name -> unit``.
    parameters:
        ``name -> default``; names in ``tunable`` may change during stepping.
    states:
        Internal (local) variables ``name -> start``; settable as initial values.
        A state named like an output is that output's internal value (not a
        separate variable).
    step:
        ``step(t, h, states, inputs, parameters)`` updates ``states`` in place
        (default: nothing).
    output:
        ``output(t, states, inputs, parameters) -> {output: value}``, evaluated
        when outputs are read, with the *current* inputs (so direct feedthrough
        is real). Default: each output equals the state of the same name.
    feedthrough:
        ``output -> inputs`` it depends on directly (the modelDescription's
        dependencies); outputs not named have none. ``None`` = not declared
        (all inputs, as FMI says).
    fail_at:
        Time (s) at or after which ``doStep`` returns ``fail_status`` with
        ``fail_message`` logged.
    call_log:
        A shared list; each FMI-like call appends ``(name, function, time)``.

    Example
    -------
    >>> m = MockSlave("clock", outputs=["y"], states={"y": 0.0},
    ...               step=lambda t, h, x, u, p: x.update(y=t + h))
    >>> m.instantiate(); m.setup_experiment(0.0, 1.0)
    >>> m.enter_initialization_mode(); m.exit_initialization_mode()
    >>> m.do_step(0.0, 0.5)
    0
    >>> m.get_real([m.vr("y")])
    [0.5]
    """

    def __init__(self, name: str = "mock", *,
                 inputs: Sequence[str] | Mapping[str, str] = (),
                 outputs: Sequence[str] | Mapping[str, str] = (),
                 parameters: Mapping[str, float] | None = None,
                 tunable: Sequence[str] = (),
                 states: Mapping[str, float] | None = None,
                 step: StepFunction | None = None,
                 output: OutputFunction | None = None,
                 feedthrough: Mapping[str, Sequence[str]] | None = None,
                 fail_at: float | None = None,
                 fail_status: Literal["warning", "discard", "error", "fatal"] = "error",
                 fail_message: str = "mock failure",
                 call_log: list | None = None,
                 can_get_and_set_state: bool = True):
        def units(ports):
            return dict(ports) if isinstance(ports, Mapping) else {p: "" for p in ports}

        in_units, out_units = units(inputs), units(outputs)
        parameters = dict(parameters or {})
        states = dict(states or {})
        variables: dict[str, VariableInfo] = {}
        vr = itertools.count()
        for n, u in in_units.items():
            variables[n] = VariableInfo(n, next(vr), causality="input", unit=u, start=0.0)
        for n, u in out_units.items():
            variables[n] = VariableInfo(n, next(vr), causality="output", unit=u,
                                        initial="calculated")
        for n, v in parameters.items():
            variables[n] = VariableInfo(
                n, next(vr), causality="parameter",
                variability="tunable" if n in tunable else "fixed", start=float(v),
                initial="exact")
        for n, v in states.items():
            if n in out_units:  # the internal value of that output, not a variable
                continue
            variables[n] = VariableInfo(n, next(vr), causality="local", start=float(v),
                                        initial="exact")
        if feedthrough is None:
            deps: dict[str, tuple[str, ...] | None] = {o: None for o in out_units}
        else:
            deps = {o: tuple(feedthrough.get(o, ())) for o in out_units}
        info = ModelInfo(model_name=name, fmi_version="2.0", guid=f"mock-{name}",
                         variables=variables, output_dependencies=deps,
                         can_get_and_set_state=can_get_and_set_state, source="mock")
        super().__init__(name, info)
        self._by_vr = {v.value_reference: v for v in variables.values()}
        self._in = {n: 0.0 for n in in_units}
        self._out_names = list(out_units)
        self._p = parameters
        self._x = states
        self._step = step
        self._output = output
        self._fail_at = fail_at
        self._fail_status = _STATUS_BY_NAME[fail_status]
        self._fail_message = fail_message
        self.call_log = call_log
        self.time = 0.0
        self.step_times: list[tuple[float, float]] = []
        self.state = "created"

    def _log_call(self, function: str, t: float | None = None) -> None:
        if self.call_log is not None:
            self.call_log.append((self.name, function, self.time if t is None else t))

    # lifecycle -----------------------------------------------------------
    def instantiate(self) -> None:
        self.state = "instantiated"
        self._log_call("instantiate")

    def setup_experiment(self, start_time, stop_time) -> None:
        self.time = float(start_time)

    def enter_initialization_mode(self) -> None:
        self.state = "initialization"

    def exit_initialization_mode(self) -> None:
        self.state = "stepping"

    def terminate(self) -> None:
        self.state = "terminated"
        self._log_call("terminate")

    def free(self) -> None:
        self.state = "freed"

    # variable access -----------------------------------------------------
    def _outputs(self) -> dict:
        if self._output is not None:
            return dict(self._output(self.time, self._x, self._in, self._p))
        return {o: self._x.get(o, 0.0) for o in self._out_names}

    def _set(self, vr: int, value: float) -> None:
        v = self._by_vr[vr]
        if v.causality == "input":
            self._in[v.name] = value
        elif v.causality == "parameter":
            if self.state == "stepping" and v.variability != "tunable":
                raise SlaveError(self.name, "fmi2SetReal", ERROR, self.time,
                                 f"parameter {v.name} is not tunable")
            self._p[v.name] = value
        elif v.causality == "local":
            self._x[v.name] = value
        else:
            raise SlaveError(self.name, "fmi2SetReal", ERROR, self.time,
                             f"variable {v.name} cannot be set")

    def _get(self, vr: int, outs: dict | None) -> float:
        v = self._by_vr[vr]
        if v.causality == "input":
            return self._in[v.name]
        if v.causality == "output":
            return float(outs[v.name])
        if v.causality == "parameter":
            return self._p[v.name]
        return self._x[v.name]

    def real_setter(self, vrs, values):
        def setter():
            self._log_call("set")
            try:
                for i in range(len(vrs)):
                    self._set(vrs[i], values[i])
            except SlaveError as exc:
                self.log(ERROR, "logStatusError", exc.message)
                return ERROR
            return OK
        return setter

    def real_getter(self, vrs, values):
        def getter():
            self._log_call("get")
            outs = self._outputs()
            for i in range(len(vrs)):
                values[i] = self._get(vrs[i], outs)
            return OK
        return getter

    def stepper(self):
        def step(t, h, no_set_prior=1):
            self._log_call("step", t)
            if not math.isclose(t, self.time, rel_tol=0.0, abs_tol=1e-9 * max(h, 1e-300)):
                self.log(ERROR, "logStatusError",
                         f"doStep at t = {t!r} but the slave is at {self.time!r}")
                return ERROR
            if self._fail_at is not None and t + 0.5 * h >= self._fail_at:
                self.log(self._fail_status, "logStatusError", self._fail_message)
                if self._fail_status >= DISCARD:
                    return self._fail_status
                status = self._fail_status
            else:
                status = OK
            if self._step is not None:
                self._step(t, h, self._x, self._in, self._p)
            self.step_times.append((t, h))
            self.time = t + h
            return status
        return step

    # FMU state -----------------------------------------------------------
    def get_state(self):
        if not self.info.can_get_and_set_state:
            return super().get_state()
        return (self.time, dict(self._x), dict(self._in), dict(self._p))

    def set_state(self, state) -> None:
        if not self.info.can_get_and_set_state:
            return super().set_state(state)
        t, x, u, p = state
        self.time = t
        self._x.clear(); self._x.update(x)
        self._in.clear(); self._in.update(u)
        self._p.clear(); self._p.update(p)
