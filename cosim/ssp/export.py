"""SSP 1.0 export: a scenario's system as an ``.ssp`` package or a bare ``.ssd``.

:func:`export_ssp` and :func:`export_ssd` (re-exported by
:mod:`rotorcosim.cosim.ssp`) write the components, connectors, connections,
parameter bindings, units and default experiment as SSP elements, and the
rest of the scenario as the ``org.rotorcosim.scenario`` annotation (see
``docs/ssp.md``).

Example
-------
>>> from rotorcosim.cosim.ssp.export import export_ssp       # doctest: +SKIP
>>> export_ssp("jeffcott", "jeffcott.ssp")                   # doctest: +SKIP
PosixPath('jeffcott.ssp')
"""

from __future__ import annotations

import dataclasses
import functools
import os
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Literal, Mapping
from urllib.parse import quote

from lxml import etree

from ..loading import load_scenario
from ..results import umask_mode
from ..scenario import ExperimentSpec, OutputSpec, Scenario, split_name
from ..slaves import ModelInfo, file_sha256
from .common import (
    _NSMAP,
    ANNOTATION_TYPE,
    FMU_TYPE,
    NS_SCENARIO,
    NS_SSC,
    NS_SSD,
    NS_SSV,
    SSD_NAME,
    SSPError,
    _fmu_units,
    _put_value,
    _q,
    _schema_problems,
    _Unit,
)

__all__ = ["export_ssp", "export_ssd", "Resources"]

_KINDS = ("input", "output", "parameter", "calculatedParameter")
_TYPES = ("Real", "Integer", "Boolean", "String")
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)

Resources = Literal["copy", "reference"]


def _as_scenario(scenario: Scenario | str | os.PathLike) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


def _fmt(x: float) -> str:
    return repr(float(x))


@dataclass
class _ExportComponent:
    name: str
    info: ModelInfo
    path: Path
    units: dict[str, _Unit]
    source: str = ""


def _resolve_for_export(scn: Scenario, fmu_resolver) -> tuple[Any, dict[str, _ExportComponent]]:
    from ..system import System

    system = System.from_scenario(scn, fmu_resolver=fmu_resolver)
    comps = {}
    for name, cdef in system.components.items():
        path = Path(cdef.source)
        try:
            units = _fmu_units(path)
        except Exception as exc:  # fmpy raises plain Exception on bad archives
            raise SSPError(scn.origin, f"components.{name}.fmu",
                           f"cannot read the unit definitions of '{path}' ({exc})") from None
        comps[name] = _ExportComponent(name, cdef.info, path, units)
    return system, comps


def _ssd_tree(scn: Scenario, comps: Mapping[str, _ExportComponent]):
    from ... import __version__

    root = etree.Element(_q(NS_SSD, "SystemStructureDescription"), nsmap=_NSMAP)
    root.set("version", "1.0")
    root.set("name", scn.name)
    root.set("generationTool", f"rotorcosim {__version__}")
    system = etree.SubElement(root, _q(NS_SSD, "System"), name=scn.name)
    if scn.description:
        system.set("description", scn.description)

    # units: every unit used by a Real connector, defined by the FMUs
    units: dict[str, tuple[_Unit, str]] = {}
    for c in comps.values():
        for v in c.info.variables.values():
            if v.type != "Real" or not v.unit or v.causality not in _KINDS:
                continue
            u = c.units.get(v.unit) or _Unit.parse(v.unit)
            if u is None:
                continue
            if v.unit in units and units[v.unit][0] != u:
                raise SSPError(scn.origin, f"components.{c.name}",
                               f"unit '{v.unit}' of {c.name}.{v.name} has base unit "
                               f"{u.attributes()} but {units[v.unit][1]} defines it as "
                               f"{units[v.unit][0].attributes()}; SSD unit names must be "
                               "unique")
            units.setdefault(v.unit, (u, c.name))

    values = _binding_values(scn)
    elements = etree.SubElement(system, _q(NS_SSD, "Elements"))
    for name, c in comps.items():
        el = etree.SubElement(elements, _q(NS_SSD, "Component"), name=name, type=FMU_TYPE,
                              source=c.source, implementation="CoSimulation")
        conns = [v for v in c.info.variables.values() if v.causality in _KINDS]
        if conns:
            ce = etree.SubElement(el, _q(NS_SSD, "Connectors"))
            for v in conns:
                con = etree.SubElement(ce, _q(NS_SSD, "Connector"), name=v.name, kind=v.causality)
                if v.description:
                    con.set("description", v.description)
                if v.type in _TYPES:
                    t = etree.SubElement(con, _q(NS_SSC, v.type))
                    if v.type == "Real" and v.unit in units:
                        t.set("unit", v.unit)
        if values[name]:
            pb = etree.SubElement(etree.SubElement(el, _q(NS_SSD, "ParameterBindings")),
                                  _q(NS_SSD, "ParameterBinding"))
            pv = etree.SubElement(pb, _q(NS_SSD, "ParameterValues"))
            ps = etree.SubElement(pv, _q(NS_SSV, "ParameterSet"), version="1.0", name=name)
            params = etree.SubElement(ps, _q(NS_SSV, "Parameters"))
            for var, value in values[name].items():
                p = etree.SubElement(params, _q(NS_SSV, "Parameter"), name=var)
                vtype = c.info.variables[var].type
                if vtype == "Real":
                    etree.SubElement(p, _q(NS_SSV, "Real"), value=_fmt(value))
                elif vtype in ("Integer", "Enumeration"):
                    etree.SubElement(p, _q(NS_SSV, "Integer"), value=str(int(value)))
                else:
                    etree.SubElement(p, _q(NS_SSV, "Boolean"),
                                     value="true" if value else "false")

    if scn.connections:
        ce = etree.SubElement(system, _q(NS_SSD, "Connections"))
        for c in scn.connections:
            sc, sv = split_name(c.source)
            tc, tv = split_name(c.target)
            con = etree.SubElement(ce, _q(NS_SSD, "Connection"), startElement=sc,
                                   startConnector=sv, endElement=tc, endConnector=tv)
            su = comps[sc].info.variables[sv].unit
            tu = comps[tc].info.variables[tv].unit
            if su != tu:  # a declared factor converts; no automatic conversion on top
                con.set("suppressUnitConversion", "true")
            if c.factor is not None or c.offset != 0.0:
                lt = etree.SubElement(con, _q(NS_SSC, "LinearTransformation"))
                if c.factor is not None:
                    lt.set("factor", _fmt(c.factor))
                if c.offset != 0.0:
                    lt.set("offset", _fmt(c.offset))

    if units:
        ue = etree.SubElement(root, _q(NS_SSD, "Units"))
        for uname, (u, _) in sorted(units.items()):
            ud = etree.SubElement(ue, _q(NS_SSC, "Unit"), name=uname)
            etree.SubElement(ud, _q(NS_SSC, "BaseUnit"), u.attributes())
    etree.SubElement(root, _q(NS_SSD, "DefaultExperiment"),
                     startTime=_fmt(scn.experiment.start_time),
                     stopTime=_fmt(scn.experiment.stop_time))
    ann = etree.SubElement(etree.SubElement(root, _q(NS_SSD, "Annotations")),
                           _q(NS_SSC, "Annotation"), type=ANNOTATION_TYPE)
    ann.append(_scenario_annotation(scn))
    return root


def _binding_values(scn: Scenario) -> dict[str, dict[str, float]]:
    """Per component: parameters and initial values, as written to ParameterBindings."""
    out: dict[str, dict[str, float]] = {n: dict(s.parameters) for n, s in scn.components.items()}
    for name, value in scn.initial.items():
        comp, var = split_name(name)
        if var in out[comp]:
            raise SSPError(scn.origin, f'initial."{name}"',
                           f"{name} is set both in components.{comp}.parameters and in "
                           "[initial]; SSP binds one value per variable, keep one of them")
        out[comp][var] = value
    return out


#: ``[experiment]`` keys with their own SSP element or annotation attribute
_EXPERIMENT_ATTRIBUTES = ("stop_time", "step", "start_time", "algorithm", "order")
_OUTPUT_DEFAULTS = OutputSpec()


def _master_options(ex: ExperimentSpec) -> dict[str, Any]:
    """The ``[experiment]`` options that differ from their defaults, as TOML values.

    Every field of :class:`~rotorcosim.cosim.scenario.ExperimentSpec` but the
    time span, step, algorithm and order (extrapolation, coupling, iteration
    and adaptive-step settings, parallel stepping, engine, ...): a value at its
    default is left out, so that the imported scenario states exactly what
    the exported one did.
    """
    out: dict[str, Any] = {}
    for f in dataclasses.fields(ex):
        if f.name in _EXPERIMENT_ATTRIBUTES:
            continue
        value = getattr(ex, f.name)
        default = (f.default_factory() if f.default_factory is not dataclasses.MISSING
                   else f.default)
        if value == default and type(value) is type(default):
            continue
        if value is None:  # pragma: no cover - no option defaults to a value but accepts None
            continue
        out[f.name] = (list(value) if isinstance(value, tuple)
                       else dict(value) if isinstance(value, Mapping) else value)
    return out


def _scenario_annotation(scn: Scenario):
    E = functools.partial(_q, NS_SCENARIO)
    where = scn.origin
    top = etree.Element(E("Scenario"), nsmap={"rc": NS_SCENARIO}, version="1.0")
    ex = scn.experiment
    xe = etree.SubElement(top, E("Experiment"), step=_fmt(ex.step), algorithm=ex.algorithm)
    if ex.order is not None:
        xe.set("order", " ".join(ex.order))
    for key, value in _master_options(ex).items():
        _put_value(xe, value, f"{where}: experiment.{key}", key)
    for name, spec in scn.components.items():
        ce = etree.SubElement(top, E("Component"), name=name, stepRatio=str(spec.step_ratio))
        if spec.builtin is not None:
            ce.set("builtin", spec.builtin)
        if spec.build:
            b = etree.SubElement(ce, E("Build"))
            for k, v in spec.build.items():
                _put_value(b, v, f"{where}: components.{name}.build", k)
    for ev in scn.events:
        ee = etree.SubElement(top, E("Event"), time=_fmt(ev.time))
        for var, value in ev.values.items():
            etree.SubElement(ee, E("Set"), variable=var, value=_fmt(value))
    if scn.initial:
        ie = etree.SubElement(top, E("Initial"))
        for var in scn.initial:
            etree.SubElement(ie, E("Variable"), name=var)
    out = scn.outputs
    oe = etree.SubElement(top, E("Outputs"))
    if out.interval is not None:
        oe.set("interval", _fmt(out.interval))
    if out.stream:
        oe.set("stream", "true")
    if out.chunk != _OUTPUT_DEFAULTS.chunk:
        oe.set("chunk", str(out.chunk))
    if out.variables is None:
        oe.set("variables", "all")
    else:
        for var in out.variables:
            etree.SubElement(oe, E("Variable"), name=var)
    if scn.summary is not None:
        se = etree.SubElement(top, E("Summary"), function=scn.summary.function)
        for k, v in scn.summary.options.items():
            _put_value(se, v, f"{where}: summary.options", k)
    if scn.plots is not None:
        p = scn.plots
        pe = etree.SubElement(top, E("Plots"))
        for key in ("orbit", "tdb"):
            if getattr(p, key) is not None:
                pe.set(key, " ".join(getattr(p, key)))
        if p.clearance is not None:
            pe.set("clearance", _fmt(p.clearance))
        for key in ("angle", "force"):
            if getattr(p, key) is not None:
                pe.set(key, getattr(p, key))
    return top


def _xml_bytes(root) -> bytes:
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _checked_ssd(scn: Scenario, comps) -> bytes:
    root = _ssd_tree(scn, comps)
    problems = _schema_problems(root)
    if problems:  # pragma: no cover - a defect of this module, not of the input
        raise RuntimeError(f"{scn.origin}: exported SSD does not conform to the SSP 1.0 "
                           f"schema: {problems[0]}")
    return _xml_bytes(root)


def _assign_resources(comps: Mapping[str, _ExportComponent]) -> dict[str, str]:
    """``resources/<name>.fmu`` per component; identical FMU files are stored once."""
    by_hash: dict[str, str] = {}
    out = {}
    for name, c in comps.items():
        h = c.info.file_hash or file_sha256(c.path)
        by_hash.setdefault(h, f"resources/{name}.fmu")
        out[name] = by_hash[h]
    return out


def _atomic_target(path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.chmod(fd, umask_mode())  # the written file as readable as any other of the user's
    os.close(fd)
    return Path(tmp)


def export_ssp(scenario: Scenario | str | os.PathLike, path: str | os.PathLike, *,
               fmu_resolver: Callable[..., Path] | None = None) -> Path:
    """Write a scenario's system as an SSP 1.0 package (``.ssp`` zip).

    The package holds ``SystemStructure.ssd`` and one ``resources/<name>.fmu``
    per component (builtin components are built and cached first; instances
    of the same FMU file share one resource). The system is checked against
    the FMUs first, and the SSD against the SSP 1.0 schema. The output is
    deterministic: the same scenario and FMUs give the same bytes.

    Parameters
    ----------
    scenario:
        A :class:`~rotorcosim.cosim.scenario.Scenario`, a scenario file or a
        builtin scenario name.
    path:
        The ``.ssp`` file to write (replaced atomically).
    fmu_resolver:
        ``resolver(name, **build_options) -> Path`` for ``builtin:NAME``
        (default :func:`rotorcosim.cosim.system.resolve_builtin_fmu`).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ScenarioError
        If the system is invalid (unknown ports, unit mismatch, ...).

    Example
    -------
    >>> from rotorcosim.cosim.ssp import export_ssp        # doctest: +SKIP
    >>> export_ssp("jeffcott", "jeffcott.ssp").name        # doctest: +SKIP
    'jeffcott.ssp'
    """
    scn = _as_scenario(scenario)
    path = Path(path)
    _, comps = _resolve_for_export(scn, fmu_resolver)
    resources = _assign_resources(comps)
    for name, c in comps.items():
        c.source = resources[name]
    ssd = _checked_ssd(scn, comps)
    tmp = _atomic_target(path)
    try:
        with zipfile.ZipFile(tmp, "w") as zf:
            zf.writestr(_zipinfo(SSD_NAME, zipfile.ZIP_DEFLATED), ssd)
            written = set()
            for name, c in comps.items():
                if c.source in written:
                    continue
                written.add(c.source)
                zf.writestr(_zipinfo(c.source, zipfile.ZIP_STORED), c.path.read_bytes())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _zipinfo(name: str, compression: int) -> zipfile.ZipInfo:
    zi = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
    zi.compress_type = compression
    zi.external_attr = 0o644 << 16
    return zi


def export_ssd(scenario: Scenario | str | os.PathLike, path: str | os.PathLike, *,
               resources: Resources = "copy",
               fmu_resolver: Callable[..., Path] | None = None) -> Path:
    """Write a scenario's system as a bare SSD file (an unpacked SSP).

    Parameters
    ----------
    scenario:
        A scenario, a scenario file or a builtin scenario name.
    path:
        The ``.ssd`` file to write.
    resources:
        ``"copy"``: copy the FMUs to ``resources/<name>.fmu`` next to the
        SSD (the folder is then an unpacked SSP). ``"reference"``: reference
        the FMU files where they are (relative to the SSD when possible,
        else as ``file:`` URIs; builtin FMUs live in the build cache, so such
        an SSD is only valid on this machine).
    fmu_resolver:
        As for :func:`export_ssp`.

    Example
    -------
    >>> from rotorcosim.cosim.ssp import export_ssd               # doctest: +SKIP
    >>> export_ssd("jeffcott", "out/SystemStructure.ssd").parent  # doctest: +SKIP
    PosixPath('out')
    """
    if resources not in ("copy", "reference"):
        raise ValueError(f"resources: expected 'copy' or 'reference', found {resources!r}")
    scn = _as_scenario(scenario)
    path = Path(path)
    _, comps = _resolve_for_export(scn, fmu_resolver)
    folder = path.parent.resolve()
    if resources == "copy":
        assigned = _assign_resources(comps)
        for name, c in comps.items():
            c.source = assigned[name]
    else:
        for c in comps.values():
            target = c.path.resolve()
            try:
                c.source = quote(Path(os.path.relpath(target, folder)).as_posix())
            except ValueError:  # pragma: no cover - another drive on Windows
                c.source = target.as_uri()
    ssd = _checked_ssd(scn, comps)
    if resources == "copy":
        for c in {c.source: c for c in comps.values()}.values():
            dest = folder / c.source
            if dest.resolve() != c.path.resolve():
                tmp = _atomic_target(dest)
                shutil.copyfile(c.path, tmp)
                os.replace(tmp, dest)
    tmp = _atomic_target(path)
    try:
        tmp.write_bytes(ssd)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path
