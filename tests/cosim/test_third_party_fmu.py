"""A rigid-rotor FMU written by hand in C (tests/third_party/rigid_rotor), compiled at test
time as a source FMU through fmpy's CMake route, runs in the master in place of the builtin
``rotor`` and gives the same Fig. 9 co-simulation.

Tiers: the hand-written FMU alone against the closed-form free-flight solution (exact for
polynomial motion, fourth-order convergence in the substep for the unbalance forcing); its
life cycle as the master drives it; then the builtin ``fig9`` scenario with the builtin rotor
and with this FMU, compared signal by signal, and mutated variants of the FMU that the
comparison must reject.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import zipfile
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from rotorcosim.cosim.run import execute_scenario
from rotorcosim.cosim.scenario import parse_scenario
from rotorcosim.cosim.slaves import FmuSlave, SlaveError, read_model_info
from rotorcosim.cosim.system import resolve_builtin_fmu

SOURCE_DIR = Path(__file__).parent / "third_party" / "rigid_rotor"

#: Agreement required between the builtin rotor and the hand-written one in the Fig. 9
#: co-simulation, as max |difference| / max |signal| per recorded signal. Both FMUs apply
#: the same classical RK4 with 4 substeps and zero-order-hold inputs, but the two C codes
#: (CasADi-generated vs hand-written) order the floating-point operations differently, so
#: they differ by rounding (~1e-16 per operation), amplified by the stiff contact (impacts
#: of ~5 kN over microseconds). Measured over 0.02 s (first impact, rebound, renewed
#: contact): at most 1.5e-12 for the rotor, ring, contact and AMB signals (rotor
#: displacements 3e-13, tdb.fx 1.5e-12), and still 1.7e-12 over 0.05 s: no chaotic growth
#: on this stretch. 1e-10 leaves a margin of ~60 and is 4 orders below the smallest
#: mutation checked below (a 1 ppm mass error gives ~4e-6; a missing gravity ~2e-1).
FIG9_TOLERANCE = 1e-10
#: Exceptions: the TDB base displacements xc, yc move by only ~5e-11 m (picometres, the
#: stiff hydraulic support), so their own scale is 1e-6 of the ring's and their relative
#: difference reaches 2.7e-11 (absolute 1.5e-21 m); 1e-9 keeps a margin of ~35.
FIG9_TOLERANCE_OF = {"tdb.xc": 1e-9, "tdb.yc": 1e-9}
FIG9_STOP = 0.02


# ---------------------------------------------------------------------------
# building the FMU as another tool would: zip the sources, then compile them


def _cmake_path() -> str | None:
    """PATH under which ``cmake`` is found (the cmake wheel of the test extras if need be)."""
    path = os.environ.get("PATH", "")
    if shutil.which("cmake", path=path):
        return path
    try:
        import cmake
    except ImportError:
        return None
    path = cmake.CMAKE_BIN_DIR + os.pathsep + path
    return path if shutil.which("cmake", path=path) else None


def _zip_folder(folder: Path, target: Path) -> Path:
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zf:
        for p in sorted(folder.rglob("*")):
            if p.is_file():
                zf.write(p, p.relative_to(folder).as_posix())
    return target


@pytest.fixture(scope="module")
def source_fmu(tmp_path_factory) -> Path:
    """The source-only FMU: modelDescription.xml and sources/, no binary."""
    d = tmp_path_factory.mktemp("rigid_rotor_source")
    with zipfile.ZipFile(d / "rigid_rotor_source.fmu", "w", zipfile.ZIP_DEFLATED) as zf:
        zf.write(SOURCE_DIR / "modelDescription.xml", "modelDescription.xml")
        for p in sorted((SOURCE_DIR / "sources").iterdir()):
            zf.write(p, f"sources/{p.name}")
    return d / "rigid_rotor_source.fmu"


@pytest.fixture(scope="module")
def third_party_fmu(source_fmu, tmp_path_factory) -> Path:
    """The source FMU unzipped, compiled by fmpy's CMake build and zipped again."""
    path = _cmake_path()
    if path is None:
        pytest.skip("cmake not found: install the test extras (pip install -e .[test])")
    from fmpy import extract
    from fmpy.build import build_platform_binary

    d = tmp_path_factory.mktemp("rigid_rotor_build")
    unzipped = d / "rigid_rotor"
    extract(str(source_fmu), unzipdir=str(unzipped))
    build = d / "cmake-build"
    build.mkdir()
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PATH", path)
        # libm is named so that the library is self-contained (it uses cos and sin)
        build_platform_binary(unzipped.resolve(), build_dir=build.resolve(), all_warnings=True,
                              cmake_options={"CMAKE_C_STANDARD_LIBRARIES:STRING": "-lm"})
    assert (unzipped / "binaries" / "linux64" / "rigid_rotor.so").is_file()
    return _zip_folder(unzipped, d / "rigid_rotor.fmu")


@pytest.fixture(scope="module")
def builtin_rotor_fmu() -> Path:
    # the same build as the fig9 scenario's [components.rotor]
    return resolve_builtin_fmu("rotor", n_substeps=4)


# ---------------------------------------------------------------------------
# the FMU itself


def test_source_and_built_fmu_validate(source_fmu, third_party_fmu):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(source_fmu)) == []
    assert validate_fmu(str(third_party_fmu)) == []
    with zipfile.ZipFile(third_party_fmu) as zf:
        names = set(zf.namelist())
    assert {"modelDescription.xml", "sources/rigid_rotor.c",
            "binaries/linux64/rigid_rotor.so"} <= names
    # the FMI headers come from the build tool, not from the FMU
    assert not any(n.startswith("sources/fmi2") for n in names)


def test_same_variables_as_the_builtin_rotor(third_party_fmu, builtin_rotor_fmu):
    mine, theirs = read_model_info(third_party_fmu), read_model_info(builtin_rotor_fmu)
    assert mine.model_identifier == "rigid_rotor" and mine.guid != theirs.guid
    assert set(mine.variables) == set(theirs.variables)

    def card(v):
        return (v.type, v.causality, v.variability, v.unit, v.initial,
                v.start if v.causality in ("parameter", "local") else None)

    for name, v in theirs.variables.items():
        assert card(mine.variables[name]) == card(v), name
    assert mine.variables["n_substeps"].start == 4
    assert mine.variables["n_substeps"].type == "Integer"
    for out in theirs.outputs():
        assert mine.feedthrough(out) == () == theirs.feedthrough(out), out
    # the master works by name: the value references are this FMU's own
    assert any(mine.variables[n].value_reference != v.value_reference
               for n, v in theirs.variables.items())


def _free_flight(fmu: Path, *, n_substeps: int, step: float, n_steps: int, start: dict,
                 inputs: dict):
    """Drive the FMU with fmpy alone (no project code); return t and the outputs by name."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="free")
    outs = ["x_tdb", "y_tdb", "vx_tdb", "vy_tdb", "x_amb", "angle", "speed_out"]
    try:
        slave.instantiate()
        slave.setInteger([vr["n_substeps"]], [n_substeps])
        slave.setReal([vr[k] for k in start], list(start.values()))
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.setReal([vr[k] for k in inputs], list(inputs.values()))
        rows = [slave.getReal([vr[o] for o in outs])]
        for k in range(n_steps):
            slave.doStep(k * step, step)
            rows.append(slave.getReal([vr[o] for o in outs]))
        slave.terminate()
    finally:
        slave.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)
    t = step * np.arange(n_steps + 1)
    return t, dict(zip(outs, np.array(rows).T))


def _exact(t, *, m, e, beta, W, g, Fx, Fy, x0, y0, vx0, vy0):
    """Closed-form motion of the free rotor under constant forces, gravity and unbalance."""
    ax, ay = Fx / m, Fy / m - g
    th = W * t + beta
    x = x0 + vx0 * t + 0.5 * ax * t**2 + e * (math.cos(beta) - np.cos(th)) - e * W * math.sin(beta) * t
    y = y0 + vy0 * t + 0.5 * ay * t**2 + e * (math.sin(beta) - np.sin(th)) + e * W * math.cos(beta) * t
    vx = vx0 + ax * t + e * W * (np.sin(th) - math.sin(beta))
    vy = vy0 + ay * t + e * W * (math.cos(beta) - np.cos(th))
    return x, y, vx, vy


def test_polynomial_free_flight_is_exact(third_party_fmu):
    # no unbalance: constant accelerations, which RK4 integrates exactly (to rounding);
    # checks the signs of the forces and of gravity and the per-station outputs
    m, g, W = 3.25, 9.81, 1000.0
    start = {"x": 1e-4, "y": -2e-4, "vx": 0.05, "vy": 0.02, "unbalance_eccentricity": 0.0,
             "gravity": g}
    inputs = {"fx_amb": 3.0, "fx_tdb": -1.0, "fy_amb": 40.0, "fy_tdb": -5.0}
    t, out = _free_flight(third_party_fmu, n_substeps=1, step=1e-3, n_steps=20, start=start,
                          inputs=inputs)
    x, y, vx, vy = _exact(t, m=m, e=0.0, beta=0.0, W=W, g=g, Fx=2.0, Fy=35.0, x0=1e-4,
                          y0=-2e-4, vx0=0.05, vy0=0.02)
    for name, want in (("x_tdb", x), ("y_tdb", y), ("vx_tdb", vx), ("vy_tdb", vy)):
        assert np.max(np.abs(out[name] - want)) < 1e-14 * np.max(np.abs(want)), name
    assert np.array_equal(out["x_amb"], out["x_tdb"])
    np.testing.assert_allclose(out["angle"], W * t, rtol=1e-15)
    assert np.all(out["speed_out"] == W)


def test_unbalance_response_converges_at_fourth_order(third_party_fmu):
    # unbalance forcing: RK4 error ~ h^4 in the substep h = step / n_substeps
    p = dict(m=3.25, e=1.5e-4, beta=0.7, W=1000.0, g=9.81, Fx=0.0, Fy=0.0, x0=0.0, y0=0.0,
             vx0=0.0, vy0=0.0)
    start = {"unbalance_phase": p["beta"]}
    step, n_steps = 1e-3, 20
    t = step * np.arange(n_steps + 1)
    x, y, _, _ = _exact(t, **p)
    ns = np.array([2, 4, 8, 16])
    errs = []
    for n in ns:
        _, out = _free_flight(third_party_fmu, n_substeps=int(n), step=step, n_steps=n_steps,
                              start=start, inputs={})
        errs.append(max(np.max(np.abs(out["x_tdb"] - x)), np.max(np.abs(out["y_tdb"] - y))))
    errs = np.array(errs)
    slope = np.polyfit(np.log(step / ns), np.log(errs), 1)[0]
    assert 3.8 < slope < 4.2, (slope, errs)
    # measured: slope 4.004, errors / e = 3.6e-4, 2.2e-5, 1.4e-6, 8.6e-8
    ratios = errs[:-1] / errs[1:]
    assert np.all((ratios > 14.0) & (ratios < 18.0)), ratios  # 2^4 per halving


def test_life_cycle_as_the_master_drives_it(third_party_fmu):
    slave = FmuSlave(third_party_fmu, "rotor")
    slave.instantiate()
    try:
        slave.set_values({"x": 1e-4, "vy": 0.1, "n_substeps": 2, "speed": 500.0})
        slave.setup_experiment(0.0, 1.0)
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
        vrs = [slave.vr(n) for n in ("x_tdb", "y_tdb", "vx_tdb", "vy_tdb", "angle")]
        assert slave.get_real(vrs) == [1e-4, 0.0, 0.0, 0.1, 0.0]
        h = 1e-4
        slave.set_real([slave.vr("fy_amb")], [31.0])
        for k in range(3):
            slave.do_step(k * h, h)
        state = slave.get_state()
        for k in range(3, 8):
            slave.do_step(k * h, h)
        first = slave.get_real(vrs)
        slave.set_state(state)
        for k in range(3, 8):
            slave.do_step(k * h, h)
        assert slave.get_real(vrs) == first
        assert first[4] == pytest.approx(500.0 * 8 * h, rel=1e-15)
        slave.free_state(state)
        # what may not be done in step mode is refused with a message naming the variable
        with pytest.raises(SlaveError, match="mass.*fixed parameter"):
            slave.set_real([slave.vr("mass")], [3.0])
        with pytest.raises(SlaveError, match="cannot set x now"):
            slave.set_real([slave.vr("x")], [0.0])
        with pytest.raises(SlaveError, match="expected the communication point"):
            slave.do_step(0.0, h)
        slave.terminate()
    finally:
        slave.free()


def test_bad_start_values_are_refused(third_party_fmu):
    slave = FmuSlave(third_party_fmu, "rotor")
    slave.instantiate()
    try:
        with pytest.raises(SlaveError, match=r"mass: expected a value > 0 kg, found -1"):
            slave.set_values({"mass": -1.0})
        with pytest.raises(SlaveError, match=r"n_substeps: expected an integer >= 1, found 0"):
            slave.set_values({"n_substeps": 0})
        with pytest.raises(SlaveError, match=r"cannot set x_tdb now: it is an output"):
            slave.set_real([slave.vr("x_tdb")], [1.0])
    finally:
        slave.free()


def test_reset_returns_to_the_start_values(third_party_fmu):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(third_party_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(third_party_fmu))
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="rigid_rotor",
                  instanceName="r")
    try:
        s.instantiate()
        s.setReal([vr["x"], vr["speed"]], [2e-4, 10.0])
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.doStep(0.0, 1e-3)
        assert s.getReal([vr["angle"]]) == [pytest.approx(1e-2)]
        s.reset()
        assert s.getReal([vr["x"], vr["vy"], vr["speed"]]) == [0.0, 0.0, 1000.0]
        assert s.getInteger([vr["n_substeps"]]) == [4]
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.doStep(0.0, 1e-3)  # accepted at t = 0 again
        # the defaults again: speed 1000 rad/s (W t = 1 rad), 4 substeps, at rest at 0
        _, y, _, _ = _exact(np.array([1e-3]), m=3.25, e=1.5e-4, beta=0.0, W=1000.0, g=9.81,
                            Fx=0.0, Fy=0.0, x0=0.0, y0=0.0, vx0=0.0, vy0=0.0)
        assert s.getReal([vr["y_tdb"]])[0] == pytest.approx(y[0], rel=1e-4)
        s.terminate()
    finally:
        s.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)


# ---------------------------------------------------------------------------
# the Fig. 9 co-simulation with the builtin rotor and with the hand-written one


_ROTOR_TABLE = re.compile(
    r'(?m)^\[components\.rotor\]\nfmu = "builtin:rotor"\n'
    r"parameters = \{ (?P<params>[^}]*) \}\nbuild = \{ n_substeps = 4 \}\n")


def _fig9_text() -> str:
    """The shipped fig9 scenario, shortened to FIG9_STOP s and without its (later) events."""
    text = (resources.files("rotorcosim.studies") / "scenarios" / "fig9.toml").read_text()
    text, n = re.subn(r"(?m)^stop_time = .*$", f"stop_time = {FIG9_STOP}", text)
    assert n == 1, "fig9.toml: expected one stop_time line"
    text, n = re.subn(r"(?ms)^\[\[events\]\]\n.*?(?=^\[)", "", text)
    assert n >= 1, "fig9.toml: expected [[events]] tables"
    assert _ROTOR_TABLE.search(text), "fig9.toml: [components.rotor] is not as expected"
    # The hand-written FMU declares canInterpolateInputs="false", so under the scenario's
    # linear extrapolation the master holds its inputs while the builtin rotor would
    # extrapolate them: compare the two FMUs like for like, with zero-order hold for both.
    text, n = re.subn(r'(?m)^extrapolation = "linear"$', 'extrapolation = "none"', text)
    assert n == 1, "fig9.toml: expected the extrapolation line"
    return text


def _with_third_party_rotor(text: str, fmu: Path, **parameters) -> str:
    def table(match):
        params = match.group("params")
        for k, v in parameters.items():
            params += f", {k} = {v!r}"
        return f'[components.rotor]\nfmu = "{fmu.as_posix()}"\nparameters = {{ {params} }}\n'

    text, n = _ROTOR_TABLE.subn(table, text)
    assert n == 1
    return text


def _run(text: str, label: str, base_dir: Path):
    res = execute_scenario(parse_scenario(text, origin=f"{label}.toml", base_dir=base_dir),
                           quiet=True)
    assert not res.partial, res.error
    return res


def _differences(a, b) -> dict[str, float]:
    assert np.array_equal(a.time, b.time)
    out = {}
    for name in a.names:
        x, y = np.asarray(a[name]), np.asarray(b[name])
        out[name] = float(np.max(np.abs(x - y)) / np.max(np.abs(x)))
    return out


def _beyond_tolerance(d: dict[str, float]) -> dict[str, float]:
    return {k: v for k, v in d.items() if not v < FIG9_TOLERANCE_OF.get(k, FIG9_TOLERANCE)}


@pytest.fixture(scope="module")
def fig9_builtin(tmp_path_factory):
    return _run(_fig9_text(), "fig9_builtin", tmp_path_factory.mktemp("fig9"))


def test_fig9_with_the_third_party_rotor_matches_the_builtin(fig9_builtin, third_party_fmu,
                                                             tmp_path):
    ref = fig9_builtin
    # the stretch holds contact and impacts, not only free flight
    fn = np.asarray(ref["tdb.f_normal"])
    assert fn.max() > 3e3 and 0.2 < np.mean(fn > 0) < 0.9
    res = _run(_with_third_party_rotor(_fig9_text(), third_party_fmu), "fig9_third_party",
               tmp_path)
    assert res.metadata["fmus"]["rotor"]["model_name"] == "rigid_rotor"
    assert ref.metadata["fmus"]["rotor"]["model_name"] == "rotor"
    d = _differences(ref, res)
    assert set(d) >= {"rotor.x_tdb", "rotor.y_tdb", "tdb.f_normal", "tdb.fx", "tdb.fy",
                      "tdb.x_b", "tdb.y_b", "amb.fx", "amb.fy"}
    assert not _beyond_tolerance(d), d
    assert np.array_equal(ref["rotor.angle"], res["rotor.angle"])


@pytest.mark.parametrize("mutation, at_least", [
    ({"gravity": 0.0}, 1e-2),                      # gravity left out
    ({"unbalance_phase": math.pi}, 1e-2),          # sign of the unbalance force flipped
    ({"mass": 3.25 * (1 + 1e-6)}, 1e-7),           # a 1 ppm error in the mass
])
def test_fig9_comparison_rejects_a_wrong_rotor(fig9_builtin, third_party_fmu, tmp_path,
                                               mutation, at_least):
    res = _run(_with_third_party_rotor(_fig9_text(), third_party_fmu, **mutation),
               "fig9_mutated", tmp_path)
    d = _differences(fig9_builtin, res)
    main = {k: v for k, v in d.items() if k not in FIG9_TOLERANCE_OF}
    assert max(main.values()) > max(at_least, 100 * FIG9_TOLERANCE), d


def test_fig9_substep_count_is_below_the_comparison_resolution(fig9_builtin, third_party_fmu,
                                                               tmp_path):
    # One substep fewer (3 instead of 4) is NOT visible here. Over a communication step the
    # contact and AMB forces are held constant, which RK4 integrates exactly; only the
    # unbalance forcing leaves a truncation error, ~(W h)^4 with W h = 2.5e-3 per substep:
    # scaled from the convergence test (8.6e-8 e at W h = 1/16), ~2e-13 e for 4 substeps
    # and ~7e-13 e for 3, i.e. 1e-13 of the orbit, the size of the rounding difference
    # between the two codes (measured: 1.1e-13 for rotor.x_tdb, against 3.2e-13 with 4
    # substeps). The substep count is checked by
    # test_unbalance_response_converges_at_fourth_order instead; this test checks that an
    # Integer parameter from the scenario is accepted (fmi2SetInteger before initialization)
    # and that another substep count keeps the FMU on the master's time grid.
    res = _run(_with_third_party_rotor(_fig9_text(), third_party_fmu, n_substeps=3),
               "fig9_three_substeps", tmp_path)
    assert res.metadata["fmus"]["rotor"]["parameters"]["n_substeps"] == 3
    d = _differences(fig9_builtin, res)
    assert not _beyond_tolerance(d), d


def test_linear_extrapolation_falls_back_to_hold_for_the_third_party_rotor(third_party_fmu):
    """The master extrapolates only into FMUs that declare canInterpolateInputs, and says so."""
    text = _fig9_text().replace('extrapolation = "none"', 'extrapolation = "linear"')
    res = _run(_with_third_party_rotor(text, third_party_fmu), "fig9-linear", third_party_fmu.parent)
    assert any("rotor" in n and "canInterpolateInputs" in n for n in res.metadata["notes"])
