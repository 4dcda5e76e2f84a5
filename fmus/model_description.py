"""``modelDescription.xml`` for a component's FMI 2.0 Co-Simulation FMU (3.0: ``model_description3``)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from .. import __version__
from ..models.component import Component

from .structure import output_dependencies
from .units import parse_unit

__all__ = ["model_description_xml", "VariableLayout", "unit_definitions", "log_categories",
           "substeps_description"]


@dataclass(frozen=True)
class VariableLayout:
    """Real value references: parameters, inputs, outputs, states, discrete states."""

    component: Component

    @property
    def vr_p(self) -> int:
        return 0

    @property
    def vr_u(self) -> int:
        return self.component.n_p

    @property
    def vr_y(self) -> int:
        return self.vr_u + self.component.n_u

    @property
    def vr_x(self) -> int:
        return self.vr_y + self.component.n_y

    @property
    def vr_xd(self) -> int:
        return self.vr_x + self.component.n_x


def _fmt(v: float) -> str:
    return repr(float(v))


def unit_definitions(root, c: Component, extra=None) -> None:
    """``UnitDefinitions`` for every unit the component uses (same in FMI 2.0 and 3.0).

    ``extra`` maps further unit names to :class:`~rotorcosim.fmus.units.UnitInfo`.
    """
    units = dict(extra or {})
    for v in (*c.parameters, *c.inputs, *c.outputs, *c.states, *c.discrete_states):
        if v.unit and v.unit not in units:
            units[v.unit] = parse_unit(v.unit)
    if not units:
        return
    ud = ET.SubElement(root, "UnitDefinitions")
    for name, info in sorted(units.items()):
        u = ET.SubElement(ud, "Unit", {"name": name})
        attrs = {k: str(e) for k, e in info.exponents.items()}
        if info.factor != 1.0:
            attrs["factor"] = _fmt(info.factor)
        ET.SubElement(u, "BaseUnit", attrs)


def log_categories(root) -> None:
    lc = ET.SubElement(root, "LogCategories")
    for name, desc in (("logStatusError", "errors"), ("logStatusWarning", "warnings"),
                       ("logEvents", "events"), ("logAll", "everything")):
        ET.SubElement(lc, "Category", {"name": name, "description": desc})


def substeps_description(component: Component, quiet_substeps: int | None) -> str:
    """The description of the ``n_substeps`` parameter, saying what a quiet step does.

    Example
    -------
    >>> from rotorcosim.models.jeffcott import jeffcott
    >>> substeps_description(jeffcott(), 1)   # no dormant law: no quiet step
    'integrator substeps per communication step'
    """
    text = "integrator substeps per communication step"
    if quiet_substeps and component.f_quiet is not None:
        text += (f"; while every dormant law (contact) stays dormant, {int(quiet_substeps)} "
                 "RK4 step(s) per communication step instead")
    return text


def model_description_xml(component: Component, *, guid: str, model_identifier: str,
                          source_files: list[str], n_substeps: int,
                          default_step: float | None = None,
                          quiet_substeps: int | None = None) -> str:
    """The XML text. ``guid`` may be a placeholder while hashing the content."""
    c = component
    lay = VariableLayout(c)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0",
        "modelName": c.name,
        "guid": guid,
        "description": c.description or c.name,
        "generationTool": f"rotorcosim {__version__}",
        "version": __version__,
        "variableNamingConvention": "structured",
        "numberOfEventIndicators": "0",
    })
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": model_identifier,
        "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "true",
        "maxOutputDerivativeOrder": "1",
        "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false",
    })
    sf = ET.SubElement(cs, "SourceFiles")
    for name in source_files:
        ET.SubElement(sf, "File", {"name": name})

    unit_definitions(root, c)
    log_categories(root)

    de = {"startTime": "0.0"}
    if default_step:
        de["stepSize"] = _fmt(default_step)
    ET.SubElement(root, "DefaultExperiment", de)

    mv = ET.SubElement(root, "ModelVariables")
    index = 0

    def var(name, vr, causality, variability, initial, desc, real_attrs, tag="Real"):
        nonlocal index
        attrs = {"name": name, "valueReference": str(vr), "causality": causality,
                 "variability": variability}
        if initial:
            attrs["initial"] = initial
        if desc:
            attrs["description"] = desc
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        ET.SubElement(sv, tag, {k: v for k, v in real_attrs.items() if v is not None})
        index += 1
        return index

    def real(unit, start=None, lo=None, hi=None, nominal=None):
        d = {"unit": unit or None}
        if start is not None:
            d["start"] = _fmt(start)
        if lo is not None and lo != float("-inf"):
            d["min"] = _fmt(lo)
        if hi is not None and hi != float("inf"):
            d["max"] = _fmt(hi)
        if nominal is not None and nominal != 1.0:
            d["nominal"] = _fmt(nominal)
        return d

    param_index = []
    for k, q in enumerate(c.parameters):
        param_index.append(var(q.name, lay.vr_p + k, "parameter", "tunable" if q.tunable else "fixed", "exact",
            q.description, real(q.unit, q.value, *q.bounds)))
    input_index = []
    for k, i in enumerate(c.inputs):
        input_index.append(var(i.name, lay.vr_u + k, "input", "continuous", None, i.description,
                               real(i.unit, i.start)))
    output_index = []
    for k, o in enumerate(c.outputs):
        output_index.append(var(o.name, lay.vr_y + k, "output", "continuous", "calculated",
                                o.description, real(o.unit)))
    state_index = []
    for k, s in enumerate(c.states):
        state_index.append(var(s.name, lay.vr_x + k, "local", "continuous", "exact", s.description or "state",
            real(s.unit, s.start, nominal=s.nominal)))
    dstate_index = []
    for k, s in enumerate(c.discrete_states):
        dstate_index.append(var(s.name, lay.vr_xd + k, "local", "discrete", "exact",
                                s.description or "discrete state", real(s.unit, s.start)))
    var("n_substeps", 0, "parameter", "fixed", "exact",
        substeps_description(c, quiet_substeps), {"start": str(int(n_substeps)), "min": "1"},
        tag="Integer")

    _model_structure(root, c, input_index, output_index,
                     {"inputs": input_index, "parameters": param_index, "states": state_index,
                      "discrete_states": dstate_index})

    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"



def _model_structure(root, c: Component, input_index, output_index, index_of) -> None:
    """``Outputs`` (direct feedthrough from inputs) and ``InitialUnknowns``.

    The initial value of an output (``initial="calculated"``) depends on the
    inputs, parameters and states (all ``initial="exact"``) that appear in its
    equation; both lists come from the sparsity of ``g``.
    """
    deps = output_dependencies(c)
    ms = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(ms, "Outputs")
    for k, d in enumerate(deps):
        listed = " ".join(str(input_index[j]) for j in d.inputs)
        ET.SubElement(outs, "Unknown", {"index": str(output_index[k]), "dependencies": listed})
    init = ET.SubElement(ms, "InitialUnknowns")
    for k, d in enumerate(deps):
        known = sorted(index_of[kind][j] for kind in index_of for j in getattr(d, kind))
        ET.SubElement(init, "Unknown", {"index": str(output_index[k]),
                                        "dependencies": " ".join(map(str, known))})
