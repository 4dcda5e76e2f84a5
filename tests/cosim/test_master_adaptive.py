"""Adaptive communication steps: error control with rollback, contact onset, the tick grid.

The contact case: a 0.1 kg mass on a 100 N/m spring moving at 1 m/s towards a
rigid wall 10 mm away, with Hertz contact (1e9 N/m^1.5, Hunt-Crossley damping).
The mass and the wall are separate FMUs (the wall outputs the contact force
and the gap, direct feedthrough of the position). The free motion allows
steps of ~0.3 ms, the impact (~0.35 ms long, ~1 kN) needs steps of ~0.1 us.
Reference: the monolithic model of the same equations (compose + CVODES).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorcosim.cosim.master.adaptive import Adaptive
from rotorcosim.cosim.master.algorithms import Jacobi
from rotorcosim.cosim.master.events import Event
from rotorcosim.cosim.run import simulate
from rotorcosim.cosim.scenario import ScenarioError
from mock_slave import MockSlave
from rotorcosim.cosim.system import System
from rotorcosim.cosim.master.ticks import TICKS_PER_SECOND

# -- mock slaves: the grid, events, crossings -------------------------------------------


def integrator(name="ramp"):
    """y' = rate (tunable parameter), integrated exactly; y is recorded."""
    return MockSlave(name, outputs=["y"], parameters={"rate": 1.0}, tunable=["rate"],
                     states={"y": 0.0}, step=lambda t, h, x, u, p: x.update(y=x["y"] + p["rate"] * h))


def test_scheduled_events_and_output_points_are_never_stepped_over():
    m = integrator()
    alg = Adaptive(step=0.05, min_step=0.001, max_step=0.4, record_steps=True)
    res = simulate(System({"ramp": m}), alg, stop_time=1.0, interval=0.25,
                   events=[Event(0.35, {"ramp.rate": -2.0})])
    assert not res.partial, res.error
    np.testing.assert_array_equal(res.time, [0.0, 0.25, 0.5, 0.75, 1.0])
    # exact piecewise-linear answer: the event acts at 0.35 exactly
    t = res.time
    np.testing.assert_allclose(res["ramp.y"], np.where(t <= 0.35, t, 0.35 - 2 * (t - 0.35)),
                               rtol=0, atol=1e-15)
    starts = [T for T, _ in alg.step_log]
    assert 350_000_000 in starts  # a step begins at the event tick
    ends = {T + H for T, H in alg.step_log}
    assert {250_000_000, 500_000_000, 750_000_000, 1_000_000_000} <= ends
    assert all(isinstance(T, int) and isinstance(H, int) for T, H in alg.step_log)
    assert max(H for _, H in alg.step_log) <= 400_000_000


def test_a_zero_crossing_is_located_to_the_resolution():
    """g(t) = 0.7 - t^2 (a mock 'gap'): the linear prediction of its zero is late, so the
    step that crosses is rejected and repeated up to just past the crossing at sqrt(0.7)."""
    g = MockSlave("probe", outputs=["g"], states={"tau": 0.0},
                  step=lambda t, h, x, u, p: x.update(tau=t + h),
                  output=lambda t, x, u, p: {"g": 0.7 - x["tau"] ** 2})
    t_cross = math.sqrt(0.7)
    res_s = 1e-6
    alg = Adaptive(step=0.5, min_step=1e-7, max_step=0.5, indicators=["probe.g"],
                   event_resolution=res_s, record_steps=True)
    res = simulate(System({"probe": g}), alg, stop_time=2.0, interval=2.0)
    assert not res.partial, res.error
    st = res.metadata["statistics"]
    ends = np.array([(T + H) / TICKS_PER_SECOND for T, H in alg.step_log])
    lengths = np.array([H / TICKS_PER_SECOND for _, H in alg.step_log])
    k = int(np.argmax(ends >= t_cross))  # the step in which g changes sign
    print(f"crossing step ends at {ends[k]!r} s, length {lengths[k]:.3e} s; event rejections "
          f"{st['event_rejections']}, steps {st['communication_steps']}")
    assert t_cross <= ends[k] <= t_cross + res_s
    assert st["event_rejections"] >= 1
    assert lengths[k + 1:].max() > 0.1  # away from the crossing the steps grow again


def test_bad_options_are_rejected():
    with pytest.raises(ValueError, match=r"min_step: expected at most step = 0.001 s"):
        Adaptive(step=1e-3, min_step=1e-2)
    with pytest.raises(ValueError, match="max_step: expected at least min_step"):
        Adaptive(step=1e-3, min_step=1e-4, max_step=1e-5)
    with pytest.raises(ValueError, match="whole number of nanoseconds"):
        Adaptive(step=1e-3, min_step=1.5e-10)
    with pytest.raises(ValueError, match="indicators: expected a sequence"):
        Adaptive(step=1e-3, indicators="a.gap")
    m = integrator()
    with pytest.raises(ScenarioError, match=r"indicators\[0\]: ramp.rate is a Real parameter"):
        simulate(System({"ramp": m}), Adaptive(step=0.1, indicators=["ramp.rate"]),
                 stop_time=1.0)


# -- the contact case with real FMUs ---------------------------------------------------

fmus = pytest.importorskip("rotorcosim.fmus")

from rotorcosim.models.compose import compose  # noqa: E402
from rotorcosim.models.examples import hertz_wall, spring_mass_body  # noqa: E402
from rotorcosim.models.simulate import simulate as simulate_model  # noqa: E402

T_END = 0.03
GRID = 1e-4
CONNECTIONS = [("b.x", "w.x"), ("b.v", "w.v"), ("w.f", "b.f")]
NOMINAL = {"b.x": 1e-2, "b.v": 1.0, "w.f": 100.0}


def body():
    return spring_mass_body()


def wall():
    return hertz_wall()


@pytest.fixture(scope="module")
def paths():
    return {"b": fmus.build_fmu(body(), n_substeps=4), "w": fmus.build_fmu(wall())}


@pytest.fixture(scope="module")
def reference():
    mono = compose("body_wall", {"b": body(), "w": wall()}, CONNECTIONS)
    t = np.arange(round(T_END / GRID) + 1) * GRID
    res = simulate_model(mono, t, rtol=1e-11, atol=1e-14)
    gap = res.output("w.gap")
    i = int(np.argmax(gap < 0))
    t_on = t[i - 1] + GRID * gap[i - 1] / (gap[i - 1] - gap[i])
    j = i + int(np.argmax(gap[i:] > 0))
    t_off = t[j - 1] + GRID * gap[j - 1] / (gap[j - 1] - gap[j])
    return t, res.output("b.x"), t_on, t_off


def run(paths, alg, interval=1e-3):
    s = System({"b": paths["b"], "w": paths["w"]}, CONNECTIONS)
    res = simulate(s, alg, stop_time=T_END, variables=["b.x", "w.f"], interval=interval)
    assert not res.partial, res.error
    return res


def error(res, reference):
    t, x, _, _ = reference
    idx = np.rint(res.time / GRID).astype(int)
    return float(np.max(np.abs(res["b.x"] - x[idx])) / np.max(np.abs(x)))


def test_adaptive_steps_reject_and_recover_at_contact_onset(paths, reference):
    _, _, t_on, t_off = reference
    alg = Adaptive(step=GRID, min_step=1e-8, max_step=1e-3, tolerance=1e-4,
                   indicators=["w.gap"], nominal=NOMINAL, record_steps=True)
    res = run(paths, alg)
    st = res.metadata["statistics"]
    log = np.array(alg.step_log, dtype=float) / TICKS_PER_SECOND
    starts, lengths = log[:, 0], log[:, 1]
    rej = [(T / TICKS_PER_SECOND, H / TICKS_PER_SECOND, why) for T, H, why, _ in alg.rejections]
    at_onset = [r for r in rej if abs(r[0] - t_on) < 1e-6]
    err = error(res, reference)
    before = lengths[starts + lengths < t_on - 1e-3]
    inside = lengths[(starts > t_on) & (starts + lengths < t_off)]
    after = lengths[starts > t_off + 3e-3]
    boundary = np.min(np.abs(starts - t_on))
    print(f"onset {t_on:.8f} s, contact until {t_off:.6f} s; a step starts {boundary:.2e} s "
          f"from the onset; rejections there: {[(round(h, 9), w) for _, h, w in at_onset]}")
    print(f"steps: before {before.min():.2e}..{before.max():.2e}, in contact "
          f"{inside.min():.2e}..{inside.max():.2e}, after {after.min():.2e}..{after.max():.2e}; "
          f"{st['communication_steps']} accepted, {st['rejected_steps']} rejected, error {err:.2e}")
    # the approach of the gap brings a step boundary onto the onset
    assert boundary < 1e-7
    # the first contact step is rejected (force error) and shortened until accepted
    assert len(at_onset) >= 2 and all(w == "error" for _, _, w in at_onset)
    assert at_onset[-1][1] < 0.2 * at_onset[0][1]
    # free flight in big steps, the contact in small ones, and big steps again after it
    assert before.max() > 1e-4 and after.max() > 1e-4
    assert inside.max() < 2e-6
    assert st["forced_steps"] == 0
    assert err < 2e-4


def test_adaptive_reaches_fixed_step_accuracy_with_far_fewer_steps(paths, reference):
    fixed = run(paths, Jacobi(step=2e-6, extrapolation="linear"))
    adaptive = run(paths, Adaptive(step=GRID, min_step=1e-8, max_step=1e-3, tolerance=1e-4,
                                   indicators=["w.gap"], nominal=NOMINAL))
    zoh = run(paths, Jacobi(step=1e-6))
    n_f = fixed.metadata["statistics"]["communication_steps"]
    n_a = adaptive.metadata["statistics"]["communication_steps"]
    e_f, e_a, e_z = error(fixed, reference), error(adaptive, reference), error(zoh, reference)
    print(f"fixed 2 us, linear: error {e_f:.2e} in {n_f} steps; adaptive: {e_a:.2e} in {n_a} "
          f"steps ({n_f / n_a:.0f}x fewer); fixed 1 us zero-order hold: {e_z:.2e}")
    assert e_a <= e_f
    assert 3 * n_a <= n_f


def test_adaptive_with_iterative_coupling_is_more_accurate_at_the_same_steps(paths, reference):
    kw = dict(step=GRID, min_step=1e-8, max_step=1e-3, tolerance=1e-4, indicators=["w.gap"],
              nominal=NOMINAL)
    explicit = run(paths, Adaptive(**kw))
    from rotorcosim.cosim.master.coupling import IQNILS

    iterated = run(paths, Adaptive(**kw, coupling=IQNILS(), coupling_tolerance=1e-8))
    se, si = (r.metadata["statistics"] for r in (explicit, iterated))
    ee, ei = error(explicit, reference), error(iterated, reference)
    print(f"explicit: {se['communication_steps']} steps, error {ee:.2e}; IQN-ILS: "
          f"{si['communication_steps']} steps, {si['mean_iterations']:.2f} iterations/step, "
          f"error {ei:.2e}")
    assert si["unconverged_steps"] == 0
    assert ei < 0.5 * ee
    assert math.isclose(si["communication_steps"], se["communication_steps"], rel_tol=0.2)
