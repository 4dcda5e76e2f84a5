"""FMI 3.0 Co-Simulation FMUs as slaves, through fmpy's :class:`~fmpy.fmi3.FMU3Slave`.

:class:`Fmu3Slave` gives the master the same view of an FMI 3.0 FMU as
:class:`~rotorcosim.cosim.slaves.FmuSlave` gives of an FMI 2.0 one: Float64
variables are the master's ``Real`` (fast setters and getters bound once over
``fmi3SetFloat64`` / ``fmi3GetFloat64``), the other numeric types (Float32, the
signed and unsigned 8- to 64-bit integers, Boolean) can be set as parameters and
start values, FMU state get/set/free for rollback, and first-order input
derivatives through the ``der(input)`` variables FMI 3.0 declares for them (an
input ``derivative`` attribute) -- FMI 3.0 has no ``fmi2SetRealInputDerivatives``.
Event mode, clocks and intermediate updates are not used (clocked FMUs are
refused when their model description is read).

The compiled engine calls FMI 2.0-shaped functions; for an FMI 3.0 slave it calls
the adapters of ``cosim/engine/c/fmi3_shim.c`` (:meth:`Fmu3Slave.fmi2_handle`),
which forward to ``fmi3SetFloat64`` / ``fmi3GetFloat64`` / ``fmi3DoStep`` and map
input derivatives to the ``der(input)`` variables.

Example
-------
>>> from rotorcosim.cosim.fmi3_slave import Fmu3Slave
>>> # Fmu3Slave("model.fmu", "controller") for any FMI 3.0 Co-Simulation FMU
"""

from __future__ import annotations

import ctypes
from functools import partial
from pathlib import Path
from typing import Mapping

from .model_info import ModelInfo, read_model_info
from .slaves import _LOG_ROUTES, ERROR, LibrarySlave, SlaveError, real_array, vr_array

__all__ = ["Fmu3Slave", "SETTABLE_TYPES"]

#: FMI 3.0 types the master sets (parameters, start values) and their ctypes
SETTABLE_TYPES = {
    "Real": ctypes.c_double, "Float32": ctypes.c_float,
    "Int8": ctypes.c_int8, "UInt8": ctypes.c_uint8, "Int16": ctypes.c_int16,
    "UInt16": ctypes.c_uint16, "Int32": ctypes.c_int32, "UInt32": ctypes.c_uint32,
    "Int64": ctypes.c_int64, "UInt64": ctypes.c_uint64, "Boolean": ctypes.c_bool,
    "Enumeration": ctypes.c_int64,
}
_SETTER = {"Real": "fmi3SetFloat64", "Enumeration": "fmi3SetInt64"}


class _ShimContext(ctypes.Structure):
    """``rc3_ctx`` of ``cosim/engine/c/fmi3_shim.c``."""

    _fields_ = [("instance", ctypes.c_void_p), ("set_float64", ctypes.c_void_p),
                ("get_float64", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("n_der", ctypes.c_int32), ("der_of", ctypes.c_void_p),
                ("der_vr", ctypes.c_void_p), ("scratch", ctypes.c_void_p)]


def _route_log(env, status, category, message):
    slave = _LOG_ROUTES.get(int(env or 0))
    if slave is not None:
        slave.log(int(status), category.decode("utf-8", "replace") if category else "",
                  message.decode("utf-8", "replace") if message else "")


def _logger():
    from fmpy.fmi3 import fmi3LogMessageCallback

    return fmi3LogMessageCallback(_route_log)


_LOGGER = None


class Fmu3Slave(LibrarySlave):
    """An FMI 3.0 Co-Simulation FMU instance driven through its shared library.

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
    """

    _FMI = "3"
    _STATE = "FMUState"

    def __init__(self, path: str | Path, name: str, *, info: ModelInfo | None = None,
                 logging_on: bool = False):
        super().__init__(path, name, info=info, logging_on=logging_on)
        self._times = (0.0, None)
        # doStep's output arguments, allocated once
        self._flags = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()]
        self._last = ctypes.c_double()

    @property
    def can_interpolate_inputs(self) -> bool:
        """Every Float64 input has a ``der(input)`` variable."""
        return self.info.can_interpolate_inputs

    # lifecycle -----------------------------------------------------------
    def instantiate(self) -> None:
        global _LOGGER
        from fmpy.fmi3 import FMU3Slave, fmi3IntermediateUpdateCallback

        self._load(FMU3Slave, "fmi3InstantiateCoSimulation")
        if _LOGGER is None:
            _LOGGER = _logger()
        resource = str(Path(self._unzip, "resources")) + "/"
        self._intermediate = fmi3IntermediateUpdateCallback()
        self._c = self._fmu.fmi3InstantiateCoSimulation(
            self.name.encode(), self.info.guid.encode(), resource.encode(),
            False, self.logging_on, False, False, (ctypes.c_uint * 0)(), 0,
            ctypes.c_void_p(self._env), _LOGGER, self._intermediate)
        self._instantiated("fmi3InstantiateCoSimulation")
        self._bind("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep", "fmi3GetFMUState",
                   "fmi3SetFMUState", "fmi3FreeFMUState")

    def setup_experiment(self, start_time: float, stop_time: float | None) -> None:
        self._times = (float(start_time), stop_time)  # FMI 3.0: given when initializing

    def enter_initialization_mode(self) -> None:
        start, stop = self._times
        self._call("fmi3EnterInitializationMode", False, ctypes.c_double(0.0),
                   ctypes.c_double(start), stop is not None,
                   ctypes.c_double(0.0 if stop is None else float(stop)))

    # typed setters (parameters, start values) ---------------------------
    def set_values(self, values: Mapping[str, float]) -> None:
        groups: dict[str, tuple[list[int], list]] = {}
        for name, value in values.items():
            v = self.info.variables[name]
            vrs, vals = groups.setdefault(v.type, ([], []))
            vrs.append(v.value_reference)
            vals.append(value)
        for vtype, (vrs, vals) in groups.items():
            ctype = SETTABLE_TYPES.get(vtype)
            if ctype is None:
                raise SlaveError(self.name, f"fmi3Set{vtype}", ERROR,
                                 message=f"cannot set {vtype} variables")
            fname = _SETTER.get(vtype, f"fmi3Set{vtype}")
            conv = float if ctype in (ctypes.c_double, ctypes.c_float) else (
                bool if ctype is ctypes.c_bool else int)
            arr = (ctype * len(vals))(*[conv(x) for x in vals])
            self._call(fname, vr_array(vrs), len(vrs), arr, len(vrs))

    def set_integer(self, vrs, values) -> None:
        if vrs:
            arr = (ctypes.c_int32 * len(vrs))(*[int(v) for v in values])
            self._call("fmi3SetInt32", vr_array(vrs), len(vrs), arr, len(vrs))

    def set_boolean(self, vrs, values) -> None:
        if vrs:
            arr = (ctypes.c_bool * len(vrs))(*[bool(v) for v in values])
            self._call("fmi3SetBoolean", vr_array(vrs), len(vrs), arr, len(vrs))

    # fast accessors ------------------------------------------------------
    def real_setter(self, vrs, values):
        return partial(self._f["fmi3SetFloat64"], self._c, vrs, len(vrs), values, len(vrs))

    def real_getter(self, vrs, values):
        return partial(self._f["fmi3GetFloat64"], self._c, vrs, len(vrs), values, len(vrs))

    def real_derivative_setter(self, vrs, values):
        """``f()`` setting ``values[i]`` into ``der(input vrs[i])`` (FMI 3.0 input derivatives)."""
        missing = [vr for vr in vrs if vr not in self.info.input_derivatives]
        if missing:
            raise SlaveError(self.name, "fmi3SetFloat64", ERROR,
                             message=f"{self.path}: inputs with value references {missing} "
                                     "declare no der() variable")
        ders = vr_array([self.info.input_derivatives[vr] for vr in vrs])
        call = partial(self._f["fmi3SetFloat64"], self._c, ders, len(vrs), values, len(vrs))
        call.ders = ders  # keep the array alive with the call
        return call

    def stepper(self):
        do_step = self._f["fmi3DoStep"]
        c = self._c
        ev, term, early = (ctypes.byref(f) for f in self._flags)
        last = ctypes.byref(self._last)

        def step(t: float, h: float, no_set_prior: int) -> int:
            return do_step(c, t, h, bool(no_set_prior), ev, term, early, last)
        return step

    # the compiled loop ----------------------------------------------------
    def fmi2_handle(self, *, name: str | None = None):
        """An FMI 2.0-shaped handle for the compiled loop (``cosim/engine/c/fmi3_shim.c``).

        The loop's ``component`` is a context holding this instance, its
        ``fmi3SetFloat64`` / ``fmi3GetFloat64`` / ``fmi3DoStep`` and the ``der(input)``
        value references; the shim's functions have the FMI 2.0 signatures.
        """
        from .engine.build import load_library
        from .engine.program import FmiHandle

        if self._c is None:
            raise SlaveError(self.name, "fmi3InstantiateCoSimulation", ERROR,
                             message="the FMU is not instantiated")
        lib = load_library()
        ders = sorted(self.info.input_derivatives.items())
        n = len(ders)
        ctx = _ShimContext()
        ctx.instance = self._c
        dll = self._fmu.dll
        ctx.set_float64, ctx.get_float64, ctx.do_step = (
            ctypes.cast(getattr(dll, f), ctypes.c_void_p)
            for f in ("fmi3SetFloat64", "fmi3GetFloat64", "fmi3DoStep"))
        keep = (vr_array([k for k, _ in ders]), vr_array([v for _, v in ders]),
                (ctypes.c_uint * max(n, 1))())
        ctx.n_der = n
        ctx.der_of, ctx.der_vr, ctx.scratch = (ctypes.cast(a, ctypes.c_void_p) for a in keep)
        self._shim = (ctx, keep)  # alive as long as the slave
        addr = [ctypes.cast(getattr(lib, f), ctypes.c_void_p).value for f in (
            "rc3_set_real", "rc3_get_real", "rc3_do_step", "rc3_set_real_input_derivatives")]
        return FmiHandle.from_addresses(name or self.name, ctypes.addressof(ctx), addr[0],
                                        addr[1], addr[2],
                                        addr[3] if self.can_interpolate_inputs else 0,
                                        owner=self)
