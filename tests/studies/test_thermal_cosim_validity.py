"""Validity of the slow-time (quasi-static rotor) model on a lightly damped rotor.

``example_rotor`` (beam rotor, first critical 641.4 rad/s, rotor pole damping 1.2 1/s) with
the compliant ``[seal]`` element has its lower threshold at 630.593 rad/s. The slow-time
co-simulation (harmonic FMU of the explicit matrices + revolution-averaged rub + thermal FMU)
always reproduces the pole of its own quasi-static model; it matches the exact closed-loop
pole (Nyquist, eq 41) within 10 % where ``quasi_static_ratio = |s| / min |i Omega - lambda_k|``
is small, and ``rotorcosim stability``'s ratio flags the speeds near the critical where it
does not.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rotorcosim.cosim.run import execute_scenario
from rotorcosim.cosim.scenario import ComponentSpec
from rotorcosim.cosim.loading import load_scenario
from rotorcosim.studies.spiral import fit_spiral
from rotorcosim.studies.stability import stability_report
from rotorcosim.cosim.system import resolve_builtin_fmu
from rotorcosim.fmus import build_fmu
from rotorcosim.models.registry import split_build_options
from rotorcosim.models.thermal import harmonic
from rotorcosim.models.thermal.realization import build_realization
from rotorcosim.models.thermal.section import ThermalSection
from rotorcosim.optimization.thermal_stability import example_loop, example_rotor

SPEEDS = [615.0, 625.0, 629.0, 632.0, 634.0, 636.0, 640.0]


def _resolver(name, **options):
    if name in ("rotor_harmonic", "rub_mean", "rotor_fe_seal"):
        builder, model = split_build_options(options)
        return Path(build_fmu(getattr(harmonic, name)(**model), **builder))
    return resolve_builtin_fmu(name, **options)


@pytest.fixture(scope="module")
def example_scenario():
    """thermal_spiral with the example rotor's harmonic FMU and the [seal] default element."""
    fmu = build_fmu(harmonic.harmonic_rotor(example_rotor(), name="rotor_example"),
                    n_substeps=1)
    scn = load_scenario("thermal_spiral")
    comps = dict(scn.components)
    comps["rotor"] = ComponentSpec("rotor", str(fmu), {"unbalance_eccentricity": 0.0})
    rub = comps["rub"]
    comps["rub"] = dataclasses.replace(rub, parameters={**rub.parameters, "k_seal": 1e5})
    return dataclasses.replace(scn, components=comps,
                               experiment=dataclasses.replace(scn.experiment, stop_time=40.0),
                               outputs=dataclasses.replace(scn.outputs, interval=0.25),
                               initial={"thermal.bend_u[0]": 1e-6})


REAL = build_realization(ThermalSection.from_table1(), n_modes=24, n_elements=60)  # the FMU's


def _quasi_static_poles(loop, speed, step):
    """Poles of the slow-time model: continuous, and as co-simulated (heat held over a step).

    The quasi-static loop is ``a' = P a + r g psi``, ``psi = sum a`` with the heat gain
    ``g = W / psi`` at ``s = 0``; explicit coupling holds ``W_k = g psi_k`` over each step,
    ``a_{k+1} = e^{P h} a_k + P^-1 (e^{P h} - 1) r g psi_k``, exactly.
    """
    g = complex(loop.heat_gain(np.array(0j), speed=speed))
    p, r = REAL.poles, REAL.residues
    ones = np.ones(p.size)
    ev = np.linalg.eigvals(np.diag(p).astype(complex) + g * np.outer(r, ones))
    e = np.exp(p * step)
    evd = np.linalg.eigvals(np.diag(e).astype(complex) + g * np.outer((e - 1) / p * r, ones))
    zd = evd[np.argmax(np.abs(evd))]
    return complex(ev[np.argmax(ev.real)]), complex(np.log(zd)) / step


@pytest.mark.slow
def test_slow_time_model_is_valid_where_the_quasi_static_ratio_is_small(example_scenario):
    loop = example_loop()
    records, thresholds, _ = stability_report(loop, SPEEDS)
    assert thresholds == [pytest.approx(630.593, abs=1e-3)]
    for w, rec in zip(SPEEDS, records):
        scn = dataclasses.replace(example_scenario, components={
            **example_scenario.components,
            "rotor": dataclasses.replace(example_scenario.components["rotor"],
                                         parameters={"unbalance_eccentricity": 0.0,
                                                     "speed": w})})
        res = execute_scenario(scn, quiet=True, fmu_resolver=_resolver)
        assert not res.partial, res.error
        z = res["rotor.x_seal_re"] + 1j * res["rotor.x_seal_im"]
        fit = fit_spiral(res.time, z, window=(10.0, 40.0), steady=0.0)
        exact = complex(rec["dominant_pole"]["real"], rec["dominant_pole"]["imag"])
        quasi, cosim = _quasi_static_poles(loop, w, scn.experiment.step)
        ratio = rec["quasi_static_ratio"]
        # the co-simulation solves its own model exactly (up to the thermal FMU's RK4
        # substeps); the explicit coupling moves the pole by O(step) from the continuous one
        assert abs(fit.pole - cosim) < 1e-4 * abs(cosim), (w, fit.pole, cosim)
        assert abs(cosim - quasi) < 0.05 * abs(quasi), (w, cosim, quasi)
        if ratio < 0.05:
            assert (fit.growth_rate > 0) == (not rec["stable"]), (w, fit.pole)
            assert abs(fit.growth_rate - exact.real) <= 0.1 * abs(exact.real), (w, fit.pole, exact)
        else:
            # next to the critical speed the rotor's own dynamics are as slow as the spiral:
            # the quasi-static rotor is not valid there, and the ratio says so
            assert w == 640.0 and ratio > 0.3
            assert abs(fit.growth_rate - exact.real) > 0.3 * abs(exact.real)
