"""FMI 3.0 Co-Simulation export of the builtin components (``build_fmu(..., fmi_version=3)``).

The FMI 3.0 FMU shares the numerics of the FMI 2.0 one, so driven the same way the two
give the same numbers bit for bit; fmpy validates every builtin's FMI 3.0 export
(schema, variables, ModelStructure, buildDescription.xml) and runs it.
"""

import shutil
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.model_description import read_build_description
from fmpy.validation import validate_fmu

from rotorcosim.fmus import BuildError, build_fmu
from rotorcosim.fmus.model_description3 import derivative_unit
from rotorcosim.models.registry import builtin_component, builtin_names


@pytest.mark.slow
@pytest.mark.parametrize("name", builtin_names())
def test_builtin_fmi3_export_validates(name):
    c = builtin_component(name)
    path = build_fmu(c, fmi_version=3)
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.fmiVersion == "3.0" and md.coSimulation.maxOutputDerivativeOrder == 1
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    v = {x.name: x for x in md.modelVariables}
    md2 = read_model_description(str(build_fmu(c)))
    for x2 in md2.modelVariables:  # same names, causalities, units; Real -> Float64
        x3 = v[x2.name]
        assert (x3.causality, x3.variability, x3.unit) == (x2.causality, x2.variability, x2.unit)
        assert x3.type == {"Real": "Float64", "Integer": "Int32"}[x2.type]
    for i in c.inputs:
        d = v[f"der({i.name})"]
        assert d.causality == "input" and d.derivative is v[i.name]
        assert d.unit == derivative_unit(i.unit)
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    assert f"binaries/x86_64-linux/{md.coSimulation.modelIdentifier}.so" in names
    bd = read_build_description(str(path), validate=True)
    assert {s for cfg in bd for fs in cfg.sourceFileSets for s in fs.sourceFiles} == {
        n[len("sources/"):] for n in names if n.startswith("sources/") and n.endswith(".c")}


def test_derivative_units():
    assert [derivative_unit(u) for u in ("m", "m/s", "m/s2", "N", "", "N.s/m", "rad/s")] == [
        "m/s", "m/s2", "m/s3", "N/s", "1/s", "N.s/m.s", "rad/s2"]


def test_fmi_version_is_in_the_cache_key_and_checked():
    c = builtin_component("jeffcott")
    p2, p3 = build_fmu(c), build_fmu(c, fmi_version=3)
    assert p2.parent != p3.parent and p2.name == p3.name == "jeffcott.fmu"
    assert read_model_description(str(p2)).fmiVersion == "2.0"
    with pytest.raises(BuildError, match="jeffcott: fmi_version must be 2 or 3, found 4"):
        build_fmu(c, fmi_version=4)


def test_simulate_fmu_equals_the_fmi2_twin_with_an_input_signal():
    c = builtin_component("rotor")
    t = np.linspace(0.0, 0.02, 21)
    sig = np.zeros(21, dtype=[("time", float), ("fx_amb", float), ("fy_tdb", float)])
    sig["time"], sig["fx_amb"], sig["fy_tdb"] = t, 30.0 * np.sin(300 * t), -20.0
    outs = [o.name for o in c.outputs]
    r2 = simulate_fmu(str(build_fmu(c)), stop_time=0.02, output_interval=1e-4, input=sig,
                      output=outs)
    r3 = simulate_fmu(str(build_fmu(c, fmi_version=3)), stop_time=0.02, output_interval=1e-4,
                      input=sig, output=outs)
    assert len(r3) == 201 and np.max(np.abs(r3["x_amb"])) > 1e-6
    for o in outs:
        np.testing.assert_array_equal(r3[o], r2[o])


class Twins:
    """The FMI 2.0 and FMI 3.0 FMUs of one component, instantiated and initialized."""

    def __init__(self, name):
        self.c = c = builtin_component(name)
        self.dirs, self.vr = [], []
        for version, cls in ((2, FMU2Slave), (3, FMU3Slave)):
            path = str(build_fmu(c, fmi_version=version))
            md = read_model_description(path)
            d = extract(path)
            self.dirs.append(d)
            self.vr.append({v.name: v.valueReference for v in md.modelVariables})
            fmu = cls(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"twin{version}")
            fmu.instantiate()
            if version == 2:
                fmu.setupExperiment(startTime=0.0)
                fmu.enterInitializationMode()
                self.f2 = fmu
            else:
                fmu.enterInitializationMode(startTime=0.0)
                self.f3 = fmu
            fmu.exitInitializationMode()

    def refs(self, names, version):
        return [self.vr[version - 2][n] for n in names]

    def close(self):
        for f in (self.f2, self.f3):
            f.terminate()
            f.freeInstance()
        for d in self.dirs:
            shutil.rmtree(d, ignore_errors=True)


def test_input_derivatives_state_rollback_and_output_derivatives_match():
    tw = Twins("tdb")
    c = tw.c
    ins = [i.name for i in c.inputs]
    outs = [o.name for o in c.outputs]
    u = np.array([6.0e-4, 1e-4, 0.02, -0.01, 600.0, 0.0, 0.0, 0.0])  # beyond the clearance
    du = np.array([1e-3, -2e-3, 0.0, 0.0, 0.0, 600.0, 1e-4, 0.0])
    try:
        f2, f3 = tw.f2, tw.f3
        t, h = 0.0, 1e-5
        for k in range(40):
            f2.setReal(tw.refs(ins, 2), list(u))
            f2.setRealInputDerivatives(tw.refs(ins, 2), [1] * len(ins), list(du))
            f3.setFloat64(tw.refs(ins, 3), list(u))
            f3.setFloat64(tw.refs([f"der({n})" for n in ins], 3), list(du))
            if k == 20:
                s2, s3 = f2.getFMUstate(), f3.getFMUState()
            f2.doStep(t, h)
            f3.doStep(t, h)
            t += h
            y2 = f2.getReal(tw.refs(outs, 2))
            assert f3.getFloat64(tw.refs(outs, 3)) == y2
            d2 = f2.getRealOutputDerivatives(tw.refs(outs, 2), [1] * len(outs))
            assert f3.getOutputDerivatives(tw.refs(outs, 3), [1] * len(outs)) == d2
        assert max(abs(v) for v in y2[:3]) > 0.0  # the rotor is in contact: forces act
        # rollback to step 20 and repeat the step: same outputs in both versions
        f2.setFMUstate(s2)
        f3.setFMUState(s3)
        f2.doStep(20 * h, h)
        f3.doStep(20 * h, h)
        assert f3.getFloat64(tw.refs(outs, 3)) == f2.getReal(tw.refs(outs, 2))
        blob = f3.serializeFMUState(s3)
        s3b = f3.deserializeFMUState(blob)
        f3.setFMUState(s3b)
        assert f3.getFloat64(tw.refs(["time"], 3)) == [20 * h]
    finally:
        tw.close()


def test_fmi3_calls_outside_the_supported_set_fail_with_a_reason():
    tw = Twins("jeffcott")
    try:
        f3 = tw.f3
        for call in (f3.enterEventMode, lambda: f3.setFloat64(tw.refs(["x"], 3), [1.0]),
                     lambda: f3.getBoolean([0]), lambda: f3.setFloat64(tw.refs(["time"], 3), [1.0])):
            with pytest.raises(Exception, match="fmi3"):
                call()
        assert f3.getInt32(tw.refs(["n_substeps"], 3)) == [10]
    finally:
        tw.close()


def test_fmpy_compiles_the_fmi3_sources(tmp_path):
    """Other tools build the FMI 3.0 FMU from sources/buildDescription.xml (fmpy's CMake build)."""
    from fmpy.build import build_platform_binary

    if shutil.which("cmake") is None:
        pytest.fail("cmake is needed to check source FMUs (it is in the test extras)")
    fmu = build_fmu(builtin_component("jeffcott"), fmi_version=3)
    unzip = tmp_path / "unzipped"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzip)
    so = unzip / "binaries" / "x86_64-linux" / "jeffcott.so"
    so.unlink()
    (tmp_path / "build").mkdir()
    build_platform_binary(unzip, build_dir=tmp_path / "build",
                          cmake_options={"CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm"})
    assert so.exists()
    rebuilt = tmp_path / "rebuilt.fmu"
    shutil.make_archive(str(rebuilt.with_suffix("")), "zip", unzip)
    rebuilt.with_suffix(".zip").rename(rebuilt)
    a = simulate_fmu(str(fmu), stop_time=0.01, output_interval=1e-4, output=["x"])
    b = simulate_fmu(str(rebuilt), stop_time=0.01, output_interval=1e-4, output=["x"])
    assert np.allclose(a["x"], b["x"], rtol=1e-12, atol=0)
