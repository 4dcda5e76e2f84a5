"""Thermal spiral co-simulation: slow-time components, scenarios and cross-method agreement.

* the quasi-static rotor against the rotor package's receptance and unbalance response;
* the revolution-averaged rub against a numerical revolution average of ``rub_heat`` and
  against the linear ``FrictionElement`` coefficients;
* the slow-time co-simulation (FMUs of ``thermal_spiral``) at 11 speeds on both sides of the
  842.9 rad/s threshold: grows where Nyquist says unstable, decays where stable, growth and
  spiral rates within 10 % of the dominant closed-loop pole;
* first-order convergence of the co-simulated spiral rate in the communication step;
* the full time-domain model (composed FE rotor + rub_heat + thermal, RK4 at 50 us) against
  the slow-time co-simulation at one unstable point;
* the ``thermal_short`` (time-domain FMUs) and ``thermal_spiral`` scenarios end to end.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from rotorcosim.cosim.run import execute_scenario, run_scenario
from rotorcosim.cosim.loading import load_scenario
from rotorcosim.studies.spiral import fit_spiral, summarize
from rotorcosim.studies.stability import loop_from_scenario
from rotorcosim.cosim.system import resolve_builtin_fmu
from rotorcosim.fmus import build_fmu
from rotorcosim.models.compose import compose
from rotorcosim.models.registry import split_build_options
from rotorcosim.models.rotor.model import LinearRotorSystem
from rotorcosim.models.rotor.response import static_deflection, unbalance_response
from rotorcosim.models.simulate import rk4_step_function
from rotorcosim.models.thermal import harmonic
from rotorcosim.models.thermal.component import thermal_bend
from rotorcosim.models.thermal.fe_rotor import FERotorBend
from rotorcosim.models.thermal.heat_input import FrictionElement
from rotorcosim.models.thermal.realization import build_realization
from rotorcosim.models.thermal.rub import rub_heat
from rotorcosim.models.thermal.section import ThermalSection
from rotorcosim.optimization.thermal_stability import (assess_stability, dominant_pole,
                                                       example_rotor)

THRESHOLD = 842.916  # rad/s, thermal_spiral configuration (rotorcosim stability)


@functools.lru_cache(maxsize=None)
def _fmu(name: str, options: tuple) -> Path:
    opts = dict(options)
    if name in ("rotor_harmonic", "rub_mean", "rotor_fe_seal"):
        builder, model = split_build_options(opts)
        return Path(build_fmu(getattr(harmonic, name)(**model), **builder))
    return resolve_builtin_fmu(name, **opts)


def resolver(name, **options):
    """Builtin FMUs, including the slow-time builtins of models/thermal/harmonic.py."""
    return _fmu(name, tuple(sorted(options.items())))


def variant(scn, *, speed=None, stop=None, step=None, interval=None, rotor=None, rub=None,
            rotor_build=None, thermal_build=None, initial=None):
    """A copy of scenario ``scn`` with some values changed."""
    comps = dict(scn.components)

    def upd(name, params=None, build=None):
        c = comps[name]
        comps[name] = dataclasses.replace(
            c, parameters={**c.parameters, **(params or {})},
            build={**c.build, **(build or {})})

    rp = dict(rotor or {})
    if speed is not None:
        rp["speed"] = speed
        if scn.components["rub"].builtin == "rub":       # rub_heat: speed is a parameter
            upd("rub", {"speed": speed})
    upd("rotor", rp, rotor_build)
    upd("rub", rub)
    upd("thermal", None, thermal_build)
    ex = scn.experiment
    ex = dataclasses.replace(ex, stop_time=stop if stop is not None else ex.stop_time,
                             step=step if step is not None else ex.step)
    out = scn.outputs
    if interval is not None:
        out = dataclasses.replace(out, interval=interval)
    return dataclasses.replace(scn, components=comps, experiment=ex, outputs=out,
                               initial={**scn.initial, **(initial or {})})


@pytest.fixture(scope="module")
def spiral_scenario():
    return load_scenario("thermal_spiral")


@pytest.fixture(scope="module")
def spiral_loop(spiral_scenario):
    return loop_from_scenario(spiral_scenario)[0]


# ---------------------------------------------------------------------------
# components


def test_harmonic_rotor_is_the_rotor_package_receptance():
    red = harmonic.table1_seal_rotor()
    c = harmonic.harmonic_rotor(red, stations=["seal", "amb"])
    fe = FERotorBend(red, "seal")
    psi = 1.3e-5 - 0.7e-5j
    for w in (150.0, 300.0, 850.0):
        # bend only: B G_R(i W) K_R e_j psi (the loop's own bend response)
        p = c.parameter_vector({"speed": w, "unbalance_eccentricity": 0.0, "gravity": 0.0})
        y = c.outputs_dict(c.evaluate_outputs(0.0, [], u=[psi.real, psi.imag], p=p))
        Z = np.array([y["x_seal_re"] + 1j * y["x_seal_im"], y["y_seal_re"] + 1j * y["y_seal_im"]])
        ref = fe.at_speed(w).bend_response(np.array(1j * w), "complex") * psi
        assert np.max(np.abs(Z - ref)) < 1e-9 * np.max(np.abs(ref))
        # unbalance only, against models/rotor's unbalance response at two stations
        e, beta = 2e-5, 0.4
        rr = dataclasses.replace(red.rotor, distributed_eccentricity=e, distributed_phase=beta)
        ur = unbalance_response(LinearRotorSystem.project(rr, red.T, kind="reduced"), [w],
                                stations=["seal", "amb"])
        p = c.parameter_vector({"speed": w, "unbalance_eccentricity": e, "unbalance_phase": beta,
                                "gravity": 0.0})
        y = c.outputs_dict(c.evaluate_outputs(0.0, [], u=[0.0, 0.0], p=p))
        for k, s in enumerate(("seal", "amb")):
            X = y[f"x_{s}_re"] + 1j * y[f"x_{s}_im"]
            Y = y[f"y_{s}_re"] + 1j * y[f"y_{s}_im"]
            assert abs(X - ur.X[0, k]) < 1e-12 * abs(ur.X[0, k])
            assert abs(Y - ur.Y[0, k]) < 1e-12 * abs(ur.Y[0, k])
    # static sag, against models/rotor's static deflection
    y = c.outputs_dict(c.evaluate_outputs(0.0, [], u=[0.0, 0.0], p=c.parameter_vector()))
    sd = static_deflection(red, gravity=9.81)
    assert y["y0_seal"] == pytest.approx(sd.y("seal"), rel=1e-12)
    assert y["x0_seal"] == 0.0 and y["speed_out"] == 1000.0
    # explicit matrices (example rotor): the matrices' own bend response
    er = example_rotor()
    c2 = harmonic.harmonic_rotor(er)
    for w in (600.0, 641.0):
        p = c2.parameter_vector({"speed": w, "gravity": 0.0})
        y = c2.outputs_dict(c2.evaluate_outputs(0.0, [], u=[psi.real, psi.imag], p=p))
        Z = np.array([y["x_seal_re"] + 1j * y["x_seal_im"], y["y_seal_re"] + 1j * y["y_seal_im"]])
        ref = er.at_speed(w).bend_response(np.array(1j * w), "complex") * psi
        assert np.max(np.abs(Z - ref)) < 1e-8 * np.max(np.abs(ref))


def _revolution_average_of_rub_heat(X, Y, x0, y0, params, speed, n=4000):
    """Brute force: rub_heat along the synchronous orbit, averaged over one revolution."""
    rh = rub_heat()
    keep = {q.name for q in rh.parameters}
    p = rh.parameter_vector({k: v for k, v in params.items() if k in keep} | {"speed": speed})
    tau = 2 * np.pi * np.arange(n) / n
    e = np.exp(1j * tau)
    u = np.vstack([x0 + np.real(X * e), y0 + np.real(Y * e),
                   np.real(1j * speed * X * e), np.real(1j * speed * Y * e)])
    out = np.array(rh.g.map(n)(np.zeros(n), np.zeros((0, n)), np.zeros((0, n)), u,
                               np.tile(p[:, None], (1, n))))
    names = [o.name for o in rh.outputs]
    Q, fc = out[names.index("Q_dot")], out[names.index("f_c")]
    th0, th1 = params.get("theta0", 0.0), params["half_arc"]
    W = np.mean(math.sin(th1) / th1 * np.exp(1j * th0) * Q * np.exp(-1j * tau))
    return W, Q.mean(), fc.mean(), fc.max(), np.mean(fc > 0)


RUB_CASES = {
    "intermittent": (1e-5 + 2e-6j, -2e-6 + 1e-5j, 0.0, 0.0, dict(k_seal=1e5)),
    "angled": (3e-5 + 1e-5j, 5e-6 - 2e-5j, 0.0, 0.0, dict(k_seal=4e6, mu=0.3, theta0=0.7,
                                                        half_arc=0.4)),
    "clearance_offset": (3e-5 + 1e-5j, 5e-6 - 2e-5j, 1e-6, -3e-6,
                         dict(k_seal=4e6, clearance=1e-5, theta0=-1.0)),
    "preload_partial": (3e-5 + 1e-5j, 5e-6 - 2e-5j, 0.0, 0.0, dict(k_seal=4e6, preload=50.0,
                                                                   theta0=2.0)),
    "preload_full": (3e-5 + 1e-5j, 5e-6 - 2e-5j, 0.0, 0.0, dict(k_seal=4e6, preload=500.0,
                                                                theta0=2.0)),
    "no_contact": (3e-5 + 1e-5j, 5e-6 - 2e-5j, 0.0, 0.0, dict(k_seal=4e6, clearance=1e-3)),
}


@pytest.mark.parametrize("case", sorted(RUB_CASES))
def test_mean_rub_is_the_revolution_average_of_rub_heat(case):
    X, Y, x0, y0, par = RUB_CASES[case]
    par = {"half_arc": 0.2618} | par
    mr = harmonic.mean_rub_heat()
    speed = 900.0
    y = mr.outputs_dict(mr.evaluate_outputs(
        0.0, [], u=[X.real, X.imag, Y.real, Y.imag, x0, y0, speed], p=mr.parameter_vector(par)))
    W = y["W_u"] + 1j * y["W_v"]
    Wb, Qb, fb, fpb, cfb = _revolution_average_of_rub_heat(X, Y, x0, y0, par, speed)
    scale_f = max(fpb, 1.0)
    if case == "no_contact":
        assert W == 0 and y["Q_mean"] == 0 and y["f_mean"] == 0 and y["contact_fraction"] == 0
        assert Wb == 0 and Qb == 0
        return
    # quadrature error of the brute force (4000 points, kinks at contact loss) ~ 1e-7
    assert abs(W - Wb) < 1e-6 * abs(Wb)
    assert y["Q_mean"] == pytest.approx(Qb, rel=1e-6)
    assert y["f_mean"] == pytest.approx(fb, abs=1e-6 * scale_f)
    assert y["f_peak"] == pytest.approx(fpb, rel=1e-6)
    assert y["contact_fraction"] == pytest.approx(cfb, abs=2.0 / 4000)
    assert y["Q_dot"] == pytest.approx(abs(W), rel=1e-14)
    assert y["theta_q"] == pytest.approx(np.angle(W), abs=1e-14)


def test_mean_rub_linear_limits_are_the_friction_element():
    mr = harmonic.mean_rub_heat()
    X, Y = 1e-6 + 2e-7j, -3e-7 + 1e-6j
    w, th0 = 900.0, 0.3
    eB, eF = 0.5 * (X - 1j * Y), 0.5 * (X + 1j * Y)

    def W(par):
        y = mr.outputs_dict(mr.evaluate_outputs(
            0.0, [], u=[X.real, X.imag, Y.real, Y.imag, 0.0, 0.0, w],
            p=mr.parameter_vector({"k_seal": 4e6, "theta0": th0} | par)))
        return y["W_u"] + 1j * y["W_v"]

    def fe(contact, f0=0.0):
        el = FrictionElement(friction_coefficient=0.2, stiffness=4e6, angle=th0,
                             half_arc=0.2618, rotor_radius=0.015, contact=contact,
                             static_force=f0)
        wB, wF = el.heat_moment_coefficients(1j * w, speed=w)
        return complex(wB * eB + wF * eF)

    # eq 25 heat rate: exactly the intermittent element (D/4)
    assert abs(W({"whirl_sliding": 0.0}) - fe("intermittent")) < 1e-12 * abs(fe("intermittent"))
    # never separating: exactly the preloaded element with its whirl-sliding term
    assert abs(W({"preload": 100.0}) - fe("preloaded", 100.0)) < 1e-12 * abs(fe("preloaded", 100))
    # whirl sliding of an intermittent contact: second order, of relative size |E|/R
    E = -X * math.sin(th0) + Y * math.cos(th0)
    rel = abs(W({}) - fe("intermittent")) / abs(fe("intermittent"))
    assert 0.1 * abs(E) / 0.015 < rel < 2.0 * abs(E) / 0.015


# ---------------------------------------------------------------------------
# slow-time co-simulation against Nyquist and the dominant pole


SPEEDS = [700.0, 760.0, 800.0, 820.0, 835.0, 850.0, 865.0, 880.0, 900.0, 950.0, 1000.0]


@pytest.mark.slow
def test_slow_time_spiral_agrees_with_nyquist_and_the_dominant_pole(spiral_scenario,
                                                                    spiral_loop):
    """11 speeds, 5 below and 6 above the threshold; linear amplitudes (initial bend 1 urad)."""
    assert sum(w < THRESHOLD for w in SPEEDS) >= 5 and sum(w > THRESHOLD for w in SPEEDS) >= 5
    rows = []
    for w in SPEEDS:
        scn = variant(spiral_scenario, speed=w, stop=120.0, interval=0.5,
                      rotor={"unbalance_eccentricity": 0.0},
                      initial={"thermal.bend_u[0]": 1e-6})
        res = execute_scenario(scn, quiet=True, fmu_resolver=resolver)
        assert not res.partial, res.error
        z = res["rotor.x_seal_re"] + 1j * res["rotor.x_seal_im"]
        fit = fit_spiral(res.time, z, window=(20.0, 120.0))
        ny = assess_stability(spiral_loop, w, keep_curves=False)
        rows.append((w, ny.stable, ny.nyquist_encirclements, fit.pole, ny.pole.s))
    for w, stable, n_enc, s_fit, s_pole in rows:
        assert (s_fit.real > 0) == (not stable), (w, s_fit, stable)
        assert n_enc == (0 if stable else 1)
        assert abs(s_fit.real - s_pole.real) <= 0.1 * abs(s_pole.real), (w, s_fit, s_pole)
        assert abs(s_fit.imag - s_pole.imag) <= 0.1 * abs(s_pole.imag), (w, s_fit, s_pole)


def _slow_time_model_pole(scn, speed: float) -> complex:
    """Exact pole of the slow-time model itself: the FMUs' realization with the gain g0."""
    hr = harmonic.rotor_harmonic()
    mr = harmonic.rub_mean()
    ph = hr.parameter_vector({"speed": speed, "unbalance_eccentricity": 0.0})
    pm = mr.parameter_vector(dict(scn.components["rub"].parameters))

    def W(psi):
        y = hr.outputs_dict(hr.evaluate_outputs(0.0, [], u=[psi.real, psi.imag], p=ph))
        ym = mr.outputs_dict(mr.evaluate_outputs(
            0.0, [], u=[y["x_seal_re"], y["x_seal_im"], y["y_seal_re"], y["y_seal_im"],
                        y["x0_seal"], y["y0_seal"], speed], p=pm))
        return ym["W_u"] + 1j * ym["W_v"]

    g = W(1e-6 + 0j) / 1e-6
    assert abs(W(1e-6j) / 1e-6j - g) < 1e-9 * abs(g)    # complex-linear (whirl_sliding = 0)
    real = build_realization(ThermalSection.from_table1(), n_modes=24, n_elements=60)
    ev = np.linalg.eigvals(np.diag(real.poles).astype(complex)
                           + g * np.outer(real.residues, np.ones(real.n_modes)))
    return complex(ev[np.argmax(ev.real)])


def test_spiral_rate_converges_first_order_in_the_communication_step(spiral_scenario):
    """Explicit coupling holds the heat input over a step: an O(step) error, slope 1."""
    w = 900.0
    exact = _slow_time_model_pole(spiral_scenario, w)
    steps = [0.2, 0.1, 0.05]
    err = []
    for h in steps:
        scn = variant(spiral_scenario, speed=w, stop=100.0, step=h, interval=0.2,
                      rotor={"unbalance_eccentricity": 0.0},
                      thermal_build={"n_substeps": max(1, int(round(h / 0.0025)))},
                      initial={"thermal.bend_u[0]": 1e-6})
        res = execute_scenario(scn, quiet=True, fmu_resolver=resolver)
        z = res["rotor.x_seal_re"] + 1j * res["rotor.x_seal_im"]
        err.append(abs(fit_spiral(res.time, z, window=(20.0, 100.0)).pole - exact))
    slope = np.polyfit(np.log(steps), np.log(err), 1)[0]
    assert 0.9 < slope < 1.1, (err, slope)
    # at the scenarios' 0.05 s step the pole is off by 0.5 % of |s| (mostly in Im s)
    assert err[-1] < 1e-2 * abs(exact)


# ---------------------------------------------------------------------------
# full time domain against slow time


#: the reduced rotor of the full time-domain comparison: modes below 20 krad/s without the
#: static correction (whose 364 krad/s vectors would need RK4 steps below 7.7 us)
TD_ROTOR = {"cutoff": 2e4, "static_correction": False}


def _full_time_domain_growth(speed, k, *, dt=5e-5, t_end=8.0, every=200):
    rot = harmonic.rotor_fe_seal(**TD_ROTOR)
    sysc = compose("spiral_td", {"rotor": rot, "rub": rub_heat(),
                                 "thermal": thermal_bend(rotor_angle="input")},
                   [("rotor.x_seal", "rub.x"), ("rotor.y_seal", "rub.y"),
                    ("rotor.vx_seal", "rub.vx"), ("rotor.vy_seal", "rub.vy"),
                    ("rub.Q_dot", "thermal.Q_dot"), ("rub.theta_q", "thermal.theta_q"),
                    ("rotor.angle", "thermal.phi_r"),
                    ("thermal.psi_u", "rotor.psi_u"), ("thermal.psi_v", "rotor.psi_v")])
    p = sysc.parameter_vector({"rotor.unbalance_eccentricity": 0.0, "rotor.gravity": 0.0,
                               "rotor.speed": speed, "rub.k_seal": k, "rub.speed": speed,
                               "thermal.heat_arc": 0.2618})
    step = rk4_step_function(sysc)
    x, t = ca.MX.sym("x", sysc.n_x), ca.MX.sym("t")
    u0 = np.zeros(sysc.n_u)
    xn = step(t, x, ca.DM.zeros(0, 1), u0, u0, p, dt)
    F = ca.Function("F", [ca.vertcat(t, x)], [ca.vertcat(t + dt, xn)])
    z = ca.MX.sym("z", sysc.n_x + 1)
    G = ca.Function("G", [z], [F.mapaccum("block", every)(z)[:, -1]])
    run = G.mapaccum("run", int(round(t_end / dt / every)))
    x0 = sysc.start_vector()
    x0[sysc.index("states", "thermal.bend_u[0]")] = 1e-5
    traj = np.array(run(np.r_[0.0, x0]))
    ts, X = traj[0], traj[1:]
    n = 24
    psi = (X[[sysc.index("states", f"thermal.bend_u[{m}]") for m in range(n)]].sum(axis=0)
           + 1j * X[[sysc.index("states", f"thermal.bend_v[{m}]") for m in range(n)]].sum(axis=0))
    return fit_spiral(ts, psi, window=(3.0, t_end), steady=0.0)


@pytest.mark.slow
def test_full_time_domain_growth_agrees_with_slow_time(spiral_scenario):
    """No unbalance: the bend spirals about 0; rotor-frame bend fitted over 3..8 s."""
    w, k = 1000.0, 8e6
    full = _full_time_domain_growth(w, k)
    # 10 ms steps: the O(step) coupling error is 1 % of this fast pole at the usual 50 ms
    scn = variant(spiral_scenario, speed=w, stop=8.0, step=0.01, interval=0.05,
                  thermal_build={"n_substeps": 4},
                  rotor={"unbalance_eccentricity": 0.0, "gravity": 0.0}, rotor_build=TD_ROTOR,
                  rub={"whirl_sliding": 1.0, "k_seal": k},
                  initial={"thermal.bend_u[0]": 1e-5})
    res = execute_scenario(scn, quiet=True, fmu_resolver=resolver)
    psi = res["thermal.psi_u"] + 1j * res["thermal.psi_v"]
    slow = fit_spiral(res.time, psi, window=(3.0, 8.0), steady=0.0)
    pole = dominant_pole(loop_from_scenario(scn)[0], w)
    print(f"full {full.pole:.5f}, slow {slow.pole:.5f}, pole {pole.s:.5f}")
    assert full.growth_rate > 0 and slow.growth_rate > 0
    assert full.growth_rate == pytest.approx(slow.growth_rate, rel=0.01)
    assert full.spiral_rate == pytest.approx(slow.spiral_rate, rel=0.02)
    assert slow.growth_rate == pytest.approx(pole.growth_rate, rel=0.005)
    assert full.growth_rate == pytest.approx(pole.growth_rate, rel=0.01)


# ---------------------------------------------------------------------------
# the scenarios end to end


@pytest.mark.slow
def test_thermal_short_checks_the_slow_time_averaging(tmp_path):
    r = run_scenario("thermal_short", out_dir=tmp_path, quiet=True, fmu_resolver=resolver)
    assert not r.partial, r.error
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert "summary_error" not in summary
    chk = summary["averaging_check"]
    # after 0.3 s the rotor transient is down to 1e-7; the bend drifts by ~1e-4 over the
    # 4-revolution window: the time-domain orbit and heat agree with the slow-time components
    assert chk["vector_rel_diff"] < 2e-3
    assert chk["heat_rel_diff"] < 2e-3
    assert abs(complex(*chk["bend_rad"])) == pytest.approx(2e-4, rel=0.05)
    assert summary["model"] == "time-domain"


def test_thermal_spiral_scenario_summary_and_figure(tmp_path):
    r = run_scenario("thermal_spiral", out_dir=tmp_path / "run", quiet=True,
                     fmu_resolver=resolver)
    assert not r.partial, r.error
    s = json.loads((tmp_path / "run" / "summary.json").read_text())
    sp, lin = s["spiral"], s["linear_pole"]
    assert s["model"] == "slow-time" and lin["converged"]
    assert sp["growth_rate_per_s"] == pytest.approx(lin["growth_rate_per_s"], rel=0.01)
    assert sp["spiral_rate_rad_s"] == pytest.approx(lin["spiral_rate_rad_s"], rel=0.02)
    assert sp["fit_residual"] < 1e-6
    assert s["vibration"]["amplitude_ratio"] > 10      # 3.4 um -> ~0.1 mm
    assert -2.2 < sp["turns_in_window"] < -1.5          # against the rotation
    # the hook draws the spiral when given a folder
    out = summarize(r.results, **dict(r.scenario.summary.options), out_dir=tmp_path)
    png = Path(out["plots"]["spiral"])
    assert png.is_file() and png.read_bytes()[:4] == b"\x89PNG"


def test_rotorcosim_run_thermal_spiral_with_the_registry_entries(tmp_path, monkeypatch, capsys):
    """``rotorcosim run thermal_spiral`` once the slow-time builtins are registered."""
    from rotorcosim.studies import cli
    from rotorcosim.models import registry

    for name in ("rotor_harmonic", "rub_mean", "rotor_fe_seal"):
        monkeypatch.setitem(registry.BUILTIN, name, f"rotorcosim.models.thermal.harmonic:{name}")
    assert cli.main(["run", "thermal_spiral", "--out", str(tmp_path), "-q"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "complete" and "summary_error" not in s
    assert s["spiral"]["growth_rate_per_s"] > 0
    assert (tmp_path / "results.h5").is_file()
