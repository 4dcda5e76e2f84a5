"""Build a component into a standalone FMI 2.0 (or 3.0) Co-Simulation FMU, cached by content.

The ``.fmu`` holds ``modelDescription.xml``, ``sources/`` (the shared wrapper,
the generated model code and the FMI headers, so other tools can compile it)
and ``binaries/linux64/<modelIdentifier>.so`` compiled with the system C
compiler. A build is keyed by the SHA-256 of everything that goes into it; an
unchanged component is a cache hit and is not compiled again.

Example
-------
>>> from rotorcosim.models.jeffcott import jeffcott
>>> from rotorcosim.fmus import build_fmu
>>> path = build_fmu(jeffcott())   # doctest: +SKIP
>>> path.name                      # doctest: +SKIP
'jeffcott.fmu'
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from ..models.component import Component

from .cache import build_lock, c_compiler, cache_dir
from .codegen import Method, generate, model_identifier
from .model_description import model_description_xml
from .model_description3 import build_description_xml, model_description_xml3

__all__ = ["build_fmu", "BuildInfo", "BuildError", "cache_dir", "last_build_info"]

_C_DIR = Path(__file__).parent / "c"
#: the numerics and the instance registry, shared by both FMI versions
_SHARED_C = ("rc_model.c", "rc_access.c", "rc_registry.c")
_SHARED_H = ("rc_model.h", "rc_registry.h")

FmiVersion = Literal[2, 3]


@dataclass(frozen=True)
class _Flavour:
    """What differs between an FMI 2.0 and an FMI 3.0 build."""

    api_c: tuple[str, ...]
    api_h: tuple[str, ...]
    fmi_headers: tuple[str, ...]
    platform_dir: str

    @property
    def sources(self) -> list[str]:
        return [*self.api_c, *_SHARED_C, "model_casadi.c"]


_FLAVOURS = {
    2: _Flavour(("fmi2_wrapper.c", "fmi2_unsupported.c"), ("fmi2_instance.h",),
                ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"), "linux64"),
    3: _Flavour(("fmi3_wrapper.c", "fmi3_unsupported.c"), ("fmi3_instance.h",),
                ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"), "x86_64-linux"),
}
_CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-fvisibility=hidden", "-Wall",
           "-Wno-unused-function", "-Wno-unused-variable", "-Wno-unused-but-set-variable")


class BuildError(RuntimeError):
    """The FMU could not be built; the message names the component and the cause."""


@dataclass(frozen=True)
class BuildInfo:
    path: Path
    key: str
    cache_hit: bool
    seconds: float


_last: list[BuildInfo] = []


def last_build_info() -> BuildInfo | None:
    """What the most recent :func:`build_fmu` call did (cache hit, time)."""
    return _last[-1] if _last else None


def _fmi_headers(flavour: _Flavour) -> dict[str, str]:
    import fmpy

    d = Path(fmpy.__file__).parent / "c-code"
    missing = [h for h in flavour.fmi_headers if not (d / h).exists()]
    if missing:
        raise BuildError(f"FMI headers {missing} not found in {d} (fmpy installation)")
    return {h: (d / h).read_text() for h in flavour.fmi_headers}


def _compiler() -> str:
    cc = c_compiler()
    if not cc:
        raise BuildError("no C compiler found: install gcc (or set CC)")
    return cc


def _guid(key: str) -> str:
    h = key[:32]
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"


def build_fmu(
    component: Component,
    out_dir: str | os.PathLike | None = None,
    *,
    method: Method = "rk4",
    n_substeps: int = 10,
    max_step: float | None = None,
    quiet_substeps: int | None = None,
    default_step: float | None = None,
    use_cache: bool = True,
    fmi_version: FmiVersion = 2,
) -> Path:
    """Build ``component`` into ``<name>.fmu`` and return its path.

    Parameters
    ----------
    component:
        The component to package.
    out_dir:
        Where to put the ``.fmu`` (a copy of the cached one); default: the cache.
    method:
        One-step map: ``"rk4"`` (explicit, default), ``"implicit-euler"`` or
        ``"trapezoidal"`` (Newton with a convergence check; fmi2Error when it
        does not converge).
    n_substeps:
        Default integrator substeps per communication step (FMU Integer
        parameter ``n_substeps``, settable before initialization).
    max_step:
        Upper bound on the internal step in seconds (0/None: only ``n_substeps``).
    quiet_substeps:
        For a component with dormant laws (contact), the RK4 steps per
        communication step while every law stays dormant (None: as
        ``n_substeps``). The step is cut into ``quiet_substeps`` segments; a
        segment over which one RK4 step without the dormant laws finds every
        guard negative at all its stages is that one step, any other segment
        in substeps of the usual length (``h / n_substeps``). Fewer than
        ``n_substeps`` makes free flight cheaper; the quiet dynamics (mount,
        actuator) must be resolved by the longer step.
    default_step:
        ``DefaultExperiment/@stepSize`` written into the model description.
    use_cache:
        Reuse a cached build with the same content key (default).
    fmi_version:
        ``2`` (default): FMI 2.0 Co-Simulation, binary in ``binaries/linux64``;
        ``3``: FMI 3.0 Co-Simulation, binary in ``binaries/x86_64-linux``,
        input derivatives as ``der(u)`` variables (see
        :mod:`~rotorcosim.fmus.model_description3`). Both have the same
        numerics; the version is part of the cache key.
    """
    if not isinstance(component, Component):
        raise BuildError(f"build_fmu: expected a Component, found {type(component).__name__}")
    if int(n_substeps) < 1:
        raise BuildError(f"{component.name}: n_substeps must be >= 1, found {n_substeps}")
    if max_step is not None and not max_step > 0:
        raise BuildError(f"{component.name}: max_step must be > 0, found {max_step}")
    if quiet_substeps is not None and (isinstance(quiet_substeps, bool)
                                       or not isinstance(quiet_substeps, int)
                                       or quiet_substeps < 1):
        raise BuildError(f"{component.name}: quiet_substeps must be an integer >= 1, "
                         f"found {quiet_substeps!r}")
    if fmi_version not in _FLAVOURS:
        raise BuildError(f"{component.name}: fmi_version must be 2 or 3, found {fmi_version!r}")
    t_start = time.perf_counter()
    mid = model_identifier(component)
    flavour = _FLAVOURS[fmi_version]
    sources = flavour.sources
    wrapper = {name: (_C_DIR / name).read_text()
               for name in (*flavour.api_c, *_SHARED_C, *flavour.api_h, *_SHARED_H)}
    headers = _fmi_headers(flavour)
    if fmi_version == 3:
        headers["buildDescription.xml"] = build_description_xml(mid, sources)

    def render(guid):
        code = generate(component, guid=guid, method=method, n_substeps=n_substeps,
                        max_step=max_step or 0.0, quiet_substeps=quiet_substeps or 0)
        if fmi_version == 3:
            md = model_description_xml3(component, token=guid, model_identifier=mid,
                                        n_substeps=n_substeps, default_step=default_step,
                                        quiet_substeps=quiet_substeps)
        else:
            md = model_description_xml(component, guid=guid, model_identifier=mid,
                                       source_files=sources, n_substeps=n_substeps,
                                       default_step=default_step, quiet_substeps=quiet_substeps)
        return code, md

    try:
        code, md = render("{GUID}")
    except Exception as exc:  # CasADi errors, codegen errors
        raise BuildError(f"{component.name}: code generation failed: {exc}") from exc
    cc = _compiler()
    h = hashlib.sha256()
    for part in (code.casadi_c, code.casadi_h, code.config_h, md, *wrapper.values(),
                 *headers.values(), cc, " ".join(_CFLAGS), sys.platform, f"fmi{fmi_version}"):
        h.update(part.encode())
        h.update(b"\0")
    key = h.hexdigest()
    guid = _guid(key)
    code, md = render(guid)

    cached = cache_dir() / "fmus" / key[:20] / f"{mid}.fmu"
    hit = use_cache and cached.exists()
    if not hit:
        with build_lock(cached):
            hit = use_cache and cached.exists()  # built meanwhile by another process
            if not hit:
                _compile_and_zip(component, cached, mid, code, md, wrapper, headers, cc, flavour)
    result = cached
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        result = out / f"{mid}.fmu"
        _atomic_copy(cached, result)
    _last.append(BuildInfo(result, key, hit, time.perf_counter() - t_start))
    del _last[:-1]
    return result


def _atomic_copy(src: Path, dst: Path) -> None:
    fd, tmp = tempfile.mkstemp(dir=dst.parent, prefix=dst.name, suffix=".tmp")
    os.close(fd)
    try:
        shutil.copyfile(src, tmp)
        os.replace(tmp, dst)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _compile_and_zip(component, target: Path, mid, code, md, wrapper, headers, cc,
                     flavour: _Flavour) -> None:
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"rotorcosim-{mid}-") as tmp:
        root = Path(tmp)
        src = root / "sources"
        src.mkdir()
        for name, text in wrapper.items():
            (src / name).write_text(text)
        (src / "model_casadi.c").write_text(code.casadi_c)
        (src / "model_casadi.h").write_text(code.casadi_h)
        (src / "model_config.h").write_text(code.config_h)
        for name, text in headers.items():
            (src / name).write_text(text)
        (root / "modelDescription.xml").write_text(md)
        bindir = root / "binaries" / flavour.platform_dir
        bindir.mkdir(parents=True)
        so = bindir / f"{mid}.so"
        cmd = [cc, *_CFLAGS, "-I", str(src), "-o", str(so),
               *(str(src / name) for name in flavour.sources), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"{component.name}: C compilation failed ({' '.join(cmd[:1])}):\n"
                             f"{proc.stderr.strip()[-4000:]}")
        fd, tmpzip = tempfile.mkstemp(dir=target.parent, prefix=f"{mid}.", suffix=".fmu.tmp")
        os.close(fd)
        try:
            with zipfile.ZipFile(tmpzip, "w", zipfile.ZIP_DEFLATED) as z:
                for path in sorted(root.rglob("*")):
                    if path.is_file():
                        z.write(path, path.relative_to(root).as_posix())
            os.replace(tmpzip, target)
        except BaseException:
            Path(tmpzip).unlink(missing_ok=True)
            raise
