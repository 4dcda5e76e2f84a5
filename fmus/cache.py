"""The FMU cache, and the lookup of a builtin FMU before anything is built.

:func:`~rotorcosim.fmus.builder.build_fmu` keys a build by the content of the
generated code, so it has to construct the component (its CasADi expression
graph) and generate its C before it knows whether the cache holds it. For a
``builtin:NAME`` component, :func:`rotorcosim.fmus.builtin.builtin_fmu` first looks the FMU up by a
*recipe key* (:func:`builtin_key`) made of everything that determines the
build:

* the component source: every file of the ``models`` package (equations,
  factories and the parameter files in ``models/data``) and of the ``fmus``
  package (code generation, model description, the C wrapper);
* the builtin's name and its factory (model) options, i.e. its parameters;
* the build options (``method``, ``n_substeps``, ``max_step``, ...);
* the versions of rotorcosim, CasADi, NumPy, SciPy and fmpy (whose FMI headers
  go into the FMU), the Python version, the platform and the C compiler
  (``$CC`` or ``cc``: path, size and modification time).

A change to any of them gives a new recipe key, so the component is built
again (and keyed by content as before). A hit needs no CasADi and no code
generation: its cost is reading the source files and one small index file.

Example
-------
>>> from rotorcosim.fmus.cache import builtin_key
>>> builtin_key("jeffcott", {"n_substeps": 10}) != builtin_key("jeffcott", {})
True
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import sys
import tempfile
from contextlib import contextmanager
from importlib.util import find_spec
from pathlib import Path
from typing import Any, Iterator, Mapping

__all__ = ["cache_dir", "builtin_key", "build_lock", "lookup", "record", "source_digest"]

#: packages whose files determine a builtin FMU
SOURCE_PACKAGES = ("rotorcosim.models", "rotorcosim.fmus")
#: distributions whose versions determine a builtin FMU
VERSIONED = ("rotorcosim", "casadi", "numpy", "scipy", "fmpy")


def cache_dir() -> Path:
    """``$ROTORCOSIM_CACHE`` or ``~/.cache/rotorcosim`` (``$XDG_CACHE_HOME`` honoured)."""
    env = os.environ.get("ROTORCOSIM_CACHE")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or (Path.home() / ".cache")
    return Path(base) / "rotorcosim"


def _package_dirs(packages) -> list[Path]:
    dirs = []
    for name in packages:
        spec = find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            raise RuntimeError(f"package {name} not found: cannot key the FMU cache")
        dirs.extend(Path(p) for p in spec.submodule_search_locations)
    return dirs


def source_digest(dirs=None) -> str:
    """SHA-256 over the relative paths and bytes of every source file under ``dirs``.

    ``dirs`` defaults to the folders of :data:`SOURCE_PACKAGES` (computed once
    per process: a build runs the modules the process imported); compiled
    bytecode (``__pycache__``, ``*.pyc``) is left out.
    """
    if dirs is None:
        return _package_digest()
    h = hashlib.sha256()
    for root in [Path(d) for d in dirs]:
        files = sorted(p for p in root.rglob("*") if p.is_file()
                       and "__pycache__" not in p.parts and p.suffix != ".pyc")
        for p in files:
            h.update(p.relative_to(root).as_posix().encode() + b"\0")
            h.update(p.read_bytes())
            h.update(b"\0")
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def _package_digest() -> str:
    return source_digest(_package_dirs(SOURCE_PACKAGES))


@functools.lru_cache(maxsize=1)
def _installed_versions() -> tuple[tuple[str, str], ...]:
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for dist in VERSIONED:
        try:
            out.append((dist, version(dist)))
        except PackageNotFoundError:
            out.append((dist, ""))
    return tuple(out)


def _versions() -> dict[str, str]:
    """The installed versions of :data:`VERSIONED` (looked up once per process)."""
    return dict(_installed_versions())


def c_compiler() -> str | None:
    """The C compiler every build uses: ``$CC``, else ``cc`` or ``gcc`` on the ``PATH``.

    The FMU builds, the compiled loop and the CSV formatter compile with it, and
    the recipe key names it (:func:`builtin_key`); ``None`` where there is none.
    """
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def _compiler_id() -> str:
    cc = c_compiler() or ""
    path = shutil.which(cc) if cc else None
    if not path:
        return cc
    st = os.stat(os.path.realpath(path))
    return f"{cc}:{os.path.realpath(path)}:{st.st_size}:{st.st_mtime_ns}"


def builtin_key(name: str, options: Mapping[str, Any], *, sources: str | None = None,
                versions: Mapping[str, str] | None = None) -> str:
    """The recipe key of builtin component ``name`` built with ``options``.

    Parameters
    ----------
    name:
        Builtin component name (``models.registry.BUILTIN``).
    options:
        A scenario's ``build`` table: :func:`~rotorcosim.fmus.build_fmu`
        keywords and the builtin factory's (model) options; ``use_cache`` is
        not part of the recipe.
    sources, versions:
        Override :func:`source_digest` and the package versions (tests).
    """
    recipe = {
        "name": name,
        "options": {k: v for k, v in options.items() if k != "use_cache"},
        "sources": source_digest() if sources is None else sources,
        "versions": dict(_versions() if versions is None else versions),
        "python": sys.version,
        "platform": sys.platform,
        "compiler": _compiler_id(),
    }
    text = json.dumps(recipe, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _index(key: str) -> Path:
    return cache_dir() / "fmus" / "builtin" / f"{key[:32]}.json"


def lookup(key: str) -> Path | None:
    """The cached FMU recorded under recipe ``key``, or ``None``."""
    try:
        entry = json.loads(_index(key).read_text())
    except (OSError, ValueError):
        return None
    path = cache_dir() / "fmus" / str(entry.get("fmu", ""))
    return path if entry.get("key") == key and path.is_file() else None


def record(key: str, fmu: Path) -> None:
    """Note that recipe ``key`` built ``fmu`` (a file inside the cache)."""
    index = _index(key)
    index.parent.mkdir(parents=True, exist_ok=True)
    rel = Path(fmu).resolve().relative_to((cache_dir() / "fmus").resolve()).as_posix()
    fd, tmp = tempfile.mkstemp(dir=index.parent, prefix=index.name, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump({"key": key, "fmu": rel}, fh)
    os.replace(tmp, index)


@contextmanager
def build_lock(target: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``target`` (a cache entry) while it is built.

    Processes that build the same entry at once (sweep workers, parallel test
    workers sharing one cache) then compile it once: the second waits, and finds
    the entry when it gets the lock. The lock is an advisory ``flock`` on
    ``target.lock``; where ``fcntl`` does not exist the block runs unlocked, which
    is still correct because every entry is written atomically.
    """
    try:
        import fcntl
    except ImportError:  # not POSIX
        yield
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target.with_name(target.name + ".lock"), "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
