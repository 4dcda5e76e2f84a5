"""SSP 1.0 import: ``.ssp`` / ``.ssd`` files of any tool as a scenario.

:func:`import_ssp` (re-exported by :mod:`rotorcosim.cosim.ssp`) reads the
components, connections (with their linear transformations and unit
conversions), parameter bindings and default experiment of an SSD, and the
``org.rotorcosim.scenario`` annotation when present, into a
:class:`~rotorcosim.cosim.scenario.Scenario` (see ``docs/ssp.md``).

Example
-------
>>> from rotorcosim.cosim.ssp.importer import import_ssp          # doctest: +SKIP
>>> import_ssp("jeffcott.ssp").experiment.step               # doctest: +SKIP
1e-05
"""

from __future__ import annotations

import dataclasses

import difflib
import functools
import math
import os
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any, Literal, Mapping
from urllib.parse import unquote, urlparse

from lxml import etree

from ..scenario import Scenario, ScenarioError, parse_scenario, split_name
from ..slaves import ModelInfo, VariableInfo, file_sha256, read_model_info
from .common import (
    ANNOTATION_TYPE,
    FMU_TYPE,
    NS_SCENARIO,
    NS_SSC,
    NS_SSD,
    NS_SSV,
    PARAMETER_SET_TYPE,
    SSD_NAME,
    SSPError,
    _conversion,
    _fmu_units,
    _get_table,
    _parser,
    _q,
    _read_units,
    _schema_problems,
    _Unit,
)

__all__ = ["import_ssp", "Builtins", "Unmatched"]

Builtins = Literal["archive", "rebuild"]
Unmatched = Literal["error", "ignore"]


def _cache_root() -> Path:
    from ...fmus import cache_dir

    return cache_dir() / "ssp"


def _extract(ssp: Path, dest_root: Path | None) -> Path:
    """Unpack ``ssp`` into ``<dest_root>/<stem>-<hash>/`` once (content-addressed)."""
    origin = str(ssp)
    try:
        zf = zipfile.ZipFile(ssp)
    except zipfile.BadZipFile:
        raise SSPError(origin, "", "not a zip archive (an .ssp must be a zip file)") from None
    with zf:
        names = zf.namelist()
        for n in names:
            p = PurePosixPath(n)
            if p.is_absolute() or ".." in p.parts or "\\" in n:
                raise SSPError(origin, "", f"archive member '{n}' points outside the archive")
        if SSD_NAME not in names:
            raise SSPError(origin, "", f"no {SSD_NAME} in the archive (found {names[:5]})")
        root = Path(dest_root) if dest_root is not None else _cache_root()
        target = root / f"{ssp.stem}-{file_sha256(ssp)[:16]}"
        if (target / ".complete").is_file():
            return target
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=root, prefix=".extract-"))
        try:
            zf.extractall(tmp)
            (tmp / ".complete").write_text(origin)
            if target.exists():
                shutil.rmtree(target)
            os.replace(tmp, target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            if (target / ".complete").is_file():  # another process finished first
                return target
            raise
    return target


def _close(name: str, names) -> str:
    m = difflib.get_close_matches(name, list(names), n=3)
    return f"; did you mean {' or '.join(repr(x) for x in m)}?" if m else ""


def _bool_attr(value: str | None, default: bool = False) -> bool:
    if value is None:
        return default
    return value.strip() in ("true", "1")


@dataclass
class _Comp:
    name: str
    path: Path
    fmu: str
    info: ModelInfo
    units: dict[str, _Unit]
    connectors: dict[str, str] | None  # name -> kind, None if the element declares none


class _Importer:
    """Reads one SSD (and the files it references) into a scenario table."""

    def __init__(self, ssd: Path, origin: str, *, archive: str | None, validate: bool,
                 unmatched: Unmatched):
        self.ssd = ssd
        self.folder = ssd.parent
        self.origin = origin
        self.archive = archive
        self.validate = validate
        self.unmatched = unmatched

    def err(self, element: str, message: str) -> SSPError:
        return SSPError(self.origin, element, message)

    # -- files ---------------------------------------------------------------
    def parse(self, path: Path, origin: str, root_tag: str):
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise SSPError(origin, "", "file not found") from None
        return self.parse_bytes(data, origin, root_tag)

    def parse_bytes(self, data: bytes, origin: str, root_tag: str):
        try:
            root = etree.fromstring(data, _parser())
        except etree.XMLSyntaxError as exc:
            raise SSPError(origin, f"line {exc.lineno}", f"malformed XML: {exc.msg}") from None
        if root.tag != root_tag:
            raise SSPError(origin, f"line {root.sourceline}",
                           f"expected root element {root_tag}, found {root.tag}")
        if self.validate:
            problems = _schema_problems(root)
            if problems:
                more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
                line, _, msg = problems[0].partition(": ")
                raise SSPError(origin, line, f"does not conform to the SSP 1.0 schema: "
                                             f"{msg}{more}")
        version = root.get("version", "")
        if not version.startswith("1."):
            raise SSPError(origin, root.tag.split("}")[-1],
                           f"expected SSP version 1.x, found {version!r}")
        return root

    def resolve(self, uri: str | None, element: str) -> Path:
        """A local file path for a ``source`` URI (relative to the SSD by default)."""
        if not uri:
            raise self.err(element, "missing source attribute")
        u = urlparse(uri)
        if u.fragment:
            raise self.err(element, f"source '{uri}': fragment identifiers (SSD variants "
                                    "inside nested SSPs) are not supported")
        if u.scheme in ("http", "https"):
            raise self.err(element, f"source '{uri}': remote sources are not supported; "
                                    "download the file and reference it locally")
        if u.scheme == "file":
            path = Path(unquote(u.path))
        elif u.scheme and len(u.scheme) > 1:
            raise self.err(element, f"source '{uri}': URI scheme '{u.scheme}' is not supported")
        else:
            rel = Path(unquote(uri))
            path = rel if rel.is_absolute() else self.folder / rel
        if self.archive is not None:
            inside = path.resolve().is_relative_to(self.folder.resolve())
            if not inside:
                raise self.err(element, f"source '{uri}' points outside {self.archive}")
            if not path.is_file():
                raise self.err(element, f"source '{uri}' not found in {self.archive}")
        elif not path.is_file():
            raise self.err(element, f"source '{uri}' not found (looked at '{path}')")
        return path

    # -- components ----------------------------------------------------------
    def component(self, el) -> _Comp:
        name = el.get("name")
        label = f"Component {name}"
        ctype = el.get("type", FMU_TYPE)
        if ctype != FMU_TYPE:
            raise self.err(label, f"component type '{ctype}' is not supported; expected "
                                  f"'{FMU_TYPE}' (an FMU)")
        impl = el.get("implementation", "any")
        if impl == "ModelExchange":
            raise self.err(label, "implementation 'ModelExchange' is not supported; expected "
                                  "'CoSimulation' or 'any'")
        uri = el.get("source")
        path = self.resolve(uri, label)
        try:
            info = read_model_info(path)
            units = _fmu_units(path)
        except ValueError as exc:
            raise self.err(label, str(exc)) from None
        except Exception as exc:  # fmpy raises plain Exception on bad archives
            raise self.err(label, f"'{uri}' is not a readable FMU ({exc})") from None
        if not info.fmi_version.startswith("2."):
            raise self.err(label, f"expected an FMI 2.0 Co-Simulation FMU, found FMI "
                                  f"{info.fmi_version} in '{uri}'")
        u = urlparse(uri)
        fmu = str(path.resolve()) if (u.scheme == "file" or Path(unquote(uri)).is_absolute()) \
            else Path(unquote(uri)).as_posix()
        connectors = None
        ce = el.find(_q(NS_SSD, "Connectors"))
        if ce is not None:
            connectors = {}
            for c in ce.findall(_q(NS_SSD, "Connector")):
                connectors[c.get("name")] = self.connector(c, name, info, uri)
        return _Comp(name, path, fmu, info, units, connectors)

    def connector(self, c, comp: str, info: ModelInfo, uri: str) -> str:
        cname, kind = c.get("name"), c.get("kind")
        label = f"Component {comp}: Connector {cname}"
        v = info.variables.get(cname)
        if v is None:
            raise self.err(label, f"'{cname}' is not a variable of '{uri}'"
                                  f"{_close(cname, info.variables)}")
        if kind == "inout":
            raise self.err(label, "connector kind 'inout' is not supported for FMU components")
        if kind != v.causality:
            raise self.err(label, f"kind '{kind}' does not match the FMU's causality "
                                  f"'{v.causality}'")
        for t in c:
            if not isinstance(t.tag, str) or not t.tag.startswith(f"{{{NS_SSC}}}"):
                continue
            ttype = t.tag.split("}")[1]
            if ttype != v.type and not (ttype == "Integer" and v.type == "Enumeration"):
                raise self.err(label, f"type {ttype} does not match the FMU's type {v.type}")
            unit = t.get("unit")
            if unit is not None and v.unit and unit != v.unit:
                raise self.err(label, f"unit '{unit}' does not match the FMU's unit "
                                      f"'{v.unit}' (connector unit conversion is not supported)")
        return kind

    # -- units ---------------------------------------------------------------
    def unit(self, name: str, comp: _Comp, extra: Mapping[str, _Unit] = ()) -> _Unit | None:
        for table in (extra or {}, self.units, comp.units):
            if name in table:
                return table[name]
        return _Unit.parse(name)

    def convert(self, src: str, dst: str, comp_src: _Comp, comp_dst: _Comp, label: str,
                extra: Mapping[str, _Unit] = (), origin: str | None = None
                ) -> tuple[float, float]:
        us = self.unit(src, comp_src, extra)
        ud = self.unit(dst, comp_dst)
        if us is None or ud is None:
            missing = src if us is None else dst
            raise SSPError(origin or self.origin, label, f"cannot convert '{src}' to '{dst}': no definition of unit "
                                  f"'{missing}' (add an ssc:Unit, or set "
                                  "suppressUnitConversion and a LinearTransformation)")
        conv = _conversion(us, ud)
        if conv is None:
            raise SSPError(origin or self.origin, label, f"unit '{src}' cannot be converted to '{dst}' (different "
                                  "dimensions)")
        return conv

    # -- connections -----------------------------------------------------------
    def connection(self, c, comps: Mapping[str, _Comp]) -> dict:
        se, sc = c.get("startElement"), c.get("startConnector")
        ee, ec = c.get("endElement"), c.get("endConnector")
        label = f"Connection {f'{se}.' if se else ''}{sc} -> {f'{ee}.' if ee else ''}{ec}"
        if se is None or ee is None:
            raise self.err(label, "connections to the system's own connectors are not "
                                  "supported; connect the component connectors directly")
        ends = []
        for el, con in ((se, sc), (ee, ec)):
            if el not in comps:
                raise self.err(label, f"no element '{el}' in the system; expected one of "
                                      f"{list(comps)}{_close(el, comps)}")
            comp = comps[el]
            known = comp.connectors if comp.connectors is not None else comp.info.variables
            if con not in known:
                raise self.err(label, f"no connector '{con}' on {el}{_close(con, known)}")
            ends.append((comp, comp.info.variables[con]))
        (c1, v1), (c2, v2) = ends
        if v1.causality == "input" and v2.causality == "output":
            (c1, v1), (c2, v2) = (c2, v2), (c1, v1)  # start/end do not imply direction
        if (v1.causality, v2.causality) != ("output", "input"):
            raise self.err(label, f"expected one output and one input connector, found "
                                  f"'{v1.causality}' and '{v2.causality}' (only signal "
                                  "connections output -> input are supported)")
        factor: float | None = None
        offset = 0.0
        for t in c:
            if not isinstance(t.tag, str) or not t.tag.startswith(f"{{{NS_SSC}}}"):
                continue
            kind = t.tag.split("}")[1]
            if kind != "LinearTransformation":
                raise self.err(label, f"{kind} is not supported; only LinearTransformation "
                                      "applies to Real connections")
            if t.get("factor") is not None:
                factor = self.number(t.get("factor"), label, "LinearTransformation factor")
            offset = self.number(t.get("offset", "0"), label, "LinearTransformation offset")
        # a side without a unit cannot be converted: the value passes as it is
        suppress = (_bool_attr(c.get("suppressUnitConversion")) or not v1.unit
                    or not v2.unit)
        if v1.unit != v2.unit and not suppress:
            a, b = self.convert(v1.unit, v2.unit, c1, c2, label)
            f = 1.0 if factor is None else factor
            factor, offset = f * a, f * b + offset
        elif v1.unit != v2.unit and factor is None:
            factor = 1.0  # the file says: no conversion
        out = {"from": f"{c1.name}.{v1.name}", "to": f"{c2.name}.{v2.name}"}
        if factor is not None:
            out["factor"] = factor
        if offset != 0.0:
            out["offset"] = offset
        return out

    def number(self, raw: str | None, label: str, what: str) -> float:
        try:
            x = float(raw)
        except (TypeError, ValueError):
            raise self.err(label, f"{what}: expected a number, found {raw!r}") from None
        if not math.isfinite(x):
            raise self.err(label, f"{what}: expected a finite number, found {raw!r}")
        return x

    # -- parameter bindings --------------------------------------------------
    def bindings(self, el, owner: _Comp | None, comps: Mapping[str, _Comp]) -> dict:
        """``{(component, variable): value}`` of the bindings on ``el`` (later wins)."""
        out: dict[tuple[str, str], float | int] = {}
        where = f"Component {owner.name}" if owner is not None else f"System {el.get('name')}"
        for i, b in enumerate(el.findall(f"{{{NS_SSD}}}ParameterBindings/"
                                         f"{{{NS_SSD}}}ParameterBinding")):
            label = f"{where}: ParameterBinding {i + 1}"
            btype = b.get("type", PARAMETER_SET_TYPE)
            if btype != PARAMETER_SET_TYPE:
                raise self.err(label, f"type '{btype}' is not supported; expected "
                                      f"'{PARAMETER_SET_TYPE}'")
            if b.find(_q(NS_SSD, "ParameterMapping")) is not None:
                raise self.err(label, "ParameterMapping is not supported; use the variable "
                                      "names in the parameter set")
            prefix = b.get("prefix", "")
            source = b.get("source")
            inline = b.find(_q(NS_SSD, "ParameterValues"))
            if source is not None:
                if inline is not None:
                    raise self.err(label, "has both a source and inline ParameterValues; "
                                          "expected one of them")
                pset, origin = self.parameter_file(b, source, owner, label)
            else:
                if inline is None:
                    raise self.err(label, "expected a source attribute or inline "
                                          "ParameterValues, found neither")
                kids = [k for k in inline if isinstance(k.tag, str)]
                if not kids:
                    continue
                if len(kids) > 1 or kids[0].tag != _q(NS_SSV, "ParameterSet"):
                    raise self.err(label, f"expected one inline ssv:ParameterSet, found "
                                          f"{[k.tag for k in kids]}")
                pset, origin = kids[0], self.origin
            units = _read_units(pset, NS_SSV)
            for p in pset.findall(f"{{{NS_SSV}}}Parameters/{{{NS_SSV}}}Parameter"):
                full = prefix + p.get("name")
                plabel = f"{label}: Parameter {full}"
                if owner is not None:
                    target: tuple[_Comp, str] | None = (owner, full)
                else:
                    cname, var = split_name(full)
                    target = (comps[cname], var) if cname in comps and var else None
                if target is None or target[1] not in target[0].info.variables:
                    if self.unmatched == "ignore":
                        continue
                    where_var = (f"a variable of {target[0].name}" if target is not None
                                 else "a 'component.variable' name of this system")
                    near = (_close(target[1], target[0].info.variables) if target
                            else _close(split_name(full)[0], comps))
                    raise SSPError(origin, plabel, f"'{full}' is not {where_var}{near} "
                                                   "(pass unmatched='ignore' to skip it)")
                comp, var = target
                out[(comp.name, var)] = self.parameter_value(p, comp, comp.info.variables[var],
                                                             units, origin, plabel)
        return out

    def parameter_file(self, b, source: str, owner: _Comp | None, label: str):
        base = b.get("sourceBase", "SSD")
        if base == "component":
            if owner is None:
                raise self.err(label, "sourceBase 'component' applies only to components")
            member = unquote(source)
            try:
                with zipfile.ZipFile(owner.path) as zf:
                    data = zf.read(member)
            except KeyError:
                raise self.err(label, f"source '{source}' not found inside "
                                      f"'{owner.fmu}'") from None
            origin = f"{owner.fmu}/{member}"
            return self.parse_bytes(data, origin, _q(NS_SSV, "ParameterSet")), origin
        path = self.resolve(source, label)
        origin = (f"{self.archive}/{path.relative_to(self.folder).as_posix()}"
                  if self.archive is not None else str(path))
        return self.parse(path, origin, _q(NS_SSV, "ParameterSet")), origin

    def parameter_value(self, p, comp: _Comp, v: VariableInfo, units, origin: str,
                        label: str) -> float | int:
        if v.variability == "constant" or not (
                v.causality in ("parameter", "input") or v.initial in ("exact", "approx")):
            raise SSPError(origin, label, f"{comp.name}.{v.name} (causality '{v.causality}', "
                                          f"variability '{v.variability}') cannot be "
                                          "parameterized")
        el = next((k for k in p if isinstance(k.tag, str) and k.tag.startswith(f"{{{NS_SSV}}}")
                   and k.tag != _q(NS_SSV, "Annotations")), None)
        if el is None:  # pragma: no cover - the schema requires a value element
            raise SSPError(origin, label, "expected a value element")
        ptype = el.tag.split("}")[1]
        raw = el.get("value")
        expected = "Integer" if v.type == "Enumeration" else v.type
        if ptype != expected:
            raise SSPError(origin, label, f"type {ptype} does not match the type {v.type} of "
                                          f"{comp.name}.{v.name}")
        if ptype == "Real":
            x = self.number(raw, label, "value")
            unit = el.get("unit")
            if unit and v.unit and unit != v.unit:
                a, b = self.convert(unit, v.unit, comp, comp, label, units, origin)
                x = a * x + b
            return x
        if ptype == "Integer":
            try:
                return int(raw)
            except (TypeError, ValueError):
                raise SSPError(origin, label, f"expected an integer value, found "
                                              f"{raw!r}") from None
        if ptype == "Boolean":
            return 1 if _bool_attr(raw) else 0
        raise SSPError(origin, label, f"{ptype} parameters are not supported")

    # -- our annotation --------------------------------------------------------
    def annotation(self, root) -> dict | None:
        found = [a for a in root.findall(f"{{{NS_SSD}}}Annotations/{{{NS_SSC}}}Annotation")
                 if a.get("type") == ANNOTATION_TYPE]
        if not found:
            return None
        label = f"Annotation {ANNOTATION_TYPE}"

        def err(msg):
            return self.err(label, msg)

        top = found[0].find(_q(NS_SCENARIO, "Scenario"))
        if top is None:
            raise err(f"expected a {{{NS_SCENARIO}}}Scenario element")
        if not top.get("version", "").startswith("1."):
            raise err(f"expected annotation version 1.x, found {top.get('version')!r}")
        E = functools.partial(_q, NS_SCENARIO)
        allowed = {E(t) for t in ("Experiment", "Component", "Event", "Initial", "Outputs",
                                  "Summary", "Plots")}
        for child in top:
            if isinstance(child.tag, str) and child.tag not in allowed:
                raise err(f"unknown element {child.tag}")
        out: dict[str, Any] = {"components": {}, "events": []}
        ex = top.find(E("Experiment"))
        if ex is not None:
            out["step"] = self.number(ex.get("step"), label, "Experiment step")
            out["algorithm"] = ex.get("algorithm", "gauss-seidel")
            if ex.get("order") is not None:
                out["order"] = ex.get("order").split()
            out["options"] = _get_table(ex, err)  # the master options (extrapolation, ...)
        for c in top.findall(E("Component")):
            entry: dict[str, Any] = {}
            if c.get("stepRatio") is not None:
                try:
                    entry["step_ratio"] = int(c.get("stepRatio"))
                except ValueError:
                    raise err(f"Component {c.get('name')}: stepRatio: expected an integer, "
                              f"found {c.get('stepRatio')!r}") from None
            if c.get("builtin"):
                entry["builtin"] = c.get("builtin")
            build = c.find(E("Build"))
            if build is not None:
                entry["build"] = _get_table(build, err)
            out["components"][c.get("name")] = entry
        for e in top.findall(E("Event")):
            t = self.number(e.get("time"), label, "Event time")
            values = {s.get("variable"): self.number(s.get("value"), label,
                                                     f"Event at {t!r} s: Set value")
                      for s in e.findall(E("Set"))}
            out["events"].append({"time": t, "set": values})
        ini = top.find(E("Initial"))
        out["initial"] = ([v.get("name") for v in ini.findall(E("Variable"))]
                          if ini is not None else [])
        oe = top.find(E("Outputs"))
        if oe is not None:
            outputs: dict[str, Any] = {}
            if oe.get("variables") != "all":
                outputs["variables"] = [v.get("name") for v in oe.findall(E("Variable"))]
            if oe.get("interval") is not None:
                outputs["interval"] = self.number(oe.get("interval"), label, "Outputs interval")
            if oe.get("stream") is not None:
                outputs["stream"] = _bool_attr(oe.get("stream"))
            if oe.get("chunk") is not None:
                try:
                    outputs["chunk"] = int(oe.get("chunk"))
                except ValueError:
                    raise err(f"Outputs chunk: expected an integer, found "
                              f"{oe.get('chunk')!r}") from None
            out["outputs"] = outputs
        se = top.find(E("Summary"))
        if se is not None:
            out["summary"] = {"function": se.get("function"), "options": _get_table(se, err)}
        pe = top.find(E("Plots"))
        if pe is not None:
            plots: dict[str, Any] = {}
            for key in ("orbit", "tdb"):
                if pe.get(key) is not None:
                    plots[key] = pe.get(key).split()
            if pe.get("clearance") is not None:
                plots["clearance"] = self.number(pe.get("clearance"), label, "Plots clearance")
            for key in ("angle", "force"):
                if pe.get(key) is not None:
                    plots[key] = pe.get(key)
            out["plots"] = plots
        return out

    def experiment(self, root, ann: dict | None, *, step, start_time, stop_time,
                   algorithm) -> dict[str, Any]:
        """The ``[experiment]`` table: explicit values, else the file's."""
        de = root.find(_q(NS_SSD, "DefaultExperiment"))
        t0 = start_time
        if t0 is None:
            t0 = (self.number(de.get("startTime"), "DefaultExperiment", "startTime")
                  if de is not None and de.get("startTime") is not None else 0.0)
        t1 = stop_time
        if t1 is None:
            if de is None or de.get("stopTime") is None:
                raise self.err("DefaultExperiment", "no stopTime; give the stop time "
                                                    "explicitly (stop_time=...)")
            t1 = self.number(de.get("stopTime"), "DefaultExperiment", "stopTime")
        h = step if step is not None else (ann or {}).get("step")
        if h is None:
            raise self.err("DefaultExperiment",
                           "SSP 1.0 has no communication step and the file has no "
                           f"{ANNOTATION_TYPE} annotation; give the step explicitly "
                           "(import_ssp(..., step=...), or --step on the command line)")
        experiment: dict[str, Any] = {"start_time": t0, "stop_time": t1, "step": h}
        alg = algorithm if algorithm is not None else (ann or {}).get("algorithm")
        if alg is not None:
            experiment["algorithm"] = alg
        if ann and "order" in ann and algorithm in (None, "gauss-seidel"):
            experiment["order"] = ann["order"]
        if ann and (algorithm is None or algorithm == ann.get("algorithm")):
            # options of the annotated algorithm (another algorithm given: its defaults)
            experiment.update(ann.get("options", {}))
        return experiment

    # -- the whole file ------------------------------------------------------
    def run(self, *, step, start_time, stop_time, algorithm, builtins: Builtins) -> Scenario:
        root = self.parse(self.ssd, self.origin, _q(NS_SSD, "SystemStructureDescription"))
        self.units = _read_units(root, NS_SSD)
        system = root.find(_q(NS_SSD, "System"))
        sname = system.get("name")
        comps: dict[str, _Comp] = {}
        elements = system.find(_q(NS_SSD, "Elements"))
        for el in (elements if elements is not None else []):
            if not isinstance(el.tag, str):
                continue
            kind = el.tag.split("}")[1]
            if kind == "System":
                raise self.err(f"System {el.get('name')}", "nested systems are not supported; "
                                                          "flatten the system first")
            if kind != "Component":
                raise self.err(f"{kind} {el.get('name')}", f"{kind} is not supported")
            if el.get("name") in comps:
                raise self.err(f"Component {el.get('name')}", "duplicate element name")
            comps[el.get("name")] = self.component(el)
        if not comps:
            raise self.err(f"System {sname}", "expected at least one Component, found none")
        connections = [self.connection(c, comps) for c in
                       system.findall(f"{{{NS_SSD}}}Connections/{{{NS_SSD}}}Connection")]

        values: dict[tuple[str, str], float | int] = {}
        for el in (elements if elements is not None else []):
            if isinstance(el.tag, str):
                values.update(self.bindings(el, comps[el.get("name")], comps))
        values.update(self.bindings(system, None, comps))  # the system level takes precedence

        ann = self.annotation(root)
        experiment = self.experiment(root, ann, step=step, start_time=start_time,
                                     stop_time=stop_time, algorithm=algorithm)
        initial_names = set((ann or {}).get("initial", ()))
        data: dict[str, Any] = {"name": root.get("name") or sname}
        if system.get("description"):
            data["description"] = system.get("description")
        data["experiment"] = experiment
        ann_comps = (ann or {}).get("components", {})
        for extra in ann_comps:
            if extra not in comps:
                raise self.err(f"Annotation {ANNOTATION_TYPE}",
                               f"Component {extra}: no such element in the system")
        components: dict[str, Any] = {}
        initial: dict[str, float | int] = {}
        for name, comp in comps.items():
            a = ann_comps.get(name, {})
            entry: dict[str, Any] = {"fmu": comp.fmu}
            if builtins == "rebuild" and a.get("builtin"):
                entry["fmu"] = f"builtin:{a['builtin']}"
                if a.get("build"):
                    entry["build"] = a["build"]
            params = {}
            for (cname, var), value in values.items():
                if cname != name:
                    continue
                full = f"{name}.{var}"
                v = comp.info.variables[var]
                if full in initial_names or v.causality != "parameter":
                    initial[full] = value
                else:
                    params[var] = value
            if params:
                entry["parameters"] = params
            if a.get("step_ratio", 1) != 1:
                entry["step_ratio"] = a["step_ratio"]
            components[name] = entry
        data["components"] = components
        order = [n for n in (ann or {}).get("initial", ()) if n in initial]
        initial = {n: initial[n] for n in [*order, *(n for n in initial if n not in order)]}
        if connections:
            data["connections"] = connections
        if ann and ann["events"]:
            data["events"] = ann["events"]
        if initial:
            data["initial"] = initial
        for key in ("outputs", "summary", "plots"):
            if ann and key in ann:
                data[key] = ann[key]
        scn = self.scenario(data)
        if builtins == "archive" and any(a.get("builtin") for a in ann_comps.values()):
            scn = dataclasses.replace(scn, model_text=self.model_text(data, ann_comps))
        return scn

    def model_text(self, data: dict, ann_comps: Mapping[str, Mapping[str, Any]]) -> str:
        """The scenario TOML with the ``builtin:`` components the FMUs were exported from."""
        import tomli_w

        comps = {}
        for name, entry in data["components"].items():
            a = ann_comps.get(name, {})
            entry = dict(entry)
            if a.get("builtin"):
                entry["fmu"] = f"builtin:{a['builtin']}"
                if a.get("build"):
                    entry["build"] = a["build"]
            comps[name] = entry
        return tomli_w.dumps({**data, "components": comps})

    def scenario(self, data: dict) -> Scenario:
        import tomli_w

        text = tomli_w.dumps(data)
        keys = {"experiment.stop_time": "DefaultExperiment stopTime",
                "experiment.start_time": "DefaultExperiment startTime"}
        try:
            return parse_scenario(text, origin=self.origin, base_dir=self.folder,
                                  name=data["name"])
        except ScenarioError as exc:
            raise SSPError(self.origin, keys.get(exc.key, exc.key), exc.problem) from None


def import_ssp(path: str | os.PathLike, *, step: float | None = None,
               start_time: float | None = None, stop_time: float | None = None,
               algorithm: Literal["gauss-seidel", "jacobi"] | None = None,
               builtins: Builtins = "archive", unmatched: Unmatched = "error",
               validate: bool = True, extract_dir: str | os.PathLike | None = None) -> Scenario:
    """Read an SSP 1.0 system (``.ssp``, ``.ssd`` or unpacked SSP folder) as a scenario.

    Components become FMU instances (``source`` resolved relative to the SSD,
    or inside the ``.ssp``, which is unpacked once into a content-addressed
    folder of the build cache), connections ``element.connector`` pairs
    (with their ``LinearTransformation`` and automatic unit conversion from
    the ``Units``), parameter bindings (inline ``ssv:ParameterValues`` and
    external ``.ssv`` files) parameters or initial values, and
    ``DefaultExperiment`` the time span. The ``org.rotorcosim.scenario``
    annotation, when present, restores everything SSP has no element for.

    Parameters
    ----------
    path:
        ``.ssp`` archive, ``.ssd`` file, or a folder holding
        ``SystemStructure.ssd``.
    step:
        Communication step (s). SSP 1.0 has none: required unless the file
        has our annotation; overrides the annotation if given.
    start_time, stop_time:
        Override ``DefaultExperiment`` (``stop_time`` is required if the file
        has no ``stopTime``).
    algorithm:
        Master algorithm; default from the annotation, else Gauss-Seidel.
    builtins:
        ``"archive"``: use the FMUs in the package. ``"rebuild"``: components
        exported from ``builtin:NAME`` are ``builtin:NAME`` again (built from
        the component library with the recorded build options).
    unmatched:
        ``"error"`` (default): a bound parameter name that matches no variable
        is an error. ``"ignore"``: skip it (the SSP standard's rule).
    validate:
        Check every SSD/SSV against the SSP 1.0 schema first.
    extract_dir:
        Folder to unpack ``.ssp`` archives into (default: the build cache).

    Returns
    -------
    Scenario
        A parsed scenario; its ``text`` is the equivalent scenario TOML and its
        ``base_dir`` the SSD's folder.

    Raises
    ------
    SSPError
        Naming the file and the element, e.g.
        ``system.ssd: Connection rotor.x_tdb -> tdb.x_r: no connector 'x_r' on tdb``.

    Example
    -------
    >>> from rotorcosim.cosim.ssp import import_ssp                # doctest: +SKIP
    >>> scn = import_ssp("vendor_system.ssd", step=1e-5)           # doctest: +SKIP
    >>> sorted(scn.components)                                     # doctest: +SKIP
    ['controller', 'rotor']
    """
    if builtins not in ("archive", "rebuild"):
        raise ValueError(f"builtins: expected 'archive' or 'rebuild', found {builtins!r}")
    if unmatched not in ("error", "ignore"):
        raise ValueError(f"unmatched: expected 'error' or 'ignore', found {unmatched!r}")
    path = Path(path)
    archive = None
    if path.is_dir():
        ssd = path / SSD_NAME
        origin = str(ssd)
        if not ssd.is_file():
            raise SSPError(str(path), "", f"no {SSD_NAME} in this folder")
    elif not path.exists():
        raise SSPError(str(path), "", "file not found")
    elif path.suffix.lower() == ".ssp" or (path.suffix.lower() != ".ssd"
                                           and zipfile.is_zipfile(path)):
        folder = _extract(path, Path(extract_dir) if extract_dir is not None else None)
        ssd = folder / SSD_NAME
        archive = str(path)
        origin = f"{path}/{SSD_NAME}"
    else:
        ssd = path
        origin = str(path)
    imp = _Importer(ssd, origin, archive=archive, validate=validate, unmatched=unmatched)
    return imp.run(step=step, start_time=start_time, stop_time=stop_time,
                   algorithm=algorithm, builtins=builtins)
