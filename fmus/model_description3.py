"""``modelDescription.xml`` for a component's FMI 3.0 Co-Simulation FMU.

The variables are those of the FMI 2.0 model description (same names, units,
causalities and, for the Float64 variables, the same value references), plus
what FMI 3.0 asks for or does differently:

- ``time``, the independent variable (value reference ``n_real + 1``);
- ``n_substeps`` as an ``Int32`` parameter (value reference ``n_real``; FMI 3.0
  value references are unique across types);
- ``der(u)`` for every input ``u``: a Float64 input with ``derivative`` = the
  input's value reference, the first-order input derivative that FMI 2.0 sets
  with ``fmi2SetRealInputDerivatives`` (value references from ``n_real + 2``);
- ``ModelStructure`` as ``Output`` / ``InitialUnknown`` elements whose
  dependencies are value references.

Example
-------
>>> from rotorcosim.models.jeffcott import jeffcott
>>> xml = model_description_xml3(jeffcott(), token="{x}", model_identifier="jeffcott",
...                              n_substeps=10)
>>> 'fmiVersion="3.0"' in xml and 'name="der(fx)"' in xml
True
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import replace

from .. import __version__
from ..models.component import Component
from .model_description import (VariableLayout, _fmt, log_categories, substeps_description,
                                unit_definitions)
from .structure import output_dependencies
from .units import parse_unit

__all__ = ["model_description_xml3", "derivative_unit", "build_description_xml"]


def derivative_unit(unit: str) -> str:
    """The unit of ``der(v)`` for a variable in ``unit``: ``m`` -> ``m/s``, ``m/s`` -> ``m/s2``."""
    if unit in ("", "1", "-"):
        return "1/s"
    if "/" not in unit:
        return f"{unit}/s"
    num, den = unit.split("/")
    m = re.fullmatch(r"s\^?(\d+)", den)
    if den == "s":
        return f"{num}/s2"
    if m:
        return f"{num}/s{int(m.group(1)) + 1}"
    return f"{num}/{den}.s"


def _derivative_unit_info(unit: str):
    info = parse_unit(unit)
    exps = dict(info.exponents)
    exps["s"] = exps.get("s", 0) - 1
    return replace(info, name=derivative_unit(unit), exponents={k: e for k, e in exps.items() if e})


def _float64(mv, name, vr, causality, variability, *, initial=None, desc="", unit="", start=None,
             lo=None, hi=None, nominal=None, derivative=None):
    attrs = {"name": name, "valueReference": str(vr), "causality": causality,
             "variability": variability}
    if desc:
        attrs["description"] = desc
    if initial:
        attrs["initial"] = initial
    if unit:
        attrs["unit"] = unit
    if lo is not None and lo != float("-inf"):
        attrs["min"] = _fmt(lo)
    if hi is not None and hi != float("inf"):
        attrs["max"] = _fmt(hi)
    if nominal is not None and nominal != 1.0:
        attrs["nominal"] = _fmt(nominal)
    if start is not None:
        attrs["start"] = _fmt(start)
    if derivative is not None:
        attrs["derivative"] = str(derivative)
    ET.SubElement(mv, "Float64", attrs)


def _variables(root, c: Component, n_substeps: int, quiet_substeps: int | None) -> None:
    lay = VariableLayout(c)
    n_real = lay.vr_xd + c.n_xd
    mv = ET.SubElement(root, "ModelVariables")
    _float64(mv, "time", n_real + 1, "independent", "continuous", desc="simulation time", unit="s")
    for k, q in enumerate(c.parameters):
        _float64(mv, q.name, lay.vr_p + k, "parameter", "tunable" if q.tunable else "fixed",
                 desc=q.description, unit=q.unit, start=q.value, lo=q.bounds[0], hi=q.bounds[1])
    for k, i in enumerate(c.inputs):
        _float64(mv, i.name, lay.vr_u + k, "input", "continuous", desc=i.description, unit=i.unit,
                 start=i.start)
    for k, i in enumerate(c.inputs):
        _float64(mv, f"der({i.name})", n_real + 2 + k, "input", "continuous",
                 desc=f"time derivative of {i.name} (input extrapolation over a step)",
                 unit=derivative_unit(i.unit), start=0.0, derivative=lay.vr_u + k)
    for k, o in enumerate(c.outputs):
        _float64(mv, o.name, lay.vr_y + k, "output", "continuous", initial="calculated",
                 desc=o.description, unit=o.unit)
    for k, s in enumerate(c.states):
        _float64(mv, s.name, lay.vr_x + k, "local", "continuous", initial="exact",
                 desc=s.description or "state", unit=s.unit, start=s.start, nominal=s.nominal)
    for k, s in enumerate(c.discrete_states):
        _float64(mv, s.name, lay.vr_xd + k, "local", "discrete", initial="exact",
                 desc=s.description or "discrete state", unit=s.unit, start=s.start)
    ET.SubElement(mv, "Int32", {"name": "n_substeps", "valueReference": str(n_real),
                                "causality": "parameter", "variability": "fixed",
                                "description": substeps_description(c, quiet_substeps),
                                "min": "1", "start": str(int(n_substeps))})


def _model_structure(root, c: Component) -> None:
    lay = VariableLayout(c)
    base = {"inputs": lay.vr_u, "parameters": lay.vr_p, "states": lay.vr_x,
            "discrete_states": lay.vr_xd}
    ms = ET.SubElement(root, "ModelStructure")
    deps = output_dependencies(c)
    for k, d in enumerate(deps):
        ET.SubElement(ms, "Output", {"valueReference": str(lay.vr_y + k),
                                     "dependencies": " ".join(str(lay.vr_u + j) for j in d.inputs)})
    for k, d in enumerate(deps):
        known = sorted(base[kind] + j for kind in base for j in getattr(d, kind))
        ET.SubElement(ms, "InitialUnknown", {"valueReference": str(lay.vr_y + k),
                                             "dependencies": " ".join(map(str, known))})


def model_description_xml3(component: Component, *, token: str, model_identifier: str,
                           n_substeps: int, default_step: float | None = None,
                           quiet_substeps: int | None = None) -> str:
    """The XML text; ``token`` (the instantiation token) may be a placeholder while hashing."""
    c = component
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0",
        "modelName": c.name,
        "instantiationToken": token,
        "description": c.description or c.name,
        "generationTool": f"rotorcosim {__version__}",
        "version": __version__,
        "variableNamingConvention": "structured",
    })
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier,
        "needsExecutionTool": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "false",
        "providesAdjointDerivatives": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "maxOutputDerivativeOrder": "1",
        "providesIntermediateUpdate": "false",
        "mightReturnEarlyFromDoStep": "false",
        "hasEventMode": "false",
    })
    extra = {"s": parse_unit("s")}
    for i in c.inputs:
        info = _derivative_unit_info(i.unit)
        extra[info.name] = info
    unit_definitions(root, c, extra)
    log_categories(root)
    de = {"startTime": "0.0"}
    if default_step:
        de["stepSize"] = _fmt(default_step)
    ET.SubElement(root, "DefaultExperiment", de)
    _variables(root, c, n_substeps, quiet_substeps)
    _model_structure(root, c)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def build_description_xml(model_identifier: str, sources: list[str]) -> str:
    """``sources/buildDescription.xml``: how another tool compiles the FMU's sources."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    bc = ET.SubElement(root, "BuildConfiguration", {"modelIdentifier": model_identifier})
    sfs = ET.SubElement(bc, "SourceFileSet", {"language": "C99"})
    for name in sources:
        ET.SubElement(sfs, "SourceFile", {"name": name})
    ET.SubElement(bc, "Library", {"name": "m"})
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
