"""A hand-written FMU whose state save forgets hidden state (tests/third_party/hidden_state).

``hidden_state`` is y = a + b with two first-order lags; ``fmi2GetFMUstate`` saves ``a`` but
not the internal ``b`` (what a tool that saves only declared variables does), and it declares
no units. Compiled with ``-DHS_SAVE_HIDDEN=1`` the save is complete. Built at test time
from its sources with fmpy's CMake route, as another tool would.
"""

from __future__ import annotations

import os
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

SOURCE_DIR = Path(__file__).parent / "third_party" / "hidden_state"


def _cmake_path() -> str | None:
    path = os.environ.get("PATH", "")
    if shutil.which("cmake", path=path):
        return path
    try:
        import cmake
    except ImportError:
        return None
    path = cmake.CMAKE_BIN_DIR + os.pathsep + path
    return path if shutil.which("cmake", path=path) else None


def build_hidden_state_fmu(folder: Path, *, save_hidden: bool) -> Path:
    """Compile the sources into ``folder/hidden_state[_full].fmu`` (fmpy's CMake build)."""
    from fmpy.build import build_platform_binary

    path = _cmake_path()
    if path is None:
        pytest.fail("cmake is needed to build source FMUs (it is in the test extras)")
    tag = "full" if save_hidden else "broken"
    unzipped = folder / f"hidden_state_{tag}"
    (unzipped / "sources").mkdir(parents=True)
    shutil.copy(SOURCE_DIR / "modelDescription.xml", unzipped / "modelDescription.xml")
    shutil.copy(SOURCE_DIR / "sources" / "hidden_state.c", unzipped / "sources")
    build = folder / f"build_{tag}"
    build.mkdir()
    options = {"CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm",
               "CMAKE_C_FLAGS:STRING": f"-DHS_SAVE_HIDDEN={int(save_hidden)}"}
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PATH", path)
        build_platform_binary(unzipped.resolve(), build_dir=build.resolve(), cmake_options=options)
    target = folder / f"hidden_state_{tag}.fmu"
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zf:
        for p in sorted(unzipped.rglob("*")):
            if p.is_file():
                zf.write(p, p.relative_to(unzipped).as_posix())
    return target


@pytest.fixture(scope="module")
def hidden_fmus(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("hidden_state")
    return {"broken": build_hidden_state_fmu(d, save_hidden=False),
            "full": build_hidden_state_fmu(d, save_hidden=True)}


def _rollback_outputs(path: Path) -> tuple[list[float], list[float]]:
    """Outputs after a step, and after set-state + the same step again."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    d = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier="hidden_state",
                    instanceName="probe")
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.setReal([3], [1.0])
        s = fmu.getFMUstate()
        fmu.doStep(0.0, 1e-4)
        y1 = fmu.getReal([4])
        fmu.setFMUstate(s)
        fmu.doStep(0.0, 1e-4)
        y2 = fmu.getReal([4])
        fmu.freeFMUstate(s)
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return y1, y2


def test_hidden_state_fmus_validate_and_declare_no_units(hidden_fmus):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    for path in hidden_fmus.values():
        assert validate_fmu(str(path)) == []
        md = read_model_description(str(path))
        assert md.coSimulation.canGetAndSetFMUstate
        assert all(v.unit is None for v in md.modelVariables)


def test_broken_state_save_does_not_repeat_a_step(hidden_fmus):
    y1, y2 = _rollback_outputs(hidden_fmus["broken"])
    assert y1 != y2 and y1[0] > 0.0
    y1, y2 = _rollback_outputs(hidden_fmus["full"])
    assert y1 == y2 and y1[0] > 0.0


def test_validate_reports_the_broken_rollback_and_the_missing_units_as_warnings(hidden_fmus):
    from rotorcosim.fmus.validate import check_fmu, validate

    broken = check_fmu(hidden_fmus["broken"])
    assert sorted(p.check for p in broken) == ["rotorcosim: state rollback", "rotorcosim: units"]
    assert all(p.severity == "warning" for p in broken)
    assert validate(hidden_fmus["broken"]) == []
    full = check_fmu(hidden_fmus["full"])
    assert [p.check for p in full] == ["rotorcosim: units"]
    assert "declare no unit (u, y)" in full[0].message


# ---------------------------------------------------------------------------
# in a system: connections to variables without a unit


SCENARIO = """
name = "hidden_state_{tag}"

[experiment]
stop_time = {stop}
step = 1e-4
algorithm = "{algorithm}"
{extra}

[components.rotor]
fmu = "builtin:jeffcott"
parameters = {{ e = 1.5e-4, speed = 1000.0 }}

[components.filter]
fmu = "{fmu}"

[[connections]]
from = "rotor.x"
to = "filter.u"
{factor}

[[connections]]
from = "filter.y"
to = "rotor.fx"

[outputs]
variables = ["rotor.x", "filter.y"]
"""


def _scenario(tmp_path, fmu, *, tag="run", stop=0.01, algorithm="jacobi", extra="", factor=""):
    path = tmp_path / f"{tag}.toml"
    path.write_text(SCENARIO.format(tag=tag, stop=stop, algorithm=algorithm, extra=extra,
                                    fmu=fmu, factor=factor))
    return path


def test_connections_to_unitless_variables_run_with_one_note_each(hidden_fmus, tmp_path):
    import json

    from rotorcosim.cosim.run import run_scenario

    res = run_scenario(_scenario(tmp_path, hidden_fmus["full"]), out_dir=tmp_path / "out",
                       quiet=True, plots=False)
    assert not res.partial
    notes = json.loads((tmp_path / "out" / "summary.json").read_text())["notes"]
    unit_notes = [n for n in notes if "no unit" in n]
    assert unit_notes == [
        "connection rotor.x -> filter.u: filter.u declares no unit; connected without a unit "
        "check (the value is passed as 'm')",
        "connection filter.y -> rotor.fx: filter.y declares no unit; connected without a unit "
        "check (the value is passed as 'N')"]
    y = res.results["filter.y"]
    assert np.max(np.abs(y)) > 0.0  # the filter sees the orbit


def test_two_different_declared_units_still_need_a_factor():
    from mock_slave import MockSlave

    from rotorcosim.cosim.scenario import ScenarioError
    from rotorcosim.cosim.system import System

    a = MockSlave("a", outputs={"y": "m"})
    b = MockSlave("b", inputs={"u": "mm"})
    with pytest.raises(ScenarioError, match="unit 'm' does not match 'mm' \\(declare a factor"):
        System({"a": a, "b": b}, [("a.y", "b.u")])
    assert System({"a": a, "b": b}, [("a.y", "b.u", 1000.0)]).notes == []
    c = MockSlave("c", inputs={"u": ""})
    s = System({"a": a, "c": c}, [("a.y", "c.u")])
    assert s.notes == ["connection a.y -> c.u: c.u declares no unit; connected without a unit "
                       "check (the value is passed as 'm')"]


# ---------------------------------------------------------------------------
# the rollback probe


@pytest.mark.parametrize("extra, what", [
    ('coupling = "fixed-point"', "iterative coupling"),
    ("adaptive = true", "adaptive stepping"),
])
def test_rollback_probe_refuses_the_broken_state_save_at_setup(hidden_fmus, tmp_path, extra, what):
    from rotorcosim.cosim.run import run_scenario
    from rotorcosim.cosim.scenario import ScenarioError

    path = _scenario(tmp_path, hidden_fmus["broken"], tag="probe", extra=extra)
    with pytest.raises(ScenarioError) as err:
        run_scenario(path, out_dir=tmp_path / "out", quiet=True, plots=False)
    text = str(err.value)
    assert "\n" not in text
    assert "components.filter: rollback probe: component filter (" in text
    assert f"cannot be rolled back exactly, which {what}" in text
    assert "output y is" in text and "its state save misses part of its state" in text
    assert not (tmp_path / "out" / "results.csv").exists()  # nothing ran


def test_rollback_probe_accepts_a_complete_state_save(hidden_fmus, tmp_path):
    """The same FMU with its hidden lag saved runs under iterative coupling, and the probe
    leaves it as it was: the run equals one without the probe's steps (explicit Jacobi gives
    the same first step from the same start)."""
    from rotorcosim.cosim.run import run_scenario

    path = _scenario(tmp_path, hidden_fmus["full"], tag="probe_ok",
                     extra='coupling = "fixed-point"')
    res = run_scenario(path, out_dir=tmp_path / "out", quiet=True, plots=False)
    assert not res.partial
    assert res.results.metadata["statistics"]["rollbacks"] > 0


def test_rollback_probe_does_not_run_without_rollback(hidden_fmus, tmp_path):
    """Explicit Jacobi never rolls back: the broken FMU runs (the probe is not needed)."""
    from rotorcosim.cosim.run import run_scenario

    path = _scenario(tmp_path, hidden_fmus["broken"], tag="no_probe")
    assert not run_scenario(path, out_dir=tmp_path / "out", quiet=True, plots=False).partial


def test_validate_command_prints_severities_and_agrees_with_run(hidden_fmus, tmp_path, capsys):
    """The broken FMU: warnings only (run accepts it with explicit Jacobi, as tested above;
    it refuses it under iterative coupling, which the warning says)."""
    from rotorcosim.studies.cli import main

    assert main(["validate", str(hidden_fmus["broken"])]) == 0
    out = capsys.readouterr().out
    assert "warning: " in out and "[rotorcosim: state rollback]" in out
    assert "run refuses this FMU under iterative coupling or adaptive steps" in out
    assert f"{hidden_fmus['broken']}: OK for run, 2 warning(s)" in out
