"""Slaves: the master's view of one co-simulation unit (an FMU instance or a mock).

A slave exposes its variables (:class:`ModelInfo`), a small lifecycle
(instantiate, initialize, step, terminate, free) and *fast* accessors for
the inner loop: :meth:`Slave.real_setter` / :meth:`Slave.real_getter` bind a
preallocated ctypes array of value references and one of values once, and
return zero-argument callables that move the values and return the FMI
status code. :meth:`Slave.stepper` returns ``step(t, h, no_set_prior)``.
Nothing is allocated per step.

:class:`FmuSlave` wraps an FMI 2.0 Co-Simulation FMU through fmpy's
:class:`~fmpy.fmi2.FMU2Slave`, calling the shared library's functions
directly (about 0.7-0.9 us per call instead of 1.6-4 us through fmpy's
list-based API). The test suite's ``MockSlave`` (``tests/mock_slave.py``) is a
pure-Python slave for tests of the master. What a slave's model description
declares is read by :mod:`.model_info`.

Example
-------
>>> from mock_slave import MockSlave  # tests/mock_slave.py
>>> from rotorcosim.cosim.slaves import real_array, vr_array
>>> s = MockSlave("gain", inputs=["u"], outputs=["y"], parameters={"k": 2.0},
...               output=lambda t, x, u, p: {"y": p["k"] * u["u"]},
...               feedthrough={"y": ["u"]})
>>> s.instantiate(); s.setup_experiment(0.0, 1.0)
>>> s.enter_initialization_mode(); s.exit_initialization_mode()
>>> s.set_real([s.info.variables["u"].value_reference], [3.0])
>>> s.get_real([s.info.variables["y"].value_reference])
[6.0]
"""

from __future__ import annotations

import ctypes
import itertools
import shutil
import tempfile
from abc import ABC, abstractmethod
from collections import deque
from functools import partial
from pathlib import Path
from typing import Callable, Literal, Mapping, Sequence

__all__ = [
    "OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING", "STATUS_NAMES",
    "VariableInfo", "ModelInfo", "SlaveError", "Slave", "LibrarySlave", "FmuSlave",
    "read_model_info", "file_sha256", "real_array", "vr_array",
]

from .model_info import ModelInfo, VariableInfo, file_sha256, read_model_info

OK, WARNING, DISCARD, ERROR, FATAL, PENDING = range(6)
STATUS_NAMES = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")

Causality = Literal["parameter", "calculatedParameter", "input", "output", "local",
                    "independent", "structuralParameter"]


def status_name(status: int) -> str:
    """FMI 2.0 name of a status code (``3 -> 'fmi2Error'``)."""
    return STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else f"status {status}"


def real_array(n: int) -> ctypes.Array:
    """A zero-filled ``fmi2Real`` (double) array of length ``n``."""
    return (ctypes.c_double * n)()


def vr_array(vrs: Sequence[int]) -> ctypes.Array:
    """An ``fmi2ValueReference`` (unsigned int) array holding ``vrs``."""
    return (ctypes.c_uint * len(vrs))(*vrs)


class SlaveError(RuntimeError):
    """An FMI call returned fmi2Discard, fmi2Error or fmi2Fatal (or failed to run).

    ``str(err)`` names the component, the FMI function, the time and the
    FMU's own log message.
    """

    def __init__(self, component: str, function: str, status: int,
                 time: float | None = None, message: str = ""):
        self.component = component
        self.function = function
        self.status = status
        self.time = time
        self.message = message
        at = f" at t = {time:.9g} s" if time is not None else ""
        text = f"component {component}: {function}{at} returned {status_name(status)}"
        if message:
            text += f": {message}"
        super().__init__(text)


# ---------------------------------------------------------------------------
# the slave interface


class Slave(ABC):
    """Base class of everything the master can step.

    Subclasses implement the lifecycle and the fast accessors. The
    friendly :meth:`set_real` / :meth:`get_real` check the status and raise
    :class:`SlaveError`; the fast accessors return the status code and leave
    handling to the master.
    """

    #: instance name (the component name in the system)
    name: str
    info: ModelInfo

    def __init__(self, name: str, info: ModelInfo):
        self.name = name
        self.info = info
        self.messages: deque[tuple[int, str, str]] = deque(maxlen=64)
        #: worst status a fast call returned (set by the master through mark_failed)
        self.failed_status = OK

    def mark_failed(self, status: int) -> None:
        """Record that a fast call returned ``status`` (>= fmi2Discard)."""
        self.failed_status = max(self.failed_status, int(status))

    # lifecycle -----------------------------------------------------------
    @abstractmethod
    def instantiate(self) -> None: ...

    @abstractmethod
    def setup_experiment(self, start_time: float, stop_time: float | None) -> None: ...

    @abstractmethod
    def enter_initialization_mode(self) -> None: ...

    @abstractmethod
    def exit_initialization_mode(self) -> None: ...

    @abstractmethod
    def terminate(self) -> None: ...

    @abstractmethod
    def free(self) -> None: ...

    # fast accessors ----------------------------------------------------------
    @abstractmethod
    def real_setter(self, vrs: ctypes.Array, values: ctypes.Array) -> Callable[[], int]:
        """``f()`` that sets ``values[i]`` into variable ``vrs[i]``; returns the status."""

    @abstractmethod
    def real_getter(self, vrs: ctypes.Array, values: ctypes.Array) -> Callable[[], int]:
        """``f()`` that reads variable ``vrs[i]`` into ``values[i]``; returns the status."""

    @abstractmethod
    def stepper(self) -> Callable[[float, float, int], int]:
        """``step(t, h, no_set_prior)``: doStep from ``t`` over ``h``; returns the status."""

    # FMU state -------------------------------------------------------------
    def get_state(self):
        raise SlaveError(self.name, "fmi2GetFMUstate", ERROR,
                         message="this slave cannot get and set its state")

    def set_state(self, state) -> None:
        raise SlaveError(self.name, "fmi2SetFMUstate", ERROR,
                         message="this slave cannot get and set its state")

    def free_state(self, state) -> None:
        pass

    # friendly accessors --------------------------------------------------
    def _check(self, status: int, function: str, time: float | None = None) -> None:
        if status >= DISCARD:
            raise SlaveError(self.name, function, status, time, self.last_message())

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        """Set Real variables by value reference (checked)."""
        if len(vrs) != len(values):
            raise ValueError(f"{self.name}: {len(vrs)} value references but {len(values)} values")
        if not vrs:
            return
        vals = real_array(len(values))
        vals[:] = [float(v) for v in values]
        self._check(self.real_setter(vr_array(vrs), vals)(), "fmi2SetReal")

    def set_integer(self, vrs: Sequence[int], values: Sequence[int]) -> None:
        """Set Integer variables (checked); not every slave has them."""
        if vrs:
            raise SlaveError(self.name, "fmi2SetInteger", ERROR,
                             message="this slave has no Integer variables")

    def set_boolean(self, vrs: Sequence[int], values: Sequence[bool]) -> None:
        """Set Boolean variables (checked); not every slave has them."""
        if vrs:
            raise SlaveError(self.name, "fmi2SetBoolean", ERROR,
                             message="this slave has no Boolean variables")

    def set_values(self, values: Mapping[str, float]) -> None:
        """Set variables by name, each through the setter of its FMI type."""
        groups: dict[str, tuple[list[int], list]] = {}
        for name, value in values.items():
            v = self.info.variables[name]
            vrs, vals = groups.setdefault(v.type, ([], []))
            vrs.append(v.value_reference)
            vals.append(value)
        for vtype, (vrs, vals) in groups.items():
            if vtype == "Real":
                self.set_real(vrs, vals)
            elif vtype in ("Integer", "Enumeration"):
                self.set_integer(vrs, [int(x) for x in vals])
            elif vtype == "Boolean":
                self.set_boolean(vrs, [bool(x) for x in vals])
            else:
                raise SlaveError(self.name, "fmi2Set" + vtype, ERROR,
                                 message=f"cannot set {vtype} variables")

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        """Read Real variables by value reference (checked)."""
        if not vrs:
            return []
        vals = real_array(len(vrs))
        self._check(self.real_getter(vr_array(vrs), vals)(), "fmi2GetReal")
        return list(vals)

    def do_step(self, t: float, h: float) -> int:
        """One checked doStep; returns the status (OK or Warning)."""
        status = self.stepper()(t, h, 1)
        self._check(status, "fmi2DoStep", t)
        return status

    def vr(self, name: str) -> int:
        """Value reference of variable ``name``."""
        return self.info.variables[name].value_reference

    # log -------------------------------------------------------------------
    def log(self, status: int, category: str, message: str) -> None:
        """Record one log message of this instance."""
        self.messages.append((status, category, message))

    def last_message(self) -> str:
        """The most recent warning/error messages of the FMU (or its last message)."""
        if not self.messages:
            return ""
        bad = [m for s, _, m in self.messages if s >= WARNING]
        if bad:
            return " | ".join(bad[-3:])
        return self.messages[-1][2]


# ---------------------------------------------------------------------------
# FMI 2.0 Co-Simulation FMUs through fmpy


_LOG_ROUTES: dict[int, "LibrarySlave"] = {}
_ENV_IDS = itertools.count(1)


def _make_callbacks(env: int):
    """One callbacks struct per instance; messages are routed by componentEnvironment."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
    )

    cb = fmi2CallbackFunctions()
    cb.logger = _LOGGER
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = env
    try:
        from fmpy.logging import addLoggerProxy  # formats the variadic arguments

        addLoggerProxy(ctypes.byref(cb))
    except Exception:  # pragma: no cover - proxy library missing on the platform
        pass
    return cb


def _route_log(env, instance_name, status, category, message):
    slave = _LOG_ROUTES.get(int(env or 0))
    text = message.decode("utf-8", "replace") if message else ""
    cat = category.decode("utf-8", "replace") if category else ""
    if slave is not None:
        slave.log(int(status), cat, text)
    else:  # an instance that is not ours: behave like fmpy's default logger
        from fmpy.fmi1 import printLogMessage

        printLogMessage(env, instance_name, status, category, message)


def _logger_type():
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE

    return fmi2CallbackLoggerTYPE(_route_log)


_LOGGER = _logger_type()


class LibrarySlave(Slave):
    """What FMI 2.0 and 3.0 FMU slaves share: loading the library, calls, their end of life.

    A subclass names its FMI generation (``_FMI``: ``"2"`` or ``"3"``) and its
    fmpy class, and instantiates the FMU in :meth:`instantiate` after
    :meth:`_load`. Calls go through :meth:`_call`, which raises
    :class:`SlaveError` with the FMU's last message on ``Discard`` or worse;
    ``fmiXFreeInstance`` is skipped after ``Fatal``, as FMI requires.
    """

    _FMI = "2"
    _STATE = "FMUstate"  # the spelling of fmi2GetFMUstate

    def __init__(self, path: str | Path, name: str, *, info: ModelInfo | None = None,
                 logging_on: bool = False):
        info = info if info is not None else read_model_info(path)
        super().__init__(name, info)
        if not info.fmi_version.startswith(f"{self._FMI}."):
            raise ValueError(f"{path}: FMI {info.fmi_version}: expected an FMI {self._FMI}.0 "
                             "Co-Simulation FMU")
        self.path = Path(path)
        self.logging_on = bool(logging_on)
        self._unzip: str | None = None
        self._fmu = None
        self._c = None
        self._f: dict = {}
        self._env = 0
        self._state = "created"

    def _load(self, fmu_class, instantiate_name: str) -> None:
        """Unzip the FMU and load its library with fmpy's ``fmu_class``."""
        from fmpy import extract

        self._unzip = tempfile.mkdtemp(prefix=f"rotorcosim_{self.name}_")
        try:
            extract(str(self.path), unzipdir=self._unzip)
            self._fmu = fmu_class(guid=self.info.guid, unzipDirectory=self._unzip,
                                  modelIdentifier=self.info.model_identifier,
                                  instanceName=self.name)
        except Exception as exc:
            shutil.rmtree(self._unzip, ignore_errors=True)
            self._unzip = None
            raise SlaveError(self.name, instantiate_name, ERROR,
                             message=f"{self.path}: cannot load the FMU ({exc})") from None
        self._env = next(_ENV_IDS)
        _LOG_ROUTES[self._env] = self

    def _bind(self, *names: str) -> None:
        dll = self._fmu.dll
        self._f.update({n: getattr(dll, n) for n in names})

    def _instantiated(self, function: str) -> None:
        """Check the instance ``function`` returned; release the library if it is NULL."""
        if not self._c:
            msg = self.last_message()
            self._release_library()
            raise SlaveError(self.name, function, ERROR,
                             message=msg or f"{self.path}: {function} returned NULL")
        self._state = "instantiated"

    def _call(self, fname: str, *args, time: float | None = None) -> int:
        fn = self._f.get(fname)
        if fn is None:
            fn = self._f[fname] = getattr(self._fmu.dll, fname)
        status = int(fn(self._c, *args))
        if status >= DISCARD:
            if status >= ERROR:
                self._state = "error" if status == ERROR else "fatal"
            raise SlaveError(self.name, fname, status, time, self.last_message())
        return status

    def exit_initialization_mode(self) -> None:
        self._call(f"fmi{self._FMI}ExitInitializationMode")
        self._state = "stepping"

    def terminate(self) -> None:
        if self._state in ("stepping", "instantiated"):
            self._state = "terminated"
            self._call(f"fmi{self._FMI}Terminate")

    def free(self) -> None:
        """Free the instance (skipped after Fatal, as FMI requires) and the files."""
        if self._c and self._state != "fatal":
            getattr(self._fmu.dll, f"fmi{self._FMI}FreeInstance")(self._c)
        self._c = None
        self._release_library()
        self._state = "freed"

    def _release_library(self) -> None:
        _LOG_ROUTES.pop(self._env, None)
        if self._fmu is not None:
            try:
                self._fmu.freeLibrary()
            except Exception:  # pragma: no cover - platform specific
                pass
            self._fmu = None
        if self._unzip:
            shutil.rmtree(self._unzip, ignore_errors=True)
            self._unzip = None

    def mark_failed(self, status: int) -> None:
        super().mark_failed(status)
        if status >= ERROR:
            self._state = "error" if status == ERROR else "fatal"

    # FMU state (``fmi2GetFMUstate``, ``fmi3GetFMUState``, ...) ------------
    def get_state(self):
        if not self.info.can_get_and_set_state:
            return super().get_state()
        state = ctypes.c_void_p()
        self._call(f"fmi{self._FMI}Get{self._STATE}", ctypes.byref(state))
        return state

    def set_state(self, state) -> None:
        if not self.info.can_get_and_set_state:
            return super().set_state(state)
        self._call(f"fmi{self._FMI}Set{self._STATE}", state)

    def free_state(self, state) -> None:
        if self.info.can_get_and_set_state and self._c:
            self._call(f"fmi{self._FMI}Free{self._STATE}", ctypes.byref(state))


class FmuSlave(LibrarySlave):
    """An FMI 2.0 Co-Simulation FMU instance driven through its shared library.

    Parameters
    ----------
    path:
        The ``.fmu`` file.
    name:
        Instance name (the component name in the system).
    info:
        Its :class:`ModelInfo`; read from ``path`` when not given.
    logging_on:
        Ask the FMU for debug logging (``loggingOn``).

    Example
    -------
    >>> import os
    >>> from rotorcosim.cosim.slaves import FmuSlave
    >>> # FmuSlave("model.fmu", "rotor") for any FMI 2.0 CS FMU
    """

    _FMI = "2"

    def __init__(self, path: str | Path, name: str, *, info: ModelInfo | None = None,
                 logging_on: bool = False):
        super().__init__(path, name, info=info, logging_on=logging_on)
        self._callbacks = None

    # lifecycle -----------------------------------------------------------
    def instantiate(self) -> None:
        from fmpy.fmi2 import FMU2Slave

        self._load(FMU2Slave, "fmi2Instantiate")
        self._callbacks = _make_callbacks(self._env)
        self._bind("fmi2SetReal", "fmi2GetReal", "fmi2DoStep", "fmi2SetInteger",
                   "fmi2SetBoolean", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
                   "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2FreeInstance",
                   "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate")
        resource = Path(self._unzip, "resources").as_uri()
        self._c = self._fmu.fmi2Instantiate(
            self.name.encode(), 1, self.info.guid.encode(), resource.encode(),
            ctypes.byref(self._callbacks), 0, 1 if self.logging_on else 0)
        self._instantiated("fmi2Instantiate")

    def setup_experiment(self, start_time: float, stop_time: float | None) -> None:
        self._call("fmi2SetupExperiment", 0, 0.0, float(start_time),
                   0 if stop_time is None else 1, 0.0 if stop_time is None else float(stop_time))

    def enter_initialization_mode(self) -> None:
        self._call("fmi2EnterInitializationMode")

    def set_integer(self, vrs, values) -> None:
        if vrs:
            vals = (ctypes.c_int * len(vrs))(*[int(v) for v in values])
            self._call("fmi2SetInteger", vr_array(vrs), len(vrs), vals)

    def set_boolean(self, vrs, values) -> None:
        if vrs:
            vals = (ctypes.c_int * len(vrs))(*[1 if v else 0 for v in values])
            self._call("fmi2SetBoolean", vr_array(vrs), len(vrs), vals)

    # handles for compiled loops --------------------------------------------
    @property
    def fmu(self):
        """The fmpy :class:`~fmpy.fmi2.FMU2Slave` holding the loaded library (``None``
        before :meth:`instantiate` and after :meth:`free`)."""
        return self._fmu

    @property
    def component(self) -> int | None:
        """The ``fmi2Component`` of the instance (``None`` before :meth:`instantiate`
        and after :meth:`free`); pass it as the first argument of :meth:`function`."""
        return self._c

    def function(self, name: str):
        """The ctypes function ``name`` of the FMU's library (fmpy's argument types set).

        Raises
        ------
        SlaveError
            If the FMU is not instantiated or its library lacks ``name``.

        Example
        -------
        >>> step = slave.function("fmi2DoStep")         # doctest: +SKIP
        >>> step(slave.component, 0.0, 1e-5, 1)          # doctest: +SKIP
        0
        """
        if self._fmu is None:
            raise SlaveError(self.name, name, ERROR, message="the FMU is not instantiated")
        if name in self._f:
            return self._f[name]
        try:
            return getattr(self._fmu.dll, name)
        except AttributeError:
            raise SlaveError(self.name, name, ERROR,
                             message=f"{self.path}: the FMU's library has no {name}") from None

    # fast accessors ------------------------------------------------------
    def real_setter(self, vrs, values):
        return partial(self._f["fmi2SetReal"], self._c, vrs, len(vrs), values)

    def real_derivative_setter(self, vrs, values):
        """``f()`` calling ``fmi2SetRealInputDerivatives`` (order 1 for every ``vrs[i]``)."""
        n = len(vrs)
        orders = (ctypes.c_int * n)(*([1] * n))
        call = partial(self.function("fmi2SetRealInputDerivatives"), self._c, vrs, n, orders,
                       values)
        call.orders = orders  # keep the array alive with the call
        return call

    def real_getter(self, vrs, values):
        return partial(self._f["fmi2GetReal"], self._c, vrs, len(vrs), values)

    def stepper(self):
        return partial(self._f["fmi2DoStep"], self._c)
