"""Validate an FMU: fmpy's schema/structure validation plus this package's own checks.

Every problem carries the severity it has when ``rotorcosim run`` meets the FMU, and
which check found it (``check`` starts with ``fmpy`` or ``rotorcosim``):

error (``run`` refuses the FMU or fails on it)
    the archive does not open or has no readable ``modelDescription.xml``; not a
    Co-Simulation FMU; an FMI version other than 2.0 or 3.0; FMI 3.0 clocks; no
    binary for this platform; the binary does not instantiate with the model
    description's GUID / instantiation token, initialize and take one step; outputs
    that are not finite (a connected FMU receives NaN).
warning (``run`` goes on; the FMU may still be wrong)
    problems fmpy's validation reports (``run`` reads the model description without
    schema validation, so e.g. an ``InitialUnknowns`` list other than the one fmpy
    expects does not stop it); units that ``UnitDefinitions`` does not declare;
    outputs missing from ``ModelStructure/Outputs`` (``run`` then assumes they depend
    on every input, which can make a false algebraic loop); a state save that does not
    repeat a step bit for bit (``run`` refuses the FMU when iterative coupling or
    adaptive steps would roll it back, see the rollback probe); variables without a
    unit (connections to them are accepted with a note).

Example
-------
>>> from rotorcosim.fmus.validate import check_fmu, validate
>>> validate("missing.fmu")
['missing.fmu: file not found']
>>> print(check_fmu("missing.fmu")[0])
error: missing.fmu: file not found [rotorcosim: archive]
"""

from __future__ import annotations

import math
import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

__all__ = ["Problem", "check_fmu", "validate", "SUPPORTED_FMI_VERSIONS"]

#: FMI versions of Co-Simulation FMUs the master runs
SUPPORTED_FMI_VERSIONS = ("2.0", "3.0")
_PLATFORM_DIR = {"2.0": "linux64", "3.0": "x86_64-linux"}


@dataclass(frozen=True)
class Problem:
    """One finding: its run-time severity, the check that made it and the message."""

    severity: Literal["error", "warning"]
    message: str
    check: str

    @property
    def own(self) -> bool:
        """True for this package's own checks, False for fmpy's validation."""
        return self.check.startswith("rotorcosim")

    def __str__(self) -> str:
        return f"{self.severity}: {self.message} [{self.check}]"


def validate(path, *, simulate_step: float | None = None) -> list[str]:
    """The problems ``run`` would stop on, as ``"<path>: <message>"`` (empty when none)."""
    return [p.message for p in check_fmu(path, simulate_step=simulate_step)
            if p.severity == "error"]


def check_fmu(path, *, simulate_step: float | None = None) -> list[Problem]:
    """Every problem found, errors first, each with its run-time severity."""
    path = Path(path)
    name = str(path)
    found: list[Problem] = []

    def add(severity, message, check):
        found.append(Problem(severity, f"{name}: {message}", check))

    md = _read(path, add)
    if md is None:
        return found
    _static_checks(path, md, add)
    if not any(p.severity == "error" for p in found):
        found += [Problem(s, f"{name}: {m}", c) for s, m, c in _run_checks(path, md, simulate_step)]
    return sorted(found, key=lambda p: p.severity != "error")


def _read(path: Path, add):
    """The model description, or None after reporting why it cannot be read."""
    import fmpy
    from fmpy.validation import validate_fmu

    if not path.exists():
        add("error", "file not found", "rotorcosim: archive")
        return None
    if not zipfile.is_zipfile(path):
        add("error", "not a zip archive (an FMU is a zip file)", "rotorcosim: archive")
        return None
    try:
        md = fmpy.read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises on unreadable XML
        add("error", f"model description could not be read: {exc}", "rotorcosim: archive")
        return None
    try:
        fmpy_problems = validate_fmu(str(path))
    except Exception as exc:  # pragma: no cover - validate_fmu catches its own errors
        fmpy_problems = [str(exc)]
    for p in fmpy_problems:
        add("warning", p, "fmpy.validation")
    return md


def _static_checks(path: Path, md, add) -> None:
    if md.fmiVersion not in SUPPORTED_FMI_VERSIONS:
        add("error", f"FMI {md.fmiVersion}: expected one of {list(SUPPORTED_FMI_VERSIONS)}",
            "rotorcosim: version")
        return
    if md.coSimulation is None:
        add("error", "not a Co-Simulation FMU (Model Exchange only)", "rotorcosim: interface")
        return
    clocks = [v.name for v in md.modelVariables if v.type == "Clock"]
    if clocks:
        add("error", f"FMI 3.0 clocks are not supported (clock variables {clocks})",
            "rotorcosim: clocks")
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    mid = md.coSimulation.modelIdentifier
    so = f"binaries/{_PLATFORM_DIR[md.fmiVersion]}/{mid}.so"
    if so not in names:
        add("error", f"no binary {so}", "rotorcosim: binary")
    declared = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        if v.unit and v.unit not in declared:
            add("warning", f"variable {v.name}: unit {v.unit!r} is not in UnitDefinitions",
                "rotorcosim: units")
    listed = {u.variable.name for u in md.outputs}
    for v in md.modelVariables:
        if v.causality == "output" and v.name not in listed:
            add("warning", f"output {v.name} missing from ModelStructure/Outputs (taken as "
                           "depending on every input)", "rotorcosim: model structure")
    unitless = [v.name for v in md.modelVariables
                if v.causality in ("input", "output") and v.type in ("Real", "Float64", "Float32")
                and not (v.unit or (v.declaredType is not None and v.declaredType.unit))]
    if unitless:
        add("warning", f"{len(unitless)} input/output variable(s) declare no unit "
                       f"({', '.join(unitless[:6])}{', ...' if len(unitless) > 6 else ''}): "
                       "connections to them are accepted without a unit check, with a note",
            "rotorcosim: units")


def _run_checks(path, md, step) -> list[tuple[str, str, str]]:
    """Instantiate, initialize, step, and roll back once (FMI 2.0 or 3.0)."""
    from fmpy import extract

    problems: list[tuple[str, str, str]] = []
    outputs = [v for v in md.modelVariables
               if v.causality == "output" and v.type in ("Real", "Float64")]
    vrs = [v.valueReference for v in outputs]
    if step is None:
        de = md.defaultExperiment
        step = float(de.stepSize) if de is not None and de.stepSize else 1e-5
    unzip = extract(str(path))
    fmu = None
    check = "rotorcosim: instantiate and step"
    try:
        fmu, get = _instance(md, unzip)
        y0 = get(vrs)
        bad = [v.name for v, y in zip(outputs, y0) if not math.isfinite(y)]
        if bad:
            problems.append(("error", f"initial outputs not finite: {bad}", check))
        if md.coSimulation.canGetAndSetFMUstate:
            y1, y2 = _rollback(fmu, md, get, vrs, step)
            if list(y1) != list(y2):
                problems.append(("warning", "get/set FMU state does not reproduce a step bit for "
                                            "bit (run refuses this FMU under iterative coupling or "
                                            "adaptive steps)", "rotorcosim: state rollback"))
        else:
            fmu.doStep(0.0, step)
            y1 = get(vrs)
        bad = [v.name for v, y in zip(outputs, y1) if not math.isfinite(y)]
        if bad:
            problems.append(("error", f"outputs not finite after one step of {step} s: {bad}",
                             check))
        fmu.terminate()
    except Exception as exc:
        problems.append(("error", f"instantiate/initialize/step failed: {exc}", check))
    finally:
        if fmu is not None:
            try:
                fmu.freeInstance()
            except Exception:
                pass
        shutil.rmtree(unzip, ignore_errors=True)
    return problems


def _instance(md, unzip):
    """An initialized fmpy slave of either FMI version and its Real/Float64 getter."""
    mid = md.coSimulation.modelIdentifier
    if md.fmiVersion == "3.0":
        from fmpy.fmi3 import FMU3Slave

        fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzip, modelIdentifier=mid,
                        instanceName="validate")
        fmu.instantiate()
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        return fmu, lambda vrs: fmu.getFloat64(vrs) if vrs else []
    from fmpy.fmi2 import FMU2Slave

    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier=mid,
                    instanceName="validate")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, lambda vrs: fmu.getReal(vrs) if vrs else []


def _rollback(fmu, md, get, vrs, step):
    """Outputs after one step, and after restoring the state and taking it again.

    The Real inputs are first moved off their start values by 1e-6 (relative), so that
    state the FMU hides changes over the step and a save that misses it shows.
    """
    v3 = md.fmiVersion == "3.0"
    inputs = [v for v in md.modelVariables
              if v.causality == "input" and v.type in ("Real", "Float64") and v.derivative is None]
    if inputs:
        values = []
        for v in inputs:
            start = float(v.start) if v.start is not None else 0.0
            values.append(start + 1e-6 * (1.0 + abs(start)))
        (fmu.setFloat64 if v3 else fmu.setReal)([v.valueReference for v in inputs], values)
    s = fmu.getFMUState() if v3 else fmu.getFMUstate()
    fmu.doStep(0.0, step)
    y1 = get(vrs)
    (fmu.setFMUState if v3 else fmu.setFMUstate)(s)
    fmu.doStep(0.0, step)
    y2 = get(vrs)
    (fmu.freeFMUState if v3 else fmu.freeFMUstate)(s)
    return y1, y2
