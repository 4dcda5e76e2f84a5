"""FMI 3.0 Co-Simulation FMUs in the master, next to FMI 2.0 ones.

The package's own FMI 3.0 export (tests/fmus/test_fmi3_export.py) is the FMI 3.0 FMU
here: its numerics are those of the FMI 2.0 build, so a system in which some
components are FMI 3.0 must give the FMI 2.0 system's results bit for bit, in the Python
loop and in the compiled loop (through the FMI 2.0-shaped shim) -- through
fmi3SetFloat64/GetFloat64/DoStep, the der(u) input-derivative variables (Fig. 9 uses
first-order extrapolation), the FMI 3.0 state functions (iterative coupling rolls back)
and Int32 parameters.
"""

from __future__ import annotations

import re
import zipfile
from importlib import resources

import numpy as np
import pytest

from rotorcosim.cosim.run import run_scenario
from rotorcosim.cosim.scenario import ScenarioError
from rotorcosim.fmus import build_fmu
from rotorcosim.models.registry import builtin_component


def _fig9(stop=0.02, *, fmi3=("rotor", "tdb"), extra=""):
    """The builtin fig9 scenario, shortened, with some builtins built as FMI 3.0."""
    text = resources.files("rotorcosim.studies").joinpath("scenarios/fig9.toml").read_text()
    text, n = re.subn(r"(?m)^stop_time = .*$", f"stop_time = {stop}{extra}", text)
    assert n == 1
    text = re.sub(r"(?ms)^\[\[events\]\]\n.*?(?=^\[)", "", text)
    text = re.sub(r"(?ms)^\[summary\]\n.*?(?=^\[|\Z)", "", text)
    for name in fmi3:
        text, n = re.subn(rf"(?ms)(^\[components\.{name}\]\n.*?^build = \{{ )",
                          r"\1fmi_version = 3, ", text)
        assert n == 1, name
    return text


def _run(tmp_path, text, tag, **kw):
    path = tmp_path / f"{tag}.toml"
    path.write_text(text)
    res = run_scenario(path, out_dir=tmp_path / tag, quiet=True, plots=False, **kw)
    assert not res.partial, res.error
    return res


def _same(a, b):
    assert a.results.names == b.results.names
    np.testing.assert_array_equal(a.results.time, b.results.time)
    for name in a.results.names:
        np.testing.assert_array_equal(a.results[name], b.results[name], err_msg=name)


@pytest.fixture(scope="module")
def fmi2_runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmi2")
    return {e: _run(d, _fig9(fmi3=()), f"fmi2_{e}", engine=e) for e in ("python", "compiled")}


@pytest.mark.slow
def test_mixed_fmi2_fmi3_system_equals_its_fmi2_twin_in_both_engines(fmi2_runs, tmp_path):
    assert fmi2_runs["compiled"].results.metadata["engine"] == "compiled"
    for engine in ("python", "compiled"):
        mixed = _run(tmp_path, _fig9(), f"mixed_{engine}", engine=engine)
        meta = mixed.results.metadata
        assert meta["engine"] == engine and meta["notes"] == []
        assert [meta["fmus"][n]["fmi_version"] for n in ("rotor", "amb", "tdb")] == [
            "3.0", "2.0", "3.0"]
        _same(mixed, fmi2_runs[engine])
        _same(mixed, fmi2_runs["python"])
    assert np.max(np.abs(mixed.results["tdb.fx"])) > 100.0  # the rotor hits the TDB
    # the default engine is the compiled loop for FMI 3.0 components too
    assert _run(tmp_path, _fig9(), "mixed_default").results.metadata["engine"] == "compiled"


def test_fmi3_without_input_derivatives_holds_its_inputs_in_the_compiled_loop(tmp_path):
    """An FMI 3.0 FMU whose inputs have no der() variables: zero-order hold, with the note,
    in both engines alike."""
    src = build_fmu(builtin_component("rotor", ), fmi_version=3, n_substeps=4)
    plain = tmp_path / "rotor_noder.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(plain, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(r'(<Float64 name="der\([a-z_]+\)"[^>]*?) derivative="\d+"',
                              r"\1", data.decode()).encode()
            zout.writestr(item, data)
    text = _fig9(0.004, fmi3=()).replace('fmu = "builtin:rotor"', f'fmu = "{plain}"', 1)
    text = text.replace("build = { n_substeps = 4 }\n", "", 1)
    runs = [_run(tmp_path, text, f"noder_{e}", engine=e) for e in ("python", "compiled")]
    for r in runs:
        assert any("component rotor does not declare canInterpolateInputs" in n
                   for n in r.results.metadata["notes"])
    _same(runs[0], runs[1])


def test_iterative_coupling_rolls_fmi3_components_back_like_fmi2(tmp_path):
    extra = '\ncoupling = "fixed-point"'
    two = _run(tmp_path, _fig9(0.004, fmi3=(), extra=extra), "it2")
    three = _run(tmp_path, _fig9(0.004, extra=extra), "it3")
    assert three.results.metadata["statistics"]["rollbacks"] > 0  # and the probe passed
    _same(three, two)


def test_fmi3_int32_parameter_and_unit_and_causality_checks(tmp_path):
    # n_substeps is an Int32 parameter of the FMI 3.0 export: set from the scenario
    text = _fig9(0.004, fmi3=("rotor",)).replace(
        "parameters = { unbalance_eccentricity = 1.5e-4, speed = 1000.0 }",
        "parameters = { unbalance_eccentricity = 1.5e-4, speed = 1000.0, n_substeps = 4 }", 1)
    text = text.replace("build = { fmi_version = 3, n_substeps = 4 }",
                        "build = { fmi_version = 3, n_substeps = 9 }", 1)
    _same(_run(tmp_path, text, "int32"), _run(tmp_path, _fig9(0.004, fmi3=()), "int32_ref"))
    # units and causalities of an FMI 3.0 component are checked as for FMI 2.0
    bad_unit = _fig9(0.004).replace('to = "amb.x_r"', 'to = "amb.angle"', 1)
    bad_unit = bad_unit.replace('from = "rotor.angle"\nto = "amb.angle"',
                                'from = "rotor.angle"\nto = "amb.x_r"', 1)
    with pytest.raises(ScenarioError, match="unit 'm' does not match 'rad'"):
        _run(tmp_path, bad_unit, "unit")
    bad_causality = _fig9(0.004).replace('from = "rotor.x_amb"', 'from = "rotor.fx_amb"', 1)
    with pytest.raises(ScenarioError, match="rotor.fx_amb has causality 'input', expected "
                                            "'output'"):
        _run(tmp_path, bad_causality, "causality")


def test_fmi3_clocks_are_refused_with_a_one_line_error(tmp_path):
    src = build_fmu(builtin_component("jeffcott"), fmi_version=3)
    clocked = tmp_path / "clocked.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(clocked, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.decode().replace(
                    "</ModelVariables>", '  <Clock name="tick" valueReference="999" '
                    'causality="input" variability="discrete" intervalVariability="constant" '
                    'intervalDecimal="0.001"/>\n  </ModelVariables>').encode()
            zout.writestr(item, data)
    path = tmp_path / "clock.toml"
    path.write_text(f'name = "clock"\n[experiment]\nstop_time = 0.001\nstep = 1e-4\n'
                    f'[components.rotor]\nfmu = "{clocked}"\n')
    with pytest.raises(ScenarioError) as err:
        run_scenario(path, out_dir=tmp_path / "out", quiet=True, plots=False)
    text = str(err.value)
    assert "\n" not in text
    assert "FMI 3.0 clocks are not supported; the FMU declares clock variable(s) ['tick']" in text
