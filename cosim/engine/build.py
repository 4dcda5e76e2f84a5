"""Compile and load the C loop of the fast path (``c/fastloop.c``), and its ABI.

The constants and ctypes structs here mirror ``c/fastloop.h``;
:func:`load_library` checks the compiled library against them. The compiled
library is cached (:func:`library_path`) and loaded once per process.
Public names are re-exported by :mod:`rotorcosim.cosim.engine.fastpath`.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

from .. import clib

__all__ = [
    "FastPathError", "FastPathSpecError", "library_path", "load_library",
    "OP_SET", "OP_SET_DER", "OP_STEP", "OP_GET", "OP_COPY",
]

# -- constants mirrored from c/fastloop.h -------------------------------------------
ABI_VERSION = 2
OP_SET, OP_SET_DER, OP_STEP, OP_GET, OP_COPY = range(5)
COPY_PLAIN, COPY_AFFINE, COPY_DIFF, COPY_SLOPE, COPY_EXTRAP, COPY_CONST = range(6)
_RC_DONE, _RC_BUFFER_FULL, _RC_ERROR, _RC_WARNING, _RC_FAILED = range(5)
FUNCTION_NAMES = {OP_SET: "fmi2SetReal", OP_SET_DER: "fmi2SetRealInputDerivatives",
                  OP_STEP: "fmi2DoStep", OP_GET: "fmi2GetReal", OP_COPY: "copy"}
_STATUS_NAMES = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal",
                 "fmi2Pending")
#: ticks up to which int64 -> double is exact (so both engines round t_k alike)
MAX_EXACT_TICK = 2**53
#: largest phase period (least common multiple of the step ratios)
MAX_PERIOD = 100_000


class FastPathError(RuntimeError):
    """The C loop could not be compiled or loaded, or an engine was misused."""


class FastPathSpecError(ValueError):
    """A program specification is invalid; the message names the slot or port."""


# -- compile and load the C loop -------------------------------------------------------
_C_DIR = Path(__file__).parent / "c"
_SOURCES = ("fastloop.c", "fastloop.h", "fmi3_shim.c")
_FMI_HEADERS = ("fmi2FunctionTypes.h", "fmi2TypesPlatform.h", "fmi3FunctionTypes.h",
                "fmi3PlatformTypes.h")
_CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-Wall")
_lib: list[ctypes.CDLL] = []


def _fmi_header_dir() -> Path:
    import fmpy

    d = Path(fmpy.__file__).parent / "c-code"
    missing = [h for h in _FMI_HEADERS if not (d / h).exists()]
    if missing:
        raise FastPathError(f"FMI headers {missing} not found in {d} (fmpy installation)")
    return d


def library_path(*, rebuild: bool = False) -> Path:
    """Path of the compiled loop library, compiling it on first use.

    The library is cached under ``rotorcosim.fmus.cache_dir() / "fastloop"``,
    keyed by the SHA-256 of its sources, the FMI headers, the compiler and
    the flags (:func:`rotorcosim.cosim.clib.library_path`).

    Example
    -------
    >>> library_path().suffix   # doctest: +SKIP
    '.so'
    """
    hdr = _fmi_header_dir()
    sources = [_C_DIR / s for s in _SOURCES] + [hdr / s for s in _FMI_HEADERS]
    try:
        return clib.library_path("fastloop", sources, flags=_CFLAGS, purpose="the fast path",
                                 rebuild=rebuild)
    except clib.CompileError as exc:
        raise FastPathError(str(exc)) from exc


def load_library() -> ctypes.CDLL:
    """The loaded loop library (compiled on first use), checked against this module."""
    if _lib:
        return _lib[0]
    lib = ctypes.CDLL(str(library_path()))
    lib.rc_abi_version.restype = ctypes.c_int
    lib.rc_sizeof_engine.restype = ctypes.c_int32
    if lib.rc_abi_version() != ABI_VERSION:
        raise FastPathError(f"fast path library ABI {lib.rc_abi_version()}, expected {ABI_VERSION}")
    if lib.rc_sizeof_engine() != ctypes.sizeof(_Engine):
        raise FastPathError(f"fast path engine struct is {lib.rc_sizeof_engine()} bytes in C, "
                            f"expected {ctypes.sizeof(_Engine)}")
    for name, args in (("rc_run", [ctypes.POINTER(_Engine), ctypes.c_int64, ctypes.c_int32]),
                       ("rc_refresh", [ctypes.POINTER(_Engine)]),
                       ("rc_record", [ctypes.POINTER(_Engine)])):
        f = getattr(lib, name)
        f.argtypes = args
        f.restype = ctypes.c_int
    _lib.append(lib)
    return lib


# -- ctypes mirrors of the structs in fastloop.h ---------------------------------------
_i32, _i64, _dbl, _vp = ctypes.c_int32, ctypes.c_int64, ctypes.c_double, ctypes.c_void_p


class _Slot(ctypes.Structure):
    _fields_ = [("component", _vp), ("set_real", _vp), ("get_real", _vp), ("do_step", _vp),
                ("set_real_input_derivatives", _vp)]


class _Op(ctypes.Structure):
    _fields_ = [("kind", _i32), ("slot", _i32), ("n", _i32), ("vr", _i32), ("val", _i32),
                ("copy_begin", _i32), ("copy_mid", _i32), ("copy_end", _i32),
                ("tick_offset", _i32), ("function", _i32), ("h", _dbl)]


class _Copy(ctypes.Structure):
    _fields_ = [("mode", _i32), ("dst", _i32), ("src", _i32), ("aux", _i32), ("flag", _i32),
                ("reserved", _i32), ("a", _dbl), ("b", _dbl), ("c", _dbl)]


class _Report(ctypes.Structure):
    _fields_ = [("slot", _i32), ("op", _i32), ("function", _i32), ("status", _i32),
                ("k", _i64)]


class _Engine(ctypes.Structure):
    _fields_ = [
        ("n_slots", _i32), ("period", _i32), ("slots", ctypes.POINTER(_Slot)),
        ("ops", ctypes.POINTER(_Op)), ("copies", ctypes.POINTER(_Copy)),
        ("phase_begin", ctypes.POINTER(_i32)), ("phase_end", ctypes.POINTER(_i32)),
        ("refresh_begin", ctypes.POINTER(_i32)), ("refresh_end", ctypes.POINTER(_i32)),
        ("record_begin", ctypes.POINTER(_i32)), ("record_end", ctypes.POINTER(_i32)),
        ("vrs", ctypes.POINTER(ctypes.c_uint)), ("orders", ctypes.POINTER(ctypes.c_int)),
        ("values", ctypes.POINTER(_dbl)),
        ("t0", _i64), ("dt", _i64), ("ticks_per_second", _i64),
        ("n_obs", _i32), ("stop_on_warning", _i32), ("obs", ctypes.POINTER(_i32)),
        ("decimation", _i64), ("buf_rows", _i64), ("rows", _i64),
        ("buf", ctypes.POINTER(_dbl)), ("buf_k", ctypes.POINTER(_i64)),
        ("k", _i64), ("n_warnings", _i64), ("log_capacity", _i32), ("log_count", _i32),
        ("log", ctypes.POINTER(_Report)), ("error", _Report), ("failed", _i32),
        ("reserved", _i32),
    ]
