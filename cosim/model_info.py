"""What an FMU's model description declares, as the master needs it.

:func:`read_model_info` reads ``modelDescription.xml`` (through fmpy) into a
:class:`ModelInfo` of :class:`VariableInfo` entries: causality, variability,
unit, start value, value reference, direct-feedthrough dependencies and the
co-simulation capabilities; :func:`file_sha256` identifies an FMU file.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

__all__ = ["VariableInfo", "ModelInfo", "read_model_info", "file_sha256"]


def file_sha256(path: str | Path) -> str:
    """Hex SHA-256 of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


# ---------------------------------------------------------------------------
# variable descriptions


@dataclass(frozen=True)
class VariableInfo:
    """One scalar variable as declared in a modelDescription (or by a mock)."""

    name: str
    value_reference: int
    type: str = "Real"
    causality: str = "local"
    variability: str = "continuous"
    unit: str = ""
    start: float | None = None
    initial: str | None = None
    min: float | None = None
    max: float | None = None
    description: str = ""


@dataclass(frozen=True)
class ModelInfo:
    """What the master needs to know about a slave before instantiating it.

    ``output_dependencies`` maps each output to the inputs it depends on
    *directly* (FMI ``ModelStructure/Outputs`` ``dependencies``); ``None``
    means not declared, which FMI says must be read as "all inputs".
    """

    model_name: str
    fmi_version: str
    guid: str
    variables: Mapping[str, VariableInfo]
    output_dependencies: Mapping[str, tuple[str, ...] | None]
    can_get_and_set_state: bool = False
    model_identifier: str = ""
    source: str = ""
    file_hash: str | None = None
    #: FMI 3.0: value reference of each input's ``der(input)`` variable (the variable
    #: whose ``derivative`` attribute names it); FMI 2.0 uses fmi2SetRealInputDerivatives
    input_derivatives: Mapping[int, int] = field(default_factory=dict)
    #: FMI 2.0 ``canInterpolateInputs``; FMI 3.0: every input has a ``der(input)``
    can_interpolate_inputs: bool = False

    def inputs(self) -> list[str]:
        return [v.name for v in self.variables.values() if v.causality == "input"]

    def outputs(self) -> list[str]:
        return [v.name for v in self.variables.values() if v.causality == "output"]

    def feedthrough(self, output: str) -> tuple[str, ...]:
        """Inputs that ``output`` depends on directly."""
        deps = self.output_dependencies.get(output, ())
        if deps is None:
            return tuple(self.inputs())
        return deps


def _float_or_none(s) -> float | None:
    if s is None:
        return None
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


def read_model_info(path: str | Path) -> ModelInfo:
    """Read the variables and output dependencies of an FMU file.

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ValueError
        The file is not an FMU, or not a Co-Simulation FMU.
    """
    from fmpy import read_model_description

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: FMU file not found")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises plain Exception on bad archives
        raise ValueError(f"{path}: not a readable FMU ({exc})") from None
    if md.coSimulation is None:
        raise ValueError(f"{path}: expected a Co-Simulation FMU, found Model Exchange only")
    clocks = [v.name for v in md.modelVariables if v.type == "Clock"]
    if clocks:
        raise ValueError(f"{path}: FMI 3.0 clocks are not supported; the FMU declares clock "
                         f"variable(s) {clocks}")
    variables: dict[str, VariableInfo] = {}
    for v in md.modelVariables:
        unit = v.unit
        if unit is None and v.declaredType is not None:
            unit = v.declaredType.unit
        vtype = "Real" if v.type == "Float64" else v.type  # FMI 3.0 Float64 is FMI 2.0 Real
        variables[v.name] = VariableInfo(
            name=v.name, value_reference=int(v.valueReference), type=vtype,
            causality=v.causality or "local", variability=v.variability or "continuous",
            unit=unit or "", start=_float_or_none(v.start), initial=v.initial,
            min=_float_or_none(v.min), max=_float_or_none(v.max),
            description=v.description or "",
        )
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    deps: dict[str, tuple[str, ...] | None] = {}
    for u in md.outputs:
        if u.dependencies is None:
            deps[u.variable.name] = None
        else:
            deps[u.variable.name] = tuple(d.name for d in u.dependencies if d.name in inputs)
    for name, v in variables.items():  # outputs missing from ModelStructure
        if v.causality == "output" and name not in deps:
            deps[name] = None
    guid = md.guid if md.fmiVersion.startswith("2") else (md.instantiationToken or "")
    ders = {int(v.derivative.valueReference): int(v.valueReference) for v in md.modelVariables
            if v.causality == "input" and v.derivative is not None}
    if md.fmiVersion.startswith("2"):
        interpolates = bool(md.coSimulation.canInterpolateInputs)
    else:
        real_inputs = [int(v.valueReference) for v in md.modelVariables
                       if v.causality == "input" and v.type == "Float64" and v.derivative is None]
        interpolates = bool(real_inputs) and all(vr in ders for vr in real_inputs)
    return ModelInfo(
        model_name=md.modelName or "", fmi_version=md.fmiVersion, guid=guid or "",
        variables=variables, output_dependencies=deps,
        can_get_and_set_state=bool(md.coSimulation.canGetAndSetFMUstate),
        model_identifier=md.coSimulation.modelIdentifier or "",
        source=str(path), file_hash=file_sha256(path),
        input_derivatives=ders, can_interpolate_inputs=interpolates,
    )


# ---------------------------------------------------------------------------
# errors
