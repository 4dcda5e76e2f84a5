"""Rows of doubles as CSV text, every number as ``repr(float)``, formatted in C.

``results.csv`` holds each number as Python's shortest round-trip text
(``repr``). Formatting a block of rows with ``repr`` costs ~1 us a number;
:func:`csv_rows` formats it at C speed instead, with the same bytes:

1. ``orjson`` serializes the block (a 2-D float64 array) with the shortest
   round-trip digits of each double, the digits ``repr`` writes;
2. a small C pass (``c/csvtext.c``, compiled on first use and cached by
   :func:`rotorcosim.cosim.clib.library_path`) turns that text into CSV rows
   and rewrites the two ranges where orjson's notation differs from repr's:
   ``0.00003`` becomes ``3e-05`` (1e-5 <= \\|x\\| < 1e-4) and ``1e-6``
   becomes ``1e-06`` (1e-9 <= \\|x\\| < 1e-5).

A block holding a NaN or an infinity (JSON has no text for them), and every
block where orjson cannot be imported or no C compiler is found, is formatted
with ``repr`` (:func:`repr_rows`): the same bytes, more slowly.
:func:`unavailable` says why the C path is not used, if it is not.

Example
-------
>>> import numpy as np
>>> from rotorcosim.cosim.csvtext import csv_rows
>>> csv_rows(np.array([0.0, 1e-5]), np.array([[3e-5, -2.5e-7], [1e16, float("nan")]]))
b'0.0,3e-05,-2.5e-07\\n1e-05,1e+16,nan\\n'
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import BinaryIO

import numpy as np

__all__ = ["csv_rows", "fast_rows", "repr_rows", "unavailable", "write_rows"]

_SOURCE = Path(__file__).parent / "c" / "csvtext.c"
_CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-Wall")
#: numbers of every notation orjson writes: loading checks that they come out as repr writes them
_PROBE = np.array([[1e-5, 3.0000000000000004e-05, -1.5e-05, 9.999999999999999e-05, 1e-4,
                    -0.0001234, 1e-6, 1.5e-07, 9.99e-10, 1e-10],
                   [1e16, -1.2345e+300, 1234567890123456.0, 1.0, -0.0, 0.0, 5e-324,
                    1.7976931348623157e308, 0.1, 2.5e-300]])
#: the formatter, loaded once per process: orjson's ``dumps``, ``option`` and ``error``
#: and the C functions ``rows`` and ``capacity``; or ``reason``, why it cannot be had
_formatter: dict = {}


def _load() -> dict:
    """The formatter's parts, or ``{"reason": ...}`` when it cannot be had (loaded once)."""
    if _formatter:
        return _formatter
    try:
        import ctypes

        import orjson

        from . import clib

        lib = ctypes.CDLL(str(clib.library_path("csvtext", (_SOURCE,), flags=_CFLAGS,
                                                purpose="the CSV formatter")))
        rows, capacity = lib.rc_csv_rows, lib.rc_csv_capacity
        rows.argtypes = [ctypes.c_char_p, ctypes.c_int64, ctypes.c_void_p]
        rows.restype = capacity.restype = ctypes.c_int64
        capacity.argtypes = [ctypes.c_int64]
        parts = dict(dumps=orjson.dumps, option=orjson.OPT_SERIALIZE_NUMPY,
                     error=orjson.JSONEncodeError, rows=rows, capacity=capacity)
        if _c_rows(parts, _PROBE) != repr_rows(_PROBE).encode("ascii"):
            raise ImportError(f"orjson {getattr(orjson, '__version__', '?')} writes numbers "
                              "in a notation this formatter does not rewrite to repr's")
        _formatter.update(parts)
    except (ImportError, OSError, RuntimeError) as exc:  # clib.CompileError is a RuntimeError
        _formatter["reason"] = f"{type(exc).__name__}: {exc}"
    return _formatter


def _c_rows(f: dict, table: np.ndarray) -> memoryview | None:
    """The C formatter's text of a finite ``table`` (None: orjson or the C pass refused it)."""
    try:
        text = f["dumps"](np.ascontiguousarray(table, dtype=np.float64), option=f["option"])
    except f["error"]:
        return None
    out = np.empty(f["capacity"](len(text)), dtype=np.uint8)
    n = f["rows"](text, len(text), out.ctypes.data)
    return None if n < 0 else memoryview(out)[:n]


def unavailable() -> str | None:
    """Why :func:`csv_rows` formats with ``repr`` only (None: the C formatter is used).

    Example
    -------
    >>> unavailable() is None   # doctest: +SKIP
    True
    """
    return _load().get("reason")


def fast_rows(table: np.ndarray) -> memoryview | None:
    """CSV text (ASCII bytes) of the rows of a 2-D float64 ``table`` from the C formatter.

    None where it does not apply: a non-finite value in the table, no
    formatter (:func:`unavailable`), or text it does not expect (then it
    refuses the whole table rather than write other bytes than ``repr``).
    """
    f = _load()
    if "reason" in f or not len(table) or not np.isfinite(table).all():
        return None
    return _c_rows(f, table)


def repr_rows(table: np.ndarray) -> str:
    """CSV text of the rows of a 2-D ``table``, each number as ``repr(float)`` (the reference)."""
    return "".join([",".join(map(repr, row)) + "\n" for row in np.asarray(table).tolist()])


def write_rows(fh: BinaryIO, time, values) -> None:
    """Write rows ``time[i], values[i, :]`` to the binary file ``fh``, each number as ``repr``.

    The bytes are those of ``csv.writer`` on ``repr(float(v))`` strings (none
    needs quoting), whichever way the rows are formatted (:func:`fast_rows`,
    else :func:`repr_rows`).
    """
    table = np.column_stack((np.asarray(time, dtype=float), np.asarray(values, dtype=float)))
    text = fast_rows(table)
    fh.write(repr_rows(table).encode("ascii") if text is None else text)


def csv_rows(time, values) -> bytes:
    """The bytes :func:`write_rows` writes for rows ``time[i], values[i, :]``."""
    fh = io.BytesIO()
    write_rows(fh, time, values)
    return fh.getvalue()
