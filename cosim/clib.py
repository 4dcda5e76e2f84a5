"""Compile small C libraries for ctypes, cached by content.

The compiled loop of the fast path (:mod:`.engine.build`) and the CSV
number formatter (:mod:`.csvtext`) are C sources shipped with the package,
compiled on first use with the machine's C compiler and loaded with
:mod:`ctypes`. :func:`library_path` compiles such a library once: the result
is cached under ``rotorcosim.fmus.cache_dir() / NAME``, keyed by the SHA-256
of the sources' text, the compiler, the flags and the platform, so a later
process (or a forked one) only hashes the sources and finds the file.

Example
-------
>>> from pathlib import Path
>>> from rotorcosim.cosim import clib
>>> src = Path(clib.__file__).parent / "c" / "csvtext.c"
>>> clib.library_path("csvtext", (src,), flags=("-O2", "-fPIC", "-shared"),
...                   purpose="the CSV formatter").suffix   # doctest: +SKIP
'.so'
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Sequence

__all__ = ["CompileError", "compiler", "library_path"]


class CompileError(RuntimeError):
    """No C compiler was found, or compiling a library failed (the message says which)."""


def compiler(purpose: str) -> str:
    """The C compiler: ``$CC``, else ``cc`` or ``gcc`` on the ``PATH``.

    Raises
    ------
    CompileError
        None is found (``purpose`` names what it was needed for).
    """
    from ..fmus.cache import c_compiler

    cc = c_compiler()
    if not cc:
        raise CompileError(f"no C compiler found for {purpose}: install gcc (or set CC)")
    return cc


def library_path(name: str, sources: Sequence[Path], *, flags: Sequence[str], purpose: str,
                 rebuild: bool = False) -> Path:
    """Path of shared library ``NAME.so`` built from ``sources``, compiling it on first use.

    Parameters
    ----------
    name:
        The library's name: its cache folder and file name.
    sources:
        Every file the library is made of, in a fixed order: their text keys
        the cache; the ``.c`` files are compiled (in this order), the folders
        of all of them are the include path (headers are listed here so that
        a change to one rebuilds).
    flags:
        Compiler flags (part of the key).
    purpose:
        What the library is, for error messages ("the fast path").
    rebuild:
        Compile even when the cache holds the library.

    Raises
    ------
    CompileError
        No compiler, or the compiler failed (its last error lines are given).
    """
    from ..fmus import cache_dir
    from ..fmus.cache import build_lock

    cc = compiler(purpose)
    sources = [Path(s) for s in sources]
    h = hashlib.sha256()
    for text in [s.read_text() for s in sources] + [cc, " ".join(flags), sys.platform]:
        h.update(text.encode())
        h.update(b"\0")
    target = cache_dir() / name / h.hexdigest()[:20] / f"{name}.so"
    if target.exists() and not rebuild:
        return target
    with build_lock(target):
        if target.exists() and not rebuild:  # built meanwhile by another process
            return target
        _compile(cc, sources, flags, target, purpose)
    return target


def _compile(cc: str, sources: list[Path], flags: Sequence[str], target: Path,
             purpose: str) -> None:
    """Compile ``sources`` into ``target`` atomically (a temporary file renamed into place)."""
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f"{target.stem}.", suffix=".so.tmp")
    os.close(fd)
    includes = [arg for d in dict.fromkeys(s.parent for s in sources) for arg in ("-I", str(d))]
    cmd = [cc, *flags, *includes, "-o", tmp, *[str(s) for s in sources if s.suffix == ".c"]]
    try:
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as exc:  # $CC names no program
            raise CompileError(f"compiling {purpose} failed ({cc}): {exc}") from exc
        if proc.returncode != 0:
            raise CompileError(f"compiling {purpose} failed ({cc}):\n"
                               f"{proc.stderr.strip()[-4000:]}")
        os.replace(tmp, target)
    finally:
        Path(tmp).unlink(missing_ok=True)
