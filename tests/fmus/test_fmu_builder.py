"""FMU builder: validation, accuracy against CVODES, state rollback, cache, sources."""

import shutil
import zipfile

import casadi as ca
import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

from rotorcosim.fmus import BuildError, build_fmu, last_build_info
from rotorcosim.fmus import codegen
from rotorcosim.fmus.validate import validate
from rotorcosim.models.component import ComponentBuilder
from rotorcosim.models.simulate import simulate


def open_slave(path, name="inst"):
    md = read_model_description(str(path))
    unzip = extract(str(path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, vr, md


def test_jeffcott_fmu_validates(jeffcott_fmu):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(jeffcott_fmu)) == []
    assert validate(jeffcott_fmu) == []


def test_model_description_contents(jeffcott_fmu):
    md = read_model_description(str(jeffcott_fmu))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    units = {u.name: u for u in md.unitDefinitions}
    assert units["N.s/m"].baseUnit.kg == 1 and units["N.s/m"].baseUnit.s == -1
    v = {v.name: v for v in md.modelVariables}
    assert v["k"].unit == "N/m" and v["k"].variability == "fixed"
    assert v["c"].variability == "tunable"
    assert v["fx"].causality == "input" and v["x"].causality == "output"
    assert all(u.dependencies == [] for u in md.outputs)  # no direct feedthrough
    with zipfile.ZipFile(jeffcott_fmu) as z:
        names = set(z.namelist())
    assert {"sources/fmi2_wrapper.c", "sources/rc_model.c", "sources/model_casadi.c", "sources/model_config.h",
            "sources/fmi2Functions.h", "binaries/linux64/jeffcott.so"} <= names


def test_fmu_matches_cvodes_reference(jeffcott_fmu, jeffcott_component):
    """fmpy.simulate_fmu of the FMU vs the component integrated by CVODES."""
    # for Co-Simulation FMUs fmpy's communication step is output_interval
    res = simulate_fmu(str(jeffcott_fmu), stop_time=0.2, output_interval=1e-4,
                       output=["x", "y"])
    ref = simulate(jeffcott_component, res["time"], rtol=1e-12, atol=1e-16)
    for name in ("x", "y"):
        scale = np.max(np.abs(ref.output(name)))
        err = np.max(np.abs(res[name] - ref.output(name))) / scale
        assert err < 1e-6, f"{name}: relative error {err:.2e}"


def test_feedthrough_dependencies_are_declared(tmp_path):
    b = ComponentBuilder("ft")
    k = b.parameter("k", 2.0)
    u1 = b.input("u1", unit="m")
    b.input("u2", unit="m")
    x = b.state("x", unit="m")
    b.der(x, -x + u1)
    b.output("y_direct", k * u1, unit="m")
    b.output("y_state", x, unit="m")
    path = build_fmu(b.build(), tmp_path)
    md = read_model_description(str(path))
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert deps == {"y_direct": ["u1"], "y_state": []}
    assert validate(path) == []


def test_rollback_is_bit_identical(jeffcott_fmu):
    fmu, vr, _ = open_slave(jeffcott_fmu)
    out = [vr["x"], vr["y"], vr["vx"], vr["vy"]]
    t, h = 0.0, 1e-4
    for _ in range(50):
        fmu.setReal([vr["fx"]], [3.0])
        fmu.doStep(t, h)
        t += h
    state = fmu.getFMUstate()
    fmu.setReal([vr["fx"]], [-7.0])
    fmu.doStep(t, h)
    first = fmu.getReal(out)
    fmu.setFMUstate(state)
    fmu.setReal([vr["fx"]], [-7.0])
    fmu.doStep(t, h)
    assert fmu.getReal(out) == first

    blob = fmu.serializeFMUstate(state)
    fresh, _, _ = open_slave(jeffcott_fmu, name="fresh")
    s2 = fresh.deSerializeFMUstate(blob)
    fresh.setFMUstate(s2)
    fresh.setReal([vr["fx"]], [-7.0])
    fresh.doStep(t, h)
    assert fresh.getReal(out) == first
    # both continue identically
    for f in (fmu, fresh):
        f.doStep(t + h, h)
    assert fresh.getReal(out) == fmu.getReal(out)
    for f in (fmu, fresh):
        f.terminate()
        f.freeInstance()


def test_second_build_is_a_cache_hit(tmp_path):
    from rotorcosim.models.jeffcott import jeffcott

    c = jeffcott("jeffcott_cache_probe")
    p1 = build_fmu(c)
    assert not last_build_info().cache_hit
    p2 = build_fmu(jeffcott("jeffcott_cache_probe"))
    info = last_build_info()
    assert info.cache_hit and p1 == p2 and info.seconds < 1.0
    # a changed component is a different build
    build_fmu(c.with_defaults({"k": 1.0e5}))
    assert not last_build_info().cache_hit


def test_generated_error_directive_fails_the_build(monkeypatch):
    from rotorcosim.models.jeffcott import jeffcott

    real = codegen.generate

    def broken(*a, **k):
        g = real(*a, **k)
        return codegen.GeneratedCode("#error unsupported\n" + g.casadi_c, g.casadi_h, g.config_h)

    monkeypatch.setattr("rotorcosim.fmus.builder.generate", broken)
    with pytest.raises(BuildError, match="#error"):
        build_fmu(jeffcott("jeffcott_error_probe"))


def test_fmpy_compiles_the_sources(jeffcott_fmu, tmp_path):
    """Other tools can build the FMU from sources/: fmpy's CMake build must succeed."""
    from fmpy.build import build_platform_binary

    if shutil.which("cmake") is None:
        pytest.fail("cmake is needed to check source FMUs (it is in the test extras)")
    unzip = tmp_path / "unzipped"
    with zipfile.ZipFile(jeffcott_fmu) as z:
        z.extractall(unzip)
    (unzip / "binaries" / "linux64" / "jeffcott.so").unlink()
    (tmp_path / "build").mkdir()
    build_platform_binary(unzip, build_dir=tmp_path / "build")
    assert (unzip / "binaries" / "linux64" / "jeffcott.so").exists()
    rebuilt = tmp_path / "rebuilt.fmu"
    shutil.make_archive(str(rebuilt.with_suffix("")), "zip", unzip)
    rebuilt.with_suffix(".zip").rename(rebuilt)
    a = simulate_fmu(str(jeffcott_fmu), stop_time=0.01, output_interval=1e-4, output=["x"])
    b = simulate_fmu(str(rebuilt), stop_time=0.01, output_interval=1e-4, output=["x"])
    assert np.allclose(a["x"], b["x"], rtol=1e-12, atol=0)


def stiff_component():
    """x' = -lam (x - cos t): stiff for large lam; exact solution near cos t."""
    b = ComponentBuilder("stiff")
    lam = b.parameter("lam", 1e6, unit="1/s", bounds=(0, 1e12))
    x = b.state("x", start=1.0)
    b.der(x, -lam * (x - ca.cos(b.time)))
    b.output("y", x)
    return b.build()


def test_implicit_method_handles_stiffness(tmp_path):
    c = stiff_component()
    imp = build_fmu(c, tmp_path / "imp", method="implicit-euler", n_substeps=1)
    assert validate(imp) == []
    res = simulate_fmu(str(imp), stop_time=0.1, output_interval=1e-3, output=["y"])
    # backward Euler on a stiff relaxation: tracks cos t to O(1/lam + h/lam)
    assert np.max(np.abs(res["y"][1:] - np.cos(res["time"][1:]))) < 1e-5
    exp = build_fmu(c, tmp_path / "exp", method="rk4", n_substeps=1)
    with pytest.raises(Exception):
        simulate_fmu(str(exp), stop_time=0.1, output_interval=1e-3, output=["y"])


def test_trapezoidal_is_second_order(tmp_path):
    """Error ratio for halved step ~ 4 on a smooth non-stiff problem."""
    import casadi as ca

    b = ComponentBuilder("decay")
    x = b.state("x", start=1.0)
    b.der(x, -x + ca.sin(b.time))
    b.output("y", x)
    c = b.build()
    path = build_fmu(c, tmp_path, method="trapezoidal", n_substeps=1)
    exact = simulate(c, np.array([0.0, 1.0]), rtol=1e-12, atol=1e-14).output("y")[-1]
    errs = []
    for h in (0.02, 0.01, 0.005):
        r = simulate_fmu(str(path), stop_time=1.0, output_interval=h, output=["y"])
        errs.append(abs(r["y"][-1] - exact))
    slopes = np.diff(np.log(errs)) / np.diff(np.log([0.02, 0.01, 0.005]))
    assert np.all(np.abs(slopes - 2.0) < 0.1), slopes


def test_newton_failure_is_reported(tmp_path):
    """Newton that cannot converge within its iteration cap -> fmi2Error with a message."""
    from fmpy.fmi1 import FMICallException

    b = ComponentBuilder("hard")
    x = b.state("x", start=1.0)
    b.der(x, -x**9)
    b.output("y", x)
    path = build_fmu(b.build(), tmp_path, method="implicit-euler", n_substeps=1)
    fmu, vr, _ = open_slave(path)
    # x1 + h x1^9 = 1 with h = 1e8: Newton from x1 = 1 needs far more than 20 iterations
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e8)


def test_discrete_clock_in_fmu_matches_reference(tmp_path):
    """A sampled P controller on a first-order plant: FMU == reference simulation."""
    b = ComponentBuilder("sampled")
    b.parameter("Ts", 1e-3, unit="s", bounds=(1e-9, 1.0))
    kp = b.parameter("kp", 5.0)
    x = b.state("x", start=1.0)
    uc = b.discrete_state("u_ctrl")
    b.update(uc, -kp * x)
    b.clock("Ts")
    b.der(x, -x + uc)
    b.output("y", x)
    c = b.build()
    path = build_fmu(c, tmp_path, n_substeps=4)
    # communication step 0.25 ms: ticks every 4th step; and 2.5 ms: several ticks per step
    for step in (2.5e-4, 2.5e-3):
        r = simulate_fmu(str(path), stop_time=0.02, output_interval=step, output=["y"])
        ref = simulate(c, r["time"], method="rk4", max_step=step / 4)
        assert np.max(np.abs(r["y"] - ref.output("y"))) < 1e-12
    assert validate(path) == []


def test_input_derivatives_extrapolate(tmp_path):
    """With du/dt set, an integrator driven by a ramp is exact (first-order hold)."""
    b = ComponentBuilder("integrator")
    u = b.input("u")
    x = b.state("x")
    b.der(x, u)
    b.output("y", x)
    path = build_fmu(b.build(), tmp_path, n_substeps=2)
    fmu, vr, md = open_slave(path)
    assert md.coSimulation.canInterpolateInputs
    t, h = 0.0, 0.1
    for _ in range(10):
        fmu.setReal([vr["u"]], [t])            # u(t) = t
        fmu.setRealInputDerivatives([vr["u"]], [1], [1.0])
        fmu.doStep(t, h)
        t += h
    assert fmu.getReal([vr["y"]])[0] == pytest.approx(0.5, rel=1e-12)  # integral of t
    fmu.terminate()
    fmu.freeInstance()
