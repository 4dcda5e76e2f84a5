"""Co-simulation of real FMUs (built from models/) against an independent numeric solution.

Two Jeffcott rotor FMUs coupled through a spring FMU (direct feedthrough:
force from displacement) are compared with the monolithic ODE of the same
component equations integrated by scipy (DOP853, tight tolerances). The
zero-order-hold coupling error of Jacobi and Gauss-Seidel must fall like
the first power of the communication step.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

fmus = pytest.importorskip("rotorcosim.fmus")

from rotorcosim.cosim.master.algorithms import GaussSeidel, Jacobi  # noqa: E402
from rotorcosim.cosim.run import simulate  # noqa: E402
from rotorcosim.cosim.slaves import FmuSlave  # noqa: E402
from rotorcosim.cosim.system import System  # noqa: E402
from rotorcosim.models.component import ComponentBuilder  # noqa: E402
from rotorcosim.models.jeffcott import jeffcott  # noqa: E402

T_END = 0.04
K_S = 1.5e5  # N/m, coupling spring


def spring(unit: str = "m"):
    """Linear spring between two rotors: f_a = -k (z_a - z_b), f_b = -f_a."""
    scale = {"m": 1.0, "mm": 1e-3}[unit]
    b = ComponentBuilder(f"spring_{unit}", description="linear coupling spring")
    k = b.parameter("k_s", K_S, unit="N/m", description="spring stiffness", bounds=(0, 1e12))
    xa = b.input("xa", unit=unit)
    ya = b.input("ya", unit=unit)
    xb = b.input("xb", unit=unit)
    yb = b.input("yb", unit=unit)
    b.output("fxa", -k * scale * (xa - xb), unit="N")
    b.output("fya", -k * scale * (ya - yb), unit="N")
    b.output("fxb", k * scale * (xa - xb), unit="N")
    b.output("fyb", k * scale * (ya - yb), unit="N")
    return b.build()


@pytest.fixture(scope="module")
def fmu_paths():
    return {"jeffcott": fmus.build_fmu(jeffcott(), n_substeps=8),
            "spring_m": fmus.build_fmu(spring("m")),
            "spring_mm": fmus.build_fmu(spring("mm"))}


def connections(factor=None):
    pos = [("a.x", "s.xa"), ("a.y", "s.ya"), ("b.x", "s.xb"), ("b.y", "s.yb")]
    force = [("s.fxa", "a.fx"), ("s.fya", "a.fy"), ("s.fxb", "b.fx"), ("s.fyb", "b.fy")]
    if factor is not None:
        pos = [(s, t, factor) for s, t in pos]
    return pos + force


PARAMS = {"a": {"e": 1.5e-4, "speed": 800.0}, "b": {"e": 0.0, "speed": 800.0}}


def system(paths, spring_key="spring_m", factor=None):
    return System({"a": paths["jeffcott"], "b": paths["jeffcott"], "s": paths[spring_key]},
                  connections(factor), parameters=PARAMS)


@pytest.fixture(scope="module")
def reference():
    """Monolithic ODE of the same components, integrated by scipy."""
    ja = jeffcott()
    pa, pb = ja.parameter_vector(PARAMS["a"]), ja.parameter_vector(PARAMS["b"])
    sp = spring("m")
    ps = sp.parameter_vector()

    def rhs(t, z):
        xa, xb = z[:4], z[4:]
        f = sp.evaluate_outputs(t, [], u=[xa[0], xa[1], xb[0], xb[1]], p=ps)
        da = ja.derivatives(t, xa, u=f[0:2], p=pa)
        db = ja.derivatives(t, xb, u=f[2:4], p=pb)
        return np.concatenate([da, db])

    t_eval = np.linspace(0.0, T_END, 401)
    sol = solve_ivp(rhs, (0.0, T_END), np.zeros(8), method="DOP853", rtol=1e-11, atol=1e-15,
                    t_eval=t_eval, dense_output=True)
    assert sol.success
    return sol


def coupling_deviation(paths, reference, algorithm, h):
    """Signed deviation of a.x and b.x from the monolithic solution (relative to max |b.x|)."""
    res = simulate(system(paths), algorithm(step=h), stop_time=T_END,
                   variables=["a.x", "a.y", "b.x", "b.y"], interval=1e-4)
    assert not res.partial, res.error
    z = reference.sol(res.time)
    scale = np.max(np.abs(z[4]))
    return np.concatenate([res["a.x"] - z[0], res["b.x"] - z[4]]) / scale


def coupling_error(paths, reference, algorithm, h):
    return float(np.max(np.abs(coupling_deviation(paths, reference, algorithm, h))))


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", [Jacobi, GaussSeidel])
def test_coupling_error_converges_first_order(fmu_paths, reference, algorithm):
    steps = np.array([1e-4, 5e-5, 2.5e-5, 1.25e-5])
    devs = [coupling_deviation(fmu_paths, reference, algorithm, h) for h in steps]
    errs = np.array([np.max(np.abs(d)) for d in devs])
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    print(f"{algorithm.__name__}: relative errors {errs}, slope {slope:.3f}")
    assert 0.85 < slope < 1.15
    # the co-simulation converges to the monolithic solution itself: the
    # Richardson-extrapolated deviation 2 e(h/2) - e(h) is far below e(h/2)
    rich = np.max(np.abs(2 * devs[-1] - devs[-2])) / errs[-1]
    print(f"{algorithm.__name__}: extrapolated/finest deviation {rich:.3f}")
    assert rich < 0.1


def test_memoryless_coupling_makes_jacobi_and_gauss_seidel_coincide(fmu_paths, reference):
    """The rotors talk only through the stateless spring, whose forces are resolved
    (feedthrough) at every point: both algorithms give each rotor the same inputs."""
    d_j = coupling_deviation(fmu_paths, reference, Jacobi, 5e-5)
    d_gs = coupling_deviation(fmu_paths, reference, GaussSeidel, 5e-5)
    assert np.max(np.abs(d_j - d_gs)) < 1e-9 * np.max(np.abs(d_j))


@pytest.fixture(scope="module")
def chain_reference():
    """b driven one way by a: f_b = -K_S z_a (monolithic, scipy)."""
    ja = jeffcott()
    pa, pb = ja.parameter_vector(PARAMS["a"]), ja.parameter_vector(PARAMS["b"])

    def rhs(t, z):
        return np.concatenate([ja.derivatives(t, z[:4], u=[0.0, 0.0], p=pa),
                               ja.derivatives(t, z[4:], u=-K_S * z[:2], p=pb)])

    sol = solve_ivp(rhs, (0.0, T_END), np.zeros(8), method="DOP853", rtol=1e-11, atol=1e-15,
                    dense_output=True)
    assert sol.success
    return sol


def chain_deviation(paths, ref, algorithm, h):
    s = System({"a": paths["jeffcott"], "b": paths["jeffcott"]},
               [("a.x", "b.fx", -K_S), ("a.y", "b.fy", -K_S)], parameters=PARAMS)
    res = simulate(s, algorithm(step=h), stop_time=T_END, variables=["b.x"], interval=1e-4)
    z = ref.sol(res.time)
    return (res["b.x"] - z[4]) / np.max(np.abs(z[4]))


def test_jacobi_and_gauss_seidel_hold_opposite_ends_of_the_step(fmu_paths, chain_reference):
    """Jacobi holds a.x(t_k) over the step, Gauss-Seidel (a before b) a.x(t_k+1): first-order
    errors of opposite sign, so their mean is second order (a linear system)."""
    steps = np.array([1e-4, 5e-5, 2.5e-5])
    dj = [chain_deviation(fmu_paths, chain_reference, Jacobi, h) for h in steps]
    dg = [chain_deviation(fmu_paths, chain_reference, GaussSeidel, h) for h in steps]
    ej = np.array([np.max(np.abs(d)) for d in dj])
    eg = np.array([np.max(np.abs(d)) for d in dg])
    em = np.array([np.max(np.abs(0.5 * (a + b))) for a, b in zip(dj, dg)])
    sj, sg, sm = (np.polyfit(np.log(steps), np.log(e), 1)[0] for e in (ej, eg, em))
    print(f"chain: Jacobi {ej} (slope {sj:.3f}), Gauss-Seidel {eg} (slope {sg:.3f}), "
          f"mean {em} (slope {sm:.3f})")
    assert 0.85 < sj < 1.15 and 0.85 < sg < 1.15
    assert 1.8 < sm < 2.2
    # opposite signs at leading order
    assert np.dot(dj[-1], dg[-1]) < -0.9 * np.linalg.norm(dj[-1]) * np.linalg.norm(dg[-1])


def test_unit_conversion_factor_gives_the_same_answer(fmu_paths):
    from rotorcosim.cosim.scenario import ScenarioError

    with pytest.raises(ScenarioError, match="unit 'm' does not match 'mm'"):
        system(fmu_paths, "spring_mm")
    h = 5e-5
    r_m = simulate(system(fmu_paths, "spring_m"), GaussSeidel(step=h), stop_time=0.01,
                   variables=["b.x", "b.y"])
    r_mm = simulate(system(fmu_paths, "spring_mm", factor=1e3), GaussSeidel(step=h),
                    stop_time=0.01, variables=["b.x", "b.y"])
    scale = np.max(np.abs(r_m["b.x"]))
    assert np.max(np.abs(r_mm["b.x"] - r_m["b.x"])) < 1e-12 * scale + 1e-18


def test_fmu_state_get_set_round_trip(fmu_paths):
    s = FmuSlave(fmu_paths["jeffcott"], "rotor")
    s.instantiate()
    try:
        s.setup_experiment(0.0, 1.0)
        s.enter_initialization_mode()
        s.exit_initialization_mode()
        vr = [s.vr("x"), s.vr("y")]
        for k in range(10):
            s.do_step(k * 1e-4, 1e-4)
        st = s.get_state()
        saved = s.get_real(vr)
        for k in range(10, 20):
            s.do_step(k * 1e-4, 1e-4)
        assert s.get_real(vr) != saved
        s.set_state(st)
        assert s.get_real(vr) == saved
        s.free_state(st)
    finally:
        s.terminate()
        s.free()


def test_inner_loop_cost_per_step(fmu_paths):
    """Measure the master overhead with 3 FMUs and 8 connections (reported, loose guard)."""
    n = 20000
    sysm = system(fmu_paths)
    alg = GaussSeidel(step=1e-5)
    t0 = time.perf_counter()
    res = simulate(sysm, alg, stop_time=n * 1e-5, variables=["a.x"], interval=1e-2)
    wall = time.perf_counter() - t0
    us = res.metadata["us_per_step"]
    print(f"3 FMUs, 8 connections, Gauss-Seidel: {us:.2f} us/step ({wall:.2f} s wall)")
    # 3 doStep + 3 set + 3 get + 2 feedthrough calls ~ 11 FMI calls at ~1 us each
    assert us < 80.0


def test_builtin_jeffcott_scenario_end_to_end(tmp_path):
    """run_scenario on the builtin demo: files, the event at 0.1 s, analytic steady orbit."""
    from rotorcosim.cosim.plots import rotating_frame
    from rotorcosim.cosim.run import run_scenario

    r = run_scenario("jeffcott", out_dir=tmp_path, quiet=True)
    assert not r.partial
    assert {"csv", "hdf5", "summary", "orbit"} <= set(r.files)
    res = r.results
    # the same model and event integrated monolithically by scipy
    comp = jeffcott()
    p0 = comp.parameter_vector({"e": 1.5e-4, "speed": 1000.0})
    p1 = comp.parameter_vector({"e": 1.5e-4, "speed": 1000.0, "beta": np.pi / 2})
    kw = dict(method="DOP853", rtol=1e-12, atol=1e-16)
    s0 = solve_ivp(lambda t, z: comp.derivatives(t, z, u=[0, 0], p=p0), (0, 0.1), np.zeros(4),
                   dense_output=True, **kw)
    s1 = solve_ivp(lambda t, z: comp.derivatives(t, z, u=[0, 0], p=p1), (0.1, 0.2),
                   s0.y[:, -1], dense_output=True, **kw)
    t = res.time
    ref = np.where(t <= 0.1, s0.sol(np.minimum(t, 0.1))[0], s1.sol(np.maximum(t, 0.1))[0])
    dev = np.max(np.abs(res["rotor.x"] - ref)) / np.max(np.abs(ref))
    print(f"jeffcott scenario vs scipy: max relative deviation {dev:.2e}")
    assert dev < 1e-6  # RK4 with 10 substeps of 1e-5 s inside the FMU
    # and the analytic steady orbit H e^{i(Wt + beta)} once the transient has decayed
    m, k, c, e, W = 3.25, 2.925e5, 390.0, 1.5e-4, 1000.0
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    H = e * W**2 / (wn**2 - W**2 + 2j * zeta * wn * W)
    u, v = rotating_frame(res["rotor.x"], res["rotor.y"], W * t)
    zr = u + 1j * v
    after = t >= 0.19
    # free-vibration transient of the phase jump: |dH| W / wn ~ 5 |H| at 0.1 s, decaying
    # like exp(-zeta wn (t - 0.1))
    bound = 5.0 * np.exp(-zeta * wn * 0.09)
    print(f"steady orbit deviation {np.max(np.abs(zr[after] - 1j * H)) / abs(H):.3e}, "
          f"transient bound {bound:.3e}")
    assert np.max(np.abs(zr[after] - 1j * H)) < bound * abs(H)


def test_real_fmu_error_stops_the_run_with_its_log_message(tmp_path):
    """A destabilizing feedback (negative stiffness 1e12 N/m) drives the Jeffcott FMU's state
    towards overflow until the fed-back force is infinite; the FMU rejects it with fmi2Error
    and its own log message, which reach the error; results are kept, marked partial."""
    import json

    from rotorcosim.cosim.run import run_scenario

    text = """
[experiment]
stop_time = 0.05
step = 1e-4

[components.rotor]
fmu = "builtin:jeffcott"

[[connections]]
from = "rotor.x"
to = "rotor.fx"
factor = 1e12

[outputs]
variables = ["rotor.x"]
"""
    path = tmp_path / "unstable.toml"
    path.write_text(text)
    r = run_scenario(path, out_dir=tmp_path / "out", quiet=True)
    assert r.partial
    assert r.error.startswith("component rotor: fmi2SetReal at t = ")
    assert "returned fmi2Error" in r.error
    assert "fx: expected a finite value, found inf" in r.error  # the FMU's own log message
    t_fail = r.results.time[-1]
    assert 0.0 < t_fail < 0.05
    assert f"at t = {t_fail:.9g} s" in r.error
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "partial" and "found inf" in summary["error"]
    print(f"unstable run stopped at t = {t_fail:.4g} s: {r.error}")


def test_initial_state_value_is_applied(fmu_paths):
    s = System({"rotor": fmu_paths["jeffcott"]}, initial={"rotor.x_pos": 1e-4},
               parameters={"rotor": {"e": 0.0}})
    res = simulate(s, GaussSeidel(step=1e-4), stop_time=0.01, variables=["rotor.x"])
    assert res["rotor.x"][0] == 1e-4
    # free vibration from x0: x(t) = x0 e^{-zeta wn t} (cos wd t + zeta wn / wd sin wd t)
    m, k, c = 3.25, 2.925e5, 390.0
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    t = res.time
    x = 1e-4 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    assert np.max(np.abs(res["rotor.x"] - x)) < 1e-6 * 1e-4
